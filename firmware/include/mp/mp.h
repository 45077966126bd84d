/*
 * mp/mp.h — Manipulation Primitives as data (Kröger & Finkemeyer, sections
 * III and IV): a net of primitives MP = {hybrid move HM, tool commands tau,
 * termination condition lambda}, the MP file's bounded parser, and the
 * per-cycle evaluator of the termination conditions and their filters.
 *
 * Everything lives in fixed pools sized below; nothing is allocated, every
 * loop is bounded. Values in mp_net_t are SI (m, rad, m/s, N, N m, s);
 * the MP file and the expressions of lambda use mm and degrees (see
 * firmware/mp/README.md, the file's reference page).
 */
#ifndef MP_MP_H
#define MP_MP_H

#include "primo/err.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- compile-time sizes ---- */
#define MP_MAX_PRIMS 32        /* primitives in one net */
#define MP_MAX_TRANS 128       /* transitions in one net */
#define MP_MAX_SETPOINTS 256   /* controller levels of all DOFs of all MPs */
#define MP_MAX_LEVELS 4        /* control levels of one DOF (the last is pose) */
#define MP_MAX_NODES 1024      /* expression nodes (postfix) of all conditions and filters */
#define MP_MAX_EXPR_NODES 96   /* nodes of one condition */
#define MP_MAX_DEPTH 64        /* nesting of one expression (parentheses, operators) */
#define MP_STACK 32            /* evaluation stack of one expression */
/* The run-time state's pools (mp_state_t) may be set per target (-D, see
 * mk/target.mk: the Cortex-M7 controller's 64 KiB RAM budget); the parser's
 * messages name the defaults, so a board that overrides them checks a
 * parsed net against its own sizes (hal/cortex-m/mp_flash.c). */
#ifndef MP_MAX_FILTERS
#define MP_MAX_FILTERS 32      /* distinct filters of a net (identical ones are shared) */
#endif
#define MP_AVG_MAX_N 1000      /* window of one avg() filter, cycles */
#ifndef MP_AVG_POOL
#define MP_AVG_POOL 2048       /* samples of all avg() windows (a force/velocity one takes 3n) */
#endif
#define MP_NAME_MAX 24         /* characters of an MP name, NUL included */
#define MP_MAX_OUTPUTS 8       /* digital outputs do1..do8 */
#define MP_MAX_INPUTS 8        /* digital inputs din1..din8 */
#define MP_MAX_LINE 1024       /* characters of one line of the file */
#define MP_DOFS 6              /* x y z rx ry rz, or q1..q6 */

typedef char mp_cfg_nodes_fit[(MP_MAX_NODES >= MP_MAX_EXPR_NODES) ? 1 : -1];
typedef char mp_cfg_levels_fit[(MP_MAX_SETPOINTS >= MP_DOFS * MP_MAX_LEVELS) ? 1 : -1];

/* ---- the model ---- */

/* frames of a task frame (RF, ANC, FFC) */
typedef enum mp_frame {
	MP_FRAME_NONE = 0, /* FFC only: no feed-forward */
	MP_FRAME_HF,       /* the robot's hand (flange) frame */
	MP_FRAME_WF,       /* world */
	MP_FRAME_BF,       /* robot base */
	MP_FRAME_EF        /* external (moving) frame, e.g. the conveyor */
} mp_frame_t;

/* TF = {theta, RF, ANC, FFC} */
typedef struct mp_task_frame {
	double theta[6]; /* x y z (m); rx ry rz (rad): R = Rz(rz) Ry(ry) Rx(rx), as the moves file */
	mp_frame_t rf, anc, ffc;
} mp_task_frame_t;

typedef enum mp_space {
	MP_SPACE_TASK = 0, /* DOFs x y z rx ry rz of the task frame */
	MP_SPACE_JOINT     /* DOFs q1..q6 */
} mp_space_t;

/* the controllers c of the adaptive selection matrix */
typedef enum mp_ctrl {
	MP_CTRL_POSE = 0, /* the OTG: target, optional v/a/j limits; always available */
	MP_CTRL_VELOCITY, /* a set velocity */
	MP_CTRL_FORCE,    /* force (x y z) or torque (rx ry rz) set-point, admittance gain */
	MP_CTRL_DISTANCE  /* the distance sensor: a set distance, gain */
} mp_ctrl_t;

/* One level of one DOF. Units SI; translational DOFs m, N; rotational rad,
 * N m; joints rad. */
typedef struct mp_setpoint {
	mp_ctrl_t ctrl;
	bool hold;     /* pose: hold the commanded position of the MP's start (target unused) */
	double target; /* pose: target position; velocity: velocity; force: F or T; distance: m */
	double v_max, a_max, j_max; /* pose: limits, 0 = the cycle's default limits (never < 0) */
	double gain;   /* force: admittance gain (m/s per N, rad/s per N m); distance: 1/s */
} mp_setpoint_t;

/* a DOF's ordered levels: sp[first .. first+n) in the net's pool, level 0
 * first (used when available), the last one always MP_CTRL_POSE */
typedef struct mp_dof {
	uint16_t first;
	uint8_t n;
} mp_dof_t;

#define MP_NEXT_SUCCESS (-2) /* mp_transition_t.next / mp_state_t.active: terminal states */
#define MP_NEXT_ERROR (-3)

typedef struct mp_transition {
	uint16_t prog, prog_len; /* the condition's postfix program in net->node */
	int16_t next;            /* MP index, MP_NEXT_SUCCESS or MP_NEXT_ERROR */
	uint16_t line;           /* line of its `when` in the file */
} mp_transition_t;

typedef struct mp_prim {
	char name[MP_NAME_MAX];
	mp_space_t space;
	mp_task_frame_t tf;        /* task space only */
	mp_dof_t dof[MP_DOFS];     /* every DOF has at least its pose level */
	uint8_t do_mask, do_value; /* tau: outputs do(i+1) to set (bit i) and their values */
	uint16_t trans, n_trans;   /* transitions net->trans[trans .. +n_trans), in priority order */
	uint16_t line;             /* line of its `mp` in the file */
} mp_prim_t;

/* the signals lambda may read (index of a bit in mp_fired_t.unavailable) */
typedef enum mp_sig {
	MP_SIG_FX = 0, MP_SIG_FY, MP_SIG_FZ, MP_SIG_TX, MP_SIG_TY, MP_SIG_TZ,
	MP_SIG_F, MP_SIG_DIST,
	MP_SIG_X, MP_SIG_Y, MP_SIG_Z, MP_SIG_RX, MP_SIG_RY, MP_SIG_RZ,
	MP_SIG_VX, MP_SIG_VY, MP_SIG_VZ,
	MP_SIG_Q1, MP_SIG_Q2, MP_SIG_Q3, MP_SIG_Q4, MP_SIG_Q5, MP_SIG_Q6,
	MP_SIG_T, MP_SIG_REACHED,
	MP_SIG_DIN1, MP_SIG_DIN2, MP_SIG_DIN3, MP_SIG_DIN4,
	MP_SIG_DIN5, MP_SIG_DIN6, MP_SIG_DIN7, MP_SIG_DIN8,
	MP_SIG_COUNT
} mp_sig_t;

/* one postfix instruction (private layout; see firmware/mp/mp_priv.h) */
typedef struct mp_node {
	uint8_t op;
	uint8_t arg;  /* signal id or filter kind */
	uint16_t idx; /* filter slot */
	double k;     /* constant, or a signal's file-unit scale */
} mp_node_t;

typedef enum mp_filter_kind {
	MP_FILTER_LOWPASS = 0, /* first order: y += dt/(tau+dt) (x - y); the first sample sets y */
	MP_FILTER_AVG,         /* mean of the last n samples (of those since the start, if fewer) */
	MP_FILTER_DEBOUNCE     /* true once cond has been true without a break for >= s */
} mp_filter_kind_t;

/* A filter of the net: its input is either a vector-valued signal
 * (group != 0: F, T or v, all three components filtered so that
 * mp_filters_transform can rotate them; comp picks the output) or the
 * program prog[0..prog_len) evaluated every cycle. */
typedef struct mp_filter {
	mp_filter_kind_t kind;
	uint8_t group; /* 0 none, 1 force Fx..Fz, 2 torque Tx..Tz, 3 velocity vx..vz */
	uint8_t comp;  /* 0..2 */
	uint16_t prog, prog_len;
	double param;       /* tau_s, n, or s */
	uint16_t ring, n;   /* avg: its window in the state's sample pool, n samples per lane */
	uint16_t line, col; /* where it was written first */
} mp_filter_t;

/* an MP net, as loaded from an MP file */
typedef struct mp_net {
	uint16_t n_prims, n_trans, n_sp, n_nodes, n_filters, n_ring;
	int16_t start;
	mp_prim_t prim[MP_MAX_PRIMS];
	mp_transition_t trans[MP_MAX_TRANS];
	mp_setpoint_t sp[MP_MAX_SETPOINTS];
	mp_node_t node[MP_MAX_NODES];
	mp_filter_t filter[MP_MAX_FILTERS];
} mp_net_t;

/* ---- the parser ---- */

typedef struct mp_parse_err {
	uint32_t line, col; /* 1-based; 0 when not tied to a place */
	char msg[192];      /* what was found and what was expected */
} mp_parse_err_t;

/*
 * Parses the MP file text[0..len) into net (see firmware/mp/README.md).
 * On error net is empty (n_prims == 0) and err says where and what.
 * @retval 0
 * @retval PRIMO_EINVAL  syntax, an unknown name, a missing/duplicate/unreachable MP,
 *                       no path to a terminal state
 * @retval PRIMO_ERANGE  a value out of range (limits <= 0, a filter's parameter)
 * @retval PRIMO_ENOSPC  a pool is full (MP_MAX_*)
 */
int mp_parse(const char *text, size_t len, mp_net_t *net, mp_parse_err_t *err);

/* index of the MP called name[0..len) in net, or -1 */
int mp_find(const mp_net_t *net, const char *name);

/* "Fz", "din3", ... ; "?" out of range */
const char *mp_sig_name(mp_sig_t s);

/*
 * The adaptive selection matrix: the level that DOF dof (0..5) of MP prim
 * uses this cycle — the first in its list whose controller is available
 * (bit c of avail set: controller mp_ctrl_t c is available for this DOF);
 * pose, the last level, is always available.
 * @return the set-point's index in net->sp, or -1 for a prim or dof out of range
 */
int mp_select(const mp_net_t *net, int prim, int dof, uint8_t avail);

/* the kind of a switch between two MPs (the paper's three kinds, and ends) */
typedef enum mp_switch {
	MP_SWITCH_SAME_FRAME = 0, /* task to task, the same TF: only set-points and controllers change */
	MP_SWITCH_NEW_FRAME,      /* task to task, another TF: controller and filter states are transformed */
	MP_SWITCH_TO_JOINT,       /* task space to joint space */
	MP_SWITCH_TO_TASK,        /* joint space to task space */
	MP_SWITCH_JOINT,          /* joint to joint */
	MP_SWITCH_END             /* to success or error (or an index out of range) */
} mp_switch_t;

/* the kind of the switch from MP from to MP to (to may be MP_NEXT_*) */
mp_switch_t mp_switch_kind(const mp_net_t *net, int from, int to);

/* ---- the evaluator ---- */

/* The sensor signals of one cycle, SI. NaN marks a signal that is not
 * available (a silent or failed sensor). */
typedef struct mp_signals {
	double ft[6];       /* Fx Fy Fz (N), Tx Ty Tz (N m), in the task frame */
	double dist_m;      /* the distance sensor */
	double pose[6];     /* x y z (m), rx ry rz (rad), of the tool in the task frame */
	double vel[3];      /* vx vy vz (m/s) in the task frame */
	double q_rad[6];    /* joint positions */
	bool reached;       /* the OTG reached its target */
	uint8_t din;        /* din(i+1) = bit i */
	uint8_t din_valid;  /* bit i set: din(i+1) is available */
} mp_signals_t;

/* Run-time state of a net (the net itself stays const). */
typedef struct mp_state {
	int16_t active;      /* MP index, or MP_NEXT_SUCCESS / MP_NEXT_ERROR once ended */
	double t_s;          /* time since the active MP started */
	uint32_t cycles;     /* cycles evaluated */
	struct mp_filter_state {
		double y[3];        /* lowpass: output per lane; debounce: y[0] held time (s) */
		double sum[3];      /* avg: sum of the window */
		uint16_t count;     /* avg: samples in the window; lowpass: 0 = not started */
		uint16_t head;      /* avg: next slot */
		double out;         /* this cycle's output (NaN: unknown) */
		uint64_t unavail;   /* signals missing in this cycle's input */
	} f[MP_MAX_FILTERS];
	double ring[MP_AVG_POOL];
} mp_state_t;

typedef struct mp_fired {
	int16_t trans;        /* index in net->trans of the transition that fired, -1: none */
	int16_t next;         /* its target (MP index or MP_NEXT_*), -1: none */
	uint64_t unavailable; /* bit s (mp_sig_t): s was NaN in a condition of the active MP */
} mp_fired_t;

/* state at the start MP, t = 0, filters empty */
void mp_state_init(const mp_net_t *net, mp_state_t *st);

/*
 * One cycle: updates every filter of the net with sig, evaluates the
 * active MP's transitions in priority order with t = time since it started,
 * and reports the first that is true. A fired transition makes its target
 * the active MP (t = 0) for the next cycle. A condition is true only if it
 * is definitely true: a comparison with an unavailable signal is unknown,
 * `not` keeps it unknown, `and`/`or` follow three-valued logic.
 * @retval 0
 * @retval PRIMO_ESTATE  the net has already ended (success or error): nothing evaluated
 * @retval PRIMO_EINVAL  dt_s not finite or <= 0
 */
int mp_eval_step(const mp_net_t *net, mp_state_t *st, const mp_signals_t *sig, double dt_s,
		 mp_fired_t *fired);

/*
 * Rotates the state of every filter of a force, torque or velocity signal
 * into a new task frame: every stored vector v becomes R v, R row-major,
 * R = the new frame's axes in the old one's transposed (new_R_old). Filters of
 * scalar signals (F, dist, positions, joints, expressions) are unchanged.
 */
void mp_filters_transform(const mp_net_t *net, mp_state_t *st, const double r[9]);

/*
 * Evaluates transition i's condition on the current filter outputs of st
 * (no update) — for tests and the lead's diagnostics.
 * @return 1 true, 0 false, -1 unknown
 */
int mp_eval_condition(const mp_net_t *net, const mp_state_t *st, const mp_signals_t *sig,
		      uint16_t trans, uint64_t *unavailable);

#ifdef __cplusplus
}
#endif

#endif /* MP_MP_H */
