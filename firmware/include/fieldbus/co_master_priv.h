/*
 * fieldbus/co_master_priv.h — the state of the CANopen master. Private:
 * only firmware/fieldbus/ and its tests look inside; everyone else treats
 * co_master_t as an opaque, caller-owned block of fixed size.
 */
#ifndef FIELDBUS_CO_MASTER_PRIV_H
#define FIELDBUS_CO_MASTER_PRIV_H

#include <stdbool.h>
#include <stdint.h>

#include "primo/config.h"

/* TPDOs the master expects per cycle: at most 4 per node. */
#define CO_MAX_TPDO (4 * CO_MAX_NODES)
/* The longest device name 0x1008 kept (a longer one is read to its end and cut). */
#define CO_NAME_LEN 32
/* Boot-ups of one node during its configuration that restart its sequence
 * (more: the boot fails). */
#define CO_BOOT_RESTARTS 3
/* Segments of one segmented upload before the master gives up on it. */
#define CO_SDO_MAX_SEGMENTS 64

/* One SDO request of a node's boot sequence. */
typedef struct co_step {
	uint16_t index;
	uint8_t sub;
	uint8_t op;    /* CO_STEP_* (co_master.c) */
	uint8_t len;   /* bytes written / expected (1, 2, 4) */
	uint8_t pdo;   /* PDO slot 1..4 of the node's verify/remap group, 0 = none */
	uint8_t flags; /* CO_STEPF_* */
	uint32_t value;/* written, or expected */
} co_step_t;

/* The SDO client of one node (one transfer at a time). */
typedef struct co_sdo {
	uint8_t state;      /* CO_SDO_* */
	uint8_t toggle;
	uint8_t retries;
	uint8_t segments;
	uint64_t deadline_us;
	uint32_t value;     /* expedited result */
	uint16_t len;       /* bytes of a segmented upload received */
	char buf[CO_NAME_LEN];
} co_sdo_t;

/* An expected TPDO of a node. */
typedef struct co_tpdo {
	uint16_t cob_id;
	uint8_t node;      /* index into cfg.node[] */
	uint8_t kind;      /* CO_TP_* (co_master.c) */
	uint8_t len;       /* bytes expected (at least) */
	bool got;          /* received in this cycle */
	uint8_t missed;    /* cycles in a row without it */
	bool reported;     /* TPDO_MISSING event given for this run of misses */
	uint8_t data[CO_FRAME_MAX_DLEN];
} co_tpdo_t;

typedef struct co_node_state {
	uint8_t n_steps;
	uint8_t step;          /* next step of the boot sequence */
	uint8_t remap;         /* bit p: PDO slot p must be remapped */
	uint8_t restarts;      /* boot-ups seen during its configuration */
	bool booted;           /* boot-up or heartbeat seen in BOOT */
	bool hb_seen;
	uint8_t nmt_state;     /* last heartbeat state byte */
	uint64_t hb_last_us;
	uint16_t last_emcy;
	uint32_t latched;      /* CO_LATCH_* bits: reported, not cleared yet */
	co_sdo_t sdo;
	co_step_t steps[CO_BOOT_MAX_SDO];
	char name[CO_NAME_LEN];/* 0x1008 as read */
} co_node_state_t;

/* One drive (axis) of the cycle. */
typedef struct co_axis_state {
	uint8_t node;          /* index into cfg.node[] */
	uint16_t statusword;
	enum co_402_state state;
	int32_t pos;           /* 0x6064, units */
	int32_t vel;           /* 0x606C, units/s */
	int16_t torque;        /* 0x6077, per mille */
	bool have_pos;         /* a position was ever received */
	bool fresh;
	int32_t prev_pos;      /* last fresh position, for the jump check */
	bool prev_valid;
	int32_t target;        /* last target sent, units */
	int32_t vel_off;       /* last velocity offset sent, units/s */
	bool target_valid;     /* target holds a sent or accepted set-point */
	bool enabled_prev;     /* OPERATION ENABLED at the last cycle_end */
	uint8_t reset_phase;   /* fault reset: 0 bit 7 low, 1 bit 7 high */
	uint16_t controlword;
	int32_t lim_lo, lim_hi;/* the software limits in units, rounded inwards */
} co_axis_state_t;

typedef struct co_master {
	co_master_cfg_t cfg;
	enum co_phase phase;
	enum co_drive_cmd cmd;
	uint64_t phase_start_us;
	uint64_t hb_next_us;     /* the master's next heartbeat */
	uint32_t hb_timeout_us;
	int bus_state;
	bool in_cycle;           /* between cycle_begin and cycle_end */
	bool boot_done_sent;
	uint8_t n_tpdo;
	uint16_t wc;
	uint16_t wc_silent;   /* TPDOs of silent nodes that are not required: not waited for */
	co_tpdo_t tpdo[CO_MAX_TPDO];
	co_node_state_t node[CO_MAX_NODES];
	co_axis_state_t axis[PRIMO_MAX_AXES];
	/* sensors (raw, as received) */
	int32_t ft_raw[6];
	uint8_t ft_status;
	bool ft_fresh;
	int32_t dist_um;
	uint8_t dist_status;
	bool dist_fresh;
	int8_t ft_node, dist_node;  /* index into cfg.node[], -1 = none */
	/* the cell I/O node and the conveyor encoder (index into cfg.node[], -1 = none) */
	int8_t io_node, enc_node;
	bool has_cell;           /* either of them */
	uint32_t sync_count;     /* SYNCs sent in OPERATIONAL (wraps) */
	uint64_t cycle_now_us;   /* the time of the last cycle_end */
	uint64_t io_ref_us;      /* the last I/O TPDO (before the first: OPERATIONAL's start) */
	uint8_t din_raw;
	bool din_have;
	uint8_t dout;            /* the output byte last sent */
	bool dout_sent;          /* an output RPDO went out */
	uint64_t dout_us;        /* when (cycle_end's time) */
	int32_t enc_pos_um;
	int16_t enc_vel_raw;     /* 0.1 mm/s */
	bool enc_have;           /* a sample was ever decoded */
	bool enc_pending;        /* received, not yet decoded */
	int32_t enc_rx_pos_um;   /* the pending sample */
	int16_t enc_rx_vel;
	uint32_t enc_rx_sync;    /* sync_count at the last reception */
	bool enc_rx_any;         /* a sample was ever received */
	uint32_t enc_sync;       /* sync_count of the decoded sample (0 before the first) */
	co_event_t ev[CO_EVQ_LEN];
	uint8_t ev_head, ev_n;
	co_master_stats_t stats;
} co_master_t;

#endif /* FIELDBUS_CO_MASTER_PRIV_H */
