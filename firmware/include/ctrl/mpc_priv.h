/*
 * ctrl/mpc_priv.h — the members of mpc_t (included by ctrl/mpc.h; use the
 * functions of mpc.h outside firmware/ctrl and its tests).
 */
#ifndef CTRL_MPC_PRIV_H
#define CTRL_MPC_PRIV_H

typedef struct mpc {
	mpc_cfg_t cfg;
	const kin_model_t *km;
	const mp_net_t *net;
	mp_state_t st;          /* lambda's filters and the active MP */
	int16_t prim;           /* the MP the cycle runs (-1 while ending) */
	enum mpc_status status;
	enum mpc_fault fault;
	uint8_t fault_axis;     /* MPC_FAULT_LIMIT: the joint */
	int16_t end;            /* MP_NEXT_SUCCESS / MP_NEXT_ERROR once ended, else 0 */
	uint32_t cycles;

	/* the commanded joint state (what is sent), newest first history */
	double q[MPC_NJ], dq[MPC_NJ], ddq[MPC_NJ];

	/* the active MP's coordinates: task (x y z m, rotation vector rad) or
	 * joints (rad); the commanded state and its jerk */
	bool joint;
	double x[6], v[6], a[6], j[6];
	double target[6];       /* pose targets (hold: the start's coordinates) */
	char sel[6];

	/* the task frame */
	kin_frame_t tf;         /* now, in the base frame */
	double r0[9];           /* the tool's orientation in TF when the MP started */
	bool tf_moves, tf_ff;   /* TF follows EF; EF's motion fed forward */

	/* sensors */
	bool contact;           /* force control's availability (hysteresis) */
	bool dist_avail;        /* distance control's availability */
	double ft_bias[6];      /* tare: tool on environment at the start */
	bool reached;
	double ef_s, ef_v, ef_a; /* the EF estimate: travel, speed, acceleration */
	double ef_s_prev;        /* its travel at the last cycle's instant */
	bool ef_init;
	uint8_t dout;

	/* the pose DOFs' plan, sampled while their set, targets and limits stay */
	bool pose_valid;
	bool pose_sel[6];
	double pose_lim[6][3], pose_pt[6];
	uint32_t pose_k;        /* cycles since it was planned */
	otg_traj_t tr_pose;

	otg_input_t oin;
	otg_traj_t tr;          /* the other DOFs', the EF's, the end's (planned every cycle) */
	mp_signals_t sig;
	mpc_trace_t trace;
} mpc_t;

#endif /* CTRL_MPC_PRIV_H */
