/*
 * otg_step2.c — step 2: a profile of exactly a given duration, family by
 * family (see otg_dof.h for the order).
 *
 * Everything is bounded: fixed sample counts per family and a fixed maximum
 * of root-finding iterations.
 */
#include "otg_dof_impl.h"

/* ---- step 2 ----------------------------------------------------------- */

/* family A: time-optimal pulses, cruise at vp for the rest of the time */
static double f_step2a(const fctx_t *c, double vp, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	const double tau = c->arg;
	vpeval_t e;
	if (!otg_eval_vp(pr, vp, &e)) {
		*ok = false;
		return 0.0;
	}
	return e.D + vp * (tau - e.Tp) - (pr->pt - pr->pb);
}

static double f_slack(const fctx_t *c, double vp, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	const double tau = c->arg;
	vpeval_t e;
	if (!otg_eval_vp(pr, vp, &e)) {
		*ok = false;
		return 0.0;
	}
	return tau - e.Tp;
}

/* The end-state miss of a step-2 profile of duration T ending in end[] =
 * p, v, a (step2_miss()). */
static double step2_miss_end(const otg_dof_problem_t *pr, double T, const double end[3])
{
	return fabs(end[0] - pr->pt) + (fabs(end[1] - pr->vt) + fabs(end[2] - pr->at)) * T;
}

/* step2a_at() with the pulses at vp evaluated (otg_eval_vp()) */
static bool step2a_at_e(const otg_dof_problem_t *pr, double vp, double tau, const vpeval_t *ev, otg_prof_t *out,
			double *miss)
{
	const vpeval_t e = *ev;
	double tc = tau - e.Tp;
	if (tc < -1e-12 * dmax(1.0, tau))
		return false;
	tc = dmax(tc, 0.0);
	const double dp = pr->pt - pr->pb;
	const double err = e.D + vp * tc - dp;
	if (fabs(err) > 1e-9 * (fabs(dp) + fabs(e.D) + fabs(vp * tc)) + 10.0 * otg_dist_tol(pr))
		return false;
	if (!otg_build(pr, &e.p1, vp, tc, &e.p2, out))
		return false;
	if (!miss)
		return otg_prof_reaches(pr, out, pr->nbrake);
	double end[3];
	const bool ok = otg_prof_reaches_end(pr, out, pr->nbrake, end);
	*miss = step2_miss_end(pr, out->T, end);
	return ok;
}

/* Family A's profile at vp, if it has the duration tau (after the brake)
 * and reaches the target; with miss, also its step2_miss(). */
static bool step2a_at(const otg_dof_problem_t *pr, double vp, double tau, otg_prof_t *out, double *miss)
{
	vpeval_t e;
	return otg_eval_vp(pr, vp, &e) && step2a_at_e(pr, vp, tau, &e, out, miss);
}

/* families B/C: one pulse time-optimal, the other stretched, no cruise */
static bool eval_bc(const otg_dof_problem_t *pr, double vp, double tau, int fam, pulse_t *p1,
		    pulse_t *p2)
{
	if (fam == 1) {
		if (!otg_pulse_make(pr->ab, 0.0, vp - pr->vb, &pr->lim, p1))
			return false;
		const double rest = tau - otg_pulse_time(p1);
		if (rest < 0.0)
			return false;
		return otg_pulse_stretch(0.0, pr->at, pr->vt - vp, rest, &pr->lim, p2);
	}
	if (!otg_pulse_make(0.0, pr->at, pr->vt - vp, &pr->lim, p2))
		return false;
	const double rest = tau - otg_pulse_time(p2);
	if (rest < 0.0)
		return false;
	return otg_pulse_stretch(pr->ab, 0.0, vp - pr->vb, rest, &pr->lim, p1);
}

static double f_step2bc(const fctx_t *c, double vp, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	const double arg = c->arg;
	const double tau = fabs(arg);
	const int fam = arg >= 0.0 ? 1 : 2;
	pulse_t p1, p2;
	if (!eval_bc(pr, vp, tau, fam, &p1, &p2)) {
		*ok = false;
		return 0.0;
	}
	return otg_pulse_disp(&p1, pr->vb, pr->ab) + otg_pulse_disp(&p2, vp, 0.0) - (pr->pt - pr->pb);
}

static bool step2bc_at(const otg_dof_problem_t *pr, double vp, double arg, otg_prof_t *out)
{
	const double tau = fabs(arg);
	const int fam = arg >= 0.0 ? 1 : 2;
	pulse_t p1, p2;
	if (!eval_bc(pr, vp, tau, fam, &p1, &p2))
		return false;
	const double dp = pr->pt - pr->pb;
	const double d = otg_pulse_disp(&p1, pr->vb, pr->ab) + otg_pulse_disp(&p2, vp, 0.0);
	if (fabs(d - dp) > 1e-9 * (fabs(dp) + fabs(d)) + 10.0 * otg_dist_tol(pr))
		return false;
	if (fam == 2) {
		/* The stretched pulse ramps from ab to its plateau pc: as
		 * integrated, pc carries the rounding of ab (eps |ab|, far more
		 * than eps |pc| where |pc| << |ab|), and over a plateau of
		 * 1000 s that moves the velocity by 1e-12 of vmax; the final
		 * pulse starts from the velocity p1 really reaches, so that it
		 * ends on vt (a limit itself, often) to rounding; where that
		 * pulse does not build, the nominal one (a stretched pulse
		 * that ends a rounding past vt, e.g.). */
		otg_prof_t pf;
		otg_prof_start(pr, &pf);
		otg_prof_pulse(&pf, &p1);
		double pe, ve, ae, je;
		otg_prof_at(&pf, pf.T, &pe, &ve, &ae, &je);
		pulse_t q2;
		if (otg_pulse_make(0.0, pr->at, pr->vt - ve, &pr->lim, &q2) && otg_build(pr, &p1, ve, 0.0, &q2, out) &&
		    otg_prof_reaches(pr, out, pr->nbrake))
			return true;
	}
	return otg_build(pr, &p1, vp, 0.0, &p2, out) && otg_prof_reaches(pr, out, pr->nbrake);
}

/*
 * Family A in closed form, piece by piece: between consecutive vp
 * breakpoints (otg_brk_points()) both time-optimal pulses keep their shape
 * (jerk sign J1, J2; triangular with peak u, or clamped at a limit L with
 * a plateau), and the position residual is a polynomial (derivation:
 * tools/otg_derive/step2a.py): one clamped: a quartic in the other peak;
 * both clamped: a quadratic in vp; both triangular: A(u1) + u2 B(u1) = 0
 * with u2^2 = U(u1), of degree 5 or 6 once squared — slower to bracket
 * than the residual itself, which is smooth on the piece, so a piece
 * whose ends differ in sign is bracketed directly and the polynomial is
 * kept for a piece without a sign change (a pair of roots or none).
 * Each root becomes vp, is polished on the residual itself and checked
 * by step2a_at().
 */
static void s2a_tt(double J1, double J2, double ab, double at, double vb, double vt, double dp, double tau,
		   double q[7], double ttA[4], double ttB[3], double ttU2[3])
{
	{
		const double w0 = (J1*J1*J1*J1);
		const double w1 = 6*J2*at;
		const double w2 = (J2*J2);
		const double w3 = 6*w2;
		const double w4 = (J1*J1)*w2;
		const double w5 = (J1*J1*J1);
		const double w6 = 3*(ab*ab);
		const double w7 = tau*w5;
		const double w8 = 6*w4;
		ttA[0] = 6*J2*at*vb*w0 - J2*at*w5*w6 - (ab*ab*ab)*w4 - 2*(at*at*at)*w0 - dp*w0*w3 + 6*tau*vb*w0*w2 - vt*w0*w1 - w2*w6*w7;
		ttA[1] = 0;
		ttA[2] = ab*w8 + w1*w5 + w3*w7;
		ttA[3] = -w8;
	}
	{
		const double w0 = (J1*J1*J1*J1);
		const double w1 = 6*J2;
		const double w2 = w0*w1;
		const double w3 = (J1*J1*J1);
		ttB[0] = 3*J2*(ab*ab)*w3 + 3*(at*at)*w0 - vb*w2 + vt*w2;
		ttB[1] = 0;
		ttB[2] = -w1*w3;
	}
	{
		const double w0 = J2/J1;
		ttU2[0] = -J2*vb + J2*vt + (1.0/2.0)*(ab*ab)*w0 + (1.0/2.0)*(at*at);
		ttU2[1] = 0;
		ttU2[2] = -w0;
	}
	/* Q = A^2 - U B^2 */
	for (int k = 0; k < 7; k++)
		q[k] = 0.0;
	for (int a = 0; a < 4; a++)
		for (int b = 0; b < 4; b++)
			q[a + b] += ttA[a] * ttA[b];
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			for (int c = 0; c < 3; c++)
				if (a + b + c <= 6)
					q[a + b + c] -= ttU2[a] * ttB[b] * ttB[c];
}

static void s2a_ct(double J1, double J2, double L1, double ab, double at, double vb, double vt, double dp,
		   double tau, double ct[5])
{
	const double w0 = (J2*J2*J2);
	const double w1 = (J1*J1);
	const double w2 = J2*w1;
	const double w3 = L1*w0;
	const double w4 = 24*ab;
	const double w5 = (L1*L1);
	const double w6 = w0*w5;
	const double w7 = 12*J1*vt;
	const double w8 = (ab*ab);
	const double w9 = 24*w1;
	const double w10 = 12*w1;
	const double w11 = w0*w10;
	const double w12 = 6*w8;
	const double w13 = (J2*J2);
	const double w14 = (at*at);
	const double w15 = J1*w13;
	const double w16 = w14*w15;
	const double w17 = 24*L1*w2;
	ct[0] = 24*J1*L1*ab*vt*w0 + 12*J1*L1*ab*w13*w14 + 12*J1*vb*w0*w5 + 12*J1*vb*w0*w8 - J1*vb*w3*w4 + 4*J2*L1*(at*at*at)*w1 + 8*L1*(ab*ab*ab)*w0 + 24*L1*tau*vt*w0*w1 + 12*L1*tau*w1*w13*w14 - 3*(ab*ab*ab*ab)*w0 - 3*(at*at*at*at)*w2 - dp*w3*w9 - (vb*vb)*w11 + 24*vb*vt*w0*w1 + 12*vb*w1*w13*w14 - (vt*vt)*w11 - vt*w10*w13*w14 - w0*w7*w8 - w12*w16 - w12*w6 - 6*w16*w5 - w6*w7;
	ct[1] = 0;
	ct[2] = 12*J1*w13*w5 + 12*J1*w13*w8 + 12*J2*w1*w14 - L1*tau*w13*w9 - L1*w15*w4 - at*w17 - vb*w13*w9 + 24*vt*w1*w13;
	ct[3] = w17;
	ct[4] = -J2*w10;
}

static void s2a_tc(double J1, double J2, double L2, double ab, double at, double vb, double vt, double dp,
		   double tau, double tc[5])
{
	const double w0 = (J1*J1*J1);
	const double w1 = (J2*J2);
	const double w2 = J1*w1;
	const double w3 = L2*w0;
	const double w4 = J2*at;
	const double w5 = 24*w4;
	const double w6 = 24*vt;
	const double w7 = L2*w2;
	const double w8 = (L2*L2);
	const double w9 = w0*w8;
	const double w10 = 12*J2;
	const double w11 = vb*w10;
	const double w12 = vt*w10;
	const double w13 = (at*at);
	const double w14 = w0*w13;
	const double w15 = 24*w1;
	const double w16 = w15*w3;
	const double w17 = w0*w1;
	const double w18 = 12*w17;
	const double w19 = 6*w13;
	const double w20 = (ab*ab);
	const double w21 = (J1*J1);
	const double w22 = w10*w21;
	const double w23 = w20*w21;
	const double w24 = J2*w23;
	const double w25 = 12*w1*w23;
	const double w26 = L2*tau;
	const double w27 = 24*w7;
	const double w28 = 12*w2;
	const double w29 = w15*w21;
	tc[0] = -L2*at*w20*w22 + 3*(ab*ab*ab*ab)*w2 - 4*(ab*ab*ab)*w7 + 3*(at*at*at*at)*w0 - 8*(at*at*at)*w3 - dp*w16 + tau*vb*w16 + (vb*vb)*w18 - vb*w17*w6 - vb*w25 + vb*w3*w5 + (vt*vt)*w18 + vt*w25 - w11*w14 - w11*w9 + w12*w14 + w12*w9 + w19*w24 + w19*w9 + 6*w24*w8 - w25*w26 - w3*w4*w6;
	tc[1] = 0;
	tc[2] = L2*w21*w5 + ab*w27 + vb*w29 - vt*w29 - w13*w22 - w20*w28 - w22*w8 + w26*w29;
	tc[3] = -w27;
	tc[4] = w28;
}

static void s2a_cc(double J1, double J2, double L1, double L2, double ab, double at, double vb, double vt,
		   double dp, double tau, double cc[3])
{
	const double w0 = (J1*J1);
	const double w1 = L1*w0;
	const double w2 = (J2*J2);
	const double w3 = L2*w2;
	const double w4 = L2*w1;
	const double w5 = L1*w3;
	const double w6 = 24*vt;
	const double w7 = (L1*L1);
	const double w8 = 12*w3;
	const double w9 = J1*w8;
	const double w10 = w7*w9;
	const double w11 = (ab*ab);
	const double w12 = w11*w9;
	const double w13 = (L2*L2)*w1;
	const double w14 = 12*J2;
	const double w15 = w13*w14;
	const double w16 = (at*at);
	const double w17 = w1*w14*w16;
	const double w18 = w1*w2;
	const double w19 = 12*w18;
	const double w20 = w0*w8;
	cc[0] = -24*J1*ab*vb*w5 - J2*at*w4*w6 - 3*(ab*ab*ab*ab)*w3 + 8*(ab*ab*ab)*w5 + 3*(at*at*at*at)*w1 - 8*(at*at*at)*w4 - 24*dp*w1*w3 - (vb*vb)*w20 + vb*w10 + vb*w12 + (vt*vt)*w19 + vt*w15 + vt*w17 - 6*w11*w3*w7 + 6*w13*w16;
	cc[1] = 24*J1*L1*L2*ab*w2 + 24*J2*L1*L2*at*w0 + 24*L1*L2*tau*w0*w2 + 24*L2*vb*w0*w2 - w10 - w12 - w15 - w17 - w18*w6;
	cc[2] = w19 - w20;
}

/*
 * Both pulses triangular with jerks J1, J2 on a piece whose ends differ in
 * sign: f(vp) = D1(u1) + E2(u2) + vp (tau - T1) - dp with the peaks
 * u1 = sgn(J1) sqrt(J1 (vp - vb) + ab^2/2), u2 = sgn(J2) sqrt(J2 (vt - vp)
 * + at^2/2), pulse 1's displacement D1, pulse 2's relative to vp E2, and
 * f'(vp) = tau + (ab - 1.5 u1) / J1 + (at - 1.5 u2) / J2 (derivation:
 * tools/otg_derive/step2a.py): Newton steps kept inside the bracket,
 * bisection where a step leaves it or does not halve |f|.
 */
#define TT_ITERS 60

static double s2a_tt_f(const otg_dof_problem_t *pr, double J1, double J2, double tau, double vp, double *df)
{
	const double ab = pr->ab, at = pr->at, vb = pr->vb;
	const double X1 = J1 * (vp - vb) + 0.5 * ab * ab, X2 = J2 * (pr->vt - vp) + 0.5 * at * at;
	const double r1 = X1 > 0.0 ? sqrt(X1) : 0.0, r2 = X2 > 0.0 ? sqrt(X2) : 0.0;
	const double u1 = J1 > 0.0 ? r1 : -r1, u2 = J2 > 0.0 ? r2 : -r2;
	const double D1 = (3.0 * J1 * vb * (2.0 * u1 - ab) + ab * ab * ab - 3.0 * ab * ab * u1 + 3.0 * u1 * u1 * u1) /
			  (3.0 * J1 * J1);
	const double E2 = (at * at * at - 6.0 * at * u2 * u2 + 6.0 * u2 * u2 * u2) / (6.0 * J2 * J2);
	*df = tau + (ab - 1.5 * u1) / J1 + (at - 1.5 * u2) / J2;
	return D1 + E2 + vp * (tau - (2.0 * u1 - ab) / J1) - (pr->pt - pr->pb);
}

static double s2a_tt_root(const otg_dof_problem_t *pr, double J1, double J2, double tau, double lo, double flo,
			  double hi, double fhi)
{
	double x = (lo * fhi - hi * flo) / (fhi - flo), fprev = HUGE_VAL;
	if (!(x > lo && x < hi))
		x = 0.5 * (lo + hi);
	for (int it = 0; it < TT_ITERS; it++) {
		double d;
		const double f = s2a_tt_f(pr, J1, J2, tau, x, &d);
		if (f == 0.0)
			return x;
		if ((f > 0.0) == (flo > 0.0)) {
			lo = x;
			flo = f;
		} else {
			hi = x;
		}
		double xn = d != 0.0 ? x - f / d : 0.5 * (lo + hi);
		if (!(xn > lo && xn < hi) || fabs(f) > 0.5 * fprev)
			xn = 0.5 * (lo + hi);
		fprev = fabs(f);
		if (fabs(xn - x) <= 2e-16 * fabs(x) || xn == lo || xn == hi)
			return xn;
		x = xn;
	}
	return x;
}

/* Peak of the time-optimal pulse shape (jerk J, from as to ae, velocity
 * change dv) as a function of dv: sign(J) sqrt(J dv + m), 0 below. */
static double s2a_peak(double J, double dv, double m)
{
	const double X = J * dv + m;
	const double r = X > 0.0 ? sqrt(X) : 0.0;
	return J > 0.0 ? r : -r;
}

/* Roots vp of one piece [vlo, vhi] (pulse shapes of its midpoint), whose
 * ends differ in sign (flo, fhi). */
static int s2a_piece(const otg_dof_problem_t *pr, double tau, double vlo, double vhi, double flo, double fhi,
		     double *vps, bool *exact)
{
	*exact = false;
	const double vm = 0.5 * (vlo + vhi);
	vpeval_t e; /* the shapes only */
	if (!(pr->ab == 0.0 ? otg_pulse_make_00(vm - pr->vb, &pr->lim, &e.p1)
			    : otg_pulse_make(pr->ab, 0.0, vm - pr->vb, &pr->lim, &e.p1)) ||
	    !(pr->at == 0.0 ? otg_pulse_make_00(pr->vt - vm, &pr->lim, &e.p2)
			    : otg_pulse_make(0.0, pr->at, pr->vt - vm, &pr->lim, &e.p2)))
		return 0;
	const double J1 = e.p1.J, J2 = e.p2.J, ab = pr->ab, at = pr->at, vb = pr->vb, vt = pr->vt;
	const double dp = pr->pt - pr->pb;
	const double m1 = 0.5 * ab * ab, m2 = 0.5 * at * at;
	const bool c1 = e.p1.t2 > 0.0, c2 = e.p2.t2 > 0.0;
	const double L1 = e.p1.ap, L2 = e.p2.ap;
	double q[7], r[6], A[4], B[3], U[3];
	int n = 0, deg;
	double lo, hi;
	if (c1 && c2) {
		s2a_cc(J1, J2, L1, L2, ab, at, vb, vt, dp, tau, q);
		deg = 2;
		lo = vlo;
		hi = vhi;
	} else if (c1) {
		s2a_ct(J1, J2, L1, ab, at, vb, vt, dp, tau, q);
		deg = 4;
		lo = s2a_peak(J2, vt - vhi, m2);
		hi = s2a_peak(J2, vt - vlo, m2);
	} else if (!c2 && (flo > 0.0) != (fhi > 0.0)) {
		/* both triangular: the squared polynomial is of degree 5 or 6,
		 * whose bracketing costs more than bracketing f itself on the
		 * piece (smooth there, and its ends differ in sign) */
		vps[0] = s2a_tt_root(pr, J1, J2, tau, vlo, flo, vhi, fhi);
		*exact = true;
		return 1;
	} else {
		/* (both triangular without a sign change: a pair of roots or
		 * none, which only the polynomial tells) */
		if (c2)
			s2a_tc(J1, J2, L2, ab, at, vb, vt, dp, tau, q);
		else
			s2a_tt(J1, J2, ab, at, vb, vt, dp, tau, q, A, B, U);
		deg = c2 ? 4 : 6;
		lo = s2a_peak(J1, vlo - vb, m1);
		hi = s2a_peak(J1, vhi - vb, m1);
	}
	if (lo > hi) {
		const double t = lo;
		lo = hi;
		hi = t;
	}
	const double sl = 1e-9 * (hi - lo) + 1e-300;
	const int nr = otg_poly_roots_fast(q, deg, lo - sl, hi + sl, r);
	for (int k = 0; k < nr; k++) {
		double v;
		if (c1 && c2)
			v = r[k];
		else if (c1)
			v = vt - (r[k] * r[k] - m2) / J2;
		else
			v = vb + (r[k] * r[k] - m1) / J1;
		vps[n++] = dmin(dmax(v, vlo), vhi);
	}
	return n;
}

/* f of family A at breakpoint i, evaluated once (ev[i]); at a root there
 * (within ftol) that builds: *hit */
static void s2a_eval(const otg_dof_problem_t *pr, double tau, const double *b, int i, double *fb, bool *okb,
		     bool *ev, double ftol, otg_prof_t *out, double *miss, bool *hit)
{
	if (ev[i])
		return;
	ev[i] = true;
	const int k = b[i] == pr->lim.vmax ? 0 : (b[i] == pr->lim.vmin ? 1 : -1);
	if (k >= 0) { /* from otg_dof_prepare() */
		okb[i] = pr->lim_ok[k];
		fb[i] = okb[i] ? pr->lim_D[k] + b[i] * (tau - pr->lim_Tp[k]) - (pr->pt - pr->pb) : 0.0;
		if (okb[i] && fabs(fb[i]) <= ftol && step2a_at(pr, b[i], tau, out, miss))
			*hit = true;
	} else {
		vpeval_t e;
		okb[i] = otg_eval_vp(pr, b[i], &e);
		fb[i] = okb[i] ? e.D + b[i] * (tau - e.Tp) - (pr->pt - pr->pb) : 0.0;
		if (okb[i] && fabs(fb[i]) <= ftol && step2a_at_e(pr, b[i], tau, &e, out, miss))
			*hit = true;
	}
}

/* The roots of piece (b[i-1], b[i]) that otg_build a profile. */
static bool s2a_solve(const otg_dof_problem_t *pr, double tau, const fctx_t *c, double lo, double hi,
		      double flo, double fhi, otg_prof_t *out, double *miss)
{
	const double dp = pr->pt - pr->pb;
	double vps[6];
	bool exact;
	const int n = s2a_piece(pr, tau, lo, hi, flo, fhi, vps, &exact);
	if (exact) /* bracketed on f itself: converged to the bracket's width */
		return step2a_at(pr, vps[0], tau, out, miss);
	for (int k = 0; k < n; k++) {
		/* f_step2a(), its evaluation kept for step2a_at() where the
		 * polish leaves the root as it is */
		vpeval_t e;
		if (!otg_eval_vp(pr, vps[k], &e))
			continue;
		const double f = e.D + vps[k] * (tau - e.Tp) - dp;
		/* a root of the squared polynomial with the other peak's sign
		 * (not one of f), or one lost to its rounding */
		const double fs = fabs(dp) + (fabs(pr->vb) + fabs(pr->vt) + fabs(vps[k])) * tau;
		if (!(fabs(f) <= 1e-6 * fs))
			continue;
		const double v = otg_root_polish(f_step2a, c, vps[k], f, lo, hi);
		if (v == vps[k] ? step2a_at_e(pr, v, tau, &e, out, miss) : step2a_at(pr, v, tau, out, miss))
			return true;
	}
	return false;
}

/*
 * The breakpoints' f values are what costs (two pulses each): when the
 * ends of the vp range differ in sign, a piece with a sign change is
 * found by bisection over the breakpoints (3 of up to 8 evaluated); only
 * when that piece gives no profile are the others evaluated and solved,
 * in order.
 */
static bool step2a_closed(const otg_dof_problem_t *pr, double tau, otg_prof_t *out, double *miss)
{
	double fb[NBRK];
	bool okb[NBRK], ev[NBRK] = {false};
	const double *b = pr->brk;
	const int nb = pr->nbrk;
	const fctx_t c = {pr, tau, 0, 0, otg_dist_tol(pr), 0.0, 0.0, false, false};
	bool hit = false;
	int tried = -1;
	if (nb >= 2) {
		int lo = 0, hi = nb - 1;
		s2a_eval(pr, tau, b, lo, fb, okb, ev, c.ftol, out, miss, &hit);
		s2a_eval(pr, tau, b, hi, fb, okb, ev, c.ftol, out, miss, &hit);
		if (hit)
			return true;
		if (okb[lo] && okb[hi] && (fb[lo] > 0.0) != (fb[hi] > 0.0)) {
			bool valid = true;
			for (int it = 0; it < NBRK && hi - lo > 1 && valid; it++) {
				/* the breakpoint next to where the chord crosses
				 * zero (f is often near-linear in vp), on the side
				 * that splits off the smaller part */
				const double vx = b[lo] - fb[lo] * (b[hi] - b[lo]) / (fb[hi] - fb[lo]);
				int mid = lo + 1;
				while (mid < hi - 1 && b[mid] < vx)
					mid++;
				if (mid > lo + 1 && vx - b[mid - 1] < b[mid] - vx)
					mid--;
				s2a_eval(pr, tau, b, mid, fb, okb, ev, c.ftol, out, miss, &hit);
				if (hit)
					return true;
				valid = okb[mid];
				if ((fb[mid] > 0.0) == (fb[lo] > 0.0))
					lo = mid;
				else
					hi = mid;
			}
			if (valid && hi - lo == 1) {
				tried = hi;
				if (s2a_solve(pr, tau, &c, b[lo], b[hi], fb[lo], fb[hi], out, miss))
					return true;
			}
		}
	}
	for (int i = 0; i < nb; i++) {
		s2a_eval(pr, tau, b, i, fb, okb, ev, c.ftol, out, miss, &hit);
		if (hit)
			return true;
	}
	bool change = false;
	for (int i = 1; i < nb; i++) {
		if (!okb[i - 1] || !okb[i] || (fb[i - 1] > 0.0) == (fb[i] > 0.0))
			continue;
		change = true;
		if (i != tried && s2a_solve(pr, tau, &c, b[i - 1], b[i], fb[i - 1], fb[i], out, miss))
			return true;
	}
	if (change)
		return false;
	/* f of one sign at every breakpoint: a pair of roots inside a piece
	 * (f rises through zero and back), most likely next to the
	 * breakpoint where |f| is least: those two pieces by their
	 * polynomials, then the sampled family A */
	int best = -1;
	for (int i = 0; i < nb; i++)
		if (okb[i] && (best < 0 || fabs(fb[i]) < fabs(fb[best])))
			best = i;
	for (int d = 0; d < 2 && best >= 0; d++) {
		const int i = d == 0 ? best + 1 : best;
		if (i < 1 || i >= nb || !okb[i - 1] || !okb[i])
			continue;
		if (s2a_solve(pr, tau, &c, b[i - 1], b[i], fb[i - 1], fb[i], out, miss))
			return true;
	}
	return false;
}

static bool step2_family(const otg_dof_problem_t *pr, double tau, int fam, otg_prof_t *out)
{
	double xs[NPTS];
	const int n = otg_sample_points(pr, xs);
	const vp_fn f = fam == 0 ? f_step2a : f_step2bc;
	const double arg = fam == 2 ? -tau : tau;
	const fctx_t c = {pr, arg, fam, 0, otg_dist_tol(pr), 0.0, 0.0, false, false};
	const fctx_t ct = {pr, tau, fam, 0, 0.0, 0.0, 0.0, false, false};
	double fprev = 0.0, xprev = 0.0;
	bool okprev = false;
	for (int i = 0; i < n; i++) {
		bool ok = true;
		double x = xs[i];
		double fx = 0.0;
		if (fam == 0) {
			/* one evaluation for the residual and the slack */
			vpeval_t e;
			ok = otg_eval_vp(pr, x, &e);
			if (ok) {
				fx = e.D + x * (tau - e.Tp) - (pr->pt - pr->pb);
				ok = tau - e.Tp >= 0.0;
			}
		} else {
			fx = f(&c, x, &ok);
		}
		if (ok && fabs(fx) <= c.ftol) {
			/* x itself if the polished root does not otg_build */
			const double lo = i > 0 ? xs[i - 1] : x, hi = i + 1 < n ? xs[i + 1] : x;
			const double xp = otg_root_polish(f, &c, x, fx, lo, hi);
			if (xp != x && (fam == 0 ? step2a_at(pr, xp, tau, out, NULL) : step2bc_at(pr, xp, arg, out)))
				return true;
			if (fam == 0 ? step2a_at(pr, x, tau, out, NULL) : step2bc_at(pr, x, arg, out))
				return true;
		}
		if (ok != okprev && i > 0 && fam == 0) {
			/* find the feasibility edge (cruise time 0) by bisection */
			double lo = xprev, hi = x; /* lo feasible */
			if (!okprev) {
				lo = x;
				hi = xprev;
			}
			bool okl = true, okh = true;
			double sl = f_slack(&ct, lo, &okl), sh = f_slack(&ct, hi, &okh);
			if (okl && okh && sl >= 0.0 && sh < 0.0) {
				const double e = otg_root_bracket(f_slack, &ct, lo, sl, hi, sh);
				bool oke = true;
				double fe = f(&c, e, &oke);
				bool okf = true;
				double ff = f(&c, lo, &okf);
				if (oke && fabs(fe) <= c.ftol && step2a_at(pr, e, tau, out, NULL))
					return true;
				if (oke && okf && (fe > 0.0) != (ff > 0.0)) {
					const double r = otg_root_bracket(f, &c, lo, ff, e, fe);
					if (step2a_at(pr, r, tau, out, NULL))
						return true;
				}
			}
		} else if (ok && okprev && (fx > 0.0) != (fprev > 0.0) && fx != 0.0 && fprev != 0.0) {
			const double r = otg_root_bracket(f, &c, xprev, fprev, x, fx);
			if (fam == 0 ? step2a_at(pr, r, tau, out, NULL) : step2bc_at(pr, r, arg, out))
				return true;
		}
		fprev = fx;
		okprev = ok;
		xprev = x;
	}
	return false;
}

/* ---- step 2, junction family: pulse to (vm1, am), plateau, pulse ------- */

typedef struct junction {
	pulse_t p1, p2;
	double tm, vm2;
} junction_t;

/* k(tm) = tm + T2(vm1 + am tm) - rest, rest = c->arg - T1 */
static double f_junc_time(const fctx_t *c, double tm, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	pulse_t p2;
	if (!otg_pulse_make(c->am, pr->at, pr->vt - (c->vm1 + c->am * tm), &pr->lim, &p2)) {
		*ok = false;
		return 0.0;
	}
	return tm + otg_pulse_time(&p2) - c->arg;
}

static bool junction_make(const otg_dof_problem_t *pr, double am, int var, double tau, double vm1,
			  junction_t *r)
{
	if (!otg_pulse_variant(pr->ab, am, vm1 - pr->vb, &pr->lim, var >> 1, var & 1, 0.0, &r->p1))
		return false;
	const double rest = tau - otg_pulse_time(&r->p1);
	if (!(rest >= 0.0))
		return false;
	fctx_t c = {pr, rest, 0, 0, 0.0, am, vm1, false, false};
	bool ok0 = true, ok1 = true;
	const double k0 = f_junc_time(&c, 0.0, &ok0);
	const double k1 = f_junc_time(&c, rest, &ok1);
	if (!ok0 || !ok1)
		return false;
	double tm;
	if (fabs(k0) <= 1e-13 * tau)
		tm = 0.0;
	else if (k0 < 0.0 && k1 > 0.0)
		tm = otg_root_bracket(f_junc_time, &c, 0.0, k0, rest, k1);
	else
		return false;
	bool okk = true;
	if (fabs(f_junc_time(&c, tm, &okk)) > 1e-12 * dmax(1.0, tau) || !okk)
		return false;
	r->tm = tm;
	r->vm2 = vm1 + am * tm;
	return otg_pulse_make(am, pr->at, pr->vt - r->vm2, &pr->lim, &r->p2);
}

static double f_junction(const fctx_t *c, double vm1, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	junction_t r;
	if (!junction_make(pr, c->am, c->branch, c->arg, vm1, &r)) {
		*ok = false;
		return 0.0;
	}
	const double d = otg_pulse_disp(&r.p1, pr->vb, pr->ab) + r.tm * (vm1 + 0.5 * c->am * r.tm) +
			 otg_pulse_disp(&r.p2, r.vm2, c->am);
	return d - (pr->pt - pr->pb);
}

static bool junction_cb(const fctx_t *c, double vm1, void *user)
{
	const otg_dof_problem_t *pr = c->pr;
	otg_prof_t *out = ((junc_user_t *)user)->out;
	junction_t r;
	if (!junction_make(pr, c->am, c->branch, c->arg, vm1, &r))
		return false;
	bool ok = true;
	const double f = f_junction(c, vm1, &ok);
	if (!ok || fabs(f) > 1e-9 * (fabs(pr->pt - pr->pb) + fabs(vm1) * c->arg) + 10.0 * otg_dist_tol(pr))
		return false;
	otg_prof_start(pr, out);
	const uint8_t first = out->n;
	otg_prof_pulse(out, &r.p1);
	otg_prof_add(out, r.tm, 0.0);
	otg_prof_pulse(out, &r.p2);
	return otg_prof_valid_reaches(pr, out, first);
}

/* ---- step 2, three arcs s, -s, s with a free plateau at peak or trough -- */

/* fam bit 1: mirrored; bit 0: plateau at the peak a1 (x = a1), else at the
 * trough a2 (x = a2). Five phases t1, tp1, t2, tp2, t3. */
static bool arcp_make(const fctx_t *c, double x, double t[5], double jj[5])
{
	const otg_dof_problem_t *pr = c->pr;
	const otg_lim_t *l = &pr->lim;
	const bool mir = (c->fam & 2) != 0;
	const double sg = mir ? -1.0 : 1.0, j = l->jmax, T = c->arg;
	const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb);
	const double amax = mir ? -l->amin : l->amax, amin = mir ? -l->amax : l->amin;
	const double xm = sg * x;
	double a1, a2, tp1 = 0.0, tp2 = 0.0;
	if (c->fam & 1) {
		a1 = xm;
		const double D = -2.0 * a1 * a1 - a0 * a0 + at * at + 2.0 * j * a1 * T + 2.0 * a1 * a0 -
				 2.0 * a1 * at - 2.0 * j * dv;
		double d = a1 * a1 + 0.5 * D;
		if (d < 0.0) {
			if (d < -1e-12 * (a1 * a1 + fabs(0.5 * D)))
				return false;
			d = 0.0;
		}
		a2 = a1 - sqrt(d);
		tp1 = T - (2.0 * a1 - a0 - 2.0 * a2 + at) / j;
	} else {
		a2 = xm;
		const double C = 0.5 * (-a0 * a0 - 2.0 * a2 * a2 + at * at) + j * a2 * T + a2 * (a0 + 2.0 * a2 - at) -
				 j * dv;
		double d = a2 * a2 - C;
		if (d < 0.0) {
			if (d < -1e-12 * (a2 * a2 + fabs(C)))
				return false;
			d = 0.0;
		}
		a1 = a2 + sqrt(d);
		tp2 = T - (2.0 * a1 - a0 - 2.0 * a2 + at) / j;
	}
	const double tola = 1e-12 * (amax - amin);
	if (a1 > amax + tola || a2 < amin - tola)
		return false;
	t[0] = (a1 - a0) / j;
	t[1] = tp1;
	t[2] = (a1 - a2) / j;
	t[3] = tp2;
	t[4] = (at - a2) / j;
	const double tt = 1e-12 * dmax(1.0, T);
	for (int k = 0; k < 5; k++) {
		if (t[k] < -tt)
			return false;
		t[k] = dmax(t[k], 0.0);
	}
	jj[0] = sg * j;
	jj[1] = 0.0;
	jj[2] = -sg * j;
	jj[3] = 0.0;
	jj[4] = sg * j;
	return true;
}

/* Position residual of the n constant-jerk phases (t, jj) of a step-2 arc
 * family, started from the problem's (vb, ab). */
static double arcs_residual(const fctx_t *c, const double *t, const double *jj, int n)
{
	double p = 0.0, v = c->pr->vb, a = c->pr->ab;
	for (int k = 0; k < n; k++)
		otg_integ(t[k], jj[k], &p, &v, &a);
	return p - (c->pr->pt - c->pr->pb);
}

/* Accepts a step-2 arc-family root with residual f: writes the phases
 * into *out and checks the limits and the target. */
static bool arcs_accept(const fctx_t *c, double f, const double *t, const double *jj, int n,
			otg_prof_t *out)
{
	const otg_dof_problem_t *pr = c->pr;
	if (fabs(f) > 1e-9 * (fabs(pr->pt - pr->pb) + pr->lim.vmax * c->arg) + 10.0 * otg_dist_tol(pr))
		return false;
	otg_prof_start(pr, out);
	const uint8_t first = out->n;
	for (int k = 0; k < n; k++)
		otg_prof_add(out, t[k], jj[k]);
	return otg_prof_valid_reaches(pr, out, first);
}

/* A five-phase step-2 family (the plateau pulses, the ramp-pause) by the
 * function that makes its phases from the scanned parameter x: the
 * residual, and the callback that accepts a root (its phases made once). */
typedef bool (*arcs5_make_t)(const fctx_t *c, double x, double t[5], double jj[5]);

typedef struct arcs5_user {
	otg_prof_t *out;
	arcs5_make_t make;
	otg_prof_t alt;  /* the best root whose end v or a missed (see arcs5_cb) */
	double alt_miss; /* its step2_miss(), HUGE_VAL: none */
} arcs5_user_t;

static double step2_miss(const otg_dof_problem_t *pr, const otg_prof_t *pf);

static double arcs5_f(const fctx_t *c, double x, bool *ok, arcs5_make_t make)
{
	double t[5], jj[5];
	if (!make(c, x, t, jj)) {
		*ok = false;
		return 0.0;
	}
	return arcs_residual(c, t, jj, 5);
}

/*
 * A root's duration, velocity and acceleration are met in closed form, so
 * its end v and a miss by rounding only, unless make() clamped an arc
 * time a rounding below 0 to 0 (a root just outside the family's range):
 * then the end misses by that arc's whole change (seed 3612163120 #1296:
 * a peak plateau 2.2e-12 below a0, clamped to a0, ended 2.2e-12 off at,
 * 4.3e-12 off vt; the pulse that later corrected it moved the end 4.9e-10
 * off pt, and the shrinking rest then refused it). Such a root is kept
 * while the scan goes on (the neighbouring orientation holds the exact
 * profile: the first arc of the other sign); it is the answer only if no
 * exact one is found.
 */
static bool arcs5_cb(const fctx_t *c, double x, void *user)
{
	arcs5_user_t *u = (arcs5_user_t *)user;
	double t[5], jj[5];
	if (!u->make(c, x, t, jj))
		return false;
	if (!arcs_accept(c, arcs_residual(c, t, jj, 5), t, jj, 5, u->out))
		return false;
	const otg_dof_problem_t *pr = c->pr;
	double pe, ve, ae, je;
	otg_prof_at(u->out, u->out->T, &pe, &ve, &ae, &je);
	if (otg_end_va_within(pr, ve - pr->vt, ae - pr->at, 1e-14))
		return true;
	const double miss = step2_miss(pr, u->out);
	if (miss < u->alt_miss) {
		u->alt = *u->out;
		u->alt_miss = miss;
	}
	return false;
}

static double f_arcp(const fctx_t *c, double x, bool *ok)
{
	return arcs5_f(c, x, ok, arcp_make);
}

/* Samples of an acceleration parameter: uniform over the limits, dense
 * around a0, at and 0, and a0 and at. */
static int acc_samples(const otg_dof_problem_t *pr, double *xs)
{
	const otg_lim_t *l = &pr->lim;
	int n = 0;
	/* (the last one amax itself: amin + (amax - amin) may round above
	 * it and be dropped, and a root in the last interval with it, e.g.
	 * a plateau 1.3e-6 below amax, seed 3516878384 #1566) */
	for (int k = 0; k < NJX; k++)
		n = otg_ins_sorted(xs, n, k == NJX - 1 ? l->amax : l->amin + (l->amax - l->amin) * (double)k / (double)(NJX - 1),
				   l->amin, l->amax);
	const double rg = 0.1 * (l->amax - l->amin);
	const double lo = dmin(dmin(pr->ab, pr->at), 0.0) - rg, hi = dmax(dmax(pr->ab, pr->at), 0.0) + rg;
	for (int k = 0; k <= 30; k++)
		n = otg_ins_sorted(xs, n, lo + (hi - lo) * (double)k / 30.0, l->amin, l->amax);
	/* a0 and at themselves: a plateau at a0 (at) is the edge where the
	 * first (last) arc vanishes, a state fed back along a plateau-pulse
	 * profile past its first arc; a root found between samples lies a
	 * rounding beyond it, its clamped arc then leaves the end off (seed
	 * 265692569 #615: 1e-11 s long, 3.4e-13 off vt, see arcs5_cb()) */
	n = otg_ins_sorted(xs, n, pr->ab, l->amin, l->amax);
	n = otg_ins_sorted(xs, n, pr->at, l->amin, l->amax);
	return n;
}

/* The scan of a five-phase family over the acceleration samples, in its
 * four orientations (fam) */
/* the scan of the orientations fam whose bit is set in mask */
static bool arcs5_scan(const otg_dof_problem_t *pr, double tau, vp_fn f, arcs5_user_t *u, unsigned mask)
{
	double xs[SCAN_MAX];
	const int n = mask != 0u ? acc_samples(pr, xs) : 0;
	for (int fam = 0; fam < 4; fam++) {
		if (!(mask & (1u << fam)))
			continue;
		const fctx_t c = {pr, tau, fam, 0, otg_dist_tol(pr), 0.0, 0.0, true, false};
		if (otg_scan_roots(f, &c, xs, n, arcs5_cb, u))
			return true;
	}
	if (u->alt_miss < HUGE_VAL) {
		*u->out = u->alt;
		return true;
	}
	return false;
}

static bool step2_arcs5(const otg_dof_problem_t *pr, double tau, otg_prof_t *out,
			vp_fn f, arcs5_make_t make)
{
	arcs5_user_t u;
	u.out = out;
	u.make = make;
	u.alt_miss = HUGE_VAL;
	return arcs5_scan(pr, tau, f, &u, 0xfu);
}

/* ---- the plateau family in closed form: a polynomial in the drop u ---- */

/* The plateau family in its frame (see arcp_closed()), as a function of
 * the drop u: the position residual, no checks. */
typedef struct arcp_u {
	double a0, at, v0, dp, j, T, K1, c0;
	bool peak;
} arcp_u_t;

static void arcp_u_acc(const arcp_u_t *F, double u, double *a1, double *a2)
{
	if (F->peak) {
		*a1 = (u * u - F->c0) / F->K1;
		*a2 = *a1 - u;
	} else {
		*a2 = -(u * u + F->c0) / F->K1;
		*a1 = *a2 + u;
	}
}

static double arcp_u_res(const arcp_u_t *F, double u)
{
	double a1, a2;
	arcp_u_acc(F, u, &a1, &a2);
	const double j = F->j, tp = F->T - (2.0 * u - F->a0 + F->at) / j;
	double p = 0.0, v = F->v0, a = F->a0;
	otg_integ((a1 - F->a0) / j, j, &p, &v, &a);
	if (F->peak)
		otg_integ(tp, 0.0, &p, &v, &a);
	otg_integ(u / j, -j, &p, &v, &a);
	if (!F->peak)
		otg_integ(tp, 0.0, &p, &v, &a);
	otg_integ((F->at - a2) / j, j, &p, &v, &a);
	return p - F->dp;
}

#define ARCP_FOUND 0 /* arcs5_cb() took a root */
#define ARCP_NONE 1  /* none taken: the scan of that orientation follows */
#define ARCP_EMPTY 2 /* make() refuses every x, or no residual is within
		      * arcs_accept()'s tolerance: nothing to scan */

/*
 * The plateau family of orientation fam (see arcp_make()) without the
 * scan. In its frame, with the drop u = a1 - a2 >= 0 between the peak a1
 * and the trough a2: the duration and the velocity give the plateau
 * T - (2 u - a0 + at) / j >= 0 (so u <= K1 / 2, K1 = j T + a0 - at) and
 * make the free acceleration linear in u^2: a1 = (u^2 - c0) / K1 with the
 * plateau at the peak, a2 = -(u^2 + c0) / K1 at the trough, c0 =
 * (at^2 - a0^2) / 2 - j dv. Every phase time is then a polynomial of degree
 * <= 2 in u and the position one of degree <= 6: its roots on the range of
 * u where the phases can be valid (otg_poly_roots()) are the family's
 * profiles, in the scan's order of x, each polished on f_arcp() and
 * accepted by arcs5_cb(). Returns ARCP_FOUND, ARCP_NONE or ARCP_EMPTY.
 */
static int arcp_closed(const fctx_t *c, arcs5_user_t *u)
{
	const otg_dof_problem_t *pr = c->pr;
	const otg_lim_t *l = &pr->lim;
	const bool mir = (c->fam & 2) != 0, peak = (c->fam & 1) != 0;
	const double sg = mir ? -1.0 : 1.0, j = l->jmax, T = c->arg;
	const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb);
	const double amax = mir ? -l->amin : l->amax, amin = mir ? -l->amax : l->amin;
	const double K1 = j * T + a0 - at, c0 = 0.5 * (at * at - a0 * a0) - j * dv;
	/* make()'s tolerances: an arc time 1e-12 max(1, T) below 0 (in u: half
	 * j that; in the accelerations: j that), an acceleration 1e-12 of the
	 * range beyond its limit, a square root's argument 1e-12 of a^2 below
	 * 0; widened here to 1e-6 of the scales, so that an empty range is a
	 * proof that make() refuses every x */
	const double aS = amax - amin + fabs(a0) + fabs(at);
	const double jt = j * 1e-12 * dmax(1.0, T), w = 1e-6 * aS + jt;
	if (!(K1 > 0.0))
		return K1 < -2.0 * w ? ARCP_EMPTY : ARCP_NONE;
	/* the range of u where the accelerations stay within [a0, amax]
	 * (peak; [amin, at] the trough) by the free one's bounds on u^2, and
	 * the other within (-inf, at] ([a0, +inf)) by a quadratic
	 * u^2 - K1 u + e <= 0, symmetric about K1 / 2; and u <= K1 / 2 (the
	 * plateau's time) */
	const double ts = 1e-6 * (fabs(c0) + K1 * (K1 + aS) + aS * aS) + 2.0 * jt * K1;
	const double s_lo = (peak ? c0 + a0 * K1 : -c0 - at * K1) - ts, s_hi = (peak ? c0 + amax * K1 : -c0 - amin * K1) + ts;
	const double e = peak ? -(c0 + at * K1) : c0 + a0 * K1;
	const double disc = K1 * K1 - 4.0 * e + 4.0 * ts;
	if (!(disc >= 0.0) || !(s_hi >= 0.0))
		return ARCP_EMPTY;
	const double ulo = dmax(dmax(sqrt(dmax(s_lo, 0.0)), 0.5 * (K1 - sqrt(disc))) - w, 0.0);
	const double uhi = dmin(sqrt(s_hi), 0.5 * K1) + w;
	if (!(ulo <= uhi))
		return ARCP_EMPTY;
	/* the residual is a polynomial of degree 6 in u: interpolated at the
	 * Chebyshev points of [ulo, uhi] (in s, u = um + uh s), its roots in
	 * s on [-1, 1] */
	const arcp_u_t F = {a0, at, sg * pr->vb, sg * (pr->pt - pr->pb), j, T, K1, c0, peak};
	const double um = 0.5 * (ulo + uhi), uh = 0.5 * (uhi - ulo);
	/* cos((2k + 1) pi / 14), k = 0..6 */
	static const double cheb[7] = {0.9749279121818236, 0.7818314824680298, 0.4338837391175581, 0.0,
				       -0.4338837391175581, -0.7818314824680298, -0.9749279121818236};
	double dd[7], P[7];
	for (int k = 0; k < 7; k++)
		dd[k] = arcp_u_res(&F, um + uh * cheb[k]);
	for (int l2 = 1; l2 < 7; l2++)
		for (int k = 6; k >= l2; k--)
			dd[k] = (dd[k] - dd[k - 1]) / (cheb[k] - cheb[k - l2]);
	/* Newton form to monomials */
	for (int k = 0; k < 7; k++)
		P[k] = 0.0;
	P[0] = dd[6];
	for (int k = 5; k >= 0; k--) {
		/* P = P (s - cheb[k]) + dd[k] */
		for (int q = 6; q >= 1; q--)
			P[q] = P[q - 1] - cheb[k] * P[q];
		P[0] = dd[k] - cheb[k] * P[0];
	}
	/* |P(s)| >= |P0| - sum |Pk| on [-1, 1]: no root where that is > 0;
	 * where it exceeds arcs_accept()'s tolerance (plus 1e-9 of the
	 * residuals for the interpolation's rounding) the scan can take no
	 * root either: every x it evaluates lies in the range */
	double bound = fabs(P[0]), fs = 0.0;
	for (int k = 1; k < 7; k++)
		bound -= fabs(P[k]);
	for (int k = 0; k < 7; k++)
		fs = dmax(fs, fabs(P[k]));
	if (bound > 1e-9 * (fabs(pr->pt - pr->pb) + l->vmax * T) + 10.0 * otg_dist_tol(pr) + 1e-9 * fs)
		return ARCP_EMPTY;
	if (bound > 0.0)
		return ARCP_NONE;
	double rs[OTG_POLY_MAX_DEG];
	const int n = otg_poly_roots(P, 6, -1.0, 1.0, rs);
	double r[OTG_POLY_MAX_DEG];
	for (int q = 0; q < n; q++)
		r[q] = um + uh * rs[q];
	/* x = sg a1 (sg a2) rises with u where sg (-sg) > 0 */
	const bool up = peak ? !mir : mir;
	const double rg = amax - amin;
	for (int q = 0; q < n; q++) {
		const double uq = r[up ? q : n - 1 - q];
		double a1, a2;
		arcp_u_acc(&F, uq, &a1, &a2);
		const double x = sg * (peak ? a1 : a2);
		bool ok = true;
		const double fx = f_arcp(c, x, &ok);
		if (!ok)
			continue;
		const double xp = otg_root_polish(f_arcp, c, x, fx, x - 1e-3 * rg, x + 1e-3 * rg);
		if (arcs5_cb(c, xp, u))
			return ARCP_FOUND;
		if (xp != x && arcs5_cb(c, x, u))
			return ARCP_FOUND;
	}
	return ARCP_NONE;
}

/* The plateau family: its four orientations in closed form first; where
 * none of them has a profile that reaches the target exactly, the scan of
 * step2_arcs5() over the orientations whose range is not empty (a root
 * kept by arcs5_cb() for its end miss is offered to the scan, which
 * answers with it if it finds no better one). */
static bool step2_arcp(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	arcs5_user_t u;
	u.out = out;
	u.make = arcp_make;
	u.alt_miss = HUGE_VAL;
	unsigned mask = 0u;
	for (int fam = 0; fam < 4; fam++) {
		const fctx_t c = {pr, tau, fam, 0, otg_dist_tol(pr), 0.0, 0.0, true, false};
		const int r = arcp_closed(&c, &u);
		if (r == ARCP_FOUND)
			return true;
		if (r == ARCP_NONE)
			mask |= 1u << fam;
	}
	return arcs5_scan(pr, tau, f_arcp, &u, mask);
}

/* ---- step 2, a pulse, then the ramp back paused at a free acceleration -- */

/*
 * Phases s (to the peak ap), 0 (plateau at ap), -s (to am), 0 (hold at
 * am), -s (to at), with at <= am <= ap in the frame of s (fam bit 1:
 * mirrored, s = -1). fam bit 0: the peak is the acceleration limit and
 * x = am, the plateau and the hold sharing the time left; else no
 * plateau and x = ap, am from the velocity. The two ramps after the peak
 * take (ap - at) / j whatever am, so the duration and the velocity are
 * met in closed form and the position is a 1-D root in x. (A state fed
 * back near an acceleration limit, e.g. seed 1007118309 #444 step 158:
 * 2.3e-6 s above that DOF's minimum, T = 0.488 s, only this shape
 * exists; Ruckig's profile for it.)
 */
static bool rpause_make(const fctx_t *c, double x, double t[5], double jj[5])
{
	const otg_dof_problem_t *pr = c->pr;
	const otg_lim_t *l = &pr->lim;
	const bool mir = (c->fam & 2) != 0;
	const double sg = mir ? -1.0 : 1.0, j = l->jmax, T = c->arg;
	const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb);
	const double amax = mir ? -l->amin : l->amax;
	double ap, am, tp, th;
	if (c->fam & 1) {
		ap = amax;
		am = sg * x;
		const double S = T - (2.0 * ap - a0 - at) / j;
		const double W = dv - (2.0 * ap * ap - a0 * a0 - at * at) / (2.0 * j);
		if (!(ap - am > 0.0))
			return false;
		th = (ap * S - W) / (ap - am);
		tp = S - th;
	} else {
		ap = sg * x;
		tp = 0.0;
		th = T - (2.0 * ap - a0 - at) / j;
		if (!(th > 0.0))
			return false;
		am = (dv - (2.0 * ap * ap - a0 * a0 - at * at) / (2.0 * j)) / th;
	}
	const double tola = 1e-12 * (l->amax - l->amin);
	if (ap > amax + tola || am > ap + tola || am < at - tola)
		return false;
	t[0] = (ap - a0) / j;
	t[1] = tp;
	t[2] = (ap - am) / j;
	t[3] = th;
	t[4] = (am - at) / j;
	const double tt = 1e-12 * dmax(1.0, T);
	for (int k = 0; k < 5; k++) {
		if (t[k] < -tt)
			return false;
		t[k] = dmax(t[k], 0.0);
	}
	jj[0] = sg * j;
	jj[1] = 0.0;
	jj[2] = -sg * j;
	jj[3] = 0.0;
	jj[4] = -sg * j;
	return true;
}

static double f_rpause(const fctx_t *c, double x, bool *ok)
{
	return arcs5_f(c, x, ok, rpause_make);
}

static bool step2_rpause(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	return step2_arcs5(pr, tau, out, f_rpause, rpause_make);
}

/* ---- step 2, four arcs s, -s, s, -s through a junction acceleration ---- */

/* fam: bit 1 mirrored (s = -1), bit 0 which peak takes the + root */
static bool arc4_make(const fctx_t *c, double am, double t[4], double jj[4])
{
	const otg_dof_problem_t *pr = c->pr;
	const otg_lim_t *l = &pr->lim;
	const bool mir = (c->fam & 2) != 0;
	const double sg = mir ? -1.0 : 1.0, j = l->jmax;
	const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb), m = sg * am;
	const double amax = mir ? -l->amin : l->amax, amin = mir ? -l->amax : l->amin;
	const double S = 0.5 * (j * c->arg + a0 + 2.0 * m + at);
	const double Q = j * dv + 0.5 * (a0 * a0 + 2.0 * m * m + at * at);
	double disc = 2.0 * Q - S * S;
	if (disc < 0.0) {
		if (disc < -1e-12 * (2.0 * fabs(Q) + S * S))
			return false;
		disc = 0.0;
	}
	const double r = sqrt(disc);
	const double p1 = (c->fam & 1) ? 0.5 * (S - r) : 0.5 * (S + r);
	const double p2 = S - p1;
	const double tol = 1e-12 * (amax - amin);
	if (p1 > amax + tol || p2 > amax + tol || m < amin - tol)
		return false;
	t[0] = (p1 - a0) / j;
	t[1] = (p1 - m) / j;
	t[2] = (p2 - m) / j;
	t[3] = (p2 - at) / j;
	const double tt = 1e-12 * c->arg;
	for (int k = 0; k < 4; k++) {
		if (t[k] < -tt)
			return false;
		t[k] = dmax(t[k], 0.0);
	}
	jj[0] = sg * j;
	jj[1] = -sg * j;
	jj[2] = sg * j;
	jj[3] = -sg * j;
	return true;
}

static double f_arc4(const fctx_t *c, double am, bool *ok)
{
	double t[4], jj[4];
	if (!arc4_make(c, am, t, jj)) {
		*ok = false;
		return 0.0;
	}
	return arcs_residual(c, t, jj, 4);
}

/* A step-2 end-state miss (step2_miss()) at rounding level: of the
 * positions, and of velocities and accelerations on the DOF's scales. */
static double step2_good(const otg_dof_problem_t *pr, double tau)
{
	const otg_lim_t *l = &pr->lim;
	const double vs = fabs(pr->vb) + fabs(pr->vt) + l->vmax - l->vmin;
	const double as = fabs(pr->ab) + fabs(pr->at) + l->amax - l->amin;
	return 1e-12 * (fabs(pr->pt - pr->pb) + fabs(pr->pt) + fabs(pr->pb) + vs * tau) + 1e-13 * as * tau + 1e-300;
}

/* The end-state miss step 2 compares answers by: position, plus the
 * velocity and acceleration errors over the duration (once: a rounding
 * error of the acceleration is not weighed as a position error). */
static double step2_miss(const otg_dof_problem_t *pr, const otg_prof_t *pf)
{
	double end[3], j;
	otg_prof_at(pf, pf->T, &end[0], &end[1], &end[2], &j);
	return step2_miss_end(pr, pf->T, end);
}

/* Where the 4-arc scan keeps its best root. */
typedef struct arc4_user {
	otg_prof_t *out;
	double best_miss; /* step2_miss() of *out, HUGE_VAL: none yet */
	double good;      /* a miss that ends the scan */
} arc4_user_t;

static bool arc4_cb(const fctx_t *c, double am, void *user)
{
	double t[4], jj[4];
	bool ok = true;
	const double f = f_arc4(c, am, &ok);
	if (!ok || !arc4_make(c, am, t, jj))
		return false;
	arc4_user_t *u = (arc4_user_t *)user;
	otg_prof_t pf;
	if (!arcs_accept(c, f, t, jj, 4, &pf))
		return false;
	/* the first root that reaches the target at rounding level ends the
	 * scan; of the others (within the loose acceptance) the closest is
	 * kept: near an extremal duration the family can have a root that
	 * ends 1e-8 off before the exact one, whose middle arcs take 1e-9 s,
	 * and a fed-back state inherits that error */
	const double miss = step2_miss(c->pr, &pf);
	if (miss < u->best_miss) {
		*u->out = pf;
		u->best_miss = miss;
	}
	return miss <= u->good;
}

static bool step2_arc4(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	const otg_lim_t *l = &pr->lim;
	arc4_user_t u = {out, HUGE_VAL, step2_good(pr, tau)};
	for (int fam = 0; fam < 4; fam++) {
		/* samples: uniform, refined at the edges of the real-peak window
		 * disc(m) = m^2 - 2 c m - c^2 + K >= 0 (mirrored frame) */
		const bool mir = (fam & 2) != 0;
		const double sg = mir ? -1.0 : 1.0, j = l->jmax;
		const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb);
		const double cc = 0.5 * (j * tau + a0 + at), K = 2.0 * j * dv + a0 * a0 + at * at;
		double xs[SCAN_MAX];
		int n = 0;
		for (int k = 0; k < NJX; k++)
			n = otg_ins_sorted(xs, n,
				       k == NJX - 1 ? l->amax : l->amin + (l->amax - l->amin) * (double)k / (double)(NJX - 1),
				       l->amin, l->amax);
		/* denser where the junction usually is: around a0, at, 0 */
		const double rg = 0.1 * (l->amax - l->amin);
		const double lo = dmin(dmin(pr->ab, pr->at), 0.0) - rg, hi = dmax(dmax(pr->ab, pr->at), 0.0) + rg;
		for (int k = 0; k <= 30; k++)
			n = otg_ins_sorted(xs, n, lo + (hi - lo) * (double)k / 30.0, l->amin, l->amax);
		const double d = 2.0 * cc * cc - K;
		if (d >= 0.0) {
			const double e[2] = {cc - sqrt(d), cc + sqrt(d)};
			for (int q = 0; q < 2; q++)
				for (int k = -2; k <= 2; k++) {
					const double m = e[q] + (double)k * 1e-3 * (l->amax - l->amin);
					n = otg_ins_sorted(xs, n, sg * m, l->amin, l->amax);
				}
		}
		/* the edges where the first or the last arc vanishes (p1 = a0:
		 * 2 c1 m = j dv + (at^2 - a0^2) / 2 - c1^2 with c1 = (j tau - a0
		 * + at) / 2; p2 = at likewise), and 1e-9 of the range inside
		 * either way: a root between the last sample and such an edge
		 * has no sign change, and the trend test of otg_scan_roots()
		 * misses it where f bends (seed 1936660487 #1870: the root 0.016
		 * of the range below the t0 = 0 edge, 0.1 beyond the last sample,
		 * was lost, and the DOF took its blocked interval's upper edge,
		 * 7.16 s instead of 1.25 s). (41 + 31 + 10 + 6 samples, within
		 * SCAN_MAX) */
		const double c1 = 0.5 * (j * tau - a0 + at), c2 = 0.5 * (j * tau + a0 - at);
		const double ce[2][2] = {{c1, j * dv + 0.5 * (at * at - a0 * a0)}, {c2, j * dv + 0.5 * (a0 * a0 - at * at)}};
		for (int q = 0; q < 2; q++) {
			if (!(fabs(ce[q][0]) > 0.0))
				continue;
			const double m = (ce[q][1] - ce[q][0] * ce[q][0]) / (2.0 * ce[q][0]);
			for (int k = -1; k <= 1; k++)
				n = otg_ins_sorted(xs, n, sg * (m + (double)k * 1e-9 * (l->amax - l->amin)), l->amin, l->amax);
		}
		const fctx_t c = {pr, tau, fam, 0, otg_dist_tol(pr), 0.0, 0.0, true, false};
		if (otg_scan_roots(f_arc4, &c, xs, n, arc4_cb, &u))
			return true;
	}
	return u.best_miss < HUGE_VAL;
}

/* Bounded fallback: a few plateau accelerations, each a 1-D search. */
static bool step2_junction(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	const otg_lim_t *l = &pr->lim;
#define NJUNC 24
	double ams[NJUNC];
	ams[0] = pr->ab;
	ams[1] = pr->at;
	ams[2] = 0.5 * (pr->ab + pr->at);
	for (int k = 3; k < NJUNC; k++) {
		/* amin .. amax, coarse first */
		const int q = k - 3;
		const double u01 = (double)((q * 13) % 21 + 1) / 22.0;
		ams[k] = l->amin + (l->amax - l->amin) * u01;
	}
	double xs[NJX];
	for (int k = 0; k < NJX; k++)
		xs[k] = l->vmin + (l->vmax - l->vmin) * (double)k / (double)(NJX - 1);
	junc_user_t u = {out};
	for (int m = 0; m < NJUNC; m++) {
		if (ams[m] == 0.0)
			continue;
		for (int var = 0; var < 4; var++) {
			const fctx_t c = {pr, tau, 0, var, otg_dist_tol(pr), ams[m], 0.0, true, false};
			if (otg_scan_roots(f_junction, &c, xs, NJX, junction_cb, &u))
				return true;
		}
	}
	return false;
}

/*
 * Step 2 from rest to rest with the acceleration limit the same both ways
 * (see otg_rest_to_rest()): the cruise velocity vp of family A in closed form.
 * Pulses to vp and back of duration Tp and displacement vp Tp / 2 each:
 * d = vp (tau - Tp(vp)), with Tp = vp / A + A / J where vp >= A^2 / J (a
 * quadratic in vp; its smaller root), else Tp = 2 sqrt(vp / J) (with
 * x = sqrt(vp), the cubic 2 x^3 / sqrt(J) - tau x^2 + d = 0; its root below
 * A / sqrt(J) whose cruise is >= 0). Checked by step2a_at() like every
 * family-A root; false: the general families. At rest on the target: a
 * hold of tau.
 */
static bool rest_to_rest_step2(const otg_dof_problem_t *pr, double tau, otg_prof_t *out, double *miss)
{
	const otg_lim_t *l = &pr->lim;
	const double d = pr->pt - pr->pb;
	if (pr->velocity || pr->nbrake > 0 || pr->vb != 0.0 || pr->ab != 0.0 || pr->vt != 0.0 || pr->at != 0.0)
		return false;
	if (d == 0.0) {
		/* at rest on its target: it holds for tau */
		otg_prof_start(pr, out);
		otg_prof_add(out, tau, 0.0);
		*miss = step2_miss(pr, out);
		return true;
	}
	if (l->amax != -l->amin)
		return false;
	const double sg = d > 0.0 ? 1.0 : -1.0, D = fabs(d);
	const double A = l->amax, J = l->jmax, va = A * A / J;
	const double b = tau - A / J, disc = b * b - 4.0 * D / A;
	if (disc >= 0.0 && b > 0.0) {
		const double vp = 2.0 * D / (b + sqrt(disc)); /* the smaller root, A (b - sqrt) / 2 */
		if (vp >= va && step2a_at(pr, sg * vp, tau, out, miss))
			return true;
	}
	const double sj = sqrt(J), c[4] = {D, 0.0, -tau, 2.0 / sj};
	double r[4];
	const int n = otg_poly_roots_fast(c, 3, 0.0, A / sj * (1.0 + 1e-9), r);
	for (int k = 0; k < n; k++) {
		const double vp = r[k] * r[k];
		if (tau - 4.0 * r[k] / sj >= -1e-12 * tau && step2a_at(pr, sg * vp, tau, out, miss))
			return true;
	}
	return false;
}

static int step2(otg_dof_problem_t *pr, double T, otg_prof_t *out, bool exact);

int otg_dof_step2(otg_dof_problem_t *pr, double T, otg_prof_t *out)
{
	return step2(pr, T, out, false);
}

int otg_dof_step2_exact(otg_dof_problem_t *pr, double T, otg_prof_t *out)
{
	return step2(pr, T, out, true);
}

static int step2(otg_dof_problem_t *pr, double T, otg_prof_t *out, bool exact)
{
	double tb = 0.0;
	for (uint8_t i = 0; i < pr->nbrake; i++)
		tb += pr->tb[i];
	const double tau = T - tb;
	if (!(tau >= 0.0))
		return PRIMO_EINTERNAL;
	if (pr->velocity) {
		pulse_t pl;
		if (!otg_pulse_stretch(pr->ab, pr->at, pr->vt - pr->vb, tau, &pr->lim, &pl))
			return PRIMO_EINTERNAL;
		otg_prof_start(pr, out);
		otg_prof_pulse(out, &pl);
		return 0;
	}
	otg_dof_prepare_tol(pr);
	const double tol = 1e-9 * dmax(1.0, T);
	const double good = step2_good(pr, tau);
	double miss0 = HUGE_VAL;
	if (rest_to_rest_step2(pr, tau, out, &miss0) && fabs(out->T - T) <= tol && miss0 <= good)
		return 0;
	/* (the rest-to-rest closed form needs neither) */
	for (int k = 0; k < 3; k++)
		otg_dof_prepare(pr, k);
	otg_prof_t best;
	double best_miss = HUGE_VAL;
	for (int fam = 0; fam < 7; fam++) {
		bool ok, have_miss = false;
		if (fam == 0) {
			ok = have_miss = step2a_closed(pr, tau, out, &miss0);
			ok = ok || step2_family(pr, tau, 0, out);
		} else if (fam < 3) {
			ok = step2_family(pr, tau, fam, out);
		} else if (fam == 3) {
			ok = step2_arcp(pr, tau, out);
		} else if (fam == 4) {
			ok = step2_arc4(pr, tau, out);
		} else if (fam == 5) {
			ok = step2_rpause(pr, tau, out);
		} else {
			ok = step2_junction(pr, tau, out);
		}
		/* a family may only answer with the asked duration; one that
		 * misses the target by more than rounding (within the loose
		 * acceptance of otg_prof_reaches()) is kept while the later
		 * families are asked for a better one (see arc4_cb()) */
		if (ok && fabs(out->T - T) <= tol) {
			const double miss = have_miss ? miss0 : step2_miss(pr, out);
			if (miss <= good)
				return 0;
			if (miss < best_miss) {
				best = *out;
				best_miss = miss;
			}
		}
	}
	if (best_miss < HUGE_VAL && !exact) {
		*out = best;
		return 0;
	}
	return PRIMO_EINTERNAL;
}
