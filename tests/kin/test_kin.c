/*
 * tests/kin/test_kin.c — firmware/kin through its public API: frames and
 * rotations (the rotation vector near 0 and pi), the model from the
 * generated table and the kinds it refuses, FK, the Jacobian against finite
 * differences, the closed-form IK (round trips, all configurations, nearest
 * choice, singular poses, unreachable targets, limits, bad input) and the
 * cycle IK kin_ik_step along straight Cartesian lines through the wrist,
 * elbow and shoulder singularities. Beside the API, the private helpers
 * whose results the IK rests on (kin_priv.h): kin_sincos and kin_atan2
 * against <math.h>, and the sigma_min certificate against the SVD.
 *
 * Seeded (splitmix64); KIN_TEST_SEED=N runs the random tests on another
 * seed (a fresh-seed hunt), printed on failure.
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

#include "kin/kin.h"
#include "../../firmware/kin/kin_priv.h"
#include "test_rng.h"

#define PI 3.14159265358979323846

static uint64_t seed_base = 1;

static uint64_t seed(uint64_t k)
{
	return seed_base * 1000003u + k;
}

static kin_model_t model(void)
{
	kin_model_t m;
	assert_int_equal(kin_model_init(&m), 0);
	return m;
}

static double norm3(const double *v)
{
	return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static void random_axis(uint64_t *s, double a[3])
{
	for (;;) {
		for (int i = 0; i < 3; i++)
			a[i] = uni(s, -1.0, 1.0);
		const double n = norm3(a);
		if (n > 0.1 && n < 1.0) {
			for (int i = 0; i < 3; i++)
				a[i] /= n;
			return;
		}
	}
}

static double max_abs_diff(const double *a, const double *b, int n)
{
	double w = 0.0;
	for (int i = 0; i < n; i++)
		if (fabs(a[i] - b[i]) > w)
			w = fabs(a[i] - b[i]);
	return w;
}

/* angle of a^T b */
static double rot_dist(const double a[9], const double b[9])
{
	double r[9], v[3];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			r[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
	kin_rot_to_rotvec(r, v);
	return norm3(v);
}

static double pos_dist(const double *a, const double *b)
{
	const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
	return norm3(d);
}

static void random_frame(uint64_t *s, kin_frame_t *t)
{
	double ax[3];
	random_axis(s, ax);
	kin_rot_axis_angle(ax, uni(s, -PI, PI), t->r);
	for (int i = 0; i < 3; i++)
		t->p[i] = uni(s, -2.0, 2.0);
}

/* ---- frames and rotations ---- */

static void test_frames(void **state)
{
	(void)state;
	uint64_t s = seed(1);
	for (int n = 0; n < 1000; n++) {
		kin_frame_t a, b, ab, ai, e, x;
		random_frame(&s, &a);
		random_frame(&s, &b);
		kin_frame_mul(&a, &b, &ab);
		/* the product applies b first */
		const double p[3] = {uni(&s, -1, 1), uni(&s, -1, 1), uni(&s, -1, 1)};
		double y1[3], y2[3], y3[3];
		kin_frame_apply(&b, p, y1);
		kin_frame_apply(&a, y1, y2);
		kin_frame_apply(&ab, p, y3);
		assert_true(max_abs_diff(y2, y3, 3) < 1e-14);
		/* a^-1 a = identity, and aliasing */
		kin_frame_inv(&a, &ai);
		kin_frame_mul(&ai, &a, &e);
		kin_frame_identity(&x);
		assert_true(max_abs_diff(e.p, x.p, 3) < 1e-14 && max_abs_diff(e.r, x.r, 9) < 1e-14);
		x = a;
		kin_frame_inv(&x, &x);
		assert_true(max_abs_diff(x.p, ai.p, 3) == 0.0 && max_abs_diff(x.r, ai.r, 9) == 0.0);
		x = a;
		kin_frame_mul(&x, &b, &x);
		assert_true(max_abs_diff(x.p, ab.p, 3) == 0.0 && max_abs_diff(x.r, ab.r, 9) == 0.0);
		x = b;
		kin_frame_mul(&a, &x, &x);
		assert_true(max_abs_diff(x.p, ab.p, 3) == 0.0 && max_abs_diff(x.r, ab.r, 9) == 0.0);
		/* a direction ignores the origin */
		kin_rot_apply(a.r, p, y1);
		kin_frame_apply(&a, p, y2);
		for (int i = 0; i < 3; i++)
			assert_true(fabs(y2[i] - y1[i] - a.p[i]) < 1e-15);
		assert_true(kin_rot_valid(ab.r, 1e-14));
	}
}

static void test_axis_angle(void **state)
{
	(void)state;
	const double z[3] = {0, 0, 1}, x[3] = {1, 0, 0};
	double r[9], y[3];
	kin_rot_axis_angle(z, PI / 2, r);
	kin_rot_apply(r, x, y);
	assert_true(fabs(y[0]) < 1e-16 && fabs(y[1] - 1.0) < 1e-16 && fabs(y[2]) < 1e-16);
	uint64_t s = seed(2);
	for (int n = 0; n < 1000; n++) {
		double ax[3], v[3], r2[9];
		random_axis(&s, ax);
		const double th = uni(&s, -4.0, 4.0);
		kin_rot_axis_angle(ax, th, r);
		for (int i = 0; i < 3; i++)
			v[i] = th * ax[i];
		kin_rotvec_to_rot(v, r2);
		assert_true(max_abs_diff(r, r2, 9) < 4e-15);
		assert_true(kin_rot_valid(r, 1e-14));
	}
}

/* v -> R -> v' for |v| < pi must give v back; R -> v -> R the same rotation */
static void check_rotvec(const double v[3], double tol)
{
	double r[9], w[3], r2[9];
	kin_rotvec_to_rot(v, r);
	assert_true(kin_rot_valid(r, 1e-14));
	kin_rot_to_rotvec(r, w);
	const double e = max_abs_diff(v, w, 3);
	if (!(e <= tol)) {
		print_error("rotvec (%.17g %.17g %.17g) |v| = %.17g: back (%.17g %.17g %.17g), error %.3g > %.3g\n",
			    v[0], v[1], v[2], norm3(v), w[0], w[1], w[2], e, tol);
		fail();
	}
	kin_rotvec_to_rot(w, r2);
	assert_true(max_abs_diff(r, r2, 9) < 4e-16 + tol);
}

static void test_rotvec_random(void **state)
{
	(void)state;
	uint64_t s = seed(3);
	for (int n = 0; n < 20000; n++) {
		double ax[3], v[3];
		random_axis(&s, ax);
		const double th = uni(&s, 0.0, PI);
		for (int i = 0; i < 3; i++)
			v[i] = th * ax[i];
		check_rotvec(v, 2e-15);
	}
}

static void test_rotvec_near_zero(void **state)
{
	(void)state;
	static const double th[] = {0.0, 1e-300, 1e-200, 1e-30, 1e-16, 1e-12, 1e-8, 1e-6,
				    9.99999e-5, 1e-4, 1.00001e-4, 1e-3, 1e-2};
	uint64_t s = seed(4);
	for (size_t k = 0; k < sizeof th / sizeof th[0]; k++) {
		for (int n = 0; n < 200; n++) {
			double ax[3], v[3];
			random_axis(&s, ax);
			for (int i = 0; i < 3; i++)
				v[i] = th[k] * ax[i];
			/* relative accuracy: the OTG's small rotations keep their digits */
			check_rotvec(v, 4e-16 * th[k] + 1e-300);
		}
	}
	/* an identity with rounding noise is a tiny rotation, not NaN */
	double r[9] = {1, 1e-17, 0, -1e-17, 1, 0, 0, 0, 1}, v[3];
	kin_rot_to_rotvec(r, v);
	assert_true(isfinite(v[0]) && isfinite(v[1]) && fabs(v[2] + 1e-17) < 1e-30);
}

static void test_rotvec_near_pi(void **state)
{
	(void)state;
	static const double dth[] = {1.0, 1e-1, 1e-3, 1e-6, 1e-9, 1e-12};
	uint64_t s = seed(5);
	for (size_t k = 0; k < sizeof dth / sizeof dth[0]; k++) {
		for (int n = 0; n < 500; n++) {
			double ax[3], v[3];
			random_axis(&s, ax);
			for (int i = 0; i < 3; i++)
				v[i] = (PI - dth[k]) * ax[i];
			check_rotvec(v, 2e-15);
		}
	}
	/* exactly pi: either of the two vectors, the same rotation */
	static const double axes[][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, 0, -1},
					 {0.6, 0.8, 0}, {0, -0.6, 0.8}, {0.48, 0.6, 0.64}};
	for (size_t k = 0; k < sizeof axes / sizeof axes[0] + 200; k++) {
		double ax[3], v[3], r[9], w[3], r2[9];
		if (k < sizeof axes / sizeof axes[0])
			memcpy(ax, axes[k], sizeof ax);
		else
			random_axis(&s, ax);
		for (int i = 0; i < 3; i++)
			v[i] = PI * ax[i];
		kin_rotvec_to_rot(v, r);
		kin_rot_to_rotvec(r, w);
		const double sg = (w[0] * v[0] + w[1] * v[1] + w[2] * v[2]) < 0.0 ? -1.0 : 1.0;
		for (int i = 0; i < 3; i++)
			assert_true(fabs(sg * w[i] - v[i]) < 4e-15);
		assert_true(fabs(norm3(w) - PI) < 4e-15);
		kin_rotvec_to_rot(w, r2);
		assert_true(max_abs_diff(r, r2, 9) < 4e-15);
	}
	/* the exact matrix of a half turn about x: diag(1, -1, -1) */
	const double hx[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
	double w[3];
	kin_rot_to_rotvec(hx, w);
	assert_true(fabs(fabs(w[0]) - PI) < 1e-15 && w[1] == 0.0 && w[2] == 0.0);
	/* beyond pi in: the result is the short way round (|v| <= pi) */
	for (int n = 0; n < 500; n++) {
		double ax[3], v[3], r[9], r2[9];
		random_axis(&s, ax);
		const double th = uni(&s, PI, 3 * PI);
		for (int i = 0; i < 3; i++)
			v[i] = th * ax[i];
		kin_rotvec_to_rot(v, r);
		kin_rot_to_rotvec(r, w);
		assert_true(norm3(w) <= PI + 1e-15);
		kin_rotvec_to_rot(w, r2);
		assert_true(max_abs_diff(r, r2, 9) < 1e-14);
	}
}

static void test_rpy(void **state)
{
	(void)state;
	uint64_t s = seed(6);
	for (int n = 0; n < 5000; n++) {
		const double ro = uni(&s, -PI, PI), pi = uni(&s, -PI / 2, PI / 2), ya = uni(&s, -PI, PI);
		double r[9], r2[9], a, b, c;
		kin_rpy_to_rot(ro, pi, ya, r);
		assert_true(kin_rot_valid(r, 1e-14));
		kin_rot_to_rpy(r, &a, &b, &c);
		kin_rpy_to_rot(a, b, c, r2);
		assert_true(max_abs_diff(r, r2, 9) < 1e-14);
		if (fabs(fabs(pi) - PI / 2) > 1e-3)
			assert_true(fabs(a - ro) < 1e-12 && fabs(b - pi) < 1e-12 && fabs(c - ya) < 1e-12);
	}
	/* URDF order: R = Rz(yaw) Ry(pitch) Rx(roll) */
	const double x[3] = {1, 0, 0}, zax[3] = {0, 0, 1}, yax[3] = {0, 1, 0};
	double r[9], rz[9], ry[9], rx[9], t[9], u[3], y[3];
	kin_rpy_to_rot(0.3, -0.4, 0.5, r);
	kin_rot_axis_angle(zax, 0.5, rz);
	kin_rot_axis_angle(yax, -0.4, ry);
	kin_rot_axis_angle(x, 0.3, rx);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			t[3 * i + j] = 0;
			for (int k = 0; k < 3; k++)
				t[3 * i + j] += ry[3 * i + k] * rx[3 * k + j];
		}
	kin_rot_apply(t, x, u);
	kin_rot_apply(rz, u, y);
	kin_rot_apply(r, x, u);
	assert_true(max_abs_diff(u, y, 3) < 1e-15);
	/* gimbal lock: roll 0, the same rotation */
	for (int sg = -1; sg <= 1; sg += 2) {
		double a, b, c, r2[9];
		kin_rpy_to_rot(0.7, sg * PI / 2, -0.2, r);
		kin_rot_to_rpy(r, &a, &b, &c);
		assert_true(a == 0.0 && fabs(b - sg * PI / 2) < 1e-8);
		kin_rpy_to_rot(a, b, c, r2);
		assert_true(max_abs_diff(r, r2, 9) < 1e-8);
	}
}

static void test_rot_valid(void **state)
{
	(void)state;
	double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
	assert_true(kin_rot_valid(r, 1e-12));
	r[0] = 1.0 + 1e-9;
	assert_false(kin_rot_valid(r, 1e-12));
	assert_true(kin_rot_valid(r, 1e-8));
	r[0] = -1.0; /* a reflection */
	assert_false(kin_rot_valid(r, 1e-6));
	r[0] = NAN;
	assert_false(kin_rot_valid(r, 1.0));
	r[0] = 1.0;
	assert_false(kin_rot_valid(r, NAN));
	r[4] = INFINITY;
	assert_false(kin_rot_valid(r, 1e300));
}

/* ---- the model ---- */

static void test_model_from_table(void **state)
{
	(void)state;
	const kin_model_t m = model();
	/* the rx60's numbers as plant/robot/rx60.urdf states them */
	assert_true(fabs(m.geom.base_m[2] - 0.341) < 1e-15 && m.geom.base_m[0] == 0.0);
	assert_true(fabs(m.geom.lateral_m - 0.049) < 1e-15);
	assert_true(fabs(m.geom.upper_len_m - 0.290) < 1e-15);
	assert_true(fabs(m.geom.fore_len_m - 0.310) < 1e-15);
	assert_true(m.geom.elbow_rad == 0.0);
	assert_true(fabs(m.wrist_offset_m[2] - 0.175) < 1e-15 && m.wrist_offset_m[0] == 0.0);
	assert_true(m.has_ft);
	assert_true(fabs(m.joint[4].lower_rad + 1.9111) < 1e-15 && fabs(m.joint[4].upper_rad - 2.1031) < 1e-15);
	assert_true(fabs(m.geom.weight[5] - 1.0 / (12.217 * 12.217)) < 1e-15);
}

static void expect_refused(kin_model_t m, const char *what)
{
	const int rc = kin_model_setup(&m);
	if (rc != PRIMO_EINVAL) {
		print_error("model with %s: kin_model_setup returned %d, expected PRIMO_EINVAL\n", what, rc);
		fail();
	}
	assert_true(m.geom.upper_len_m == 0.0 && m.wrist_offset_m[2] == 0.0);
}

static void test_model_refuses_other_kinds(void **state)
{
	(void)state;
	const kin_model_t good = model();
	kin_model_t m = good;
	assert_int_equal(kin_model_setup(&m), 0);

	m = good;
	m.joint[1].axis[1] = 0.0;
	m.joint[1].axis[2] = 1.0;
	expect_refused(m, "joint 2 about z");
	m = good;
	m.joint[3].axis[2] = -1.0;
	expect_refused(m, "joint 4 about -z");
	m = good;
	m.joint[4].frame.p[0] = 0.01;
	expect_refused(m, "axis 5 beside axis 4 (no spherical wrist)");
	m = good;
	m.joint[5].frame.p[1] = 0.002;
	expect_refused(m, "axis 6 beside the wrist centre");
	m = good;
	kin_rpy_to_rot(0.0, 0.1, 0.0, m.joint[2].frame.r);
	expect_refused(m, "a tilted joint 3 frame");
	m = good;
	m.joint[2].frame.p[0] = m.joint[2].frame.p[2] = 0.0;
	expect_refused(m, "no upper arm");
	m = good;
	m.joint[3].frame.p[2] = m.joint[4].frame.p[2] = 0.0;
	expect_refused(m, "no forearm");
	m = good;
	m.joint[0].lower_rad = m.joint[0].upper_rad;
	expect_refused(m, "lower limit = upper limit");
	m = good;
	m.joint[2].upper_rad = NAN;
	expect_refused(m, "a NaN limit");
	m = good;
	m.joint[5].velocity_rad_s = 0.0;
	expect_refused(m, "a zero velocity limit");
	m = good;
	m.joint[1].frame.p[2] = INFINITY;
	expect_refused(m, "an infinite offset");
	m = good;
	m.tool.r[0] = 2.0;
	expect_refused(m, "a tool rotation that is not one");
	m = good;
	m.ft.r[8] = NAN;
	expect_refused(m, "a NaN in the F/T frame");
}

/* ---- FK and Jacobian ---- */

static void test_fk_known_poses(void **state)
{
	(void)state;
	const kin_model_t m = model();
	double q[KIN_NJ] = {0};
	kin_frame_t t, f, id;
	kin_frame_identity(&id);
	assert_int_equal(kin_fk(&m, q, &t), 0);
	/* candle: 0.341 + 0.290 + 0.310 + 0.065 + 0.110 up, 49 mm to the side */
	const double p0[3] = {0, 0.049, 1.116};
	assert_true(max_abs_diff(t.p, p0, 3) < 1e-15 && max_abs_diff(t.r, id.r, 9) == 0.0);
	assert_int_equal(kin_fk_ft(&m, q, &f), 0);
	const double f0[3] = {0, 0.049, 1.006};
	assert_true(max_abs_diff(f.p, f0, 3) < 1e-15);
	q[1] = PI / 2;
	kin_fk(&m, q, &t);
	const double p1[3] = {0.775, 0.049, 0.341};
	assert_true(max_abs_diff(t.p, p1, 3) < 1e-15);
	q[0] = PI / 2;
	kin_fk(&m, q, &t);
	const double p2[3] = {-0.049, 0.775, 0.341};
	assert_true(max_abs_diff(t.p, p2, 3) < 1e-15);
	/* bad input: an error and a harmless frame */
	q[3] = NAN;
	assert_int_equal(kin_fk(&m, q, &t), PRIMO_ENONFINITE);
	assert_true(max_abs_diff(t.r, id.r, 9) == 0.0 && t.p[0] == 0.0);
	assert_int_equal(kin_fk_ft(&m, q, &f), PRIMO_ENONFINITE);
	double jac[6 * KIN_NJ];
	q[3] = -INFINITY;
	assert_int_equal(kin_jacobian(&m, q, jac), PRIMO_ENONFINITE);
	for (int i = 0; i < 6 * KIN_NJ; i++)
		assert_true(jac[i] == 0.0);
}

static void random_q(uint64_t *s, const kin_model_t *m, double margin, double q[KIN_NJ])
{
	for (int k = 0; k < KIN_NJ; k++)
		q[k] = uni(s, m->joint[k].lower_rad + margin, m->joint[k].upper_rad - margin);
}

static void test_jacobian_finite_differences(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(7);
	double worst_v = 0.0, worst_w = 0.0;
	for (int n = 0; n < 500; n++) {
		double q[KIN_NJ], jac[6 * KIN_NJ];
		random_q(&s, &m, 0.0, q);
		assert_int_equal(kin_jacobian(&m, q, jac), 0);
		for (int k = 0; k < KIN_NJ; k++) {
			const double h = 1e-6;
			double qp[KIN_NJ], qm[KIN_NJ], r[9], w[3];
			kin_frame_t tp, tm;
			memcpy(qp, q, sizeof qp);
			memcpy(qm, q, sizeof qm);
			qp[k] += h;
			qm[k] -= h;
			kin_fk(&m, qp, &tp);
			kin_fk(&m, qm, &tm);
			/* angular: rotvec(Rp Rm^T) / 2h */
			for (int i = 0; i < 3; i++)
				for (int j = 0; j < 3; j++)
					r[3 * i + j] = tp.r[3 * i] * tm.r[3 * j] + tp.r[3 * i + 1] * tm.r[3 * j + 1] +
						       tp.r[3 * i + 2] * tm.r[3 * j + 2];
			kin_rot_to_rotvec(r, w);
			for (int i = 0; i < 3; i++) {
				const double dv = (tp.p[i] - tm.p[i]) / (2 * h), dw = w[i] / (2 * h);
				worst_v = fmax(worst_v, fabs(dv - jac[i * KIN_NJ + k]));
				worst_w = fmax(worst_w, fabs(dw - jac[(3 + i) * KIN_NJ + k]));
			}
		}
	}
	/* central differences: h^2 / 6 * third derivative (~1 m) plus rounding 1e-16 / h */
	assert_true(worst_v < 1e-9);
	assert_true(worst_w < 1e-9);
}

/* ---- closed-form IK ---- */

/* where q stands, seen from outside: the wrist centre's x in the arm plane,
 * sin of the elbow angle (q3 + elbow_rad), sin q5 */
static void where(const kin_model_t *m, const double *q, double *xp, double *se, double *sw)
{
	kin_frame_t t;
	double wc[3];
	kin_fk(m, q, &t);
	kin_rot_apply(t.r, m->wrist_offset_m, wc);
	for (int i = 0; i < 3; i++)
		wc[i] = t.p[i] - wc[i] - m->geom.base_m[i];
	*xp = cos(q[0]) * wc[0] + sin(q[0]) * wc[1];
	*se = sin(q[2] + m->geom.elbow_rad);
	*sw = sin(q[4]);
}

static bool within_limits(const kin_model_t *m, const double *q)
{
	for (int k = 0; k < KIN_NJ; k++)
		if (!isfinite(q[k]) || q[k] < m->joint[k].lower_rad || q[k] > m->joint[k].upper_rad)
			return false;
	return true;
}

/* the pose errors of q against the target, computed here from kin_fk */
static void pose_errors(const kin_model_t *m, const double *q, const kin_frame_t *t, double *ep, double *er)
{
	kin_frame_t f;
	assert_int_equal(kin_fk(m, q, &f), 0);
	*ep = pos_dist(f.p, t->p);
	*er = rot_dist(f.r, t->r);
}

static void expect_reaches(const kin_model_t *m, const kin_frame_t *t, const double *q, const kin_ik_info_t *info,
			   double tol, const char *what)
{
	double ep, er;
	pose_errors(m, q, t, &ep, &er);
	if (!(ep <= tol && er <= tol) || !within_limits(m, q)) {
		print_error("%s: IK misses the pose by %.3g m, %.3g rad (q %.6f %.6f %.6f %.6f %.6f %.6f)\n", what, ep,
			    er, q[0], q[1], q[2], q[3], q[4], q[5]);
		fail();
	}
	if (info)
		assert_true(fabs(info->pos_err_m - ep) < 1e-12 && fabs(info->rot_err_rad - er) < 1e-12);
}

static double wdist(const kin_model_t *m, const double *a, const double *b)
{
	double c = 0.0;
	for (int k = 0; k < KIN_NJ; k++)
		c += m->geom.weight[k] * (a[k] - b[k]) * (a[k] - b[k]);
	return c;
}

static void test_ik_round_trip(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(8);
	int tested = 0;
	double worst_q = 0.0, worst_p = 0.0, worst_r = 0.0;
	for (int n = 0; n < 20000; n++) {
		double q[KIN_NJ], qo[KIN_NJ], xp, se, sw;
		kin_frame_t t;
		kin_ik_info_t info;
		random_q(&s, &m, 0.0, q);
		where(&m, q, &xp, &se, &sw);
		if (fabs(xp) < 0.02 || fabs(se) < 0.02 || fabs(sw) < 0.02)
			continue;
		tested++;
		kin_fk(&m, q, &t);
		const int rc = kin_ik(&m, &t, q, qo, &info);
		if (rc != 0 || max_abs_diff(q, qo, KIN_NJ) > 1e-9) {
			print_error("seed %llu case %d: rc %d, q %.17g %.17g %.17g %.17g %.17g %.17g -> %.17g %.17g %.17g "
				    "%.17g %.17g %.17g\n",
				    (unsigned long long)seed_base, n, rc, q[0], q[1], q[2], q[3], q[4], q[5], qo[0],
				    qo[1], qo[2], qo[3], qo[4], qo[5]);
			fail();
		}
		expect_reaches(&m, &t, qo, &info, 1e-9, "round trip");
		assert_true(info.flags == 0 && info.sigma_min > 0.0);
		worst_q = fmax(worst_q, max_abs_diff(q, qo, KIN_NJ));
		worst_p = fmax(worst_p, info.pos_err_m);
		worst_r = fmax(worst_r, info.rot_err_rad);
		/* from near q the same configuration (where the others are farther) */
		if (fabs(xp) > 0.1 && fabs(se) > 0.2 && fabs(sw) > 0.2) {
			double qn[KIN_NJ];
			for (int k = 0; k < KIN_NJ; k++)
				qn[k] = q[k] + uni(&s, -0.01, 0.01);
			assert_int_equal(kin_ik(&m, &t, qn, qo, NULL), 0);
			if (max_abs_diff(q, qo, KIN_NJ) > 1e-9) {
				print_error("seed %llu case %d: from near q another configuration\n",
					    (unsigned long long)seed_base, n);
				fail();
			}
		}
	}
	assert_true(tested > 10000);
	print_message("    %d round trips: worst |q - q'| %.2g rad, pose %.2g m %.2g rad\n", tested, worst_q, worst_p,
		      worst_r);
}

/* from any q_near: a solution that reaches the pose, within limits, no
 * farther from q_near than the q the pose was made from */
static void test_ik_nearest_of_all_configurations(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(9);
	int hist[9] = {0};
	for (int n = 0; n < 2000; n++) {
		double q[KIN_NJ], xp, se, sw;
		kin_frame_t t;
		random_q(&s, &m, 0.0, q);
		where(&m, q, &xp, &se, &sw);
		if (fabs(xp) < 0.02 || fabs(se) < 0.02 || fabs(sw) < 0.02)
			continue;
		kin_fk(&m, q, &t);
		int configs[8] = {0}, nconf = 0;
		for (int j = 0; j < 20; j++) {
			double qn[KIN_NJ], qo[KIN_NJ], a, b, c;
			kin_ik_info_t info;
			random_q(&s, &m, 0.0, qn);
			assert_int_equal(kin_ik(&m, &t, qn, qo, &info), 0);
			expect_reaches(&m, &t, qo, &info, 1e-9, "from a random q_near");
			if (wdist(&m, qo, qn) > wdist(&m, q, qn) + 1e-12) {
				print_error("seed %llu case %d: the IK's answer is farther from q_near than q\n",
					    (unsigned long long)seed_base, n);
				fail();
			}
			where(&m, qo, &a, &b, &c);
			const int id = (a > 0) * 4 + (b > 0) * 2 + (c > 0);
			if (!configs[id]++)
				nconf++;
		}
		hist[nconf]++;
	}
	print_message("    poses by configurations found from 20 random q_near: 1:%d 2:%d 3:%d 4:%d 5:%d 6:%d 7:%d 8:%d\n",
		      hist[1], hist[2], hist[3], hist[4], hist[5], hist[6], hist[7], hist[8]);
	assert_true(hist[4] + hist[5] + hist[6] + hist[7] + hist[8] > 0);
}

static void test_ik_singular_poses(void **state)
{
	(void)state;
	const kin_model_t m = model();
	kin_frame_t t;
	kin_ik_info_t info;
	double qo[KIN_NJ];

	/* the zero pose: wrist, elbow and shoulder singular at once */
	const double q0[KIN_NJ] = {0};
	kin_fk(&m, q0, &t);
	assert_int_equal(kin_ik(&m, &t, q0, qo, &info), 0);
	assert_true(max_abs_diff(q0, qo, KIN_NJ) < 1e-9);
	assert_true(info.flags == (KIN_IK_WRIST_SINGULAR | KIN_IK_ELBOW_SINGULAR | KIN_IK_SHOULDER_SINGULAR));
	assert_true(info.sigma_min < 1e-9);

	/* q5 = 0: only q4 + q6 is defined; q4 - q6 comes from q_near */
	const double qw[KIN_NJ] = {0.3, -0.5, 1.2, 0.7, 0.0, -0.4};
	const double qn[KIN_NJ] = {0.35, -0.45, 1.1, 2.0, 0.1, 1.0};
	kin_fk(&m, qw, &t);
	assert_int_equal(kin_ik(&m, &t, qn, qo, &info), 0);
	expect_reaches(&m, &t, qo, &info, 1e-12, "q5 = 0");
	assert_true(info.flags & KIN_IK_WRIST_SINGULAR);
	assert_true(fabs((qo[3] - qo[5]) - (qn[3] - qn[5])) < 1e-12);
	assert_true(fabs(qo[3] + qo[5] - 0.3) < 1e-9 && fabs(qo[4]) < 1e-9);
	assert_int_equal(kin_ik(&m, &t, qw, qo, &info), 0);
	assert_true(max_abs_diff(qw, qo, KIN_NJ) < 1e-9);

	/* elbow stretched (q3 = 0) */
	const double qe[KIN_NJ] = {-0.8, 0.6, 0.0, 0.4, 0.9, 0.2};
	kin_fk(&m, qe, &t);
	assert_int_equal(kin_ik(&m, &t, qe, qo, &info), 0);
	expect_reaches(&m, &t, qo, &info, 1e-12, "elbow stretched");
	assert_true(info.flags == KIN_IK_ELBOW_SINGULAR);
	assert_true(max_abs_diff(qe, qo, KIN_NJ) < 1e-7);

	/* shoulder: the wrist centre on the line of axis 1 shifted by the
	 * lateral offset (x = 0 in the arm plane: q2 = -arg(upper + e^(iq3) fore)) */
	double qs[KIN_NJ] = {1.0, 0.0, 1.0, -0.6, 0.8, 0.3};
	qs[1] = -atan2(0.310 * sin(1.0), 0.290 + 0.310 * cos(1.0));
	kin_fk(&m, qs, &t);
	assert_int_equal(kin_ik(&m, &t, qs, qo, &info), 0);
	expect_reaches(&m, &t, qo, &info, 1e-12, "shoulder singular");
	assert_true(info.flags == KIN_IK_SHOULDER_SINGULAR);
	assert_true(max_abs_diff(qs, qo, KIN_NJ) < 1e-7);

	/* random poses a hair from each singularity and at several at once */
	uint64_t s = seed(10);
	double worst = 0.0;
	for (int n = 0; n < 6000; n++) {
		double q[KIN_NJ], q2[KIN_NJ];
		random_q(&s, &m, 0.0, q);
		const int kind = n % 6;
		const double eps = pow(10.0, -uni(&s, 3.0, 15.0)) * (rng_next(&s) & 1 ? 1.0 : -1.0);
		if (kind == 0 || kind == 3 || kind == 5)
			q[4] = eps;
		if (kind == 1 || kind == 3 || kind == 4 || kind == 5)
			q[2] = eps;
		if (kind == 2 || kind == 4 || kind == 5) {
			q[1] = -atan2(0.310 * sin(q[2]), 0.290 + 0.310 * cos(q[2])) + eps;
		}
		kin_fk(&m, q, &t);
		for (int k = 0; k < KIN_NJ; k++)
			q2[k] = q[k] + uni(&s, -0.1, 0.1);
		assert_int_equal(kin_ik(&m, &t, q2, qo, &info), 0);
		expect_reaches(&m, &t, qo, &info, 1e-9, "near a singularity");
		worst = fmax(worst, fmax(info.pos_err_m, info.rot_err_rad));
	}
	print_message("    6000 near-singular poses: worst pose error %.2g\n", worst);
}

static void test_ik_unreachable(void **state)
{
	(void)state;
	const kin_model_t m = model();
	const double q0[KIN_NJ] = {0.2, 0.3, 0.4, 0.1, 0.5, 0.1};
	kin_frame_t t;
	kin_ik_info_t info;
	double qo[KIN_NJ];
	kin_fk(&m, q0, &t);
	/* 2 m away: the arm stretches toward it */
	t.p[0] = 2.0;
	t.p[1] = 0.3;
	t.p[2] = 0.8;
	assert_int_equal(kin_ik(&m, &t, q0, qo, &info), PRIMO_ERANGE);
	assert_true(info.flags & KIN_IK_UNREACHABLE);
	assert_true(within_limits(&m, qo));
	assert_true(info.pos_err_m > 1.0 && info.pos_err_m < 2.0);
	assert_true(fabs(sin(qo[2])) < 1e-9); /* stretched */
	/* the wrist centre on axis 1 itself, within the lateral offset */
	double wc[3];
	kin_rot_apply(t.r, m.wrist_offset_m, wc);
	t.p[0] = wc[0] + 0.01;
	t.p[1] = wc[1];
	t.p[2] = wc[2] + 0.7;
	assert_int_equal(kin_ik(&m, &t, q0, qo, &info), PRIMO_ERANGE);
	assert_true(info.flags & KIN_IK_UNREACHABLE);
	assert_true(within_limits(&m, qo));
	assert_true(info.pos_err_m < 0.1);
	/* right at the base: folded too far */
	t.p[0] = wc[0];
	t.p[1] = wc[1] + 0.049;
	t.p[2] = wc[2] + 0.341;
	const int rc = kin_ik(&m, &t, q0, qo, &info);
	assert_true(rc == PRIMO_ERANGE && within_limits(&m, qo) && (info.flags & KIN_IK_UNREACHABLE));
}

static void test_ik_limits(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(11);
	int limited = 0, other = 0;
	for (int n = 0; n < 4000; n++) {
		double q[KIN_NJ], qo[KIN_NJ];
		kin_frame_t t;
		kin_ik_info_t info;
		random_q(&s, &m, 0.0, q);
		/* one joint beyond its limit */
		const int k = (int)(rng_next(&s) % KIN_NJ);
		const double over = uni(&s, 0.01, 0.4);
		q[k] = (rng_next(&s) & 1) ? m.joint[k].upper_rad + over : m.joint[k].lower_rad - over;
		kin_fk(&m, q, &t);
		const int rc = kin_ik(&m, &t, q, qo, &info);
		assert_true(within_limits(&m, qo));
		if (rc == 0) {
			/* another configuration (or turn) reaches it within the limits */
			expect_reaches(&m, &t, qo, &info, 1e-9, "limits: another configuration");
			other++;
		} else {
			assert_int_equal(rc, PRIMO_ERANGE);
			assert_true(info.flags & KIN_IK_LIMITED);
			assert_false(info.flags & KIN_IK_UNREACHABLE);
			limited++;
		}
	}
	print_message("    beyond a limit: %d reached in another configuration, %d cut by the limits\n", other,
		      limited);
	assert_true(limited > 100 && other > 100);
}

static void test_ik_bad_input(void **state)
{
	(void)state;
	const kin_model_t m = model();
	const double q0[KIN_NJ] = {0.2, 0.3, 0.4, 0.1, 0.5, 0.1};
	kin_frame_t t, bad;
	kin_ik_info_t info;
	double qo[KIN_NJ], qn[KIN_NJ];
	kin_fk(&m, q0, &t);
	bad = t;
	bad.p[1] = NAN;
	assert_int_equal(kin_ik(&m, &bad, q0, qo, &info), PRIMO_ENONFINITE);
	assert_true(max_abs_diff(qo, q0, KIN_NJ) == 0.0);
	bad = t;
	bad.r[4] = INFINITY;
	assert_int_equal(kin_ik(&m, &bad, q0, qo, &info), PRIMO_ENONFINITE);
	bad = t;
	bad.r[0] *= 1.01;
	assert_int_equal(kin_ik(&m, &bad, q0, qo, &info), PRIMO_EINVAL);
	for (int i = 0; i < 9; i++)
		bad.r[i] = -t.r[i]; /* det -1 */
	assert_int_equal(kin_ik(&m, &bad, q0, qo, &info), PRIMO_EINVAL);
	memcpy(qn, q0, sizeof qn);
	qn[2] = NAN;
	qn[0] = 10.0;
	assert_int_equal(kin_ik(&m, &t, qn, qo, &info), PRIMO_ENONFINITE);
	assert_true(within_limits(&m, qo) && qo[2] == 0.0 && qo[0] == m.joint[0].upper_rad);

	/* the cycle IK: errors, and q_out is q_prev held within the limits */
	const double dq[KIN_NJ] = {0.005, 0.005, 0.005, 0.007, 0.005, 0.012};
	double dq_bad[KIN_NJ];
	assert_int_equal(kin_ik_step(&m, &t, q0, dq, 0.01, qo, &info), 0);
	assert_int_equal(kin_ik_step(&m, &t, qn, dq, 0.01, qo, &info), PRIMO_ENONFINITE);
	assert_true(within_limits(&m, qo));
	memcpy(dq_bad, dq, sizeof dq);
	dq_bad[3] = 0.0;
	assert_int_equal(kin_ik_step(&m, &t, q0, dq_bad, 0.01, qo, &info), PRIMO_EINVAL);
	assert_true(max_abs_diff(qo, q0, KIN_NJ) == 0.0);
	dq_bad[3] = NAN;
	assert_int_equal(kin_ik_step(&m, &t, q0, dq_bad, 0.01, qo, &info), PRIMO_ENONFINITE);
	assert_int_equal(kin_ik_step(&m, &t, q0, dq, -1.0, qo, &info), PRIMO_EINVAL);
	assert_int_equal(kin_ik_step(&m, &t, q0, dq, NAN, qo, &info), PRIMO_ENONFINITE);
	bad = t;
	bad.p[0] = -INFINITY;
	assert_int_equal(kin_ik_step(&m, &bad, q0, dq, 0.01, qo, NULL), PRIMO_ENONFINITE);
	assert_true(max_abs_diff(qo, q0, KIN_NJ) == 0.0);
}

/* ---- the cycle IK ---- */

static const double dt_s = 0.001;

static void dq_max_of(const kin_model_t *m, double dq[KIN_NJ])
{
	for (int k = 0; k < KIN_NJ; k++)
		dq[k] = m->joint[k].velocity_rad_s * dt_s;
}

static void test_ik_step_regular(void **state)
{
	(void)state;
	const kin_model_t m = model();
	double dq[KIN_NJ];
	dq_max_of(&m, dq);
	uint64_t s = seed(12);
	int tested = 0, scaled = 0, reconf = 0;
	for (int n = 0; n < 3000; n++) {
		double q[KIN_NJ], q1[KIN_NJ], qo[KIN_NJ], xp, se, sw;
		kin_frame_t t;
		kin_ik_info_t info;
		random_q(&s, &m, 0.05, q);
		where(&m, q, &xp, &se, &sw);
		if (fabs(xp) < 0.05 || fabs(se) < 0.1 || fabs(sw) < 0.1)
			continue;
		tested++;
		/* a small move: the closed form, exactly */
		for (int k = 0; k < KIN_NJ; k++)
			q1[k] = q[k] + uni(&s, -0.5, 0.5) * dq[k];
		kin_fk(&m, q1, &t);
		assert_int_equal(kin_ik_step(&m, &t, q, dq, 0.005, qo, &info), 0);
		assert_false(info.flags & KIN_IK_DLS);
		assert_true(max_abs_diff(qo, q1, KIN_NJ) < 1e-9);
		assert_true(info.pos_err_m < 1e-9 && info.rot_err_rad < 1e-9);
		/* a far one: the same direction, scaled to dq_max */
		for (int k = 0; k < KIN_NJ; k++)
			q1[k] = q[k] + uni(&s, -20.0, 20.0) * dq[k];
		if (!within_limits(&m, q1))
			continue;
		kin_fk(&m, q1, &t);
		double qc[KIN_NJ];
		assert_int_equal(kin_ik(&m, &t, q, qc, NULL), 0);
		if (max_abs_diff(qc, q1, KIN_NJ) > 1e-9)
			continue; /* another configuration is nearer */
		double xp1, se1, sw1;
		where(&m, q1, &xp1, &se1, &sw1);
		const int rc = kin_ik_step(&m, &t, q, dq, 0.005, qo, &info);
		if (((xp1 > 0) != (xp > 0) && fabs(xp1) > 0.03) || ((se1 > 0) != (se > 0) && fabs(se1) > 0.05) ||
		    ((sw1 > 0) != (sw > 0) && fabs(sw1) > 0.05)) {
			/* q1 is in another configuration, more than a cycle away: not
			 * swept to by the cycle IK */
			assert_int_equal(rc, PRIMO_ERANGE);
			assert_true(info.flags & KIN_IK_RECONFIGURE);
			for (int k = 0; k < KIN_NJ; k++)
				assert_true(fabs(qo[k] - q[k]) <= dq[k] * (1 + 1e-12));
			reconf++;
			continue;
		}
		if ((xp1 > 0) != (xp > 0) || (se1 > 0) != (se > 0) || (sw1 > 0) != (sw > 0))
			continue; /* across a branch boundary near a singularity */
		assert_int_equal(rc, 0);
		double sc = 0.0;
		for (int k = 0; k < KIN_NJ; k++) {
			assert_true(fabs(qo[k] - q[k]) <= dq[k] * (1 + 1e-12));
			sc = fmax(sc, fabs(q1[k] - q[k]) / dq[k]);
		}
		if (info.sigma_min >= 0.005)
			assert_false(info.flags & KIN_IK_DLS);
		if (sc > 1.0 && !(info.flags & KIN_IK_DLS)) {
			scaled++;
			for (int k = 0; k < KIN_NJ; k++)
				assert_true(fabs((qo[k] - q[k]) * sc - (q1[k] - q[k])) < 1e-9);
		}
	}
	print_message("    %d regular steps, %d far ones scaled to dq_max, %d far ones in another configuration refused\n",
		      tested, scaled, reconf);
	assert_true(tested > 1000 && scaled > 100);
}

/* a line's end not reached, and the step says why: only another
 * configuration reaches it, or a limit cuts it */
#define BLOCKED (KIN_IK_RECONFIGURE | KIN_IK_LIMITED | KIN_IK_UNREACHABLE)

typedef struct line_stats {
	int steps, dls;
	double max_pos_err_m, max_rot_err_rad, final_pos_err_m, final_rot_err_rad;
	double max_ratio; /* max |dq| / dq_max */
	uint32_t flags, last_flags;
} line_stats_t;

/*
 * Tracks the straight line from pose a to pose b (position linear,
 * orientation along the rotation vector of a^T b) at speed_m_s in
 * 1 ms cycles with kin_ik_step from q, then holds b for at most hold
 * cycles (until reached to 1e-12). Checks every step: finite,
 * |dq| <= dq_max, within limits, info's errors.
 */
static line_stats_t track_line(const kin_model_t *m, double *q, const kin_frame_t *a, const kin_frame_t *b,
			       double speed_m_s, int hold, double sigma_dls)
{
	line_stats_t st = {0, 0, 0, 0, 0, 0, 0, 0, 0};
	double dq[KIN_NJ], rel[9], v[3];
	dq_max_of(m, dq);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			rel[3 * i + j] = a->r[i] * b->r[j] + a->r[3 + i] * b->r[3 + j] + a->r[6 + i] * b->r[6 + j];
	kin_rot_to_rotvec(rel, v);
	const double len = fmax(pos_dist(a->p, b->p), 1e-9);
	const int n = (int)ceil(len / (speed_m_s * dt_s));
	for (int k = 1; k <= n + hold; k++) {
		const double u = k >= n ? 1.0 : (double)k / n;
		kin_frame_t t, d;
		double vu[3], qo[KIN_NJ];
		kin_ik_info_t info;
		for (int i = 0; i < 3; i++) {
			t.p[i] = a->p[i] + u * (b->p[i] - a->p[i]);
			vu[i] = u * v[i];
		}
		kin_rotvec_to_rot(vu, d.r);
		for (int i = 0; i < 3; i++)
			for (int j = 0; j < 3; j++)
				t.r[3 * i + j] = a->r[3 * i] * d.r[j] + a->r[3 * i + 1] * d.r[3 + j] +
						 a->r[3 * i + 2] * d.r[6 + j];
		const int rc = kin_ik_step(m, &t, q, dq, sigma_dls, qo, &info);
		assert_true(rc == 0 || rc == PRIMO_ERANGE);
		assert_true(within_limits(m, qo));
		for (int i = 0; i < KIN_NJ; i++) {
			const double r = fabs(qo[i] - q[i]) / dq[i];
			if (!(r <= 1.0 + 1e-12)) {
				print_error("step %d: joint %d moves %.3g rad, dq_max %.3g\n", k, i + 1, qo[i] - q[i],
					    dq[i]);
				fail();
			}
			st.max_ratio = fmax(st.max_ratio, r);
		}
		memcpy(q, qo, sizeof qo);
		st.steps++;
		st.dls += (info.flags & KIN_IK_DLS) != 0;
		st.flags |= info.flags;
		st.last_flags = info.flags;
		double ep, er;
		pose_errors(m, q, &t, &ep, &er);
		assert_true(fabs(ep - info.pos_err_m) < 1e-12 && fabs(er - info.rot_err_rad) < 1e-12);
		if (k <= n) {
			st.max_pos_err_m = fmax(st.max_pos_err_m, ep);
			st.max_rot_err_rad = fmax(st.max_rot_err_rad, er);
		}
		st.final_pos_err_m = ep;
		st.final_rot_err_rad = er;
		if (k > n && ep < 1e-12 && er < 1e-12)
			break; /* held and reached */
	}
	return st;
}

static void print_line(const char *what, const line_stats_t *st)
{
	print_message("    %s: %d steps, %d DLS, max |dq|/dq_max %.3f, path error max %.3g mm %.3g mrad, final %.2g m "
		      "%.2g rad\n",
		      what, st->steps, st->dls, st->max_ratio, st->max_pos_err_m * 1e3, st->max_rot_err_rad * 1e3,
		      st->final_pos_err_m, st->final_rot_err_rad);
}

/* pose at q moved by dp (m) at the same orientation */
static kin_frame_t moved(const kin_model_t *m, const double *q, const double dp[3], double s)
{
	kin_frame_t t;
	kin_fk(m, q, &t);
	for (int i = 0; i < 3; i++)
		t.p[i] += s * dp[i];
	return t;
}

static void test_ik_step_through_wrist_singularity(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(13);
	int limited = 0, dls = 0, blocked_n = 0;
	for (int n = 0; n < 20; n++) {
		/* a pose with q5 = 0 and a line through it at constant orientation */
		double qs[KIN_NJ], dir[3], q[KIN_NJ], qo[KIN_NJ];
		random_q(&s, &m, 0.3, qs);
		/* through q5 = 0 itself (the closed form passes it smoothly) or a
		 * hair beside it (the closed form would spin q4 and q6 round) */
		qs[4] = (n % 4 == 0) ? 0.0 : pow(10.0, -uni(&s, 2.0, 5.0));
		qs[2] = uni(&s, 0.5, 1.5);
		random_axis(&s, dir);
		const kin_frame_t a = moved(&m, qs, dir, -0.04), b = moved(&m, qs, dir, 0.04);
		if (kin_ik(&m, &a, qs, q, NULL) != 0 || kin_ik(&m, &b, qs, qo, NULL) != 0)
			continue;
		const line_stats_t st = track_line(&m, q, &a, &b, 0.25, 3000, 0.02);
		if (n < 3 || (st.flags & KIN_IK_LIMITED && !limited++))
			print_line(n % 4 ? "line beside q5 = 0" : "line through q5 = 0", &st);
		const bool converged = st.final_pos_err_m < 1e-9 && st.final_rot_err_rad < 1e-9;
		const bool blocked = !converged && (st.flags & BLOCKED);
		const bool ok = (st.flags & (KIN_IK_LIMITED | KIN_IK_RECONFIGURE) ||
				 (st.max_pos_err_m < 0.03 && st.max_rot_err_rad < 0.1)) &&
				(blocked || converged);
		if (!ok) {
			print_line("failing line", &st);
			print_message("    seed %llu n %d flags %x qs %.17g %.17g %.17g %.17g %.17g %.17g dir %.17g %.17g %.17g\n",
				      (unsigned long long)seed_base, n, st.flags, qs[0], qs[1], qs[2], qs[3], qs[4], qs[5],
				      dir[0], dir[1], dir[2]);
		}
		dls += st.dls;
		/* off the line only where a joint limit (q4 or q6 turning half
		 * round past the singularity) cut the branch; at the end the pose
		 * is reached, or only another configuration reaches it (and the
		 * step says so) */
		if (!(st.flags & (KIN_IK_LIMITED | KIN_IK_RECONFIGURE)))
			assert_true(st.max_pos_err_m < 0.03 && st.max_rot_err_rad < 0.1);
		if (blocked)
			blocked_n++;
		else
			assert_true(st.final_pos_err_m < 1e-9 && st.final_rot_err_rad < 1e-9);
	}
	print_message("    20 lines: %d DLS steps; %d not at the end pose, where the steps reported another configuration "
		      "or a limit\n",
		      dls, blocked_n);
	assert_true(dls > 0 && blocked_n <= 4);
}

static void test_ik_step_through_elbow_singularity(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(14);
	int blocked = 0;
	for (int n = 0; n < 20; n++) {
		/* stretched, then out along the arm 3 cm beyond the reach and back in */
		double qs[KIN_NJ], q[KIN_NJ], dir[3], wc[3];
		kin_frame_t t;
		random_q(&s, &m, 0.3, qs);
		qs[2] = 0.0;
		qs[1] = uni(&s, -1.0, 1.0);
		kin_fk(&m, qs, &t);
		/* the direction from the shoulder to the wrist centre */
		kin_rot_apply(t.r, m.wrist_offset_m, wc);
		const double sh[3] = {m.geom.base_m[0] - sin(qs[0]) * m.geom.lateral_m,
				      m.geom.base_m[1] + cos(qs[0]) * m.geom.lateral_m, m.geom.base_m[2]};
		for (int i = 0; i < 3; i++)
			dir[i] = t.p[i] - wc[i] - sh[i];
		const double l = norm3(dir);
		for (int i = 0; i < 3; i++)
			dir[i] /= l;
		const kin_frame_t in = moved(&m, qs, dir, -0.05), out = moved(&m, qs, dir, 0.03);
		if (kin_ik(&m, &in, qs, q, NULL) != 0)
			continue;
		const line_stats_t o = track_line(&m, q, &in, &out, 0.25, 50, 0.02);
		double q_out[KIN_NJ];
		memcpy(q_out, q, sizeof q_out);
		const line_stats_t back = track_line(&m, q, &out, &in, 0.25, 3000, 0.02);
		if (n < 2) {
			print_line("out beyond the stretched elbow", &o);
			print_line("and back", &back);
		}
		assert_true(o.flags & KIN_IK_UNREACHABLE);
		assert_true(fabs(sin(q_out[2])) < 0.05); /* held (nearly) stretched */
		assert_true(o.dls > 0);
		assert_true(o.final_pos_err_m > 0.025 && o.final_pos_err_m < 0.035);
		if ((back.final_pos_err_m >= 1e-9 || back.final_rot_err_rad >= 1e-9) && (back.flags & BLOCKED))
			blocked++;
		else
			assert_true(back.final_pos_err_m < 1e-9 && back.final_rot_err_rad < 1e-9);
	}
	print_message("    20 lines out and back: %d ended where the step reports another configuration or a limit\n", blocked);
	assert_true(blocked <= 4);
}

static void test_ik_step_through_shoulder_singularity(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(15);
	int blocked = 0, tried = 0;
	for (int n = 0; n < 20; n++) {
		/* the wrist centre on a horizontal line through axis 1, tool down */
		double q[KIN_NJ], qo[KIN_NJ], r[9], wc[3];
		const double h = uni(&s, 0.5, 0.8), az = uni(&s, -PI, PI), d = uni(&s, 0.15, 0.25);
		kin_rpy_to_rot(PI, 0.0, uni(&s, -1.0, 1.0), r);
		kin_frame_t a, b;
		memcpy(a.r, r, sizeof r);
		memcpy(b.r, r, sizeof r);
		kin_rot_apply(r, m.wrist_offset_m, wc);
		a.p[0] = d * cos(az) + wc[0];
		a.p[1] = d * sin(az) + wc[1];
		b.p[0] = -d * cos(az) + wc[0];
		b.p[1] = -d * sin(az) + wc[1];
		a.p[2] = b.p[2] = h + wc[2];
		const double qn[KIN_NJ] = {az, 0.5, 1.2, 0.0, 1.0, 0.0};
		if (kin_ik(&m, &a, qn, q, NULL) != 0 || kin_ik(&m, &b, qn, qo, NULL) != 0)
			continue;
		const line_stats_t st = track_line(&m, q, &a, &b, 0.25, 3000, 0.02);
		tried++;
		if (n < 2)
			print_line("wrist centre through axis 1", &st);
		assert_true(st.flags & KIN_IK_UNREACHABLE);
		if ((st.final_pos_err_m >= 1e-9 || st.final_rot_err_rad >= 1e-9) && (st.flags & BLOCKED))
			blocked++;
		else
			assert_true(st.final_pos_err_m < 1e-9 && st.final_rot_err_rad < 1e-9);
	}
	/* passing the unreachable core round axis 1 may leave the arm where only
	 * the other shoulder reaches: reported, not swept to */
	print_message("    %d lines through axis 1: %d ended where the step reports another configuration or a limit\n",
		      tried, blocked);
	assert_true(tried > 10 && blocked < tried);
}

/* from the zero pose (the candle: wrist, elbow and shoulder singular at
 * once) to poses around it: the step leaves the singularity and reaches them */
static void test_ik_step_from_the_candle(void **state)
{
	(void)state;
	const kin_model_t m = model();
	double dq[KIN_NJ];
	dq_max_of(&m, dq);
	uint64_t s = seed(16);
	int reached = 0;
	for (int n = 0; n < 20; n++) {
		double q[KIN_NJ] = {0}, qt[KIN_NJ];
		for (int k = 0; k < KIN_NJ; k++)
			qt[k] = uni(&s, -0.3, 0.3);
		kin_frame_t t;
		kin_fk(&m, qt, &t);
		int k = 0;
		double ep = 1.0, er = 1.0;
		for (; k < 3000 && (ep > 1e-12 || er > 1e-12); k++) {
			double qo[KIN_NJ];
			kin_ik_info_t info;
			const int rc = kin_ik_step(&m, &t, q, dq, 0.02, qo, &info);
			assert_true(rc == 0 || rc == PRIMO_ERANGE);
			assert_true(within_limits(&m, qo));
			for (int i = 0; i < KIN_NJ; i++)
				assert_true(fabs(qo[i] - q[i]) <= dq[i] * (1 + 1e-12));
			memcpy(q, qo, sizeof q);
			ep = info.pos_err_m;
			er = info.rot_err_rad;
		}
		if (ep < 1e-9 && er < 1e-9)
			reached++;
		if (n < 2)
			print_message("    from the candle: %d steps to %.2g m %.2g rad\n", k, ep, er);
	}
	print_message("    from the candle: %d of 20 poses reached\n", reached);
	assert_true(reached == 20);
}

/* q_prev beyond a limit: the step moves back toward the limits by at most
 * dq_max; a target only reachable beyond a limit: a bounded step, ERANGE */
static void test_ik_step_limits(void **state)
{
	(void)state;
	const kin_model_t m = model();
	double dq[KIN_NJ];
	dq_max_of(&m, dq);
	double q[KIN_NJ] = {0.3, 0.4, 0.9, 0.2, 0.8, 0.1}, qo[KIN_NJ];
	kin_frame_t t;
	kin_ik_info_t info;
	kin_fk(&m, q, &t);
	q[1] = m.joint[1].upper_rad + 0.1;
	const int rc0 = kin_ik_step(&m, &t, q, dq, 0.02, qo, &info);
	assert_true(rc0 == 0 || rc0 == PRIMO_ERANGE);
	assert_true(qo[1] < q[1] && qo[1] >= q[1] - dq[1] * (1 + 1e-12));
	for (int k = 0; k < KIN_NJ; k++)
		assert_true(fabs(qo[k] - q[k]) <= dq[k] * (1 + 1e-12));
	uint64_t s = seed(17);
	int cut = 0, reconf = 0;
	for (int n = 0; n < 2000; n++) {
		double qp[KIN_NJ], qt[KIN_NJ];
		random_q(&s, &m, 0.0, qp);
		const int j = (int)(rng_next(&s) % KIN_NJ);
		/* q_prev at a limit, the target's q beyond it */
		qp[j] = m.joint[j].upper_rad;
		memcpy(qt, qp, sizeof qt);
		qt[j] = m.joint[j].upper_rad + 0.2;
		kin_fk(&m, qt, &t);
		const int rc = kin_ik_step(&m, &t, qp, dq, 0.02, qo, &info);
		assert_true(within_limits(&m, qo));
		for (int k = 0; k < KIN_NJ; k++)
			assert_true(fabs(qo[k] - qp[k]) <= dq[k] * (1 + 1e-12));
		if (rc == PRIMO_ERANGE) {
			assert_true(info.flags & (KIN_IK_LIMITED | KIN_IK_RECONFIGURE));
			cut += (info.flags & KIN_IK_LIMITED) != 0;
			reconf += (info.flags & KIN_IK_RECONFIGURE) != 0;
		} else {
			assert_int_equal(rc, 0);
		}
	}
	print_message("    target beyond a limit: %d cut by the limits, %d only in another configuration\n", cut, reconf);
	assert_true(cut > 100 && reconf > 10);
}

/* kin_sincos and kin_atan2 against <math.h>: within 2 ulps of the result
 * (of 1 where it is below 1) on random, tiny, huge and near-pi/2-multiple
 * arguments; zeros, infinities and NaN as <math.h> has them */
static void test_trig_against_libm(void **state)
{
	(void)state;
	uint64_t s = seed(40);
	double worst_sc = 0.0, worst_at = 0.0;
	for (int n = 0; n < 200000; n++) {
		const int kind = n % 5;
		double x = uni(&s, -4.0, 4.0), sx, cx;
		if (kind == 1)
			x = uni(&s, -1e5, 1e5);
		else if (kind == 2)
			x = uni(&s, -1.0, 1.0) * 1e-9;
		else if (kind == 3)
			x = floor(uni(&s, -100.0, 100.0)) * (PI / 2.0) + uni(&s, -1e-9, 1e-9);
		else if (kind == 4)
			x = uni(&s, -1.0, 1.0) * 1e7; /* beyond 1e5: <math.h> */
		kin_sincos(x, &sx, &cx);
		const double es = fabs(sx - sin(x)) / fmax(fabs(sin(x)), 1.0);
		const double ec = fabs(cx - cos(x)) / fmax(fabs(cos(x)), 1.0);
		worst_sc = fmax(worst_sc, fmax(es, ec));
		double y = uni(&s, -1.0, 1.0), z = uni(&s, -1.0, 1.0);
		if (kind == 1)
			y *= 1e-12;
		else if (kind == 2)
			z *= 1e-12;
		else if (kind == 3)
			y *= 1e250, z *= 1e-250;
		const double a = kin_atan2(y, z), b = atan2(y, z);
		worst_at = fmax(worst_at, fabs(a - b) / fmax(fabs(b), 1.0));
	}
	print_message("    sin/cos worst %.2g, atan2 worst %.2g (relative, or absolute below 1)\n", worst_sc, worst_at);
	assert_true(worst_sc <= 4.5e-16 && worst_at <= 4.5e-16);
	const double odd[][2] = {{0.0, 1.0}, {0.0, -1.0}, {-0.0, -1.0}, {1.0, 0.0}, {-1.0, 0.0}, {0.0, 0.0},
				 {-0.0, -0.0}, {INFINITY, 1.0}, {1.0, -INFINITY}, {INFINITY, INFINITY}, {NAN, 1.0},
				 {1.0, NAN}, {1e-310, 1.0}, {1.0, 1e-310}, {1e308, -1e-308}};
	for (size_t i = 0; i < sizeof odd / sizeof odd[0]; i++) {
		const double a = kin_atan2(odd[i][0], odd[i][1]), b = atan2(odd[i][0], odd[i][1]);
		assert_true((isnan(a) && isnan(b)) || (a == b && signbit(a) == signbit(b)) || fabs(a - b) <= 4.5e-16 * fabs(b));
	}
	const double xs[] = {0.0, -0.0, INFINITY, -INFINITY, NAN, 1e5, -1e5, 0.78539816339744828, 2.356194490192345};
	for (size_t i = 0; i < sizeof xs / sizeof xs[0]; i++) {
		double sx, cx;
		kin_sincos(xs[i], &sx, &cx);
		if (isfinite(xs[i])) {
			assert_true(fabs(sx - sin(xs[i])) <= 4.5e-16 && fabs(cx - cos(xs[i])) <= 4.5e-16);
			assert_true(sx != 0.0 || signbit(sx) == signbit(xs[i]));
		} else {
			assert_true(isnan(sx) && isnan(cx));
		}
	}
}

/* a q near the singularities: each of wrist, elbow and shoulder at a
 * random distance from its singularity (1e-8 to 0.3, log-uniform) */
static void near_singular_q(uint64_t *s, const kin_model_t *m, double q[KIN_NJ])
{
	random_q(s, m, 0.0, q);
	const double d = pow(10.0, uni(s, -8.0, -0.5)) * (uni(s, 0.0, 1.0) < 0.5 ? -1.0 : 1.0);
	const int which = (int)uni(s, 0.0, 3.0);
	if (which == 0)
		q[4] = d;
	else if (which == 1)
		q[2] = -m->geom.elbow_rad + d;
}

/* the fast paths and the SVD path agree: the closed form's bound of
 * sigma_min is never above the SVD's; the LDL^T certificate that sigma_min
 * >= tau holds exactly where the SVD's sigma_min is at least tau (but
 * within 1e-7 of tau, where rounding decides); so kin_ik and
 * kin_ik_step report the SVD's value below the bound and the bound (never
 * above the SVD's value) at or above it — and kin_ik_step's DLS decision,
 * sigma_min < sigma_dls, is the SVD's */
static void test_sigma_certificate_agrees_with_svd(void **state)
{
	(void)state;
	const kin_model_t m = model();
	uint64_t s = seed(41);
	const double taus[] = {1e-4, 0.001, 0.005, 0.02, 0.05, 0.1, 0.2};
	int below = 0, above = 0, svd_path = 0, fast_path = 0, lb_proves = 0;
	double worst_ratio = 1.0;
	for (int n = 0; n < 6000; n++) {
		double q[KIN_NJ], jac[6 * KIN_NJ], qo[KIN_NJ], dq[KIN_NJ];
		if (n % 2)
			near_singular_q(&s, &m, q);
		else
			random_q(&s, &m, 0.0, q);
		assert_int_equal(kin_jacobian(&m, q, jac), 0);
		const double sv = kin_sigma_min_svd(jac);
		const double lb = kin_sigma_lower(&m, q);
		if (!(lb >= 0.0 && lb <= sv)) {
			print_error("seed %llu case %d: closed-form bound %.17g above the SVD's %.17g\n",
				    (unsigned long long)seed_base, n, lb, sv);
			fail();
		}
		worst_ratio = fmin(worst_ratio, sv > 0.0 ? lb / sv : 1.0);
		lb_proves += lb >= KIN_SIGMA_CERT;
		for (size_t i = 0; i < sizeof taus / sizeof taus[0]; i++) {
			if (fabs(sv - taus[i]) <= 1e-7 * taus[i])
				continue;
			const bool cert = kin_sigma_at_least(jac, taus[i]);
			if (cert != (sv >= taus[i])) {
				print_error("seed %llu case %d: tau %g, SVD %.17g, certificate %d\n",
					    (unsigned long long)seed_base, n, taus[i], sv, cert);
				fail();
			}
			below += sv < taus[i];
			above += sv >= taus[i];
		}
		/* kin_ik at the pose of q from q: q_out = q (to rounding) */
		kin_frame_t t;
		kin_ik_info_t info;
		kin_fk(&m, q, &t);
		/* without info the same answer, from the closed form alone */
		double qn[KIN_NJ], q_a[KIN_NJ], q_b[KIN_NJ];
		for (int k = 0; k < KIN_NJ; k++)
			qn[k] = q[k] + uni(&s, -0.3, 0.3);
		assert_int_equal(kin_ik(&m, &t, qn, q_a, &info), kin_ik(&m, &t, qn, q_b, NULL));
		assert_true(memcmp(q_a, q_b, sizeof q_a) == 0);
		if (kin_ik(&m, &t, q, qo, &info) == 0 && max_abs_diff(q, qo, KIN_NJ) < 1e-9) {
			double jo[6 * KIN_NJ];
			kin_jacobian(&m, qo, jo);
			const double so = kin_sigma_min_svd(jo);
			if (so < KIN_SIGMA_CERT * (1.0 - 1e-7)) {
				assert_true(fabs(info.sigma_min - so) <= 1e-12);
				svd_path++;
			} else if (so > KIN_SIGMA_CERT * (1.0 + 1e-7)) {
				assert_true(info.sigma_min == KIN_SIGMA_CERT);
				fast_path++;
			}
		}
		/* kin_ik_step from q: sigma_min at q, with bound max(0.02, sigma_dls) */
		for (int k = 0; k < KIN_NJ; k++)
			dq[k] = m.joint[k].velocity_rad_s * 0.001;
		const double dls[] = {0.005, 0.05};
		for (int i = 0; i < 2; i++) {
			const double bound = fmax(KIN_SIGMA_CERT, dls[i]);
			const int rc_step = kin_ik_step(&m, &t, q, dq, dls[i], qo, &info);
			assert_int_equal(kin_ik_step(&m, &t, q, dq, dls[i], q_b, NULL), rc_step);
			assert_true(memcmp(qo, q_b, sizeof qo) == 0);
			if (sv < bound * (1.0 - 1e-7))
				assert_true(fabs(info.sigma_min - sv) <= 1e-12);
			else if (sv > bound * (1.0 + 1e-7))
				assert_true(info.sigma_min == bound || fabs(info.sigma_min - sv) <= 1e-12);
			if (sv > dls[i] * (1.0 + 1e-7))
				assert_false(info.flags & KIN_IK_DLS);
		}
	}
	print_message("    certificate = SVD in %d cases below tau, %d at or above; kin_ik: %d by the SVD, %d by the certificate\n",
		      below, above, svd_path, fast_path);
	print_message("    closed-form bound <= SVD everywhere (ratio >= %.3g), proves sigma_min >= 0.02 in %d of 6000\n",
		      worst_ratio, lb_proves);
	assert_true(below > 3000 && above > 3000 && svd_path > 300 && fast_path > 1000 && lb_proves > 1500);
}

int main(void)
{
	const char *env = getenv("KIN_TEST_SEED");
	if (env && *env)
		seed_base = strtoull(env, NULL, 10);
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_frames),
		cmocka_unit_test(test_axis_angle),
		cmocka_unit_test(test_rotvec_random),
		cmocka_unit_test(test_rotvec_near_zero),
		cmocka_unit_test(test_rotvec_near_pi),
		cmocka_unit_test(test_rpy),
		cmocka_unit_test(test_rot_valid),
		cmocka_unit_test(test_model_from_table),
		cmocka_unit_test(test_model_refuses_other_kinds),
		cmocka_unit_test(test_fk_known_poses),
		cmocka_unit_test(test_jacobian_finite_differences),
		cmocka_unit_test(test_ik_round_trip),
		cmocka_unit_test(test_ik_nearest_of_all_configurations),
		cmocka_unit_test(test_ik_singular_poses),
		cmocka_unit_test(test_ik_unreachable),
		cmocka_unit_test(test_ik_limits),
		cmocka_unit_test(test_ik_bad_input),
		cmocka_unit_test(test_ik_step_regular),
		cmocka_unit_test(test_ik_step_through_wrist_singularity),
		cmocka_unit_test(test_ik_step_through_elbow_singularity),
		cmocka_unit_test(test_ik_step_through_shoulder_singularity),
		cmocka_unit_test(test_ik_step_from_the_candle),
		cmocka_unit_test(test_ik_step_limits),
		cmocka_unit_test(test_trig_against_libm),
		cmocka_unit_test(test_sigma_certificate_agrees_with_svd),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
