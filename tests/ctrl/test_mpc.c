/*
 * Tests of the MP controller (firmware/ctrl/mpc.c) in closed loop with a
 * kinematic plant: the drives follow the set-points with one cycle of delay,
 * a virtual table (a spring plane) gives the F/T sensor's wrench and the
 * distance sensor's ray, a virtual conveyor its encoder samples.
 *
 * What is asserted: contact is made and the force held; the selection
 * matrix hands a DOF from pose to force and back; every switch (a DOF's
 * controller, a new task frame, task <-> joint) keeps the commanded TCP
 * motion continuous in the base frame within the OTG's one-cycle bounds,
 * and the commanded jerk within its limits; the naive switcher does not;
 * a sensor that goes NaN hands over to the next level; the external frame
 * is tracked; the end brakes a moving arm to rest; bad input is refused.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl/mpc.h"

#define DT 0.001
#define NJ 6

static const double Q_HOME[NJ] = {0.0, 0.5235987755982988, 1.0471975511965976, 0.0, 1.5707963267948966, 0.0};

typedef struct sim {
	mpc_cfg_t cfg;
	kin_model_t km;
	mp_net_t net;
	mpc_t c;
	double q_act[NJ], q_prev[NJ];
	/* the table: the plane z = wall_z (base), stiffness k N/m */
	bool wall;
	double wall_z, k;
	bool ft_nan;        /* the F/T sensor reports NaN */
	bool dist_silent;   /* the distance sensor's TPDO does not come */
	/* the conveyor: travel s at speed v, a sample every enc_every cycles */
	double enc_s, enc_v;
	uint32_t enc_every, cycle;
	double enc_sample_s, enc_sample_v;
	uint32_t enc_age;
	/* what the controller commanded */
	double q[NJ], dq[NJ], ddq[NJ];
	uint8_t dout;
	/* the last two trace rows */
	mpc_trace_t tr, tr_prev;
	/* checks over the run */
	double worst_switch_dv, worst_switch_da; /* ratio to the bound */
	double worst_jerk;                       /* |cj| / jmax */
	int switches, ctrl_switches;
	char switch_kinds[16];
} sim_t;

static sim_t g_sim;

/* Plans that fail: the next g_fail_plans calls of otg_calculate() (the
 * link wraps it) return PRIMO_EINTERNAL with the OTG's fallback, every
 * selected DOF braking to rest from its state, as a rare input can make
 * the real one do. */
static int g_fail_plans;
int __real_otg_calculate(const otg_input_t *in, otg_traj_t *out);
int __wrap_otg_calculate(const otg_input_t *in, otg_traj_t *out);

int __wrap_otg_calculate(const otg_input_t *in, otg_traj_t *out)
{
	if (g_fail_plans <= 0 || in->iface != OTG_IFACE_POSITION)
		return __real_otg_calculate(in, out);
	g_fail_plans--;
	otg_input_t brake = *in;
	brake.iface = OTG_IFACE_VELOCITY;
	brake.sync = OTG_SYNC_NONE;
	for (int i = 0; i < in->ndof; i++)
		brake.vt[i] = brake.at[i] = 0.0;
	assert_int_equal(__real_otg_calculate(&brake, out), 0);
	out->flags |= OTG_FLAG_FALLBACK;
	return PRIMO_EINTERNAL;
}

static void tcp(const sim_t *s, const double q[NJ], kin_frame_t *t)
{
	assert_int_equal(kin_fk(&s->km, q, t), 0);
}

static void sim_init(sim_t *s, const char *text, const double q0[NJ])
{
	memset(s, 0, sizeof *s);
	assert_int_equal(kin_model_init(&s->km), 0);
	mpc_cfg_default(&s->cfg, DT);
	for (int i = 0; i < NJ; i++) {
		s->cfg.q_min_rad[i] = s->km.joint[i].lower_rad + 0.02;
		s->cfg.q_max_rad[i] = s->km.joint[i].upper_rad - 0.02;
	}
	s->cfg.jmax[3] = s->cfg.jmax[4] = s->cfg.jmax[5] = 40.0;
	mp_parse_err_t pe;
	int rc = mp_parse(text, strlen(text), &s->net, &pe);
	if (rc)
		print_error("net: %u:%u: %s\n", pe.line, pe.col, pe.msg);
	assert_int_equal(rc, 0);
	for (int i = 0; i < NJ; i++)
		s->q_act[i] = s->q_prev[i] = s->q[i] = q0[i];
	s->k = 2e4;
	s->enc_every = 10;
}

/* the measurements of this cycle */
static void sim_inputs(sim_t *s, mpc_in_t *in)
{
	memset(in, 0, sizeof *in);
	for (int i = 0; i < NJ; i++) {
		in->q_act[i] = s->q_act[i];
		in->dq_act[i] = (s->q_act[i] - s->q_prev[i]) / DT;
	}
	kin_frame_t t, ft;
	in->din_ok = true;
	in->din = s->dout; /* outputs looped back to the inputs */
	in->dist_m = 0.5;
	if (kin_fk(&s->km, s->q_act, &t) != 0 || kin_fk_ft(&s->km, s->q_act, &ft) != 0)
		return; /* a non-finite joint: no sensor readings either */
	double fenv[3] = {0, 0, 0};
	if (s->wall && t.p[2] < s->wall_z)
		fenv[2] = s->k * (s->wall_z - t.p[2]); /* the table pushes the tool up */
	/* the sensor: the tool on the flange = environment on tool + weight */
	double fb[3], tb[3], com_b[3], r[3];
	const double mg[3] = {0, 0, -9.81 * s->cfg.tool_mass_kg};
	kin_rot_apply(ft.r, s->cfg.tool_com_m, com_b);
	for (int i = 0; i < 3; i++) {
		fb[i] = fenv[i] + mg[i];
		r[i] = t.p[i] - ft.p[i];
	}
	tb[0] = r[1] * fenv[2] - r[2] * fenv[1] + com_b[1] * mg[2] - com_b[2] * mg[1];
	tb[1] = r[2] * fenv[0] - r[0] * fenv[2] + com_b[2] * mg[0] - com_b[0] * mg[2];
	tb[2] = r[0] * fenv[1] - r[1] * fenv[0] + com_b[0] * mg[1] - com_b[1] * mg[0];
	for (int i = 0; i < 3; i++) {
		in->wrench[i] = ft.r[i] * fb[0] + ft.r[3 + i] * fb[1] + ft.r[6 + i] * fb[2];
		in->wrench[3 + i] = ft.r[i] * tb[0] + ft.r[3 + i] * tb[1] + ft.r[6 + i] * tb[2];
	}
	in->ft_ok = true;
	if (s->ft_nan) {
		in->wrench[2] = (double)NAN;
	}
	/* the distance ray along the tool's z */
	in->dist_ok = !s->dist_silent;
	in->dist_in_range = false;
	const double rz = t.r[8];
	if (s->wall && rz < -1e-6) {
		const double d = (s->wall_z - t.p[2]) / rz;
		if (d >= 0 && d < 0.5) {
			in->dist_m = d;
			in->dist_in_range = true;
		} else if (d < 0) {
			in->dist_m = 0.0;
			in->dist_in_range = true;
		}
	}
	/* the encoder */
	if (s->cycle % s->enc_every == 0) {
		s->enc_sample_s = s->enc_s;
		s->enc_sample_v = s->enc_v;
		s->enc_age = 0;
	}
	in->enc_ok = true;
	in->enc_pos_m = s->enc_sample_s;
	in->enc_vel_m_s = s->enc_sample_v;
	in->enc_age_cycles = s->enc_age;
}

static void sim_start(sim_t *s)
{
	mpc_in_t in;
	sim_inputs(s, &in);
	assert_int_equal(mpc_start(&s->c, &s->cfg, &s->km, &s->net, s->q, &in), 0);
	s->tr = *mpc_trace(&s->c);
}

static double norm3(const double *a, const double *b)
{
	double s = 0;
	for (int i = 0; i < 3; i++)
		s += (a[i] - b[i]) * (a[i] - b[i]);
	return sqrt(s);
}

/* one cycle; returns the status */
static enum mpc_status sim_step(sim_t *s)
{
	mpc_in_t in;
	sim_inputs(s, &in);
	enum mpc_status st = mpc_step(&s->c, &in, s->q, s->dq, s->ddq, &s->dout);
	for (int i = 0; i < NJ; i++) {
		assert_true(isfinite(s->q[i]));
		assert_true(s->q[i] >= s->cfg.q_min_rad[i] && s->q[i] <= s->cfg.q_max_rad[i]);
	}
	s->tr_prev = s->tr;
	s->tr = *mpc_trace(&s->c);
	const mpc_trace_t *t = &s->tr, *p = &s->tr_prev;
	if (st == MPC_RUNNING) {
		for (int k = 0; k < 6; k++) {
			const double r = fabs(t->cj[k]) / t->jmax[k];
			if (r > s->worst_jerk)
				s->worst_jerk = r;
			if (r > 1.000001 && getenv("MPC_DEBUG"))
				fprintf(stderr, "cycle %u mp %d dof %d sel %c cj %g jmax %g sw %d\n", s->cycle, t->mp, k,
					t->sel[k], t->cj[k], t->jmax[k], t->sw);
		}
	}
	if (t->sw >= 0) {
		if (t->sw == MPC_SWITCH_CTRL)
			s->ctrl_switches++;
		else if (s->switches < (int)sizeof s->switch_kinds - 1)
			s->switch_kinds[s->switches++] = mpc_switch_name(t->sw)[0];
		/* the base-frame TCP motion across the switch: the new OTG's one
		 * step (per axis amax Tc, jmax Tc) bounds its change; in joint space
		 * the joints' limits bound it through the Jacobian: 0.6 m lever */
		double bv = 0, ba = 0;
		for (int k = 0; k < 3; k++) {
			const double am = t->joint ? 0.6 * t->amax[k] : t->amax[k];
			const double jm = t->joint ? 0.6 * t->jmax[k] : t->jmax[k];
			bv += am * am * DT * DT;
			ba += jm * jm * DT * DT;
		}
		const double rv = norm3(t->bv, p->bv) / sqrt(bv), ra = norm3(t->ba, p->ba) / sqrt(ba);
		if (rv > s->worst_switch_dv)
			s->worst_switch_dv = rv;
		if (ra > s->worst_switch_da)
			s->worst_switch_da = ra;
	}
	/* the plant: the drives reach the set-point one cycle later */
	for (int i = 0; i < NJ; i++) {
		s->q_prev[i] = s->q_act[i];
		s->q_act[i] = s->q[i];
	}
	s->cycle++;
	s->enc_age++;
	s->enc_s += s->enc_v * DT;
	return st;
}

/* every switch of the run within the new OTG's one-cycle bounds, the
 * commanded jerk within its limit */
static void assert_continuous(const sim_t *s)
{
	assert_true(s->worst_switch_dv <= 1.0 + 1e-6);
	assert_true(s->worst_switch_da <= 1.0 + 1e-6);
	assert_true(s->worst_jerk <= 1.0 + 1e-6);
}

static enum mpc_status sim_run(sim_t *s, double max_s)
{
	enum mpc_status st = MPC_RUNNING;
	for (uint32_t k = 0; k < (uint32_t)(max_s / DT) && st == MPC_RUNNING; k++)
		st = sim_step(s);
	return st;
}

/* ---------- the nets ---------- */

/* the tool over the table (z = 0.30 here), TF with z down */
static const char *const NET_TOUCH =
	"mp above\n"
	"  frame rf=BF at 455 49 300 180 0 0\n"
	"  x pose 0\n"
	"  y pose 0\n"
	"  z pose -3 v=100 a=500 j=5000\n"
	"  when reached -> touch\n"
	"  when t > 5 -> error\n"
	"mp touch\n"
	"  frame rf=BF at 455 49 300 180 0 0\n"
	"  z force 10 gain=0.5 else pose 20 v=2 a=50 j=500\n"
	"  when t > 3 -> slide\n"
	"mp slide\n"
	"  frame rf=BF at 455 49 300 180 0 0\n"
	"  x pose 60 v=50 a=300 j=3000\n"
	"  z force 10 gain=0.5 else pose 20 v=2 a=50 j=500\n"
	"  when t > 2 -> success\n";

static void test_touch_and_hold(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s, NET_TOUCH, Q_HOME);
	s->wall = true;
	s->wall_z = 0.30;
	sim_start(s);
	double fsum = 0;
	int fn = 0, in_force = 0;
	enum mpc_status st = MPC_RUNNING;
	for (int k = 0; k < 20000 && st == MPC_RUNNING; k++) {
		st = sim_step(s);
		const mpc_trace_t *t = &s->tr;
		if (t->sel[2] == 'F')
			in_force++;
		if (getenv("MPC_DEBUG") && k % 50 == 0)
			fprintf(stderr, "%d mp %d sel %.6s Fz %.3f cz %.5f cvz %.5f\n", k, t->mp, t->sel, t->ft[2], t->c[2] * 1e3,
				t->cv[2] * 1e3);
		/* the slide: pressing while moving along x */
		if (t->mp == 2 && t->sel[2] == 'F') {
			fsum += fabs(t->ft[2] - 10.0);
			fn++;
		}
	}
	assert_int_equal(st, MPC_SUCCESS);
	assert_true(in_force > 2000);
	assert_true(fn > 1900);
	const double mean = fsum / fn;
	print_message("force held: mean |Fz - 10 N| %.4f N over %d cycles; worst switch dv %.3f da %.3f of "
		      "the bound; worst |jerk| %.4f of its limit\n",
		      mean, fn, s->worst_switch_dv, s->worst_switch_da, s->worst_jerk);
	assert_true(mean < 0.05);
	assert_true(s->ctrl_switches >= 1); /* pose -> force on contact */
	assert_continuous(s);
}

/* the tool slides off the table's edge: force -> pose inside one MP */
static void test_contact_lost_hands_back(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp above\n"
		 "  frame rf=BF at 455 49 300 180 0 0\n"
		 "  z pose -3 v=100 a=500 j=5000\n"
		 "  when reached -> touch\n"
		 "mp touch\n"
		 "  frame rf=BF at 455 49 300 180 0 0\n"
		 "  z force 10 gain=0.5 else pose 20 v=2 a=50 j=500\n"
		 "  when t > 2 -> lift\n"
		 "mp lift\n"
		 "  frame rf=BF at 455 49 300 180 0 0\n"
		 "  z force 10 gain=0.5 else pose -30 v=50 a=300 j=3000\n"
		 "  when t > 1 and reached -> success\n",
		 Q_HOME);
	s->wall = true;
	s->wall_z = 0.30;
	sim_start(s);
	enum mpc_status st = sim_run(s, 4.0);
	assert_int_equal(st, MPC_RUNNING);
	assert_int_equal(s->tr.sel[2], 'F');
	/* the table is taken away: contact lost, the pose level takes over */
	s->wall = false;
	int handed_back = -1;
	for (int k = 0; k < 5000 && st == MPC_RUNNING; k++) {
		st = sim_step(s);
		if (handed_back < 0 && s->tr.sel[2] == 'P')
			handed_back = k;
	}
	assert_int_equal(st, MPC_SUCCESS);
	assert_true(handed_back >= 0 && handed_back < 5);
	assert_continuous(s);
}

/* new task frames and task <-> joint switches mid-motion, time-triggered */
static const char *const NET_SWITCHES =
	"mp a\n"
	"  frame rf=BF at 455 49 400 180 0 0\n"
	"  x pose 80 v=100 a=500 j=5000\n"
	"  y pose -60 v=100 a=500 j=5000\n"
	"  when t > 0.4 -> b\n"
	"mp b\n"
	"  frame rf=HF anc=WF at 0 0 110 0 0 30\n"
	"  x pose 50 v=80 a=400 j=4000\n"
	"  z pose -40 v=80 a=400 j=4000\n"
	"  rz pose 15 v=30 a=150 j=1500\n"
	"  when t > 0.35 -> c\n"
	"mp c joint\n"
	"  q1 pose 10 v=30 a=150 j=1500\n"
	"  q2 pose 30\n"
	"  q3 pose 60\n"
	"  q5 pose 90\n"
	"  when t > 0.3 -> d\n"
	"mp d\n"
	"  frame rf=WF at 400 0 350 180 0 0\n"
	"  x pose 0 v=100 a=500 j=5000\n"
	"  y pose 0 v=100 a=500 j=5000\n"
	"  z pose 0 v=100 a=500 j=5000\n"
	"  when reached -> success\n";

static void test_switches_continuous(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s, NET_SWITCHES, Q_HOME);
	sim_start(s);
	enum mpc_status st = sim_run(s, 10.0);
	assert_int_equal(st, MPC_SUCCESS);
	print_message("switches '%s': worst base-frame dv %.3f, da %.3f of the one-cycle bound; |jerk| %.4f of "
		      "its limit\n",
		      s->switch_kinds, s->worst_switch_dv, s->worst_switch_da, s->worst_jerk);
	assert_string_equal(s->switch_kinds, "ntte"); /* new_frame, to_joint, to_task, end */
	assert_continuous(s);
}

/* the naive switcher restarts from the measured state with a = 0: the
 * same net shows jumps beyond the bounds */
static void test_naive_jumps(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s, NET_SWITCHES, Q_HOME);
	s->cfg.naive = true;
	sim_start(s);
	enum mpc_status st = sim_run(s, 10.0);
	assert_int_equal(st, MPC_SUCCESS);
	print_message("naive: worst base-frame dv %.3f, da %.3f of the bound\n", s->worst_switch_dv,
		      s->worst_switch_da);
	assert_true(s->worst_switch_da > 2.0);
}

/* the F/T sensor goes NaN in contact: force control is unavailable, the
 * pose level takes over in the same cycle, nothing non-finite is sent */
static void test_ft_nan_next_level(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s, NET_TOUCH, Q_HOME);
	s->wall = true;
	s->wall_z = 0.30;
	sim_start(s);
	assert_int_equal(sim_run(s, 4.0), MPC_RUNNING);
	assert_int_equal(s->tr.sel[2], 'F');
	s->ft_nan = true;
	assert_int_equal(sim_step(s), MPC_RUNNING);
	assert_int_equal(s->tr.sel[2], 'P');
	assert_true(isnan(s->tr.ft[2]));
	assert_int_equal(sim_run(s, 0.5), MPC_RUNNING);
	assert_true(s->worst_switch_da <= 1.0 + 1e-6);
}

/* distance control down to 20 mm above the table; the sensor goes silent:
 * the pose level takes over in that cycle and holds; the condition on
 * dist is unknown and does not fire; the sensor back: distance again */
static void test_dist_silent_next_level(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp keep\n"
		 "  frame rf=BF at 455 49 300 180 0 0\n"
		 "  z distance 20 gain=5 else pose hold\n"
		 "  when dist > 450 -> error\n"
		 "  when t > 5 -> success\n",
		 Q_HOME);
	s->wall = true;
	s->wall_z = 0.30;
	sim_start(s);
	/* (from 117 mm at the 200 mm/s limit: braking with 0.5 m/s^2 takes it
	 * down to 7.7 mm, then back) */
	assert_int_equal(sim_run(s, 2.5), MPC_RUNNING);
	assert_int_equal(s->tr.sel[2], 'D');
	print_message("distance held: %.4f mm (set 20 mm)\n", s->tr.dist_m * 1e3);
	assert_true(fabs(s->tr.dist_m - 0.020) < 0.5e-3);
	s->dist_silent = true;
	assert_int_equal(sim_step(s), MPC_RUNNING);
	assert_int_equal(s->tr.sel[2], 'P');
	assert_true(isnan(s->tr.dist_m));
	assert_true(s->tr.fired_unavail & (1ull << MP_SIG_DIST));
	assert_int_equal(sim_run(s, 0.5), MPC_RUNNING);
	s->dist_silent = false;
	assert_int_equal(sim_step(s), MPC_RUNNING);
	assert_int_equal(s->tr.sel[2], 'D');
	assert_int_equal(sim_run(s, 3.0), MPC_SUCCESS);
	assert_true(s->worst_switch_dv <= 1.0 + 1e-6);
	assert_true(s->worst_switch_da <= 1.0 + 1e-6);
}

/* the distance signal out of range is the sensor's maximum, not unknown;
 * the tool commands tau reach the outputs */
static void test_dist_out_of_range_and_tau(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp a\n"
		 "  set do1=1 do3=1\n"
		 "  when dist > 400 and t > 0.01 -> b\n"
		 "  when t > 1 -> error\n"
		 "mp b\n"
		 "  set do1=0\n"
		 "  when din3 and not din1 -> success\n"
		 "  when t > 1 -> error\n",
		 Q_HOME);
	sim_start(s);
	assert_int_equal(sim_run(s, 2.0), MPC_SUCCESS);
	assert_int_equal(s->dout, 0x04);
}

/* a frame on the moving external frame, fed forward: the tool rides along */
static void test_ef_tracked(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp wait joint\n"
		 "  when t > 0.3 -> follow\n"
		 "mp follow\n"
		 "  frame rf=EF anc=EF ffc=EF at 0 0 100 180 0 0\n"
		 "  x pose 0 v=100 a=500 j=5000\n"
		 "  y pose 0 v=100 a=500 j=5000\n"
		 "  z pose 0 v=100 a=500 j=5000\n"
		 "  when t > 4 -> success\n",
		 Q_HOME);
	/* the EF of the test: under the tool, moving along -x at 20 mm/s */
	kin_frame_t t0;
	tcp(s, Q_HOME, &t0);
	s->cfg.ef_origin_m[0] = t0.p[0] + 0.03;
	s->cfg.ef_origin_m[1] = t0.p[1] + 0.02;
	s->cfg.ef_origin_m[2] = t0.p[2] - 0.12;
	s->enc_v = 0.02;
	sim_start(s);
	double worst_late = 0;
	enum mpc_status st = MPC_RUNNING;
	while (st == MPC_RUNNING) {
		st = sim_step(s);
		if (s->c.st.t_s > 2.0) {
			/* the measured TCP against the workpiece's frame now */
			kin_frame_t t;
			tcp(s, s->q_act, &t);
			double ef[3];
			for (int i = 0; i < 3; i++)
				ef[i] = s->cfg.ef_origin_m[i] + s->enc_s * s->cfg.ef_axis[i];
			const double e = sqrt((t.p[0] - ef[0]) * (t.p[0] - ef[0]) + (t.p[1] - ef[1]) * (t.p[1] - ef[1]) +
					      (t.p[2] - ef[2] - 0.1) * (t.p[2] - ef[2] - 0.1));
			if (e > worst_late)
				worst_late = e;
		}
	}
	assert_int_equal(st, MPC_SUCCESS);
	print_message("EF tracked at 20 mm/s: worst |tcp - target| %.4f mm after 2 s; the switch from joint "
		      "space onto the moving frame: dv %.3f, da %.3f of the bound\n",
		      worst_late * 1e3, s->worst_switch_dv, s->worst_switch_da);
	assert_true(worst_late < 0.01e-3); /* one cycle of the conveyor is 0.02 mm */
	assert_continuous(s);
}

/* success while a velocity DOF moves: the end brakes to rest, jerk-limited */
static void test_end_brakes(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp go\n"
		 "  frame rf=BF at 455 49 400 180 0 0\n"
		 "  y velocity 40 else pose 0\n"
		 "  when t > 1 -> success\n",
		 Q_HOME);
	sim_start(s);
	int cycles = 0;
	enum mpc_status st = MPC_RUNNING;
	double q3[NJ] = {0}, q2[NJ] = {0}, q1[NJ] = {0};
	double worst = 0;
	while (st == MPC_RUNNING && cycles < 5000) {
		st = sim_step(s);
		cycles++;
		for (int i = 0; i < NJ; i++) {
			if (cycles > 4) {
				const double j = (s->q[i] - 3 * q1[i] + 3 * q2[i] - q3[i]) / (DT * DT * DT);
				if (fabs(j) / s->cfg.jmax[i] > worst)
					worst = fabs(j) / s->cfg.jmax[i];
			}
			q3[i] = q2[i];
			q2[i] = q1[i];
			q1[i] = s->q[i];
		}
	}
	assert_int_equal(st, MPC_SUCCESS);
	assert_true(cycles > 1050); /* the brake took time */
	for (int i = 0; i < NJ; i++)
		assert_true(s->dq[i] == 0.0);
	print_message("end: at rest after %d cycles; joint jerk <= %.3f of its limit\n", cycles, worst);
	assert_true(worst < 1.5);
}

/* A plan that fails mid-motion (the switch to a new MP's targets): its
 * fallback brakes that cycle only and is never "reached"; the next cycles
 * plan anew from the state it left, so the MP ends on its targets, with
 * the motion continuous, and the failures are counted. */
static void test_failed_plan_is_not_reached(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp go\n"
		 "  frame rf=BF at 455 49 400 180 0 0\n"
		 "  x pose 0\n"
		 "  y pose 0\n"
		 "  z pose -80 v=100 a=500 j=5000\n"
		 "  when t > 0.1 -> back\n"
		 "mp back\n"
		 "  frame rf=BF at 455 49 400 180 0 0\n"
		 "  x pose 0\n"
		 "  y pose 0\n"
		 "  z pose 0 v=100 a=500 j=5000\n"
		 "  when reached -> success\n"
		 "  when t > 5 -> error\n",
		 Q_HOME);
	sim_start(s);
	enum mpc_status st = sim_step(s);
	/* "go" follows the plan of its first cycle: the next plan is the
	 * switch's; it and the two after it fail */
	g_fail_plans = 3;
	while (st == MPC_RUNNING && s->tr.mp == 0)
		st = sim_step(s);
	assert_int_equal(s->tr.mp, 1);
	assert_true(fabs(s->tr.cv[2]) > 0.01); /* moving at the switch */
	const double z_switch = s->tr.c[2];
	mpc_trace_t last = s->tr; /* the last cycle of "back" */
	for (int k = 0; k < 6000 && st == MPC_RUNNING; k++) {
		st = sim_step(s);
		if (s->tr.mp == 1)
			last = s->tr;
	}
	assert_int_equal(g_fail_plans, 0);
	assert_int_equal(st, MPC_SUCCESS);
	assert_int_equal(s->tr.otg_fallbacks, 3);
	print_message("end of back: z %.3g m, vz %.3g m/s\n", last.c[2], last.cv[2]);
	assert_true(fabs(last.c[2]) <= 1e-9 && fabs(last.cv[2]) <= 1e-9); /* on its target, at rest */
	print_message("failed plans: 3 fallbacks at z %.4f m, then the target reached\n", z_switch);
	assert_continuous(s);
}

/* a pose out of reach: a fault with the last safe set-point, never a jump */
static void test_unreachable_faults(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s,
		 "mp far\n"
		 "  frame rf=BF\n"
		 "  x pose 1500 v=200 a=500 j=4000\n"
		 "  when t > 20 -> success\n",
		 Q_HOME);
	sim_start(s);
	enum mpc_status st = sim_run(s, 20.0);
	assert_int_equal(st, MPC_FAULT);
	uint8_t axis = 9;
	const enum mpc_fault f = mpc_fault_cause(&s->c, &axis);
	assert_true(f == MPC_FAULT_IK || f == MPC_FAULT_LIMIT);
	for (int i = 0; i < NJ; i++)
		assert_true(isfinite(s->q[i]) && isfinite(s->dq[i]) && isfinite(s->ddq[i]));
}

static void test_bad_input(void **state)
{
	(void)state;
	sim_t *s = &g_sim;
	sim_init(s, NET_TOUCH, Q_HOME);
	mpc_in_t in;
	sim_inputs(s, &in);
	mpc_cfg_t bad = s->cfg;
	bad.cart_jmax[0] = 0.0;
	assert_int_equal(mpc_start(&s->c, &bad, &s->km, &s->net, s->q, &in), PRIMO_ELIMITS);
	bad = s->cfg;
	bad.vmax[2] = -1.0;
	assert_int_equal(mpc_start(&s->c, &bad, &s->km, &s->net, s->q, &in), PRIMO_ELIMITS);
	bad = s->cfg;
	bad.ef_axis[0] = 2.0;
	assert_int_equal(mpc_start(&s->c, &bad, &s->km, &s->net, s->q, &in), PRIMO_EINVAL);
	mp_net_t empty;
	memset(&empty, 0, sizeof empty);
	assert_int_equal(mpc_start(&s->c, &s->cfg, &s->km, &empty, s->q, &in), PRIMO_EINVAL);
	double qn[NJ];
	memcpy(qn, s->q, sizeof qn);
	qn[1] = (double)NAN;
	assert_int_equal(mpc_start(&s->c, &s->cfg, &s->km, &s->net, qn, &in), PRIMO_ENONFINITE);
	/* a NaN measured joint mid-run: no NaN is ever commanded */
	sim_start(s);
	assert_int_equal(sim_run(s, 0.2), MPC_RUNNING);
	s->q_act[2] = (double)NAN;
	(void)sim_step(s);
	for (int i = 0; i < NJ; i++)
		assert_true(isfinite(s->q[i]));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_touch_and_hold),
		cmocka_unit_test(test_contact_lost_hands_back),
		cmocka_unit_test(test_switches_continuous),
		cmocka_unit_test(test_naive_jumps),
		cmocka_unit_test(test_ft_nan_next_level),
		cmocka_unit_test(test_dist_silent_next_level),
		cmocka_unit_test(test_dist_out_of_range_and_tau),
		cmocka_unit_test(test_ef_tracked),
		cmocka_unit_test(test_end_brakes),
		cmocka_unit_test(test_failed_plan_is_not_reached),
		cmocka_unit_test(test_unreachable_faults),
		cmocka_unit_test(test_bad_input),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
