/*
 * ctrl/mpc.h — the Manipulation Primitive controller: runs an MP net
 * (mp/mp.h) inside the control cycle (Kröger & Finkemeyer, sections III
 * and IV). C99, no heap, caller-owned state, time passed in.
 *
 * Every cycle (mpc_step):
 *  1. the signals: the measured tool pose and velocity (FK and Jacobian of
 *     the drives' actual positions and velocities) in the active task frame
 *     TF, the F/T sensor's wrench as the force and torque the tool exerts on
 *     its environment (the tool's weight compensated, tared at the start)
 *     in TF, the distance sensor, the digital inputs, the external frame EF
 *     (the conveyor's encoder, followed by a jerk-limited estimator);
 *  2. lambda: mp_eval_step; when a transition fires the next MP takes over
 *     in this same cycle, its OTG starting from the commanded state of
 *     motion converted into its space and task frame (the paper's switch),
 *     the vector filters rotated into the new frame; its tool commands set;
 *  3. the adaptive selection matrix: per DOF the first available level
 *     (force: the F/T sensor valid and the tool in contact; distance: the
 *     sensor valid and a surface in range; velocity and pose: always);
 *     lambda's `dist` is the reading also out of range (the sensor's
 *     maximum then), NaN only when the sensor is silent or faulty;
 *  4. every DOF moves through the OTG: pose DOFs toward their target
 *     (position interface, time-synchronized), the others toward the
 *     velocity their controller asks for (velocity interface): the set
 *     velocity, the admittance v = gain (F_set - F), the distance loop
 *     v = gain (d - d_set) along the sensor's ray — so the commanded
 *     motion stays continuous and jerk-limited through every switch of a
 *     controller, a frame or a space;
 *  5. task space: the commanded tool pose TF * x, through the cycle IK
 *     (kin_ik_step) to joint set-points; joint space: the OTG's joints.
 *
 * The frames of a task frame: BF the robot base, WF the world (cfg), HF the
 * hand (the flange, as commanded when the MP starts), EF the external frame
 * EF(s) = ef_origin + s ef_axis (axes parallel to the base's), s the
 * encoder's travel. TF = RF(t0) * theta when the MP starts. A TF anchored
 * to EF (anc = EF) or fed forward from it (ffc = EF) moves with EF: with
 * ffc = EF the EF's motion is superposed on the commanded motion (the tool
 * rides along without lag); with anc = EF and ffc != EF the frame moves but
 * its motion is not compensated: the commanded motion is re-expressed in
 * the moved frame every cycle and the controllers catch up. Anchors HF, BF
 * and WF fix TF where it was placed for the whole MP.
 *
 * Task coordinates: x y z the TCP's position in TF (m); rx ry rz the
 * rotation vector of the tool's orientation in TF relative to its
 * orientation when the MP started (rad), so `pose hold` is 0 and targets are
 * rotations about TF's axes from there.
 */
#ifndef CTRL_MPC_H
#define CTRL_MPC_H

#include <stdbool.h>
#include <stdint.h>

#include "kin/kin.h"
#include "mp/mp.h"
#include "otg/otg.h"
#include "primo/err.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MPC_NJ 6
#define MPC_HIST 4 /* commanded joint positions kept (backward differences) */

typedef struct mpc_cfg {
	double cycle_s;
	/* joints: the limits of the set-points (rad), and the OTG's defaults */
	double q_min_rad[MPC_NJ], q_max_rad[MPC_NJ];
	double vmax[MPC_NJ], amax[MPC_NJ], jmax[MPC_NJ];
	/* task space defaults: [0] translation (m/s, m/s^2, m/s^3), [1] rotation */
	double cart_vmax[2], cart_amax[2], cart_jmax[2];
	double ik_sigma_dls;
	/* force control is available in contact: |F| >= contact_on_n, until
	 * |F| < contact_off_n (hysteresis) */
	double contact_on_n, contact_off_n;
	/* distance control is available for readings in [dist_min_m, dist_max_m) */
	double dist_min_m, dist_max_m;
	/* the tool's weight on the F/T sensor (compensated): mass, centre of
	 * mass in the sensor frame; gravity in the base frame */
	double tool_mass_kg, tool_com_m[3], g_base[3];
	kin_frame_t world_in_base;     /* WF */
	double ef_origin_m[3], ef_axis[3]; /* EF(s) */
	/* the EF estimator's limits (a jerk-limited follower of the encoder) */
	double ef_vmax, ef_amax, ef_jmax;
	bool naive; /* SWITCHING=naive: a new controller restarts from the measured
	               state with zero acceleration (for comparison only) */
	bool trace_base_motion; /* the trace's bv and ba (the commanded TCP motion in the
	                           base frame: three poses, ~2 900 instructions a cycle on
	                           the Cortex-M7); default true; false leaves them NaN */
} mpc_cfg_t;

/* the cell's defaults: the joint and task limits given, the rest for
 * primo's plant (tool 0.5 kg at 50 mm, contact 2 N / 0.5 N, distance
 * 0..0.45 m, WF = BF, the conveyor's EF of plant/scene/table.scene) */
void mpc_cfg_default(mpc_cfg_t *cfg, double cycle_s);

/* One cycle's measurements. A sensor whose *_ok is false is unavailable
 * (silent, faulty, out of range, or a non-finite value). */
typedef struct mpc_in {
	double q_act[MPC_NJ], dq_act[MPC_NJ];
	double wrench[6];       /* F/T: tool on flange, sensor frame (N, N m) */
	bool ft_ok;
	double dist_m;          /* the reading; out of range: the sensor's maximum */
	bool dist_ok;           /* the sensor works (fresh, no fault) */
	bool dist_in_range;     /* a surface within the sensor's range */
	uint8_t din;
	bool din_ok;
	double enc_pos_m, enc_vel_m_s; /* conveyor travel and speed at its sample */
	uint32_t enc_age_cycles;       /* cycles since that sample */
	bool enc_ok;
} mpc_in_t;

enum mpc_status {
	MPC_RUNNING = 0, /* an MP is active, or the end's stop is under way */
	MPC_SUCCESS,     /* the net ended in success, the arm at rest */
	MPC_ERROR,       /* the net ended in error, the arm at rest */
	MPC_FAULT        /* the cycle could not continue (IK, joint limit, OTG):
	                    see mpc_t.fault; the commanded state is valid, at the
	                    last safe set-point: stop from there */
};

enum mpc_fault {
	MPC_FAULT_NONE = 0,
	MPC_FAULT_IK,    /* the pose cannot be followed (reach, configuration) */
	MPC_FAULT_LIMIT, /* a joint set-point would leave its limits */
	MPC_FAULT_OTG,   /* the OTG refused its input */
	MPC_FAULT_INPUT  /* non-finite measured joint state */
};

/* per cycle, for logs, plots and tests (units SI) */
typedef struct mpc_trace {
	int16_t mp;              /* active MP, MP_NEXT_SUCCESS / MP_NEXT_ERROR once ended */
	bool joint;              /* joint-space MP */
	int8_t sw;               /* -1 none; mp_switch_t of an MP switch that acts this
	                            cycle; MPC_SWITCH_CTRL: a DOF changed controller */
	char sel[MPC_NJ];        /* 'P' 'V' 'F' 'D' per DOF */
	double c[6], cv[6], ca[6], cj[6]; /* commanded, MP coordinates */
	double bv[6], ba[6];     /* commanded TCP velocity (linear, angular) and its rate,
	                            base frame (comparable across every switch) */
	double m[6];             /* measured, MP coordinates */
	double vmax[6], amax[6], jmax[6];
	double sp[6];            /* the set-point in use */
	double ft[6];            /* tool on environment, TF (NaN: unavailable) */
	double dist_m;           /* NaN: unavailable */
	uint8_t din, dout;
	double ef_p[3], ef_v;    /* EF origin (base), speed */
	double tcp_act[3];       /* measured TCP position, base */
	uint64_t fired_unavail;  /* signals unknown in the conditions evaluated */
	uint32_t otg_fallbacks;  /* cycles whose plan failed (PRIMO_EINTERNAL): the OTG's
	                            fallback moved them, braking to rest; counted since the start */
} mpc_trace_t;

#define MPC_SWITCH_CTRL 16

#include "ctrl/mpc_priv.h" /* mpc_t */

/*
 * Starts the net at its start MP from the commanded joint state q (at
 * rest), with this cycle's measurements (the F/T sensor is tared: the arm
 * must not touch anything). The net must stay valid while it runs.
 * @retval 0, PRIMO_EINVAL (cfg invalid, net empty), PRIMO_ENONFINITE
 */
int mpc_start(mpc_t *c, const mpc_cfg_t *cfg, const kin_model_t *km, const mp_net_t *net,
	      const double q[MPC_NJ], const mpc_in_t *in);

/*
 * One cycle: measurements in, the commanded joint state out (q, dq, ddq:
 * what to send this cycle) and the digital outputs.
 * @return the status (enum mpc_status)
 */
enum mpc_status mpc_step(mpc_t *c, const mpc_in_t *in, double q[MPC_NJ], double dq[MPC_NJ],
			 double ddq[MPC_NJ], uint8_t *dout);

/* after the end or a fault (the app holds or stops the arm): the trace's
 * measured columns of this cycle, no switch */
void mpc_idle(mpc_t *c, const mpc_in_t *in);
const mpc_trace_t *mpc_trace(const mpc_t *c);
/* the fault and, for MPC_FAULT_LIMIT, the joint (axis may be NULL) */
enum mpc_fault mpc_fault_cause(const mpc_t *c, uint8_t *axis);
const char *mpc_fault_name(enum mpc_fault f);
/* "same_frame", "new_frame", "to_joint", "to_task", "joint", "end", "ctrl"; "" for -1 */
const char *mpc_switch_name(int sw);

#ifdef __cplusplus
}
#endif

#endif /* CTRL_MPC_H */
