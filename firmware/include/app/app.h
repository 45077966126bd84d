/*
 * app/app.h — the control cycle of primo: one call per cycle reads the
 * inputs (the frames received since the last call), computes, and writes
 * the outputs (the frames to send). C99, no heap, caller-owned state, time
 * passed in.
 *
 * What runs inside the cycle (issue 8): the CANopen master's boot, the
 * enable of the drives without a jump, and a program of point-to-point
 * moves — joint-space moves through the OTG in joint space, Cartesian moves
 * through the OTG in task space (x, y, z and a rotation vector about the
 * move's start orientation) and the cycle IK to joint set-points. A move may
 * start mid-motion of the previous one ("after" seconds into it): the OTG
 * then starts from the current commanded state of motion, converted into
 * the new move's space (joint <-> task) from the previous plan, as the
 * paper's switching does. Every fault (master events: missing TPDOs, EMCY,
 * drive FAULT, following error, heartbeat loss, bus-off, bad inputs; and the
 * cycle's own checks) brings the whole arm to rest through the OTG in joint
 * space from the commanded state within the stop limits, then quick-stops
 * the drives and latches APP_FAULT with the node, cause and time.
 *
 * The controllers of the Manipulation Primitives (issue 9) plug in through
 * the per-DOF set-point selection of struct app_cmd: each cycle a DOF takes
 * its set-point from the OTG, or from another controller.
 */
#ifndef APP_APP_H
#define APP_APP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "ctrl/mpc.h"
#include "fieldbus/co_master.h"
#include "kin/kin.h"
#include "otg/otg.h"
#include "primo/config.h"
#include "primo/err.h"

#ifdef __cplusplus
extern "C" {
#endif

enum app_move_kind {
	APP_MOVE_JOINT = 0, /* target joint angles */
	APP_MOVE_CART = 1   /* target tool pose in the base frame */
};

typedef struct app_move {
	enum app_move_kind kind;
	double q_rad[PRIMO_MAX_AXES]; /* APP_MOVE_JOINT */
	kin_frame_t pose;             /* APP_MOVE_CART */
	double after_s;   /* < 0: start when the previous move has arrived (and dwelt);
	                     >= 0: start this long after the previous move started
	                     (a switch mid-motion) */
	double dwell_s;   /* wait at the target before the next move */
	double speed;     /* fraction of the limits, (0, 1] */
	uint16_t line;    /* line in the moves file (for reports) */
} app_move_t;

typedef struct app_program {
	uint16_t n;
	app_move_t move[APP_MAX_MOVES];
} app_program_t;

typedef struct app_cfg {
	co_master_cfg_t bus;
	double cycle_s;                     /* = bus.cycle_us * 1e-6 */
	/* joint limits the moves are planned with (rad, rad/s, rad/s^2, rad/s^3) */
	double q_min_rad[PRIMO_MAX_AXES], q_max_rad[PRIMO_MAX_AXES];
	double vmax[PRIMO_MAX_AXES], amax[PRIMO_MAX_AXES], jmax[PRIMO_MAX_AXES];
	/* the safe stop's limits (>= the planning limits) */
	double stop_amax[PRIMO_MAX_AXES], stop_jmax[PRIMO_MAX_AXES];
	/* Cartesian limits: [0] translation (m/s, m/s^2, m/s^3), [1] rotation (rad/s ...) */
	double cart_vmax[2], cart_amax[2], cart_jmax[2];
	double ik_sigma_dls;                /* kin_ik_step damping threshold */
	uint32_t enable_timeout_cycles;     /* drives OPERATION ENABLED within this */
	double arrive_tol_rad;              /* |q_actual - q_target| for "arrived" */
	uint32_t settle_cycles;             /* the end: at rest this long, then done */
	mpc_cfg_t mpc;                      /* an MP net's controller (app_init_mp); its joint
	                                       and task limits are the ones above */
} app_cfg_t;

/* Defaults for primo's cell (rx60 limits, stop limits 2x, 100 mm/s, ...),
 * with the bus config from co_master_cfg_default(profile, cycle_us). */
void app_cfg_default(app_cfg_t *cfg, const kin_model_t *km, enum co_profile profile,
		     uint32_t cycle_us);

enum app_state {
	APP_BOOT = 0,   /* the master boots the nodes */
	APP_ENABLE,     /* drives to OPERATION ENABLED, holding the actual position */
	APP_RUN,        /* the program runs */
	APP_DONE,       /* program finished, holding, at rest */
	APP_STOPPING,   /* fault: OTG brings the arm to rest */
	APP_FAULT       /* at rest after a fault, drives quick-stopped (latched) */
};

enum app_fault_cause {
	APP_CAUSE_NONE = 0,
	APP_CAUSE_BUS,        /* a fatal master event: see fault.ev */
	APP_CAUSE_BOOT,       /* boot failed: see fault.ev */
	APP_CAUSE_ENABLE,     /* drives not enabled within enable_timeout_cycles */
	APP_CAUSE_IK,         /* Cartesian target unreachable / IK failure */
	APP_CAUSE_LIMIT,      /* a set-point would leave the joint limits */
	APP_CAUSE_OTG,        /* OTG input error */
	APP_CAUSE_COMMAND,    /* stop on request (app_request_stop) */
	APP_CAUSE_MP          /* the MP net ended in its error state */
};

typedef struct app_fault {
	enum app_fault_cause cause;
	co_event_t ev;        /* the master event for APP_CAUSE_BUS/BOOT */
	uint8_t axis;         /* for LIMIT / IK: the joint */
	uint16_t move;        /* the move running then (index), 0xFFFF none */
	uint64_t time_us;
	uint32_t cycle;
} app_fault_t;

/* Per-cycle record of what was commanded (for logs, plots, tests). */
typedef struct app_trace {
	uint32_t cycle;
	enum app_state state;
	int16_t move;                      /* index, -1 none */
	bool cart;                         /* task-space move running */
	bool switched;                     /* a move started this cycle */
	double q[PRIMO_MAX_AXES], dq[PRIMO_MAX_AXES], ddq[PRIMO_MAX_AXES]; /* commanded */
	double q_act[PRIMO_MAX_AXES];      /* measured (last fresh) */
	double x[6];                       /* commanded tool pose: x y z m, rotation vector rad (base) */
	uint32_t ik_flags;
} app_trace_t;

typedef struct app_stats {
	uint32_t cycles;
	uint32_t otg_errors;       /* otg returned an error (fallback used) */
	uint32_t ik_dls_cycles;    /* cycles with a damped / clamped IK step */
	uint32_t switches;         /* moves started mid-motion; MP nets: switches to an MP
	                              or of a DOF's controller */
	uint32_t cart_slowed;      /* Cartesian plans slowed down to keep the joint limits */
	double max_abs_dq[PRIMO_MAX_AXES], max_abs_ddq[PRIMO_MAX_AXES];
} app_stats_t;

#include "app/app_priv.h" /* app_t: private members */

/* @retval 0, PRIMO_EINVAL (cfg or program invalid), as co_master_init */
int app_init(app_t *a, const app_cfg_t *cfg, const kin_model_t *km, const app_program_t *prog);

/*
 * Like app_init, but the cycle runs the MP net `net` (ctrl/mpc.h) once the
 * drives are enabled: the net's success ends the run as a finished program
 * does (APP_DONE), its error stops the arm and latches APP_FAULT with
 * APP_CAUSE_MP, a fault of the MP controller (IK, joint limit, OTG) stops
 * the arm from the commanded state of motion like any fault. net and mpc
 * (the controller's state, caller storage) must outlive a. The MP
 * controller's limits are taken from cfg (cfg->mpc gets them).
 * @retval as app_init
 */
int app_init_mp(app_t *a, const app_cfg_t *cfg, const kin_model_t *km, const mp_net_t *net, mpc_t *mpc);
/* the MP controller's trace of this cycle, NULL when no net runs (yet) */
const mpc_trace_t *app_mp_trace(const app_t *a);

/*
 * The cycle (and, during boot, every step): rx[0..n_rx) are the frames
 * received since the last call, in order; now_us is monotonic. Frames to
 * send are queued in tx (cleared first), in send order: in the cyclic
 * phase the RPDOs of this cycle, then the SYNC of the next.
 * @retval 0, or PRIMO_ENOSPC when tx overflowed (counted; the rest follows)
 */
int app_step(app_t *a, uint64_t now_us, const co_frame_t *rx, size_t n_rx, co_txq_t *tx);

/* Feeds one received frame now (the board may feed frames as they arrive,
 * to see app_inputs_complete(); they then count as received by the next
 * app_step, whose now_us the board passes here too). */
void app_rx(app_t *a, const co_frame_t *f, uint64_t now_us);

/* true when the cyclic phase waits for this cycle's TPDOs and all have come */
bool app_inputs_complete(const app_t *a);
/* true in the cyclic phase (SYNC sent, TPDOs awaited): the board waits a
 * cycle; false while booting (the board steps on every frame) */
bool app_cyclic(const app_t *a);

enum app_state app_state(const app_t *a);
/* APP_DONE and the drives disabled after settling: the program is over */
bool app_finished(const app_t *a);
const app_fault_t *app_fault(const app_t *a);
const app_trace_t *app_trace(const app_t *a);
const app_stats_t *app_stats(const app_t *a);
co_master_t *app_master(app_t *a);
/* Oldest master event that the app has seen (for the board to print).
 * @retval 0, PRIMO_EAGAIN */
int app_event_pop(app_t *a, co_event_t *ev);

/* Stop the arm through the OTG and quick-stop (APP_CAUSE_COMMAND), e.g.
 * on SIGINT; from APP_DONE or APP_FAULT: nothing more to do. */
void app_request_stop(app_t *a, uint64_t now_us);
/* Fault reset: from APP_FAULT, reset the drives, re-enable and hold. */
int app_request_reset(app_t *a);

const char *app_state_name(enum app_state s);
const char *app_cause_name(enum app_fault_cause c);

/*
 * The moves file (text, bounded parser, no heap): see README. Parses
 * text[0..len) into prog. On error writes the line, the column and a
 * message (what was expected) into err.
 * @retval 0, PRIMO_EINVAL (syntax), PRIMO_ERANGE (a value out of range),
 *         PRIMO_ENOSPC (more than APP_MAX_MOVES moves)
 */
typedef struct app_parse_err {
	uint32_t line, col;
	char msg[96];
} app_parse_err_t;
int app_moves_parse(const char *text, size_t len, app_program_t *prog, app_parse_err_t *err);

#ifdef __cplusplus
}
#endif

#endif /* APP_APP_H */
