/*
 * kin_ik.c — inverse kinematics: the closed form of the spherical-wrist arm
 * (8 configurations, nearest to the current joint state within the limits)
 * and the control cycle's step (closed form where it is well-conditioned,
 * damped least squares near singularities, velocity-bounded, in limits).
 */
#include <math.h>
#include <stddef.h>

#include "kin/kin.h"
#include "kin_priv.h"

#define KIN_PI 3.14159265358979323846
#define KIN_2PI (2.0 * KIN_PI)

/* |sin q5| below which q4 and q6 are not separable: q4 - q6 kept from q_near */
#define KIN_WRIST_EPS 1e-10
/* a target this far (m) beyond the reach counts as unreachable */
#define KIN_REACH_TOL 1e-9
/* joint angles this far (rad) beyond a limit are rounding: clamped, admissible */
#define KIN_LIMIT_TOL 1e-12
/* one-sided Jacobi SVD: sweeps (converges quadratically: 6 x 6 needs 5 to 7) */
#define KIN_SVD_SWEEPS 12
/* target rotation orthonormality accepted */
#define KIN_ROT_TOL 1e-6
/* DLS tracks a target up to this many cycles' worth of motion away (at the
 * smallest dq_max over the reach); farther, the closed form leads */
#define KIN_TRACK_CYCLES 10.0
/* closed-form configurations */
#define KIN_NCONF 8

typedef struct ik_cand {
	double q[KIN_NJ];
	uint32_t flags;
	double viol; /* squared limit violation before clamping */
	double cost; /* weighted squared distance to q_near */
} ik_cand_t;

static double clampd(double x, double lo, double hi)
{
	return x < lo ? lo : (x > hi ? hi : x);
}

/* round(x) without the libm call: most turns are 0 */
static double round_half_away(double x)
{
	if (fabs(x) < 0.5)
		return 0.0;
	if (!(fabs(x) < 4503599627370496.0)) /* 2^52: x is an integer (or not finite) */
		return x;
	return (double)(long long)(x < 0.0 ? x - 0.5 : x + 0.5);
}

/* the angle t = a + 2 pi k nearest n within [lo, hi] (or, when no turn is
 * within, the one nearest the limits); returns the squared violation */
static double nearest_turn(double a, double n, double lo, double hi, double *t)
{
	double best = 0.0, best_v = -1.0, best_d = 0.0;
	const double base = a + KIN_2PI * round_half_away((n - a) * (1.0 / KIN_2PI));
	if (base >= lo && base <= hi) {
		*t = base; /* the turn nearest n, within the limits */
		return 0.0;
	}
	for (int k = -1; k <= 1; k++) {
		const double c = base + KIN_2PI * (double)k;
		const double ex = c < lo - KIN_LIMIT_TOL ? lo - c : (c > hi + KIN_LIMIT_TOL ? c - hi : 0.0);
		const double v = ex * ex, d = fabs(c - n);
		if (best_v < 0.0 || v < best_v || (v == best_v && d < best_d)) {
			best = c;
			best_v = v;
			best_d = d;
		}
	}
	*t = clampd(best, lo, hi);
	return best_v;
}

/* sqrt(x^2 + y^2) without hypot's cost where the squares neither overflow
 * nor underflow */
static double norm2(double x, double y)
{
	const double ax = fabs(x), ay = fabs(y);
	if (ax < 1e150 && ay < 1e150 && (ax > 1e-150 || ay > 1e-150))
		return sqrt(x * x + y * y);
	return hypot(x, y);
}

/* c = a b^T (c distinct from a and b) */
static void mul_t(const double a[9], const double b[9], double c[9])
{
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			c[3 * i + j] = a[3 * i] * b[3 * j] + a[3 * i + 1] * b[3 * j + 1] + a[3 * i + 2] * b[3 * j + 2];
}

static bool finite_n(const double *x, int n)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(x[i]))
			return false;
	return true;
}

/* q clamped into the limits, non-finite entries taken as 0 */
static void safe_hold(const kin_model_t *m, const double *q, double *q_out)
{
	for (int k = 0; k < KIN_NJ; k++) {
		const double x = isfinite(q[k]) ? q[k] : 0.0;
		q_out[k] = clampd(x, m->joint[k].lower_rad, m->joint[k].upper_rad);
	}
}

/*
 * A lower bound of the Jacobian's smallest singular value from the closed
 * form's own measures. At the wrist centre w the Jacobian is block lower
 * triangular, J_w = [A 0; B C] (the wrist's axes meet in w), and the tool's
 * is T J_w with T = [I -[r]x; 0 I], r = tool point - w, so sigma(J) >=
 * sigma(J_w) / |T^-1| (|T^-1| = sqrt(1 + |r|^2 / 4) + |r| / 2) and, from the
 * block inverse [A^-1 0; -C^-1 B A^-1 C^-1], 1 / sigma(J_w) <= max(1/a,
 * 1/c) + |B| / (a c), i.e. sigma(J_w) >= a c / (max(a, c) + |B|), with a =
 * sigma(A), c = sigma(C), |B| = sqrt 2 (axes 1, 2 = 3 perpendicular).
 * C = [z4 z5 z6]: C^T C has eigenvalues 1, 1 +- cos q5, so c = |sin q5| /
 * sqrt(1 + |cos q5|). A, rows permuted, is [xp 0; (-d, 0)^T P] with xp the
 * wrist centre's distance in the arm plane from axis 1, d the lateral
 * offset and P the planar 2 x 2 of joints 2 and 3 (columns the vectors from
 * them to w: |P|_F^2 = |v|^2 + l3^2, det P = v x forearm), so likewise a >=
 * |xp| p / (max(|xp|, p) + |d|) with p = sigma(P) in closed form. A margin
 * of 1e-6 covers rounding and the table's 1e-9 (tests/kin checks the bound
 * against the SVD).
 */
static double sigma_lower(const kin_model_t *m, double xp, double vz, double vx, double fz3, double fx3,
			  double s5, double c5)
{
	const kin_arm_geom_t *g = &m->geom;
	const double det = vx * fz3 - vz * fx3;
	const double fro = vz * vz + vx * vx + g->fore_len_m * g->fore_len_m;
	const double disc = fro * fro - 4.0 * det * det;
	const double den = fro + sqrt(disc > 0.0 ? disc : 0.0);
	const double p = den > 0.0 ? sqrt(2.0 * det * det / den) : 0.0;
	const double ax = fabs(xp), d = fabs(g->lateral_m);
	const double a = ax * p > 0.0 ? ax * p / (fmax(ax, p) + d) : 0.0;
	const double c = fabs(s5) / sqrt(1.0 + fabs(c5));
	const double w = a * c > 0.0 ? a * c / (fmax(a, c) + 1.4142135623730951) : 0.0;
	const double r = sqrt(m->wrist_offset_m[0] * m->wrist_offset_m[0] + m->wrist_offset_m[1] * m->wrist_offset_m[1] +
			      m->wrist_offset_m[2] * m->wrist_offset_m[2]);
	return w / (sqrt(1.0 + 0.25 * r * r) + 0.5 * r) * (1.0 - 1e-6);
}

/* where q stands: the wrist centre's x in the arm plane (shoulder), the
 * sine of the elbow angle, sin q5; and, when lb is not NULL, sigma_lower */
static void config_sc(const kin_model_t *m, const double c[KIN_NJ], const double sn[KIN_NJ], double *xp, double *se,
		      double *sw, double *lb)
{
	const kin_arm_geom_t *g = &m->geom;
	const double s3 = sn[2], c3 = c[2], s2 = sn[1], c2 = c[1];
	/* v = upper + e^(i q3) fore, in the arm plane's z + i x */
	const double vz = g->upper_m[1] + c3 * g->fore_m[1] - s3 * g->fore_m[0];
	const double vx = g->upper_m[0] + s3 * g->fore_m[1] + c3 * g->fore_m[0];
	*xp = g->shoulder_m[0] + s2 * vz + c2 * vx;
	/* sin(q3 + elbow_rad): e^(i elbow_rad) is the forearm's direction
	 * times the upper arm's conjugate */
	*se = (s3 * (g->fore_m[1] * g->upper_m[1] + g->fore_m[0] * g->upper_m[0]) +
	       c3 * (g->fore_m[0] * g->upper_m[1] - g->fore_m[1] * g->upper_m[0])) /
	      (g->upper_len_m * g->fore_len_m);
	*sw = sn[4];
	if (lb) {
		const double fz3 = c3 * g->fore_m[1] - s3 * g->fore_m[0], fx3 = s3 * g->fore_m[1] + c3 * g->fore_m[0];
		*lb = sigma_lower(m, *xp, vz, vx, fz3, fx3, sn[4], c[4]);
	}
}

/* config_sc at q */
static void config_of_lb(const kin_model_t *m, const double *q, double *xp, double *se, double *sw, double *lb)
{
	double c[KIN_NJ] = {0.0}, sn[KIN_NJ] = {0.0};
	kin_sincos(q[1], &sn[1], &c[1]);
	kin_sincos(q[2], &sn[2], &c[2]);
	kin_sincos(q[4], &sn[4], &c[4]);
	config_sc(m, c, sn, xp, se, sw, lb);
}

static void config_of(const kin_model_t *m, const double *q, double *xp, double *se, double *sw)
{
	config_of_lb(m, q, xp, se, sw, NULL);
}

static uint32_t flags_of(const kin_model_t *m, double xp, double se, double sw)
{
	uint32_t f = 0;
	if (fabs(sw) < KIN_SINGULAR_TOL)
		f |= KIN_IK_WRIST_SINGULAR;
	if (fabs(se) < KIN_SINGULAR_TOL)
		f |= KIN_IK_ELBOW_SINGULAR;
	if (fabs(xp) < KIN_SINGULAR_TOL * (m->geom.upper_len_m + m->geom.fore_len_m))
		f |= KIN_IK_SHOULDER_SINGULAR;
	return f;
}

/* the KIN_IK_*_SINGULAR flags of q */
static uint32_t singular_flags(const kin_model_t *m, const double *q)
{
	double xp, se, sw;
	config_of(m, q, &xp, &se, &sw);
	return flags_of(m, xp, se, sw);
}

/* q4, q5, q6 of the wrist matrix M = Rz(q4) Ry(q5) Rz(q6) with q5 >= 0; the
 * other wrist is (q4 + pi, -q5, q6 + pi). q6 comes out up to a turn (the
 * caller takes every angle modulo 2 pi). Returns false at q5 = 0 or pi,
 * where q4 and q6 are split as near q_near as the pose allows (then both
 * wrists are the same). */
static bool wrist_angles(const double mw[9], const double *q_near, double w[3])
{
	const double s5 = sqrt(mw[2] * mw[2] + mw[5] * mw[5]);
	w[1] = kin_atan2(s5, mw[8]);
	if (s5 > KIN_WRIST_EPS) {
		/* q4 and q6 alone are poorly defined at small s5 (but move R only by
		 * s5 times their error); their sum (difference, for q5 beyond pi/2)
		 * is exact: q6 is taken from it */
		w[0] = kin_atan2(mw[5], mw[2]);
		if (mw[8] > 0.0)
			w[2] = kin_atan2(mw[3] - mw[1], mw[0] + mw[4]) - w[0];
		else
			w[2] = w[0] - kin_atan2(-(mw[1] + mw[3]), mw[4] - mw[0]);
		return true;
	}
	if (mw[8] > 0.0) {
		/* q5 = 0: only q4 + q6 = atan2(M10 - M01, M00 + M11) is defined */
		const double d = kin_wrap_pi(kin_atan2(mw[3] - mw[1], mw[0] + mw[4]) - q_near[3] - q_near[5]);
		w[0] = q_near[3] + 0.5 * d;
		w[2] = q_near[5] + 0.5 * d;
	} else {
		/* q5 = pi: only q4 - q6 = atan2(-(M01 + M10), M11 - M00) */
		const double d =
			kin_wrap_pi(kin_atan2(-(mw[1] + mw[3]), mw[4] - mw[0]) - q_near[3] + q_near[5]);
		w[0] = q_near[3] + 0.5 * d;
		w[2] = q_near[5] - 0.5 * d;
	}
	return false;
}

/* an arm configuration (shoulder s, elbow e: index 2 s + e) of the closed
 * form, its joints 1 to 3 as far as computed */
typedef struct ik_arm {
	double q1, c1, s1, q3, c3, s3;
	double t1, t3; /* q1 and q3 turned nearest q_near within the limits */
	uint32_t flags; /* KIN_IK_UNREACHABLE */
	double viol, cost; /* of the joints computed so far: lower bounds */
} ik_arm_t;

/* a candidate's rank: reachable before unreachable, within limits before cut */
static int cand_rank(uint32_t flags, double viol)
{
	return ((flags & KIN_IK_UNREACHABLE) ? 2 : 0) + (viol > 0.0 ? 1 : 0);
}

/* (rank, least violation or nearest, index) of a before that of b */
static bool key_before(int ra, double va, double ca, int ia, int rb, double vb, double cb, int ib)
{
	if (ra != rb)
		return ra < rb;
	const double ma = (ra & 1) ? va : ca, mb = (rb & 1) ? vb : cb;
	if (ma != mb)
		return ma < mb;
	return ia < ib;
}

/* joint k of a candidate: the turn nearest q_near, its violation and cost */
static void cand_joint(const kin_model_t *m, int k, double raw, const double *q_near, double *q, double *viol,
		       double *cost)
{
	const double dv = nearest_turn(raw, q_near[k], m->joint[k].lower_rad, m->joint[k].upper_rad, q);
	const double dq = *q - q_near[k];
	*viol += dv;
	*cost += m->geom.weight[k] * dq * dq;
}

/*
 * The closed form. Fills q_out with the chosen configuration (finite, within
 * limits) and *flags (KIN_IK_UNREACHABLE, KIN_IK_LIMITED; not the
 * singularities); returns 0 or PRIMO_ERANGE. Inputs already checked.
 * Of the 8 configurations the one first by (rank, violation or cost,
 * index): the shoulders' q1 and the elbows' q3 are computed for all four
 * arm configurations (by algebra, no turn of the angles), q2 and the wrist
 * only for those whose cost so far (a lower bound) can still win.
 */
static int ik_closed(const kin_model_t *m, const kin_frame_t *t, const double *q_near, double *q_out,
		     uint32_t *flags)
{
	const kin_arm_geom_t *g = &m->geom;
	double r6[9], wc[3];
	ik_arm_t arm[4];

	/* flange orientation and the wrist centre */
	mul_t(t->r, m->tool.r, r6);
	kin_rot_apply(r6, m->wrist_offset_m, wc);
	for (int i = 0; i < 3; i++)
		wc[i] = t->p[i] - wc[i] - g->base_m[i];

	const double d = g->lateral_m, rr = norm2(wc[0], wc[1]);
	const double l2 = g->upper_len_m, l3 = g->fore_len_m;
	uint32_t reach = 0;
	double xp2 = (rr - d) * (rr + d);
	if (rr < fabs(d) - KIN_REACH_TOL)
		reach |= KIN_IK_UNREACHABLE;
	if (xp2 < 0.0)
		xp2 = 0.0;
	/* e^(i elbow_rad) from the arm's vectors: (fore z + i x) conj(upper z + i x) */
	const double ce = (g->fore_m[1] * g->upper_m[1] + g->fore_m[0] * g->upper_m[0]) / (l2 * l3);
	const double se = (g->fore_m[0] * g->upper_m[1] - g->fore_m[1] * g->upper_m[0]) / (l2 * l3);
	double xps[2], uz = wc[2] - g->shoulder_m[1], lws[2];

	for (int s = 0; s < 2; s++) {
		const double xp = (s == 0 ? 1.0 : -1.0) * sqrt(xp2);
		double c1, s1, q1 = q_near[0];
		/* q1 = atan2(wc y, wc x) - atan2(d, xp), its cosine and sine by the
		 * product of the two directions */
		const double cx = wc[0] * xp + wc[1] * d, sx = wc[1] * xp - wc[0] * d;
		const double n = norm2(cx, sx);
		if (rr > 1e-12 && n > 0.0) {
			c1 = cx / n;
			s1 = sx / n;
			q1 = kin_atan2(sx, cx);
		} else {
			if (rr > 1e-12)
				q1 = kin_atan2(wc[1], wc[0]) - kin_atan2(d, xp);
			kin_sincos(q1, &s1, &c1);
		}
		/* the wrist centre in the arm plane relative to joint 2: z + i x */
		const double ux = xp - g->shoulder_m[0];
		const double lw = norm2(uz, ux);
		uint32_t rf = reach;
		/* elbow angle b: cos b = (lw^2 - l2^2 - l3^2) / (2 l2 l3), by its
		 * half angle from the two factored distances (exact near 0 and pi) */
		double out = (l2 + l3 - lw) * (l2 + l3 + lw), in = (lw - fabs(l2 - l3)) * (lw + fabs(l2 - l3));
		if (lw > l2 + l3 + KIN_REACH_TOL || lw < fabs(l2 - l3) - KIN_REACH_TOL)
			rf |= KIN_IK_UNREACHABLE;
		if (out < 0.0)
			out = 0.0;
		if (in < 0.0)
			in = 0.0;
		double b = 0.0, cb = 1.0, sb = 0.0;
		if (!(out == 0.0 && in == 0.0)) {
			const double so = sqrt(out), si = sqrt(in), h = out + in;
			b = 2.0 * kin_atan2(so, si);
			cb = (in - out) / h;
			sb = 2.0 * so * si / h;
		}
		xps[s] = xp;
		lws[s] = lw;
		for (int e = 0; e < 2; e++) {
			ik_arm_t *a = &arm[2 * s + e];
			const double sbe = e == 0 ? sb : -sb;
			a->q1 = q1;
			a->c1 = c1;
			a->s1 = s1;
			a->q3 = (e == 0 ? b : -b) - g->elbow_rad;
			/* e^(i q3) = e^(+-i b) e^(-i elbow_rad) */
			a->c3 = cb * ce + sbe * se;
			a->s3 = sbe * ce - cb * se;
			a->flags = rf;
			a->viol = a->cost = 0.0;
			cand_joint(m, 0, q1, q_near, &a->t1, &a->viol, &a->cost);
			cand_joint(m, 2, a->q3, q_near, &a->t3, &a->viol, &a->cost);
		}
	}

	/* the arm configurations by their lower bound, then each that can win */
	int order[4] = {0, 1, 2, 3};
	for (int i = 1; i < 4; i++)
		for (int j = i; j > 0; j--) {
			const ik_arm_t *x = &arm[order[j]], *y = &arm[order[j - 1]];
			if (!key_before(cand_rank(x->flags, x->viol), x->viol, x->cost, order[j],
					cand_rank(y->flags, y->viol), y->viol, y->cost, order[j - 1]))
				break;
			const int tmp = order[j];
			order[j] = order[j - 1];
			order[j - 1] = tmp;
		}
	ik_cand_t best;
	int best_idx = -1, best_rank = 0;
	for (int oi = 0; oi < 4; oi++) {
		const int ai = order[oi];
		ik_arm_t *a = &arm[ai];
		if (best_idx >= 0 && !key_before(cand_rank(a->flags, a->viol), a->viol, a->cost, 2 * ai, best_rank,
						 best.viol, best.cost, best_idx))
			continue;
		const int s = ai / 2;
		const double ux = xps[s] - g->shoulder_m[0], lw = lws[s];
		const double vz = g->upper_m[1] + a->c3 * g->fore_m[1] - a->s3 * g->fore_m[0];
		const double vx = g->upper_m[0] + a->s3 * g->fore_m[1] + a->c3 * g->fore_m[0];
		/* q2 = atan2(ux, uz) - atan2(vx, vz): e^(i q2) = u conj(v) / |u v| */
		double q2 = q_near[1], c2, s2;
		const double cx = uz * vz + ux * vx, sx = ux * vz - uz * vx, n = norm2(cx, sx);
		if (norm2(vz, vx) > 1e-12 && lw > 1e-12 && n > 0.0) {
			c2 = cx / n;
			s2 = sx / n;
			q2 = kin_atan2(sx, cx);
		} else {
			kin_sincos(q2, &s2, &c2);
		}
		double q2t;
		cand_joint(m, 1, q2, q_near, &q2t, &a->viol, &a->cost);
		if (best_idx >= 0 && !key_before(cand_rank(a->flags, a->viol), a->viol, a->cost, 2 * ai, best_rank,
						 best.viol, best.cost, best_idx))
			continue;
		/* M = Ry(q2 + q3)^T Rz(q1)^T R6 */
		const double c1 = a->c1, s1 = a->s1;
		const double c23 = c2 * a->c3 - s2 * a->s3, s23 = s2 * a->c3 + c2 * a->s3;
		const double r03[9] = {c1 * c23, -s1, c1 * s23, s1 * c23, c1, s1 * s23, -s23, 0.0, c23};
		double mw[9], wr[3];
		kin_m3_tmul(r03, r6, mw);
		const bool separable = wrist_angles(mw, q_near, wr);
		for (int w = 0; w < 2; w++) {
			ik_cand_t c;
			const double turn = (w == 1 && separable) ? KIN_PI : 0.0;
			const double raw[3] = {wr[0] + turn, w == 0 ? wr[1] : -wr[1], wr[2] + turn};
			c.viol = a->viol;
			c.cost = a->cost;
			c.flags = a->flags;
			c.q[0] = a->t1;
			c.q[1] = q2t;
			c.q[2] = a->t3;
			for (int k = 3; k < KIN_NJ; k++)
				cand_joint(m, k, raw[k - 3], q_near, &c.q[k], &c.viol, &c.cost);
			const int rank = cand_rank(c.flags, c.viol);
			if (best_idx < 0 || key_before(rank, c.viol, c.cost, 2 * ai + w, best_rank, best.viol, best.cost,
						       best_idx)) {
				best = c;
				best_idx = 2 * ai + w;
				best_rank = rank;
			}
		}
	}
	for (int k = 0; k < KIN_NJ; k++)
		q_out[k] = best.q[k];
	*flags = best.flags | (best.viol > 0.0 ? (uint32_t)KIN_IK_LIMITED : 0u);
	return (*flags & (KIN_IK_UNREACHABLE | KIN_IK_LIMITED)) ? PRIMO_ERANGE : 0;
}

/*
 * One-sided Jacobi SVD of the 6 x 6 matrix whose columns are a[0..5]:
 * afterwards a[k] = sigma_k u_k, sigma[k] = |a[k]| and, when v is not
 * NULL, v[k] the right singular vectors (columns). Columns count as
 * orthogonal at a cosine of 1e-10 (the singular values are then exact to
 * rounding, the vectors to 1e-10). Bounded sweeps.
 */
static void svd6(double a[KIN_NJ][6], double v[KIN_NJ][KIN_NJ], double sigma[KIN_NJ])
{
	double n2[KIN_NJ];
	for (int k = 0; k < KIN_NJ; k++) {
		n2[k] = 0.0;
		for (int r = 0; r < 6; r++)
			n2[k] += a[k][r] * a[k][r];
	}
	if (v)
		for (int i = 0; i < KIN_NJ; i++)
			for (int j = 0; j < KIN_NJ; j++)
				v[i][j] = i == j ? 1.0 : 0.0;
	for (int sweep = 0; sweep < KIN_SVD_SWEEPS; sweep++) {
		int rotated = 0;
		for (int i = 0; i < KIN_NJ - 1; i++) {
			for (int j = i + 1; j < KIN_NJ; j++) {
				const double al = n2[i], be = n2[j];
				double ga = 0.0;
				for (int r = 0; r < 6; r++)
					ga += a[i][r] * a[j][r];
				if (!(fabs(ga) > 1e-10 * sqrt(al * be)))
					continue;
				rotated = 1;
				const double zeta = (be - al) / (2.0 * ga);
				const double tt = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
				const double c = 1.0 / sqrt(1.0 + tt * tt), s = c * tt;
				for (int r = 0; r < 6; r++) {
					const double x = a[i][r], y = a[j][r];
					a[i][r] = c * x - s * y;
					a[j][r] = s * x + c * y;
				}
				n2[i] = al - tt * ga;
				n2[j] = be + tt * ga;
				if (v) {
					for (int r = 0; r < KIN_NJ; r++) {
						const double x = v[i][r], y = v[j][r];
						v[i][r] = c * x - s * y;
						v[j][r] = s * x + c * y;
					}
				}
			}
		}
		if (!rotated)
			break;
	}
	for (int k = 0; k < KIN_NJ; k++) {
		double n = 0.0;
		for (int r = 0; r < 6; r++)
			n += a[k][r] * a[k][r];
		sigma[k] = sqrt(n);
	}
}

static double sigma_min_of(const double sigma[KIN_NJ])
{
	double s = sigma[0];
	for (int k = 1; k < KIN_NJ; k++)
		if (sigma[k] < s)
			s = sigma[k];
	return s;
}

bool kin_sigma_at_least(const double jac[6 * KIN_NJ], double tau)
{
	double col[KIN_NJ][6], l[KIN_NJ][KIN_NJ], dg[KIN_NJ];
	const double shift = tau * tau * (1.0 + 1e-9);
	for (int r = 0; r < 6; r++)
		for (int k = 0; k < KIN_NJ; k++)
			col[k][r] = jac[r * KIN_NJ + k];
	/* l[i][j] (j <= i) holds the Gram matrix jac^T jac, then the factor */
	for (int i = 0; i < KIN_NJ; i++)
		for (int j = 0; j <= i; j++) {
			const double *a = col[i], *b = col[j];
			l[i][j] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5];
		}
	for (int j = 0; j < KIN_NJ; j++) {
		double dj = l[j][j] - shift;
		for (int k = 0; k < j; k++)
			dj -= l[j][k] * l[j][k] * dg[k];
		if (!(dj > 0.0))
			return false;
		dg[j] = dj;
		for (int i = j + 1; i < KIN_NJ; i++) {
			double x = l[i][j];
			for (int k = 0; k < j; k++)
				x -= l[i][k] * l[j][k] * dg[k];
			l[i][j] = x / dj;
		}
	}
	return true;
}

double kin_sigma_lower(const kin_model_t *m, const double q[KIN_NJ])
{
	double xp, se, sw, lb;
	config_of_lb(m, q, &xp, &se, &sw, &lb);
	return lb;
}

double kin_sigma_min_svd(const double jac[6 * KIN_NJ])
{
	double a[KIN_NJ][6], sigma[KIN_NJ];
	for (int k = 0; k < KIN_NJ; k++)
		for (int r = 0; r < 6; r++)
			a[k][r] = jac[r * KIN_NJ + k];
	svd6(a, NULL, sigma);
	return sigma_min_of(sigma);
}

/* the pose error of frame f toward t: position (m), rotation vector (rad) */
static void pose_error(const kin_frame_t *f, const kin_frame_t *t, double e[6])
{
	double rt[9];
	mul_t(t->r, f->r, rt);
	for (int i = 0; i < 3; i++)
		e[i] = t->p[i] - f->p[i];
	kin_rot_to_rotvec(rt, &e[3]);
}

/* |p_t - p_f| and the angle of R_t R_f^T (the norm of pose_error's parts,
 * without the rotation's axis) */
static void pose_error_norms(const kin_frame_t *f, const kin_frame_t *t, double *pos, double *rot)
{
	double rt[9];
	mul_t(t->r, f->r, rt);
	const double d[3] = {t->p[0] - f->p[0], t->p[1] - f->p[1], t->p[2] - f->p[2]};
	const double w[3] = {0.5 * (rt[7] - rt[5]), 0.5 * (rt[2] - rt[6]), 0.5 * (rt[3] - rt[1])};
	*pos = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
	*rot = kin_atan2(sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), 0.5 * (rt[0] + rt[4] + rt[8] - 1.0));
}

static void fill_errors(const kin_model_t *m, const double *q, const kin_frame_t *t, kin_ik_info_t *info)
{
	kin_frame_t f;
	(void)kin_fk(m, q, &f);
	pose_error_norms(&f, t, &info->pos_err_m, &info->rot_err_rad);
}

static int check_target(const kin_frame_t *t)
{
	if (!finite_n(t->p, 3))
		return PRIMO_ENONFINITE;
	if (!kin_rot_valid(t->r, KIN_ROT_TOL)) /* false also for a non-finite entry */
		return finite_n(t->r, 9) ? PRIMO_EINVAL : PRIMO_ENONFINITE;
	return 0;
}

static void info_clear(kin_ik_info_t *info)
{
	info->flags = 0;
	info->pos_err_m = 0.0;
	info->rot_err_rad = 0.0;
	info->sigma_min = 0.0;
}

int kin_ik(const kin_model_t *m, const kin_frame_t *target, const double q_near[KIN_NJ],
	   double q_out[KIN_NJ], kin_ik_info_t *info)
{
	int rc = finite_n(q_near, KIN_NJ) ? check_target(target) : PRIMO_ENONFINITE;
	if (info)
		info_clear(info);
	if (rc) {
		safe_hold(m, q_near, q_out);
		return rc;
	}
	if (!info) {
		/* no report asked for: the closed form alone decides q_out and rc */
		uint32_t flags;
		return ik_closed(m, target, q_near, q_out, &flags);
	}
	rc = ik_closed(m, target, q_near, q_out, &info->flags);
	double jac[6 * KIN_NJ], lb, xp, se, sw, c[KIN_NJ], sn[KIN_NJ];
	kin_frame_t f;
	for (int k = 0; k < KIN_NJ; k++)
		kin_sincos(q_out[k], &sn[k], &c[k]);
	config_sc(m, c, sn, &xp, &se, &sw, &lb);
	info->flags |= flags_of(m, xp, se, sw);
	/* sigma_min >= the bound: by the closed form's measures, else by the
	 * factorization, else the SVD's value */
	if (lb >= KIN_SIGMA_CERT) {
		kin_fk_sc(m, q_out, c, sn, &f);
		info->sigma_min = KIN_SIGMA_CERT;
	} else {
		kin_jacobian_tool(m, q_out, jac, &f);
		info->sigma_min = kin_sigma_at_least(jac, KIN_SIGMA_CERT) ? KIN_SIGMA_CERT : kin_sigma_min_svd(jac);
	}
	pose_error_norms(&f, target, &info->pos_err_m, &info->rot_err_rad);
	return rc;
}


/* the branch tolerance: a configuration within this of a singularity
 * (|sin q5|, |sin(elbow angle)|, the shoulder's x over the reach) is on
 * either side of it — there the branches meet */
#define KIN_BRANCH_TOL 0.05

/* same configuration: each of shoulder, elbow, wrist on the same side, or
 * one of the two within tol_rel of that singularity */
static bool same_config(const kin_model_t *m, const double *qa, const double *qb, double tol_rel)
{
	double a[3], b[3];
	const double tol[3] = {tol_rel * (m->geom.upper_len_m + m->geom.fore_len_m), tol_rel, tol_rel};
	config_of(m, qa, &a[0], &a[1], &a[2]);
	config_of(m, qb, &b[0], &b[1], &b[2]);
	for (int i = 0; i < 3; i++)
		if (fabs(a[i]) > tol[i] && fabs(b[i]) > tol[i] && (a[i] > 0.0) != (b[i] > 0.0))
			return false;
	return true;
}

/* the damped least-squares step toward the target from the frame f at the
 * Jacobian's SVD: dq = V diag(sigma / (sigma^2 + lambda^2)) U^T e, with
 * a[k] = sigma_k u_k; lambda rises smoothly from 0 at sigma_dls to
 * sigma_dls at sigma_min = 0 */
static void dls_step(double a[KIN_NJ][6], double v[KIN_NJ][KIN_NJ], const double sigma[KIN_NJ],
		     double smin, double sigma_dls, const kin_frame_t *f, const kin_frame_t *target,
		     double dq[KIN_NJ])
{
	double e[6], smax = 0.0;
	const double r = sigma_dls > 0.0 ? smin / sigma_dls : 1.0;
	const double lam2 = smin < sigma_dls ? sigma_dls * sigma_dls * (1.0 - r * r) : 0.0;
	pose_error(f, target, e);
	for (int k = 0; k < KIN_NJ; k++) {
		dq[k] = 0.0;
		if (sigma[k] > smax)
			smax = sigma[k];
	}
	for (int k = 0; k < KIN_NJ; k++) {
		const double den = sigma[k] * sigma[k] + lam2;
		/* without damping, directions at rounding level are left out */
		if (!(den > 1e-18 * smax * smax) || !(den > 0.0))
			continue;
		double ue = 0.0;
		for (int i = 0; i < 6; i++)
			ue += a[k][i] * e[i];
		for (int i = 0; i < KIN_NJ; i++)
			dq[i] += v[k][i] * ue / den;
	}
}

/* q_out = q_prev + dq scaled uniformly to |dq_i| <= dq_max_i, clamped into
 * the limits (from outside them: toward them by at most dq_max); returns
 * KIN_IK_LIMITED when a limit cut it */
static uint32_t bounded_step(const kin_model_t *m, const double *q_prev, const double *dq, const double *dq_max,
			     double *q_out)
{
	uint32_t flags = 0;
	double s = 1.0;
	for (int k = 0; k < KIN_NJ; k++)
		if (fabs(dq[k]) * s > dq_max[k])
			s = dq_max[k] / fabs(dq[k]);
	for (int k = 0; k < KIN_NJ; k++) {
		const double want = q_prev[k] + s * dq[k];
		const double qk = clampd(want, m->joint[k].lower_rad, m->joint[k].upper_rad);
		if (qk != want)
			flags |= KIN_IK_LIMITED;
		q_out[k] = clampd(qk, q_prev[k] - dq_max[k], q_prev[k] + dq_max[k]);
	}
	return flags;
}

/* |position error| + reach * |rotation error| of the frame f toward t */
static double weighted_error_of(const kin_frame_t *f, const kin_frame_t *t, double reach)
{
	double pos, rot;
	pose_error_norms(f, t, &pos, &rot);
	return pos + reach * rot;
}

/* the same of q */
static double weighted_error(const kin_model_t *m, const double *q, const kin_frame_t *t, double reach)
{
	kin_frame_t f;
	(void)kin_fk(m, q, &f);
	return weighted_error_of(&f, t, reach);
}

int kin_ik_step(const kin_model_t *m, const kin_frame_t *target, const double q_prev[KIN_NJ],
		const double dq_max[KIN_NJ], double sigma_dls, double q_out[KIN_NJ],
		kin_ik_info_t *info)
{
	kin_ik_info_t local;
	if (!info)
		info = &local;
	info_clear(info);
	int rc = 0;
	if (!finite_n(q_prev, KIN_NJ) || !finite_n(dq_max, KIN_NJ) || !isfinite(sigma_dls))
		rc = PRIMO_ENONFINITE;
	else
		rc = check_target(target);
	for (int k = 0; rc == 0 && k < KIN_NJ; k++)
		if (!(dq_max[k] > 0.0))
			rc = PRIMO_EINVAL;
	if (rc == 0 && !(sigma_dls >= 0.0))
		rc = PRIMO_EINVAL;
	if (rc) {
		safe_hold(m, q_prev, q_out);
		return rc;
	}

	double q_cf[KIN_NJ], dq[KIN_NJ];
	uint32_t cf_flags = 0;
	const int rc_cf = ik_closed(m, target, q_prev, q_cf, &cf_flags);

	uint32_t flags = cf_flags & (KIN_IK_UNREACHABLE | KIN_IK_LIMITED);
	double ratio = 0.0, dq_min = dq_max[0];
	for (int k = 0; k < KIN_NJ; k++) {
		dq[k] = q_cf[k] - q_prev[k];
		ratio = fmax(ratio, fabs(dq[k]) / dq_max[k]);
		dq_min = fmin(dq_min, dq_max[k]);
	}
	/* the closed form is followed on q_prev's branch (where branches meet,
	 * near a singularity, on either); another configuration only where it
	 * is a step within this cycle — never a sweep through space to get
	 * there (KIN_IK_RECONFIGURE says one would be needed) */
	const bool cf_ok = rc_cf == 0 && (ratio <= 1.0 || same_config(m, q_cf, q_prev, KIN_BRANCH_TOL));
	if (rc_cf == 0 && !cf_ok)
		flags |= KIN_IK_RECONFIGURE;
	/* sigma_min at q_prev: proven at least tau by the closed form's
	 * measures or a factorization where the closed form leads (no DLS
	 * then), else the SVD (for the DLS step) */
	double a[KIN_NJ][6], v[KIN_NJ][KIN_NJ], sigma[KIN_NJ], jac[6 * KIN_NJ];
	kin_frame_t f;
	const double tau = fmax(KIN_SIGMA_CERT, sigma_dls);
	double smin = tau;
	bool proven = cf_ok && kin_sigma_lower(m, q_prev) >= tau;
	if (!proven) {
		kin_jacobian_tool(m, q_prev, jac, &f);
		proven = cf_ok && kin_sigma_at_least(jac, tau);
	}
	if (!proven) {
		for (int k = 0; k < KIN_NJ; k++)
			for (int r = 0; r < 6; r++)
				a[k][r] = jac[r * KIN_NJ + k];
		svd6(a, v, sigma);
		smin = sigma_min_of(sigma);
	}
	info->sigma_min = smin;
	uint32_t lim = bounded_step(m, q_prev, dq, dq_max, q_out);
	if (!cf_ok || smin < sigma_dls) {
		/*
		 * Near a singularity, out of reach or off the branch: the closed
		 * form's step where it is small (at most half of dq_max), the damped
		 * least-squares step where the closed form's rate blows up (beyond
		 * dq_max), and a smooth blend between. Not DLS when the arm is far
		 * from a target its branch reaches (the closed form's joint move
		 * gets there), nor when DLS is stuck (less than 1 % of the error: a
		 * joint limit, or the error along the singular direction, as for the
		 * stretched arm asked to bend) and the closed form is on the branch.
		 */
		const double reach = m->geom.upper_len_m + m->geom.fore_len_m;
		const double t = cf_ok ? clampd(2.0 * (1.0 - ratio), 0.0, 1.0) : 0.0;
		const double alpha = t * t * (3.0 - 2.0 * t);
		const double e0 = weighted_error_of(&f, target, reach); /* f: the tool at q_prev */
		if (alpha < 1.0 && !(cf_ok && e0 > KIN_TRACK_CYCLES * reach * dq_min)) {
			double q_dls[KIN_NJ], d[KIN_NJ];
			dls_step(a, v, sigma, smin, sigma_dls, &f, target, d);
			for (int k = 0; k < KIN_NJ; k++)
				d[k] = alpha * dq[k] + (1.0 - alpha) * d[k];
			const uint32_t lim_dls = bounded_step(m, q_prev, d, dq_max, q_dls);
			const bool stuck = e0 - weighted_error(m, q_dls, target, reach) < 0.01 * e0;
			/* out of a stuck DLS only toward the closed form on the very
			 * branch (at the singularity itself, as the stretched arm);
			 * a stuck DLS beside another branch's solution would swing
			 * between the two: it stays, and says so */
			if (!cf_ok || !stuck || !same_config(m, q_cf, q_prev, 1e-6)) {
				for (int k = 0; k < KIN_NJ; k++)
					q_out[k] = q_dls[k];
				lim = lim_dls;
				flags |= KIN_IK_DLS;
				if (cf_ok && stuck && e0 > 1e-9)
					flags |= KIN_IK_RECONFIGURE;
			}
		}
	}
	flags |= lim;
	if (info != &local) { /* the report only where asked for */
		info->flags = flags | singular_flags(m, q_out);
		fill_errors(m, q_out, target, info);
	}
	return (flags & (KIN_IK_UNREACHABLE | KIN_IK_LIMITED | KIN_IK_RECONFIGURE)) ? PRIMO_ERANGE : 0;
}
