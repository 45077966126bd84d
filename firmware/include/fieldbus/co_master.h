/*
 * fieldbus/co_master.h — the CANopen master of primo (CiA 301 NMT master,
 * SDO client, SYNC producer, heartbeat and EMCY consumer; CiA 402 drive
 * handling in cyclic synchronous position mode; the cell's CiA 401 digital
 * I/O node and CiA 406 linear encoder). C99, no heap, no clock:
 * the caller passes every received frame and the time in, and gets the
 * frames to send out. Caller-owned state (co_master_t), const config.
 *
 * Use (one control cycle; the board does the I/O):
 *
 *   co_master_init(&m, &cfg);
 *   loop:                                  // boot: until phase OPERATIONAL
 *       co_master_rx(&m, &frame, now);     //   for every frame received
 *       co_master_poll(&m, now, &tx);      //   SDO/NMT progress, timers
 *       send tx; pop and report events
 *   cycle:                                 // phase OPERATIONAL
 *       co_master_cycle_begin(&m, now, &tx);   // SYNC (+ own heartbeat)
 *       send tx; co_master_rx() each frame until co_master_cycle_complete()
 *       or the board's timeout
 *       co_master_cycle_end(&m, now, &in);     // working counter, decode
 *       ... compute set-points ...
 *       co_master_cycle_outputs(&m, &out, &tx); // RPDOs
 *       send tx; pop and report events
 *
 * Positions on the bus are drive units (encoder increments at the motor);
 * the master converts with cfg.units_per_rad, so its users see rad, rad/s,
 * N m, N, m.
 */
#ifndef FIELDBUS_CO_MASTER_H
#define FIELDBUS_CO_MASTER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fieldbus/co_frame.h"
#include "primo/config.h"
#include "primo/err.h"

#ifdef __cplusplus
extern "C" {
#endif

enum co_profile {
	CO_PROFILE_CLASSIC = 0, /* CAN 2.0A, 8-byte PDOs: RPDO1 = 0x6040 + 0x607A, TPDO1 = 0x6041 + 0x6064,
	                           TPDO2 = 0x606C + 0x6077 */
	CO_PROFILE_FD = 1       /* CAN FD + BRS: RPDO1 = 0x6040, 0x607A, 0x60B1, 0x60B2 (12 bytes),
	                           TPDO1 = 0x6041, 0x6064, 0x606C, 0x6077 (12 bytes) */
};

enum co_node_kind {
	CO_NODE_DRIVE = 0, /* CiA 402 servo drive of one joint */
	CO_NODE_FT = 1,    /* F/T sensor: 0x2000:1..6 mN / mN m, 0x2002 status */
	CO_NODE_DIST = 2,  /* distance sensor: 0x2100 um, 0x2101 status */
	CO_NODE_IO = 3,    /* CiA 401 digital I/O of the cell: TPDO1 0x6000:1 (event-driven,
	                      event timer 100 ms), RPDO1 0x6200:1 */
	CO_NODE_ENC = 4    /* CiA 406 linear absolute encoder of the conveyor: TPDO1 0x6004
	                      (1 um) + 0x6030:1 (0.1 mm/s), every 10th SYNC */
};

/* The cell I/O node's TPDO: event timer 0x1800:5 (ms) and inhibit time
 * 0x1800:3 (100 us); the master's output RPDO is refreshed at the same
 * period. The encoder sends on every CO_ENC_SYNC_DIV-th SYNC (type 10).
 * Valid: an I/O TPDO within CO_CELL_VALID_PERIODS event-timer periods, an
 * encoder sample within CO_CELL_VALID_PERIODS x CO_ENC_SYNC_DIV cycles. */
#define CO_IO_EVENT_TIMER_MS 100u
#define CO_IO_INHIBIT_100US 10u
#define CO_ENC_SYNC_DIV 10u
#define CO_CELL_VALID_PERIODS 3u

typedef struct co_node_cfg {
	uint8_t id;               /* node-ID 1..127 */
	enum co_node_kind kind;
	uint8_t axis;             /* drives: joint index 0..PRIMO_MAX_AXES-1 */
	uint32_t device_type;     /* expected 0x1000 */
	uint32_t vendor_id;       /* expected 0x1018:1, 0 = not checked */
	uint32_t product_code;    /* expected 0x1018:2, 0 = not checked */
	bool required;            /* sensors, CO_NODE_IO, CO_NODE_ENC: its events during operation
	                             (TPDO missing, bad frame, heartbeat lost, NMT state, EMCY) are
	                             fatal; false: reported, not fatal, its inputs marked not valid,
	                             and once silent for max_missed_tpdo cycles its TPDOs are not
	                             waited for (co_master_cycle_complete). Drives are always
	                             required. co_master_cfg_default sets true. */
} co_node_cfg_t;

typedef struct co_master_cfg {
	uint8_t n_nodes;
	co_node_cfg_t node[CO_MAX_NODES];
	uint8_t n_axes;               /* drives among the nodes, one per axis 0..n_axes-1 */
	enum co_profile profile;
	uint32_t cycle_us;            /* SYNC period; written to 0x1006 semantics and 0x60C2 */
	uint8_t master_id;            /* the master's own node-ID for its heartbeat (e.g. 0x7F) */
	uint16_t node_heartbeat_ms;   /* 0x1017 written to every node */
	uint16_t master_heartbeat_ms; /* the master's heartbeat period; nodes consume it (0x1016)
	                                 with 3x this as their timeout; 0 = off */
	uint32_t hb_timeout_us;       /* a node's heartbeat older than this is lost (0 = 3x 0x1017) */
	uint32_t boot_timeout_us;     /* every node's boot-up within this */
	uint32_t sdo_timeout_us;      /* per SDO request */
	uint8_t sdo_retries;          /* re-sends of a timed-out request */
	uint8_t max_missed_tpdo;      /* this many missing cycles in a row of one TPDO: fault */
	int16_t abort_connection;     /* 0x6007 written to the drives */
	double units_per_rad[PRIMO_MAX_AXES];
	double q_min_rad[PRIMO_MAX_AXES]; /* software position limits 0x607D */
	double q_max_rad[PRIMO_MAX_AXES];
	double following_window_rad;  /* 0x6065 */
	uint16_t following_timeout_ms;/* 0x6066 */
	double max_abs_velocity_rad_s;/* decoded inputs beyond this are "absurd" */
	bool sync_first;              /* lockstep: one SYNC before the NMT reset (a lockstep
	                                 plant's timers run on the wall clock until its first
	                                 SYNC; after it, on simulated time: deterministic) */
} co_master_cfg_t;

/* Fills cfg with the defaults of primo's cell: drives 1..6 (device type
 * 0x00020192), F/T 16 and distance 17 (0x00000194), classic profile at the
 * given cycle, units 2^20 * 100 / (2 pi) per rad, heartbeats 100 ms, and
 * the other fields as documented above. The caller then sets the limits. */
void co_master_cfg_default(co_master_cfg_t *cfg, enum co_profile profile, uint32_t cycle_us);

/* Appends the cell's I/O node 18 (CO_NODE_IO, device type 0x00030191,
 * product 0x0401) and the conveyor encoder 19 (CO_NODE_ENC, 0x00050196,
 * product 0x0406), vendor 0xA5, both not required. Without room for both
 * (CO_MAX_NODES) it appends nothing and sets cfg->n_nodes = 0, so that
 * co_master_init() refuses the cfg. */
void co_master_cfg_add_cell_io(co_master_cfg_t *cfg);

enum co_phase {
	CO_PHASE_INIT = 0,    /* nothing sent yet */
	CO_PHASE_BOOT,        /* NMT reset communication sent, waiting for boot-ups */
	CO_PHASE_IDENTIFY,    /* reading 0x1000 / 0x1018 of every node */
	CO_PHASE_CONFIGURE,   /* SDO writes (heartbeats, 0x6007, 0x60C2, 0x6060, limits, PDOs) */
	CO_PHASE_START,       /* NMT start sent */
	CO_PHASE_OPERATIONAL, /* cyclic: SYNC, PDOs */
	CO_PHASE_FAILED       /* boot failed: the events say why; nothing more is sent */
};

/* CiA 402 power states, decoded from the statusword */
enum co_402_state {
	CO_402_UNKNOWN = 0,
	CO_402_NOT_READY,
	CO_402_SWITCH_ON_DISABLED,
	CO_402_READY_TO_SWITCH_ON,
	CO_402_SWITCHED_ON,
	CO_402_OPERATION_ENABLED,
	CO_402_QUICK_STOP_ACTIVE,
	CO_402_FAULT_REACTION_ACTIVE,
	CO_402_FAULT
};

/* What the master drives its drives toward (controlword sequencing). */
enum co_drive_cmd {
	CO_DRIVE_CMD_DISABLE = 0,   /* shutdown: READY TO SWITCH ON, power off */
	CO_DRIVE_CMD_ENABLE,        /* shutdown -> switch on -> enable operation */
	CO_DRIVE_CMD_QUICK_STOP,    /* quick stop (0x605A decides the ramp) */
	CO_DRIVE_CMD_FAULT_RESET    /* rising edge of bit 7, then ENABLE */
};

enum co_event_kind {
	CO_EV_BOOT_DONE = 0,     /* every node configured and started */
	CO_EV_BOOT_TIMEOUT,      /* node did not boot within boot_timeout_us */
	CO_EV_IDENTITY,          /* 0x1000/0x1018 differ: code = index, detail = value read */
	CO_EV_SDO_ABORT,         /* detail = abort code, code = index, sub = subindex */
	CO_EV_SDO_TIMEOUT,       /* code = index, sub = subindex */
	CO_EV_EMCY,              /* code = EMCY error code, detail = error register | manufacturer bytes */
	CO_EV_HEARTBEAT_LOST,    /* no heartbeat for hb_timeout_us */
	CO_EV_NODE_STATE,        /* unexpected NMT state or boot-up during operation, detail = state */
	CO_EV_TPDO_MISSING,      /* max_missed_tpdo cycles in a row without a TPDO, code = COB-ID */
	CO_EV_DRIVE_FAULT,       /* drive in FAULT, code = 0x603F (from its EMCY) when known */
	CO_EV_FOLLOWING_ERROR,   /* statusword bit 13 in CSP */
	CO_EV_BUS_OFF,           /* the controller went bus-off (error frame / status) */
	CO_EV_BUS_ERROR,         /* error passive / warning / protocol errors, detail = class */
	CO_EV_BAD_INPUT,         /* a decoded input non-finite or absurd, code = COB-ID */
	CO_EV_DUPLICATE          /* a TPDO twice in one cycle (two senders of one COB-ID), code = COB-ID */
};

typedef struct co_event {
	enum co_event_kind kind;
	bool fatal;       /* the arm must be stopped */
	uint8_t node;     /* node-ID, 0 = the bus / the master */
	uint8_t sub;
	uint16_t code;
	uint32_t detail;
	uint64_t time_us; /* the time passed in when it was detected */
} co_event_t;

typedef struct co_drive_in {
	uint16_t statusword;
	enum co_402_state state;
	double q_rad;          /* position actual 0x6064 */
	double dq_rad_s;       /* velocity actual 0x606C (0 when not received) */
	double torque_permille;/* 0x6077 */
	bool fresh;            /* every TPDO of this drive arrived this cycle */
} co_drive_in_t;

typedef struct co_inputs {
	co_drive_in_t drive[PRIMO_MAX_AXES];
	double wrench[6];      /* F/T: Fx Fy Fz N, Tx Ty Tz N m, sensor frame */
	uint8_t ft_status;     /* 0x2002 bits when mapped, else 0 */
	bool ft_fresh;
	double dist_m;         /* distance sensor */
	uint8_t dist_status;   /* 0x2101: bit 0 fault, bit 1 no target in range */
	bool dist_fresh;
	/* the cell's I/O node (its event-driven TPDO is not in the working counter) */
	uint8_t din;           /* 0x6000:1: bit 0 din1 .. bit 7 din8 (the last received; 0 before) */
	bool din_valid;        /* a TPDO within the last 3 x 100 ms and the node OPERATIONAL */
	/* the conveyor encoder (1 TPDO in 10 cycles, not in the working counter) */
	double enc_pos_m;      /* 0x6004, the last sample */
	double enc_vel_m_s;    /* 0x6030:1 */
	bool enc_fresh;        /* a new sample this cycle */
	bool enc_valid;        /* a sample within the last 3 x 10 cycles */
	uint32_t enc_age_cycles; /* SYNCs since the sample was taken (UINT32_MAX: none yet) */
	uint16_t wc;           /* working counter: expected TPDOs received this cycle */
	uint16_t wc_expected;
	bool all_enabled;      /* every drive OPERATION ENABLED */
} co_inputs_t;

typedef struct co_outputs {
	double q_rad[PRIMO_MAX_AXES];       /* target position 0x607A */
	double dq_ff_rad_s[PRIMO_MAX_AXES]; /* fd: velocity offset 0x60B1 (0 = none) */
	uint8_t dout;                       /* cell I/O 0x6200:1: bit 0 do1 .. bit 7 do8 */
} co_outputs_t;

/* Counters, saturating. (The tag differs from co_master_stats(): C++ -Wshadow.) */
typedef struct co_master_counters {
	uint32_t cycles;
	uint32_t tpdo_missing;     /* TPDOs expected but not received */
	uint32_t tpdo_late;        /* received after cycle_end (counted, ignored) */
	uint32_t emcy;
	uint32_t sdo_requests, sdo_aborts, sdo_timeouts;
	uint32_t frames_rx, frames_tx, frames_ignored;
	uint32_t events_dropped;   /* event queue full */
	uint32_t bus_errors;       /* error frames received */
	uint32_t setpoints_refused;/* cycle_outputs() calls refused (non-finite / out of limit) */
	uint32_t io_tpdos, enc_tpdos; /* cell I/O and encoder TPDOs decoded */
	uint32_t io_rpdos;         /* output RPDOs sent to the cell I/O node */
} co_master_stats_t;

/* The master's state; its members are private (include the implementation's
 * header fieldbus/co_master_priv.h only in fieldbus/ and its tests). */
#include "fieldbus/co_master_priv.h"

/* @retval 0, PRIMO_EINVAL (bad cfg: ids, axes, cycle, non-finite limits) */
int co_master_init(co_master_t *m, const co_master_cfg_t *cfg);

/* Every received frame, in order (error frames included: bus-off etc.). */
void co_master_rx(co_master_t *m, const co_frame_t *f, uint64_t now_us);

/* Boot and background work: NMT, SDO, timers (heartbeat consumer, SDO and
 * boot timeouts), the master's heartbeat. Queues frames into tx.
 * Boot: NMT reset communication to all; every node's boot-up (or heartbeat)
 * within boot_timeout_us (else one BOOT_TIMEOUT event per missing node);
 * IDENTIFY: 0x1000, 0x1018:1/2 (when given), 0x1008 (segmented upload,
 * optional; kept in co_master_t); CONFIGURE: 0x1017, 0x1016:1, and for the
 * drives 0x6007, 0x60C2:1/2, 0x6060 = 8, 0x6065, 0x6066, 0x607D:1/2, for
 * the cell I/O node 0x6206:1 = 0xFF and 0x6207:1 = 0 (a dead master leaves
 * every output off), for the encoder a check of 0x6005 = 1000 nm; then
 * each PDO of the profile is read back (COB-ID, transmission type — 1 for
 * the cyclic PDOs, 255 for the I/O node's, 10 for the encoder's — the I/O
 * TPDO's inhibit time and event timer, mapping) and rewritten only when it
 * differs. The nodes are served in parallel (one SDO
 * each at a time); a boot-up during the configuration restarts that node's
 * sequence (CO_BOOT_RESTARTS times). Then NMT start (phase START), and at
 * the next call OPERATIONAL with a BOOT_DONE event. Heartbeats are
 * monitored from then on (the cell I/O node's and the encoder's TPDOs are
 * taken from NMT start on, in and between cycles). Conditions (heartbeat lost, drive fault,
 * following error, bad input, TPDO missing) are reported once when they
 * begin and again only after they have cleared.
 * @retval 0, PRIMO_ENOSPC (tx full: the rest follows at the next call) */
int co_master_poll(co_master_t *m, uint64_t now_us, co_txq_t *tx);

enum co_phase co_master_phase(const co_master_t *m);

/* Cyclic phase only. Queues the SYNC (and the master's heartbeat when due).
 * @retval 0, PRIMO_ESTATE (not OPERATIONAL) */
int co_master_cycle_begin(co_master_t *m, uint64_t now_us, co_txq_t *tx);
/* true when every expected TPDO of this cycle has arrived */
bool co_master_cycle_complete(const co_master_t *m);
/* Closes the cycle: counts missing TPDOs (events after max_missed_tpdo in a
 * row), checks the statuswords (FAULT, following error), decodes the inputs
 * (stale values are kept with fresh = false). The cell I/O node: din from
 * its last TPDO; none for 3 x 100 ms: a TPDO_MISSING event (code 0x180 +
 * id, detail ms) and din_valid = false. The encoder: a sample received
 * since the last cycle_end is decoded (enc_fresh); none for max_missed_tpdo
 * x 10 cycles: a TPDO_MISSING event (detail cycles); enc_valid as in
 * co_inputs_t. A frame of either with another length than its mapping (1,
 * 6 bytes) is not decoded: a BAD_INPUT event (detail = length). Their
 * events are fatal only when the node's cfg says `required`.
 * @retval 0, PRIMO_ESTATE */
int co_master_cycle_end(co_master_t *m, uint64_t now_us, co_inputs_t *in);
/* Queues one RPDO of set-points per drive with the controlword of its
 * sequencing. While a drive is not OPERATION ENABLED its target is its
 * actual position (an enable never jumps). Non-finite or out-of-limit
 * set-points are never sent: they are refused with PRIMO_ENONFINITE /
 * PRIMO_ERANGE and the last valid set-point is repeated. Out of limit:
 * outside q_min_rad..q_max_rad, a step from the last target of an enabled
 * drive beyond max_abs_velocity_rad_s x cycle, or (fd) |dq_ff_rad_s| beyond
 * max_abs_velocity_rad_s. One bad axis refuses the whole set (the axes stay
 * coordinated; stats.setpoints_refused counts it). Every target sent is
 * clamped into the limits, also the actual position of a drive standing
 * outside them. out == NULL: hold (the last targets). Drives of which no
 * TPDO has come yet get no RPDO. With a cell I/O node: its RPDO1 (0x200 +
 * id, 1 byte, a classic frame in both profiles) after the drives' when
 * out->dout differs from the value last sent, at the first call, and 100 ms
 * (by cycle_end's time) after the last one; a refused set or out == NULL
 * keeps the last dout. */
int co_master_cycle_outputs(co_master_t *m, const co_outputs_t *out, co_txq_t *tx);

/* What the drives are driven toward (all drives). */
void co_master_drive_cmd(co_master_t *m, enum co_drive_cmd cmd);

/* Bus state from the board (e.g. hal_can_get_status): 0 active, 1 warning,
 * 2 passive, 3 bus-off (the values of enum hal_can_state). */
void co_master_bus_state(co_master_t *m, int state, uint64_t now_us);

/* Oldest pending event. @retval 0 (event in *ev), PRIMO_EAGAIN (none) */
int co_master_event_pop(co_master_t *m, co_event_t *ev);

const co_master_stats_t *co_master_stats(const co_master_t *m);

/* Texts (static strings, never NULL): */
const char *co_phase_name(enum co_phase p);
const char *co_402_state_name(enum co_402_state s);
const char *co_event_kind_name(enum co_event_kind k);
const char *co_emcy_text(uint16_t code);         /* CiA 301/402 error code meaning */
const char *co_sdo_abort_text(uint32_t abort);   /* CiA 301 abort code meaning */
enum co_402_state co_402_decode(uint16_t statusword);

#ifdef __cplusplus
}
#endif

#endif /* FIELDBUS_CO_MASTER_H */
