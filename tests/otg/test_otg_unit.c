/*
 * cmocka edge-case unit tests of firmware/otg through its public API:
 * closed-form durations, input errors, synchronization modes, braking,
 * scale invariance, the cycle API. Expected durations are either derived
 * by hand (comment next to each) or taken from ruckig 0.19.4 (marked).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "otg/otg.h"

static otg_input_t in;
static otg_traj_t tr;

static void setup1(uint8_t ndof, double v, double a, double j)
{
	otg_input_init(&in, ndof);
	for (int i = 0; i < ndof; i++) {
		in.vmax[i] = v;
		in.amax[i] = a;
		in.jmax[i] = j;
	}
}

static void assert_close(double got, double want, double tol)
{
	if (!(fabs(got - want) <= tol * fmax(1.0, fabs(want))))
		fail_msg("got %.17g, want %.17g", got, want);
}

/* Samples the trajectory: limits hold (after any braking) and it ends at
 * the target. */
static void assert_valid(double tend_brake)
{
	const double T = tr.duration_s;
	otg_state_t s;
	for (int k = 0; k <= 2000; k++) {
		const double t = T * (double)k / 2000.0;
		otg_traj_at(&tr, t, &s);
		if (t < tend_brake)
			continue;
		for (int i = 0; i < in.ndof; i++) {
			if (!in.selected[i])
				continue;
			const double vmin = in.has_vmin ? in.vmin[i] : -in.vmax[i];
			const double amin = in.has_amin ? in.amin[i] : -in.amax[i];
			const double tv = 1e-9 * in.vmax[i], ta = 1e-9 * in.amax[i];
			if (in.iface == OTG_IFACE_POSITION && (s.v[i] > in.vmax[i] + tv || s.v[i] < vmin - tv))
				fail_msg("dof %d v %.17g at t %g", i, s.v[i], t);
			if (s.a[i] > in.amax[i] + ta || s.a[i] < amin - ta)
				fail_msg("dof %d a %.17g at t %g", i, s.a[i], t);
			if (fabs(s.j[i]) > in.jmax[i] * (1.0 + 1e-12))
				fail_msg("dof %d j %.17g at t %g", i, s.j[i], t);
		}
	}
	otg_traj_at(&tr, T, &s);
	for (int i = 0; i < in.ndof; i++) {
		if (!in.selected[i])
			continue;
		if (in.iface == OTG_IFACE_POSITION)
			assert_close(s.p[i], in.pt[i], 1e-8);
		assert_close(s.v[i], in.vt[i], 1e-8);
		assert_close(s.a[i], in.at[i], 1e-10);
	}
}

static void test_rest_to_rest_cruise(void **state)
{
	(void)state;
	setup1(1, 1.0, 1.0, 1.0);
	in.pt[0] = 10.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	/* pulse 2 s (triangle to a = 1) reaches v = 1 after 1 m; 8 m cruise */
	assert_close(tr.duration_s, 12.0, 1e-12);
	assert_valid(0.0);
}

static void test_rest_to_rest_acc_plateau(void **state)
{
	(void)state;
	setup1(1, 3.0, 1.0, 1.0);
	in.pt[0] = 100.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	/* ramp to v = 3 with a = 1: 1 s + 2 s plateau + 1 s = 4 s, 6 m each
	 * side, cruise (100 - 12) / 3 */
	assert_close(tr.duration_s, 8.0 + 88.0 / 3.0, 1e-12);
	assert_valid(0.0);
}

static void test_rest_to_rest_no_limit(void **state)
{
	(void)state;
	setup1(1, 10.0, 10.0, 1.0);
	in.pt[0] = 2.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	/* jerk +,-,-,+ of 1 s each: p = 2 j t^3 = 2 */
	assert_close(tr.duration_s, 4.0, 1e-12);
	assert_valid(0.0);
}

static void test_zero_displacement(void **state)
{
	(void)state;
	setup1(3, 1.0, 1.0, 1.0);
	in.p0[1] = in.pt[1] = 5.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 0.0, 1e-15);
	otg_state_t s;
	otg_traj_at(&tr, 3.0, &s);
	assert_close(s.p[1], 5.0, 1e-15);
	assert_close(s.v[1], 0.0, 1e-15);
}

/* DOFs at rest on their targets beside moving ones (a primitive that moves
 * some DOFs of its frame, also with asymmetric limits): they hold exactly,
 * and the others' plan is the one without them, bit for bit. */
static void test_dofs_at_rest_on_target_hold(void **state)
{
	(void)state;
	for (int asym = 0; asym < 2; asym++) {
		setup1(6, 1.0, 3.0, 30.0);
		const double p0[6] = {0.0, 0.25, -0.5, 1.5, 0.0, -2.0}, pt[6] = {0.0, 0.75, -0.5, 0.5, 1.5, -2.0};
		for (int i = 0; i < 6; i++) {
			in.p0[i] = p0[i];
			in.pt[i] = pt[i];
			in.vmax[i] = 0.5 + 0.25 * i;
		}
		if (asym) {
			in.has_amin = true;
			for (int i = 0; i < 6; i++)
				in.amin[i] = -0.5 * in.amax[i];
		}
		in.v0[4] = 0.3; /* one DOF moving at the start */
		assert_int_equal(otg_calculate(&in, &tr), 0);
		assert_valid(0.0);
		const otg_traj_t all = tr;
		for (int i = 0; i < 6; i++) {
			if (p0[i] == pt[i]) {
				assert_true(all.dof_min_duration_s[i] == 0.0);
				for (int k = 0; k <= 100; k++) {
					otg_state_t s;
					otg_traj_at(&all, all.duration_s * k / 100.0, &s);
					assert_true(s.p[i] == p0[i] && s.v[i] == 0.0 && s.a[i] == 0.0 && s.j[i] == 0.0);
				}
				in.selected[i] = false;
			}
		}
		assert_int_equal(otg_calculate(&in, &tr), 0);
		assert_true(tr.duration_s == all.duration_s);
		for (int k = 0; k <= 100; k++) {
			otg_state_t a, b;
			otg_traj_at(&all, all.duration_s * k / 100.0, &a);
			otg_traj_at(&tr, all.duration_s * k / 100.0, &b);
			for (int i = 0; i < 6; i++)
				if (in.selected[i])
					assert_true(a.p[i] == b.p[i] && a.v[i] == b.v[i] && a.a[i] == b.a[i]);
		}
	}
}

/* A DOF near rest at the level of a frame's rounding (2.9e-16 rad away,
 * v -2.3e-17, a -7.9e-17, toward its target) beside moving ones: the
 * retreat plan of three_switches (classic profile), which failed into the
 * fallback (step 1's quartic lost its root to Ferrari's cancellation;
 * test_otg_poly's test_fast_far_root). Ruckig: 1.4655131498324883 s. */
static void test_dof_near_rest_at_rounding_level(void **state)
{
	(void)state;
	static const double p0[6] = {-0.20502723955686536, 0.41621755107000219, 2.2990679568465904,
				     2.8721564426282704e-16, 0.42630714567320027, 0.14403861084200043};
	static const double v0[6] = {-0.029974037687036104, 0.094099477159326206, -0.18016793400876807,
				     -2.3168322476654693e-17, 0.086068456849358599, -0.029974037687036104};
	static const double a0[6] = {-0.082534722889437973, 0.3017137609750975, -0.57968817213094326,
				     -7.9061169522545027e-17, 0.27797441132237921, -0.08253472277841567};
	static const double pt[6] = {0, 0.52359877559829882, 1.0471975511965976, 0, 1.5707963267948966, 0};
	static const double vm[6] = {1, 1, 1.2, 1.5, 1.5, 2}, am[6] = {3, 3, 3, 4, 4, 4}, jm[6] = {30, 30, 30, 40, 40, 40};
	otg_input_init(&in, 6);
	for (int i = 0; i < 6; i++) {
		in.p0[i] = p0[i];
		in.v0[i] = v0[i];
		in.a0[i] = a0[i];
		in.pt[i] = pt[i];
		in.vmax[i] = vm[i];
		in.amax[i] = am[i];
		in.jmax[i] = jm[i];
	}
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_int_equal(tr.flags & OTG_FLAG_FALLBACK, 0);
	assert_close(tr.duration_s, 1.4655131498324883, 1e-12);
	assert_valid(0.0);
	/* the DOF alone: the triangular jerk profile of its 2.9e-16 */
	setup1(1, 1.5, 4.0, 40.0);
	in.p0[0] = p0[3];
	in.v0[0] = v0[3];
	in.a0[0] = a0[3];
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_int_equal(tr.flags & OTG_FLAG_FALLBACK, 0);
	assert_true(tr.duration_s > 6.1e-6 && tr.duration_s < 6.2e-6);
	assert_valid(0.0);
}

static void test_already_at_moving_target(void **state)
{
	(void)state;
	setup1(1, 2.0, 1.0, 1.0);
	in.p0[0] = in.pt[0] = 1.0;
	in.v0[0] = in.vt[0] = 0.5;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 0.0, 1e-12);
	otg_state_t s;
	otg_traj_at(&tr, 2.0, &s); /* continues with the target velocity */
	assert_close(s.p[0], 2.0, 1e-12);
}

static void test_at_velocity_limit(void **state)
{
	(void)state;
	setup1(1, 1.0, 1.0, 1.0);
	in.v0[0] = 1.0;
	in.vt[0] = 1.0;
	in.pt[0] = 3.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 3.0, 1e-12);
	assert_valid(0.0);
}

static void test_velocity_interface(void **state)
{
	(void)state;
	setup1(1, 1.0, 1.0, 1.0);
	in.iface = OTG_IFACE_VELOCITY;
	in.vt[0] = 1.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	/* triangle up to a = 1: 2 s */
	assert_close(tr.duration_s, 2.0, 1e-12);
	assert_valid(0.0);
	in.vt[0] = 3.0; /* plateau: 1 + 2 + 1 s */
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 4.0, 1e-12);
}

static void test_input_errors(void **state)
{
	(void)state;
	int dof = 0;
	setup1(3, 1.0, 1.0, 1.0);
	assert_int_equal(otg_input_check(&in, &dof), 0);
	assert_int_equal(dof, -1);
	in.pt[2] = NAN;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_ENONFINITE);
	assert_int_equal(dof, 2);
	in.pt[2] = 0.0;
	in.jmax[1] = 0.0;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_ELIMITS);
	assert_int_equal(dof, 1);
	in.jmax[1] = 1.0;
	in.has_vmin = true; /* vmin stays 0 */
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_ELIMITS);
	in.has_vmin = false;
	in.vt[0] = 1.5;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_EINFEASIBLE);
	assert_int_equal(dof, 0);
	/* vt = 0.9 with at = -0.5: just before, v was 0.9 + 0.125 > vmax */
	in.vt[0] = 0.9;
	in.at[0] = -0.5;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_EINFEASIBLE);
	in.at[0] = 0.5; /* arriving from below is fine */
	assert_int_equal(otg_input_check(&in, &dof), 0);
	in.at[0] = 1.5;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_EINFEASIBLE);
	in.at[0] = 0.0;
	in.ndof = 0;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_EINVAL);
	in.ndof = OTG_MAX_DOF + 1;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_EINVAL);
	in.ndof = 3;
	in.sync = (enum otg_sync)7;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_EINVAL);
	in.sync = OTG_SYNC_TIME;
	in.min_duration_s = INFINITY;
	assert_int_equal(otg_input_check(&in, &dof), PRIMO_ENONFINITE);
}

static void test_error_gives_hold_still(void **state)
{
	(void)state;
	setup1(2, 1.0, 1.0, 1.0);
	in.v0[0] = 0.5;
	in.pt[1] = NAN;
	assert_int_equal(otg_calculate(&in, &tr), PRIMO_ENONFINITE);
	/* dof 0 brakes to rest with its limits */
	otg_state_t s;
	otg_traj_at(&tr, 100.0, &s);
	assert_close(s.v[0], 0.0, 1e-12);
	assert_close(s.a[0], 0.0, 1e-12);
	assert_true(isfinite(s.p[1]));
}

static void test_time_sync(void **state)
{
	(void)state;
	setup1(2, 1.0, 1.0, 1.0);
	in.pt[0] = 10.0;
	in.pt[1] = 1.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 12.0, 1e-12);
	assert_close(tr.dof_min_duration_s[0], 12.0, 1e-12);
	assert_true(tr.dof_min_duration_s[1] < 4.0);
	assert_close(tr.dof[1].end_s, 12.0, 1e-9);
	assert_int_equal(tr.sync_used, OTG_SYNC_TIME);
	assert_valid(0.0);
}

static void test_sync_none_and_min_duration(void **state)
{
	(void)state;
	setup1(2, 1.0, 1.0, 1.0);
	in.pt[0] = 10.0;
	in.pt[1] = 2.0;
	in.sync = OTG_SYNC_NONE;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 12.0, 1e-12);
	assert_close(tr.dof[1].end_s, tr.dof_min_duration_s[1], 1e-12);
	assert_true(tr.dof[1].end_s < 12.0);
	assert_valid(0.0);
	in.sync = OTG_SYNC_TIME;
	in.min_duration_s = 20.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 20.0, 1e-12);
	assert_valid(0.0);
}

static void test_time_if_necessary(void **state)
{
	(void)state;
	setup1(2, 1.0, 1.0, 1.0);
	in.pt[0] = 10.0;
	in.pt[1] = 2.0;
	in.sync = OTG_SYNC_TIME_IF_NECESSARY;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_true(tr.dof[1].end_s < 12.0); /* zero target v, a: not synced */
	in.vt[1] = 0.2;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.dof[1].end_s, 12.0, 1e-9);
	assert_valid(0.0);
}

static void test_phase_sync(void **state)
{
	(void)state;
	setup1(2, 1.0, 1.0, 1.0);
	in.pt[0] = 2.0;
	in.pt[1] = -1.0;
	in.sync = OTG_SYNC_PHASE;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_int_equal(tr.sync_used, OTG_SYNC_PHASE);
	assert_false(tr.flags & OTG_FLAG_PHASE_FALLBACK);
	assert_valid(0.0);
	otg_state_t s;
	for (int k = 1; k < 20; k++) {
		otg_traj_at(&tr, tr.duration_s * k / 20.0, &s);
		assert_close(s.p[1], -0.5 * s.p[0], 1e-12); /* on the line */
	}
	in.v0[1] = 0.3; /* not collinear any more */
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_int_equal(tr.sync_used, OTG_SYNC_TIME);
	assert_true(tr.flags & OTG_FLAG_PHASE_FALLBACK);
	assert_valid(0.0);
}

static void test_selection(void **state)
{
	(void)state;
	setup1(2, 1.0, 1.0, 1.0);
	in.pt[0] = 1.0;
	in.selected[1] = false;
	in.v0[1] = 1.0;
	in.a0[1] = 0.5;
	in.pt[1] = NAN; /* not used */
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_int_equal(tr.dof[1].nseg, 0);
	otg_state_t s;
	otg_traj_at(&tr, 2.0, &s);
	assert_close(s.p[1], 2.0 + 1.0, 1e-12);
	assert_close(s.v[1], 2.0, 1e-12);
}

static void test_blocked_interval(void **state)
{
	(void)state;
	/* dof 1 alone could finish at 3.4256 s, but durations in
	 * (~3.5, 13.5709) are infeasible for it: the sync duration jumps
	 * over the gap (value from ruckig 0.19.4). */
	setup1(2, 1.0, 1.0, 1.0);
	in.pt[0] = 3.0; /* rest to rest, T_min = 4.5 */
	in.p0[1] = -0.5250839464560766;
	in.v0[1] = 0.8865175107241613;
	in.pt[1] = 2.5067841089562943;
	in.vt[1] = 0.8348475697597914;
	in.vmax[1] = 0.902053043969043;
	in.amax[1] = 1.5729501973147884;
	in.jmax[1] = 0.1107399081091897;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.dof_min_duration_s[1], 3.425565194998258, 1e-9);
	assert_close(tr.duration_s, 13.57087469426837, 1e-8);
	assert_valid(0.0);
}

static void test_brake_from_beyond_limits(void **state)
{
	(void)state;
	setup1(1, 1.0, 1.0, 1.0);
	in.v0[0] = 2.0;
	in.pt[0] = 5.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_true(tr.flags & OTG_FLAG_BRAKING);
	/* brake: -j for 1 s to a = -1, hold 0.5 s until v = 1 (ruckig: 5.772408) */
	assert_close(tr.duration_s, 5.772408, 1e-6);
	assert_valid(1.5);
	in.v0[0] = 0.0;
	in.a0[0] = 2.0; /* beyond amax and overshooting vmax */
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_true(tr.flags & OTG_FLAG_BRAKING);
	assert_valid(3.5);
}

static void test_scale_invariance(void **state)
{
	(void)state;
	const double base_p0 = 0.3, base_v0 = -0.4, base_a0 = 0.2, base_pt = -1.7, base_vt = 0.25;
	double T[3];
	const double sc[3] = {1.0, 1e-6, 1e6};
	for (int k = 0; k < 3; k++) {
		setup1(1, 0.9 * sc[k], 0.7 * sc[k], 1.3 * sc[k]);
		in.p0[0] = base_p0 * sc[k];
		in.v0[0] = base_v0 * sc[k];
		in.a0[0] = base_a0 * sc[k];
		in.pt[0] = base_pt * sc[k];
		in.vt[0] = base_vt * sc[k];
		assert_int_equal(otg_calculate(&in, &tr), 0);
		T[k] = tr.duration_s;
		assert_valid(0.0);
	}
	assert_close(T[1], T[0], 1e-9);
	assert_close(T[2], T[0], 1e-9);
}

static void test_cycle_reaches_target(void **state)
{
	(void)state;
	setup1(2, 1.0, 2.0, 5.0);
	in.pt[0] = 1.0;
	in.pt[1] = -0.5;
	in.v0[1] = 0.3;
	otg_state_t next;
	int k;
	for (k = 0; k < 10000; k++) {
		assert_int_equal(otg_cycle(&in, 0.001, &tr, &next), 0);
		for (int i = 0; i < 2; i++) {
			in.p0[i] = next.p[i];
			in.v0[i] = next.v[i];
			in.a0[i] = next.a[i];
		}
		if (tr.duration_s < 0.001)
			break;
	}
	assert_true(k < 10000);
	assert_close(in.p0[0], 1.0, 1e-6);
	assert_close(in.p0[1], -0.5, 1e-6);
}

static void test_traj_at_clamps_negative_time(void **state)
{
	(void)state;
	setup1(1, 1.0, 1.0, 1.0);
	in.p0[0] = 0.25;
	in.pt[0] = 1.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	otg_state_t s;
	otg_traj_at(&tr, -5.0, &s);
	assert_close(s.p[0], 0.25, 1e-15);
}

static void test_asymmetric_limits(void **state)
{
	(void)state;
	setup1(1, 1.0, 1.0, 1.0);
	in.has_vmin = true;
	in.has_amin = true;
	in.vmin[0] = -0.5;
	in.amin[0] = -2.0;
	in.pt[0] = -10.0;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	/* down with a = -2 (not reached: ramp to -0.5 needs a peak of
	 * sqrt(0.5)), cruise at -0.5 */
	assert_valid(0.0);
	assert_true(tr.duration_s > 20.0);
}

/* A closed-loop regression case: an otg-solve input (printed by
 * tests/otg/test_otg_random.c), 8 DOFs at most, time synchronization. */
typedef struct loop_case {
	uint8_t ndof;
	enum otg_interface iface;
	double p0[8], v0[8], a0[8], pt[8], vt[8], at[8], vmax[8], amax[8], jmax[8], vmin[8], amin[8];
	bool has_vmin, has_amin;
	bool sel[8];
} loop_case_t;

/* As test_otg_random's closed-loop test: dt = T0 / 160, 159 cycles with the
 * state fed back, each returns 0 and shortens the duration by dt; one
 * period before the end the rest reaches the target. */
static void run_closed_loop(const loop_case_t *c)
{
	otg_input_init(&in, c->ndof);
	in.iface = c->iface;
	in.has_vmin = c->has_vmin;
	in.has_amin = c->has_amin;
	for (int i = 0; i < c->ndof; i++) {
		in.p0[i] = c->p0[i];
		in.v0[i] = c->v0[i];
		in.a0[i] = c->a0[i];
		in.pt[i] = c->pt[i];
		in.vt[i] = c->vt[i];
		in.at[i] = c->at[i];
		in.vmax[i] = c->vmax[i];
		in.amax[i] = c->amax[i];
		in.jmax[i] = c->jmax[i];
		in.vmin[i] = c->vmin[i];
		in.amin[i] = c->amin[i];
		in.selected[i] = c->sel[i];
	}
	assert_int_equal(otg_calculate(&in, &tr), 0);
	const double T0 = tr.duration_s, dt = T0 / 160.0;
	double Tprev = T0;
	for (int k = 0; k < 159; k++) {
		otg_state_t next;
		const int rc = otg_cycle(&in, dt, &tr, &next);
		if (rc != 0)
			fail_msg("step %d: otg_cycle returned %d", k, rc);
		if (k > 0 && !(fabs(tr.duration_s - (Tprev - dt)) <= 1e-7 * fmax(1.0, T0)))
			fail_msg("step %d: duration %.17g, expected %.17g", k, tr.duration_s, Tprev - dt);
		Tprev = tr.duration_s;
		for (int i = 0; i < c->ndof; i++) {
			in.p0[i] = next.p[i];
			in.v0[i] = next.v[i];
			in.a0[i] = next.a[i];
		}
	}
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, Tprev - dt, 1e-7);
	assert_valid(0.0);
}

/* Closed-loop case 373 (seed 20260314): DOF 4 synchronized to a duration
 * 7e-13 s off took a cruise sample with a 2.9e-10 position residual as
 * its root; the fed-back states kept that error, which near the end
 * exceeded the shrinking root tolerance: PRIMO_EINTERNAL at step 155. */
static void test_closed_loop_case373(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 8,
		.p0 = {1799.4016486430382, 1371.2098217113507, 181.43221977585719, -1679.873941496651,
		 -554.16492355038417, -235.82126649274883, -1456.5696286872185, 1056.8727862078995},
		.v0 = {825.95720221286956, 304.92924815678543, 0, -593.95490842306401, -705.33763872104623,
		 -367.43022687506186, 338.37189456223786, 0},
		.a0 = {-381.74588501326235, -115.87033432023554, 146.96882853812986, 54.342421800628642,
		 -24.348505825345704, 0, 204.03067592418199, 15.083292614912452},
		.pt = {4757.3616181341931, 3373.4435811488693, -190.81643746209662, -770.19693584420304,
		 -616.52820267355537, -235.82126649274883, -307.46509813433318, 414.68050396427554},
		.vt = {-672.69842198671313, 0, -588.49896249763412, -1393.3906508917732, 0,
		 1445.3055721617254, 0, 59.027689221013134},
		.at = {-117.2992042375663, -586.29778652771097, -24.468350911348637, 46.170867950624086, 0,
		 0, 108.51393923549432, 55.630486850671701},
		.vmax = {1260.6340288526162, 314.75019741644337, 709.84963135441649, 1526.7985290827746,
		 1388.2035027148572, 1858.2659269960538, 478.93985378739973, 2724.5057637357795},
		.amax = {3072.4464245163044, 517.40844053466003, 853.46650087504497, 128.62868895606721,
		 64.582332841530302, 2585.1170341989259, 1294.28447975923, 112.79307360389772},
		.jmax = {52.178507532672697, 619.17059646565156, 122.0894968922382, 4430.229911618424,
		 205.30780337600433, 65.939019025945711, 231.52908759477134, 2376.2617944138428},
		.amin = {-4673.4620859878714, -657.88658049277001, -1569.4885734568568, -251.54793021134719,
		 -76.482669746747078, -1926.1409714097149, -1513.9435663290808, -40.343535035646511},
		.has_amin = true,
		.sel = {true, false, true, true, true, false, true, true},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 1622 (OTG_RANDOM_SEED=1, velocity interface): a
 * stretched pulse with its peak 7.8e-16 below the start acceleration had
 * the ramp clamped, not the peak: 1.5e-15 velocity error, inherited; the
 * last period came out 5.1e-6 s too long. */
static void test_closed_loop_seed1_case1622(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 5,
		.iface = OTG_IFACE_VELOCITY,
		.p0 = {0.0035191180571579376, -0.004162343717627258, 0.002252426631453903,
		 -0.001467403375961134, -0.0011701872966049368},
		.v0 = {0.0002569222820907874, -0.0074832531683931575, -0.0024041495173715835,
		 -0.0026252551604824606, 0},
		.a0 = {-0.0025243638372406353, 0.0005921573841962541, 0, 0.00033091652307283743,
		 6.506231012587017e-05},
		.pt = {0.0010592636671617698, -0.0005974878935310376, 0.002738989885823824,
		 -0.008009814754632956, -0.014736474101894069},
		.vt = {0.0007675512302514122, 0, 0, 0, 0},
		.at = {-0.0003730399454200241, 0, -4.944085560873142e-05, 0, 0},
		.vmax = {0.0007823482585801088, 0.0061435933837635315, 0.007588448436006464,
		 0.002607214150937562, 0.001229369777091303},
		.amax = {0.008138747197429724, 0.010467273801487749, 0.0007141815453253708,
		 0.003114176072709242, 0.00021763824346648325},
		.jmax = {0.009430460267828454, 0.00041908417392522574, 0.0017139361701523997,
		 0.00022403638254933232, 0.006922022845482236},
		.vmin = {-0.0008404960964614117, -0.00853322918798353, -0.008062610027729844,
		 -0.002911335362596116, -0.0010421986308446827},
		.has_vmin = true,
		.sel = {true, true, true, true, true},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 1154 (OTG_RANDOM_SEED=3): of two step-1 roots of the
 * same minimum the one with a 3e-12 relative residual was kept; the
 * inherited error exceeded the root tolerance near the end:
 * PRIMO_EINTERNAL at step 156. */
static void test_closed_loop_seed3_case1154(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 8,
		.p0 = {0.0010730327838874183, -0.0005624395972385419, -0.004630114679259653,
		 0.001377209593448633, -0.0015971111977958424, -0.00632274619445906, -0.00047542297823119123,
		 -0.0028246955504588186},
		.v0 = {7.69847567062235e-05, 0, 0, 0, -1.7450767315380875e-05, -0.0006548091179478893,
		 -0.00021171058557934838, 4.223172525239985e-05},
		.a0 = {0, 0, 7.731228468131905e-05, 0, 0.0003421945561763878, 0, 1.3318546116913376e-05,
		 -0.00011396548958472335},
		.pt = {-0.0010889700771863297, 0.0016582680401437992, -0.007007123874485516,
		 -0.002150585356438875, -0.007237085064871361, -0.025087230583431333, 0.0007934989057994972,
		 -0.0003104103921696432},
		.vt = {3.2354152264779285e-05, 0, -6.352242932402326e-05, 0.0002140879552125073, 0,
		 0.0005540735236787787, 0, -0.0002879627472962771},
		.at = {-8.878684780085238e-05, 0, -5.1777123082907394e-05, 8.437404102170295e-05, 0,
		 -0.00024050564929299775, 0, 0},
		.vmax = {8.704357507869316e-05, 0.0021985667921601104, 0.0030028425767511116,
		 0.0003219535283124823, 0.0002277695224251851, 0.0015979416847214292, 0.00044643421449568494,
		 0.0003386128909810494},
		.amax = {0.00014674590903364512, 0.002684609313104294, 0.0010123679201446026,
		 0.0018511648479699134, 0.0014050086926754813, 0.00043136358210269475,
		 2.1569187119122117e-05, 0.0033894530578574746},
		.jmax = {0.0013109113408826284, 0.0006710152017907422, 0.00884257732212716,
		 0.00012492559477165978, 0.0025599428033649487, 0.004433207121473837, 0.00017267289271008827,
		 0.00011952354547356573},
		.amin = {-0.00025684178377497635, -0.0006062939052346868, -0.0017340922542220193,
		 -0.0008054224138085974, -0.0004681860799570345, -0.00038959444650242016,
		 -5.078084302207266e-06, -0.003175587498169612},
		.has_amin = true,
		.sel = {true, true, true, true, true, true, true, true},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 1170 (OTG_RANDOM_SEED=1): DOF 2 followed a step-2
 * profile whose rest, one cycle later, was the extremal profile at the
 * lower edge of its blocked interval; the remaining duration lay 1.7e-15 s
 * above that edge, "blocked", and the duration jumped from 4.7 to 21.4 s. */
static void test_closed_loop_seed1_case1170(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 7,
		.p0 = {0.02200099562164114, -0.10061782172078883, 0.10133117597689137, -0.00921755083782789,
		 -0.004009132137073291, 0.0676742416750704, 0.07255663075896314},
		.v0 = {0.11299761474825228, -0.009074708743019272, 0, -0.016812056662326255,
		 0.04158672896953205, -0.02103913783506071, 0.0062425422292492596},
		.a0 = {-0.0019159115590916716, -0.004272196137877937, -0.049497436853891234,
		 0.005211053999644815, 0.003467591943453212, 0.009802042386155563, 0.0026172097117326144},
		.pt = {0.05164137760263867, 0.010472528443054505, 0.311561077287005, -0.1918659881561257,
		 -0.02632544070215191, 0.0676742416750704, -0.14891375038087212},
		.vt = {-0.10034955155311576, 0, 0.15897490374822756, 0.05190315314077296, 0,
		 -0.023297553642333678, 0},
		.at = {0, 0, 0, 0.00414313564640488, 0, 0, 0},
		.vmax = {0.12493632860699037, 0.13277348889172394, 0.1982954618281846, 0.05562917582060913,
		 0.04578602158548729, 0.023297553642333678, 0.006577285389243094},
		.amax = {0.008051069618924735, 0.08208202149111009, 0.11188031897345853,
		 0.010212774155796432, 0.005462292085515347, 0.07543330402265425, 0.08140278987757385},
		.jmax = {0.004785858780370691, 0.004522855951796785, 0.01514285627152381,
		 0.01542019195027159, 0.7851712403912673, 0.4944025722271898, 0.011880789593950286},
		.sel = {false, true, true, false, false, false, false},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 3376 (OTG_RANDOM_SEED=4): the four-arc step-2 root lay
 * between a valid sample and the edge of the family's valid range, with
 * no sign change between samples; the continuation of the previous
 * profile was missed and the duration jumped from 8.6 to 15.1 s. */
static void test_closed_loop_seed4_case3376(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 6,
		.p0 = {148.7462381930268, -23.86475061064897, 96.362498435482, 92.19260971230368,
		 60.473026229458064, 128.04541440561087},
		.v0 = {-3.250702515118049, 106.51200659619533, 0, -55.77799559353176, 4.2313779595576335,
		 -4.18088811266731},
		.a0 = {-6.1719956036862875, 0, 6.507173987301488, 13.527775686060508, 6.755444773533049,
		 4.522974552677272},
		.pt = {224.83448597976496, 72.4877233010896, 141.35842211205804, 213.87936183280985,
		 286.33476720867384, 225.60506683366748},
		.vt = {-1.756008795439853, 0, 0, 7.137286354294943, 0, 0},
		.at = {0, 20.39912709882889, 3.7340790619680195, -23.642520053278055, 0, 0},
		.vmax = {9.271602167472347, 133.6795013630835, 46.81705139227188, 94.08625996942777,
		 37.20370108723009, 4.786181325386763},
		.amax = {8.685324309156249, 23.130700222037362, 7.354785591345581, 46.64283969914195,
		 91.54065647241964, 10.233589032465279},
		.jmax = {118.53901522194738, 17.8980620888949, 36.85371895451334, 7.638064418643266,
		 46.488928904152054, 30.169602012393717},
		.amin = {-6.485676736497737, -24.886246629555842, -9.371280076142536, -51.69156055976494,
		 -132.0026021716592, -3.438368239181559},
		.has_amin = true,
		.sel = {true, false, true, true, true, false},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 1291 (OTG_RANDOM_SEED=6, 1 DOF): one period before the
 * end the rest is a single ramp, a 3-arc root at the end of the trough
 * range that only the snapped-peak variant meets; the last period took
 * 13.06 s instead of 0.048 s. */
static void test_closed_loop_seed6_case1291(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 1,
		.p0 = {-0.0026889909821025287},
		.v0 = {-0.021825000438875464},
		.a0 = {-0.000792106363493174},
		.pt = {-0.03529648183300347},
		.vt = {0.018495573838231052},
		.at = {0},
		.vmax = {0.02219373189454649},
		.amax = {0.05947013416110806},
		.jmax = {0.0034972005829332583},
		.sel = {true},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 3094 (OTG_RANDOM_SEED=6): a step-1 root with a 3.9e-6 s
 * arc, sqrt-sensitive in its family parameter, missed the target by
 * 1.27e-11; the inherited error later exceeded the root tolerance and
 * the duration jumped from 0.81 to 23.2 s. */
static void test_closed_loop_seed6_case3094(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 7,
		.p0 = {17.089553154700305, -11.216196527632276, 13.85919906829759, 2.2834932642002266,
		 -3.9242263881632717, 24.0801480706128, -14.40205981019274},
		.v0 = {0, 0, -0.6178145883503584, 1.6970454020286878, 1.4921027953832677, 0, 0},
		.a0 = {0, -1.7197279865957664, 0.21287474991698274, -2.6167581533543447, -1.5260486831618123,
		 5.938801263762305, 10.672888355764501},
		.pt = {-24.791109530891255, 20.085564181608255, 13.85919906829759, -26.49852809481841,
		 -3.9242263881632717, -25.074620188315038, -33.80096456183981},
		.vt = {0, -8.312155738622064, 0, 0, 0, 0, 0},
		.at = {0, 0, -1.2080524810806434, -0.27798292822816517, -1.061420718707647, 0,
		 0.1340528032830921},
		.vmax = {17.147944434353942, 13.563561496617474, 0.723321277986811, 1.774978650634321,
		 36.8674764622207, 6.444691370977083, 47.435416811122685},
		.amax = {3.968652488541321, 0.9973189174271258, 1.226304093818346, 3.3519957127015125,
		 2.857449946171852, 41.22920414812281, 54.221711198731064},
		.jmax = {5.1629087957946265, 22.1533929543385, 2.244393391001736, 2.280642996282816,
		 186.6478825102029, 11.385725056706345, 1.6136473092604806},
		.amin = {-1.7011487382875647, -1.7277416286791967, -1.215170748247839, -4.299850443065865,
		 -1.5555548566733297, -44.22853422012461, -27.959720304741808},
		.has_amin = true,
		.sel = {true, true, true, true, false, false, false},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 2242 (OTG_RANDOM_SEED=10, velocity interface): one
 * period before the end a DOF near rest had a 4.4e-14 velocity error,
 * beyond a pulse tolerance relative to its own (small) velocity; its
 * single-ramp minimum was lost and the last period took 1.41 s. */
static void test_closed_loop_seed10_case2242(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 6,
		.iface = OTG_IFACE_VELOCITY,
		.p0 = {15.604836807945073, 52.90653497263107, 59.500577966511614, -54.93484379188659,
		 61.83503649108182, -55.502468718991025},
		.v0 = {0, 5.827365740955826, 6.6134814853643915, 23.384314811740015, 0, -19.091056596082755},
		.a0 = {0, 0, 2.8680568711835908, 0, 0.48192299183451803, 3.7388501560797693},
		.pt = {-112.76261083673401, 96.49795125178063, -27.014649917721485, -34.31104476684453,
		 109.57745729104467, 77.03472656371841},
		.vt = {-4.881733468734102, 0, 0, -0.1396547297975932, 1.1451589334103058, -11.806305429211017},
		.at = {0, -0.02751362048230277, -2.527490702483065, -5.347473969807986, 0, -0.8217746729193469},
		.vmax = {4.881733468734102, 5.3069070530474844, 5.017865563496186, 9.905336804719763,
		 1.5041070313527518, 12.643623117451787},
		.amax = {43.374951607612665, 4.757319348421112, 2.8680568711835908, 69.47501267602198,
		 1.5829791726835878, 121.14737048598374},
		.jmax = {97.71769363107956, 13.250878246942973, 7.2685669551625205, 68.27859772869796,
		 105.44105051874396, 3.716759472601269},
		.sel = {true, true, true, true, true, true},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 2959 (OTG_RANDOM_SEED=10): at step 156 DOF 7 (v0 < 0,
 * a0 = 0) had 3.1e-7 less to go than its single pulse to vt covers: a
 * first arc of 6.3e-8 s. The peak of that arc is below the snap level,
 * the snapped variant (the plain pulse) was taken and then rejected for
 * its 3.1e-7 miss, and the exact root was never tried: step 1 found no
 * profile, PRIMO_EINTERNAL. */
static void test_closed_loop_seed10_case2959(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 8,
		.p0 = {-3573.2705964427805, 3716.1404524930708, -1831.819793588191, -3147.1467336657643,
		 1971.2104216969312, 3494.660619538995, 605.48375167799122, 2055.6243157640388},
		.v0 = {-2233.8070751529767, -816.78486989881742, -1412.201587577933, 1368.9566931105812,
		 -747.39540462027389, 0, 1006.8309590427948, 96.313106091841235},
		.a0 = {1290.2431516404113, 0, 1707.3448905855494, -220.12534084223296, -102.64948113410901,
		 0, 0, 0},
		.pt = {-4333.7131154015096, 3716.1404524930708, -5140.3174244016391, -3147.1467336657643,
		 2548.4916501361331, -51.795849628960696, 6949.7353811099656, 2055.6243157640388},
		.vt = {-2805.4185957258705, 0, 0, 0, 0, -1808.9804812556154, 2545.4661671592339,
		 75.950979911712693},
		.at = {979.70615939153527, 0, -1078.4953293109174, 0, 1.1848996506569165,
		 -32.578144878504276, 0, 0},
		.vmax = {4658.5812213078298, 1350.1437973660525, 1579.5930207732126, 1530.9208372517062,
		 3078.456214124913, 2685.9085148922222, 2545.4661671592339, 195.29226132103952},
		.amax = {1468.6017513885035, 157.45569132204656, 2102.6302779215039, 647.59105835791604,
		 2806.8609005432922, 102.0837000299357, 294.65159018021086, 130.13925426635186},
		.jmax = {532.64624296249485, 21897.532492592993, 603.92908693740571, 440.33367768068905,
		 127.74910405470487, 851.95992538389373, 275.21686940901265, 327.72806142607322},
		.sel = {true, true, true, true, true, true, true, true},
	};
	run_closed_loop(&c);
}

/* Closed-loop case 4082 (OTG_RANDOM_SEED=8): DOF 1 (jmax 1.2) ran 1.3e-9 s
 * above its own minimum from step 74 on, served by four arcs with a middle
 * arc of 2.3e-9 s. At step 94 an earlier step-2 family (and an earlier
 * 4-arc root) answered first with a profile 1.76e-8 off the target, within
 * the loose acceptance; the fed-back states inherited it and at step 142
 * the duration jumped to 47 s. */
static void test_closed_loop_seed8_case4082(void **state)
{
	(void)state;
	static const loop_case_t c = {
		.ndof = 2,
		.p0 = {-18.898202601474356, 34.31067690898804},
		.v0 = {0.4191005593588706, -23.344141476469936},
		.a0 = {0.8738544658081635, 6.130882431612614},
		.pt = {-69.24950836835993, -21.90213368453145},
		.vt = {8.27993106583456, 61.36471669391784},
		.at = {0.0, 0.0},
		.vmax = {12.044670533291697, 67.55675102540556},
		.amax = {1.1011633437677877, 45.7321546856642},
		.jmax = {63.4704621262978, 1.2157476688210358},
		.vmin = {-5.356167017423519, -47.311613608883675},
		.amin = {-0.39789901576104775, -22.460665231470276},
		.has_vmin = true,
		.has_amin = true,
		.sel = {true, true},
	};
	run_closed_loop(&c);
}

/*
 * Step-1 minimum durations that hang on a quartic root pair close to a
 * double root (Ferrari's resolvent root unpolished lost them: 0.635 s,
 * 0.487 s, 3.75 s instead of these; found by the closed-loop test on
 * seeds 1, 2, 3). Durations from ruckig 0.19.4.
 */
static void test_step1_near_double_quartic_roots(void **state)
{
	(void)state;
	setup1(1, 0.005222814689669545, 0.174996570502652, 0.0264036729726153);
	in.p0[0] = -0.16471395196081656;
	in.v0[0] = 0.0003114728072106109;
	in.a0[0] = -0.006042135215006284;
	in.pt[0] = -0.16489069660024705;
	in.vt[0] = -0.0005846849270676746;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 0.4024373430856767, 1e-9);
	assert_valid(0.0);

	setup1(1, 825.8204257732772, 6456.839232416624, 9634.180952340632);
	in.has_amin = true;
	in.amin[0] = -11689.889146654681;
	in.p0[0] = -3998.1817382732484;
	in.v0[0] = -59.49219750329156;
	in.a0[0] = 1893.200258024172;
	in.pt[0] = -3962.121942650743;
	in.vt[0] = 83.00954636704057;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 0.37515294964481727, 1e-9);
	assert_valid(0.0);

	setup1(1, 0.0005675769340647463, 0.006017692480244452, 0.00022698761194782155);
	in.p0[0] = -0.00031208559560963754;
	in.v0[0] = -0.00021921243096568896;
	in.a0[0] = 0.00032038515642715884;
	in.pt[0] = 0.00021008595198113557;
	in.vt[0] = 0.00044517120799303887;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 2.5505427079834524, 1e-9);
	assert_valid(0.0);
}

/*
 * A state fed back in the last period of a motion: the rest is one jerk
 * ramp to the target, inconsistent by 1.8e-11 in X0 (1e-10 of a0^2 / 2:
 * rounding of the states before). The 3-arc families' degenerate arcs of
 * -7e-12 s fail their tolerance; the answer is the ramp, -a0 / j, not a
 * 3-arc profile 2.7e-6 s longer (closed loop seed 6 #2227: the other DOFs
 * could not be stretched by that, the duration jumped to 15.8 s).
 */
static void test_step1_single_ramp_rest(void **state)
{
	(void)state;
	setup1(1, 22.30259862879461, 3.0471503702258738, 3.1730520388815213);
	in.has_amin = true;
	in.amin[0] = -2.8803108009908085;
	in.p0[0] = -9.296098366917548;
	in.v0[0] = 0.0271418052228838;
	in.a0[0] = -0.41502375936744196;
	in.pt[0] = -9.294915016847252;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 0.41502375936744196 / 3.1730520388815213, 1e-12);
	assert_valid(0.0);
}

/*
 * Acceleration limits far beyond what the jerk lets the motion reach
 * (amax 7404, amin -14654, peaks of 180 and 251): the 3-arc quartic's
 * coefficients are small against the limits' fourth power, and a
 * degeneracy test relative to that scale dropped it; the sampled scan
 * over [-7404, 0] missed the root at -251 too (random seed 13 #75928:
 * internal failure). Duration from ruckig 0.19.4.
 */
static void test_step1_limits_far_beyond_reach(void **state)
{
	(void)state;
	setup1(1, 997.4618489619091, 7403.868266366357, 195.0588433783465);
	in.has_vmin = in.has_amin = true;
	in.vmin[0] = -224.1303166847445;
	in.amin[0] = -14654.3880483101;
	in.p0[0] = 1192.81282227266;
	in.v0[0] = -53.05894654042313;
	in.a0[0] = -0.004551244100758647;
	in.pt[0] = 793.8025445409478;
	in.vt[0] = 104.80988618528998;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 4.4243800167938, 1e-9);
	assert_valid(0.0);
}

/*
 * A step-2 profile whose rest is a plateau at the current acceleration a0,
 * then a pulse to at (the state one period along a plateau-pulse profile
 * whose first arc was shorter than the period): the family's parameter,
 * the plateau acceleration, is a0 itself, the edge where the first arc
 * vanishes. The scan's root lay a rounding beyond it, the clamped arc of
 * 2.5e-12 s (scaled) left the duration 1e-11 s long and the end 3.4e-13
 * off vt; a later pulse with a peak near 0 amplified that into a position
 * miss the end of the motion refused (closed loop seed 265692569 #615,
 * DOF 2 at step 102; the duration jumped from 0.52 s to 64.6 s at step
 * 158). With a0 among the samples the profile is exact.
 */
static void test_step2_plateau_at_a0(void **state)
{
	(void)state;
	setup1(1, 0.16848587543927374, 0.01857713337036664, 0.00219310560746893);
	in.p0[0] = 0.6256396101174262;
	in.v0[0] = -0.022429450324707608;
	in.a0[0] = -0.01104215403878614;
	in.pt[0] = -0.11572962026227941;
	in.vt[0] = -0.10540555494573846;
	in.min_duration_s = 10.101814534484;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, in.min_duration_s, 1e-14);
	otg_state_t s;
	otg_traj_at(&tr, tr.duration_s, &s);
	if (!(fabs(s.p[0] - in.pt[0]) <= 1e-12 && fabs(s.v[0] - in.vt[0]) <= 1e-15 && fabs(s.a[0]) <= 1e-16))
		fail_msg("end misses by p %.3g v %.3g a %.3g", s.p[0] - in.pt[0], s.v[0] - in.vt[0], s.a[0]);
	assert_valid(0.0);
}

/*
 * Step 2 toward vt = vmax: family C's stretched pulse a0 -> 0 over the
 * rest of the time solved with a first ramp of -5.7e-12 s, within the
 * time tolerance of 0; snapped to 0, it dropped 1.9e-12 of the pulse's
 * velocity change, and the DOF ended 1.07e-14 (2e-12 of vmax) above
 * vmax (closed loop seed 2221010614 #385, DOF 1 at step 88). Such a
 * snapped root is kept only where the monotone shape does not fit: every
 * segment holds vmax to rounding and the end is vt to rounding. The
 * duration is the asked one (Ruckig: 5.060176224655492 s).
 */
static void test_step2_stretch_ends_on_vmax(void **state)
{
	(void)state;
	setup1(1, 0.005531601217113922, 0.011470249836764708, 0.000656350343129372);
	in.has_amin = true;
	in.amin[0] = -0.01859242509761985;
	in.p0[0] = -0.026582319564375106;
	in.v0[0] = -0.0002047452238808886;
	in.a0[0] = 0.001450263357653095;
	in.pt[0] = -0.01023118944118644;
	in.vt[0] = 0.005531601217113922;
	in.min_duration_s = 5.060176224655492;
	assert_int_equal(otg_calculate(&in, &tr), 0);
	assert_close(tr.duration_s, 5.060176224655492, 1e-14);
	const otg_dof_traj_t *d = &tr.dof[0];
	for (int k = 0; k < d->nseg; k++) {
		const otg_segment_t *g = &d->seg[k];
		const double t1 = k + 1 < d->nseg ? d->seg[k + 1].t0_s : d->end_s, dt = t1 - g->t0_s;
		const double v1 = g->v + g->a * dt + 0.5 * g->j * dt * dt;
		double vx = fmax(g->v, v1);
		if (g->j != 0.0 && -g->a / g->j > 0.0 && -g->a / g->j < dt)
			vx = fmax(vx, g->v - g->a * g->a / (2.0 * g->j));
		if (vx > in.vmax[0] * (1.0 + 1e-13))
			fail_msg("segment %d reaches v = %.17g, %.3g above vmax", k, vx, vx - in.vmax[0]);
	}
	otg_state_t s;
	otg_traj_at(&tr, tr.duration_s, &s);
	if (!(fabs(s.p[0] - in.pt[0]) <= 1e-15 && fabs(s.v[0] - in.vt[0]) <= 1e-16 && fabs(s.a[0]) <= 1e-16))
		fail_msg("end misses by p %.3g v %.3g a %.3g", s.p[0] - in.pt[0], s.v[0] - in.vt[0], s.a[0]);
	assert_valid(0.0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_rest_to_rest_cruise),
		cmocka_unit_test(test_rest_to_rest_acc_plateau),
		cmocka_unit_test(test_rest_to_rest_no_limit),
		cmocka_unit_test(test_zero_displacement),
		cmocka_unit_test(test_dofs_at_rest_on_target_hold),
		cmocka_unit_test(test_dof_near_rest_at_rounding_level),
		cmocka_unit_test(test_already_at_moving_target),
		cmocka_unit_test(test_at_velocity_limit),
		cmocka_unit_test(test_velocity_interface),
		cmocka_unit_test(test_input_errors),
		cmocka_unit_test(test_error_gives_hold_still),
		cmocka_unit_test(test_time_sync),
		cmocka_unit_test(test_sync_none_and_min_duration),
		cmocka_unit_test(test_time_if_necessary),
		cmocka_unit_test(test_phase_sync),
		cmocka_unit_test(test_selection),
		cmocka_unit_test(test_blocked_interval),
		cmocka_unit_test(test_brake_from_beyond_limits),
		cmocka_unit_test(test_scale_invariance),
		cmocka_unit_test(test_cycle_reaches_target),
		cmocka_unit_test(test_traj_at_clamps_negative_time),
		cmocka_unit_test(test_asymmetric_limits),
		cmocka_unit_test(test_closed_loop_case373),
		cmocka_unit_test(test_closed_loop_seed1_case1622),
		cmocka_unit_test(test_closed_loop_seed3_case1154),
		cmocka_unit_test(test_closed_loop_seed1_case1170),
		cmocka_unit_test(test_closed_loop_seed4_case3376),
		cmocka_unit_test(test_closed_loop_seed6_case1291),
		cmocka_unit_test(test_closed_loop_seed6_case3094),
		cmocka_unit_test(test_closed_loop_seed10_case2242),
		cmocka_unit_test(test_closed_loop_seed10_case2959),
		cmocka_unit_test(test_closed_loop_seed8_case4082),
		cmocka_unit_test(test_step1_near_double_quartic_roots),
		cmocka_unit_test(test_step1_single_ramp_rest),
		cmocka_unit_test(test_step1_limits_far_beyond_reach),
		cmocka_unit_test(test_step2_plateau_at_a0),
		cmocka_unit_test(test_step2_stretch_ends_on_vmax),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
