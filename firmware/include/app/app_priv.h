/*
 * app/app_priv.h — the members of app_t (included by app/app.h; use the
 * functions of app.h, not these fields, outside firmware/app and its tests).
 */
#ifndef APP_APP_PRIV_H
#define APP_APP_PRIV_H

#define APP_EVQ_LEN 16

enum app_space { APP_SPACE_JOINT = 0, APP_SPACE_CART = 1 };

typedef struct app {
	app_cfg_t cfg;
	const kin_model_t *km;
	const app_program_t *prog;
	co_master_t m;
	enum app_state st;
	uint32_t cycle;          /* cyclic-phase cycles so far */
	uint32_t state_cycles;   /* cycles in the current state */
	bool cyclic;             /* SYNC sent, this cycle's TPDOs awaited */
	bool have_inputs;        /* a fresh position of every drive seen */
	co_inputs_t inb;         /* last decoded inputs */

	/* the commanded joint motion (what is sent) */
	double q[PRIMO_MAX_AXES], dq[PRIMO_MAX_AXES], ddq[PRIMO_MAX_AXES];

	/* the active plan: its space, the OTG's input and trajectory from the
	 * state at the start of this cycle (the plan of the last cycle is kept
	 * for the state conversion at a switch) */
	enum app_space space;
	bool have_plan;
	uint32_t plan_k;         /* cycles since the plan started: the commanded
	                            state is the plan at plan_k * cycle */
	otg_input_t oin;
	otg_traj_t tr;
	/* task space: x[0..2] position, x[3..5] rotation vector of R * rref^T */
	double x[6], dx[6], ddx[6];
	double rref[9];
	double cart_scale;       /* time scale of the Cartesian plan (joint limits) */
	bool checking;           /* the joint-limit check of a Cartesian plan from rest runs */
	uint8_t check_k, check_it; /* its next instant, its pass */
	double check_ratio;      /* the largest joint-limit ratio found so far */
	double check_q[PRIMO_MAX_AXES]; /* the configuration followed along the plan */

	int16_t move;            /* running move, -1 none */
	uint32_t move_cycles;    /* since it started */
	bool arrived;            /* the commanded motion reached its target */
	uint32_t dwell_cycles;
	double q_target[PRIMO_MAX_AXES];
	double x_target[6];

	/* an MP net instead of the moves program (app_init_mp) */
	const mp_net_t *net;
	mpc_t *mpc;
	bool mp_running;         /* mpc_start done */
	uint8_t dout;            /* the digital outputs the net commands */

	bool stop_requested;
	bool quick_stop_sent;
	app_fault_t fault;
	app_trace_t trace;
	app_stats_t stats;

	co_event_t evq[APP_EVQ_LEN];
	uint8_t ev_head, ev_n;
	uint32_t ev_dropped;
} app_t;

#endif /* APP_APP_PRIV_H */
