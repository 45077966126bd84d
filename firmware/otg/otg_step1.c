/*
 * otg_step1.c — step 1: every valid extremal profile of a DOF (the shortest
 * is its minimum, the others bound its blocked intervals).
 *
 * Everything is bounded: fixed sample counts per family and a fixed maximum
 * of root-finding iterations.
 */
#include "otg_dof_impl.h"

/* How far a profile ends from the target: position (velocity interface:
 * velocity) and acceleration, in the units of the target position. */
static double prof_miss(const otg_dof_problem_t *pr, const otg_prof_t *pf)
{
	double p, v, a, j;
	otg_prof_at(pf, pf->T, &p, &v, &a, &j);
	if (pr->velocity)
		return fabs(v - pr->vt) + fabs(a - pr->at) * pf->T;
	return fabs(p - pr->pt) + (fabs(v - pr->vt) + fabs(a - pr->at) * pf->T) * pf->T;
}

/* Does a profile end on vt and at to 1e-13 of the DOF's scales? */
static bool prof_va_ok(const otg_dof_problem_t *pr, const otg_prof_t *pf)
{
	double p, v, a, j;
	otg_prof_at(pf, pf->T, &p, &v, &a, &j);
	return otg_end_va_within(pr, v - pr->vt, a - pr->at, 1e-13);
}

/*
 * Adds a step-1 profile, sorted by duration. Two within 1e-11 s are the
 * same extremal profile found twice (two families meet there): the one
 * that ends closer to the target stays. Keeping the first one found
 * instead could keep a root with a residual far above rounding, which
 * every state fed back from it then inherits. Within 1e-8 s, where one
 * of the two misses the target by more than 100 otg_dist_tol() and 1e3
 * times more than the other, they are also one: near a double root a
 * family's root with an arc dropped (5.8e-9 off in position, 290
 * otg_dist_tol) otherwise stood beside the exact one as a blocked
 * interval's lower edge. (A miss of 1.5 otg_dist_tol is a fed-back
 * state's own: such a pair is two profiles.)
 */
static void cand_add(const otg_dof_problem_t *pr, otg_step1_t *s1, const otg_prof_t *pf)
{
	const double T = pf->T;
	for (int i = 0; i < s1->ncand; i++) {
		const double gap = fabs(s1->T[i] - T);
		if (gap > 1e-8 * dmax(1.0, T))
			continue;
		/* one that ends on vt and at to 1e-13 of the DOF's scales and
		 * one that does not: the same, the former stays (seed
		 * 1577948729 #58, step 138: at the edge a1 = a0 = amin of the
		 * plateau family, the root's two arcs of -1e-12 s taken as 0
		 * gave the one-pulse profile with its plateau 1.4e-11 s
		 * longer, 2.2e-13 off vt; kept, it stood as a blocked
		 * interval's lower edge, the synchronized plan took it and the
		 * last period's ramp refused the velocity it carried) */
		const bool vo = prof_va_ok(pr, pf), vi = prof_va_ok(pr, &s1->prof[i]);
		if (vo != vi) {
			if (vo) {
				s1->T[i] = T; /* within 1e-8: the order stays */
				s1->prof[i] = *pf;
			}
			return;
		}
		const double miss = prof_miss(pr, pf), mi = prof_miss(pr, &s1->prof[i]);
		/* (the velocity interface asks only here: not prepared) */
		const double dtol = pr->velocity ? otg_dist_tol_of(pr) : otg_dist_tol(pr);
		if (gap <= 1e-11 * dmax(1.0, T) || dmax(miss, mi) > 1e3 * dmin(miss, mi) + 100.0 * dtol) {
			if (miss < mi) {
				/* same slot: the order by duration stays within 1e-11 */
				s1->T[i] = T;
				s1->prof[i] = *pf;
			}
			return;
		}
	}
	if (s1->ncand >= OTG_MAX_CAND) {
		/* keep the shortest ones */
		if (T >= s1->T[OTG_MAX_CAND - 1])
			return;
		s1->ncand--;
	}
	int k = s1->ncand;
	while (k > 0 && s1->T[k - 1] > T) {
		s1->T[k] = s1->T[k - 1];
		s1->prof[k] = s1->prof[k - 1];
		k--;
	}
	s1->T[k] = T;
	s1->prof[k] = *pf;
	s1->ncand++;
}

/* ---- 3-arc family: jerk s, (0 at a limit), -s, (0 at a limit), s -------- */

#define NARC 16

typedef struct arc3 {
	double t[5], j[5];
	bool snappable; /* the peak is sqrt(rounding): vm1 != 0 snaps it */
} arc3_t;

/* fam bit 0: parameter is the plateau time at the lower limit (else the
 * trough acceleration a2); bit 1: mirrored (jerk -, +, -). branch: sign of
 * the peak acceleration a1. */
static bool arc3_make(const fctx_t *c, double x, arc3_t *r)
{
	const otg_dof_problem_t *pr = c->pr;
	const otg_lim_t *l = &pr->lim;
	const bool mir = (c->fam & 2) != 0;
	const double sg = mir ? -1.0 : 1.0, j = l->jmax;
	const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb);
	const double amax = mir ? -l->amin : l->amax, amin = mir ? -l->amax : l->amin;
	double a2, tp2;
	if (c->fam & 1) {
		a2 = amin;
		tp2 = x;
	} else {
		a2 = x;
		tp2 = 0.0;
	}
	const double q = 0.5 * (a0 * a0 + 2.0 * a2 * a2 - at * at);
	double X = j * (dv - a2 * tp2) + q;
	const double xs = 0.5 * (a0 * a0 + 2.0 * a2 * a2 + at * at) + fabs(j * dv) + fabs(j * a2 * tp2);
	if (X < 0.0) {
		if (X < -1e-13 * xs)
			return false;
		X = 0.0;
	}
	r->snappable = X > 0.0 && X < 1e-10 * xs;
	if (c->vm1 != 0.0 && X < 1e-10 * xs)
		X = 0.0; /* asked for: a1 = sqrt(rounding) as a1 = 0 */
	double a1 = c->branch == 0 ? sqrt(X) : -sqrt(X);
	double tp1 = 0.0;
	if (a1 > amax) {
		a1 = amax;
		tp1 = (dv - a2 * tp2 - (a1 * a1 - q) / j) / a1;
	}
	const double tolt = 2e-12 * (fabs(a0) + fabs(a1) + fabs(a2) + fabs(at)) / j;
	double t1 = (a1 - a0) / j, t2 = (a1 - a2) / j, t3 = (at - a2) / j;
	if (t1 < -tolt || t2 < -tolt || t3 < -tolt || tp1 < -4.0 * tolt)
		return false;
	r->t[0] = dmax(t1, 0.0);
	r->t[1] = dmax(tp1, 0.0);
	r->t[2] = dmax(t2, 0.0);
	r->t[3] = tp2;
	r->t[4] = dmax(t3, 0.0);
	r->j[0] = sg * j;
	r->j[1] = 0.0;
	r->j[2] = -sg * j;
	r->j[3] = 0.0;
	r->j[4] = sg * j;
	return true;
}

/* The end position of profile r less the target displacement. */
static double arc3_f(const fctx_t *c, const arc3_t *r)
{
	double p = 0.0, v = c->pr->vb, a = c->pr->ab;
#pragma GCC unroll 5
	for (int k = 0; k < 5; k++)
		otg_integ(r->t[k], r->j[k], &p, &v, &a);
	return p - c->arg;
}

static double f_arc3(const fctx_t *c, double x, bool *ok)
{
	arc3_t r;
	if (!arc3_make(c, x, &r)) {
		*ok = false;
		return 0.0;
	}
	return arc3_f(c, &r);
}

/* End state of phases t[0..n) with jerks jj from (v, a), and its distance
 * from (dp, vt, at) in units of position over the duration T. */
static double arc_resid(const otg_dof_problem_t *pr, const double *t, const double *jj, int n, double r[3])
{
	double p = 0.0, v = pr->vb, a = pr->ab, T = 0.0;
#pragma GCC unroll 5
	for (int k = 0; k < n; k++) {
		otg_integ(t[k], jj[k], &p, &v, &a);
		T += t[k];
	}
	r[0] = p - (pr->pt - pr->pb);
	r[1] = v - pr->vt;
	r[2] = a - pr->at;
	return fabs(r[0]) + T * (fabs(r[1]) + 0.5 * T * fabs(r[2]));
}

#define ARC_NEWTON_ITERS 3

/*
 * Newton steps on the three arc times t[0], t[2], t[4] of a 3-arc profile
 * (plateaus t[1], t[3] fixed) towards the exact end state; kept only
 * while the residual decreases and every time stays > 0. For a root whose
 * family parameter is sqrt-sensitive (an arc of a few microseconds: one
 * ulp of the parameter moves the end position by 1e-11 of the distance),
 * the times themselves are well-conditioned. The derivative of the end
 * state by phase i's duration is its end rate (v, a, j) carried over the
 * remaining time tau: (v + a tau + j tau^2 / 2, a + j tau, j).
 */
static void arc3_newton(const otg_dof_problem_t *pr, arc3_t *r, double f, const double *va)
{
	double res[3];
	double e;
	if (va) {
		/* arc_resid() of the end state known: f = p - (pt - pb) and va
		 * = (v, a) from the same integration, T the same sum */
		double T = 0.0;
#pragma GCC unroll 5
		for (int k = 0; k < 5; k++)
			T += r->t[k];
		res[0] = f;
		res[1] = va[0] - pr->vt;
		res[2] = va[1] - pr->at;
		e = fabs(res[0]) + T * (fabs(res[1]) + 0.5 * T * fabs(res[2]));
	} else {
		e = arc_resid(pr, r->t, r->j, 5, res);
	}
	if (e <= 4e-15 * (fabs(pr->pt) + fabs(pr->pb)))
		return;
	for (int it = 0; it < ARC_NEWTON_ITERS; it++) {
		if (!(r->t[0] > 0.0 && r->t[2] > 0.0 && r->t[4] > 0.0))
			return;
		double m[3][3];
		double v = pr->vb, a = pr->ab, p = 0.0, tau = 0.0;
		double ve[5], ae[5];
#pragma GCC unroll 5
		for (int k = 0; k < 5; k++) {
			otg_integ(r->t[k], r->j[k], &p, &v, &a);
			ve[k] = v;
			ae[k] = a;
		}
#pragma GCC unroll 5
		for (int q = 4; q >= 0; q--) {
			if ((q & 1) == 0) {
				const int col = q / 2;
				const double jq = r->j[q];
				m[0][col] = ve[q] + ae[q] * tau + 0.5 * jq * tau * tau;
				m[1][col] = ae[q] + jq * tau;
				m[2][col] = jq;
			}
			tau += r->t[q];
		}
		/* Cramer's rule on m d = -res */
		const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
				   m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
				   m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
		if (!(fabs(det) > 0.0) || !isfinite(det))
			return;
		double d[3];
#pragma GCC unroll 3
		for (int col = 0; col < 3; col++) {
			double mm[3][3];
			for (int i = 0; i < 3; i++)
				for (int k = 0; k < 3; k++)
					mm[i][k] = k == col ? -res[i] : m[i][k];
			d[col] = (mm[0][0] * (mm[1][1] * mm[2][2] - mm[1][2] * mm[2][1]) -
				  mm[0][1] * (mm[1][0] * mm[2][2] - mm[1][2] * mm[2][0]) +
				  mm[0][2] * (mm[1][0] * mm[2][1] - mm[1][1] * mm[2][0])) / det;
		}
		arc3_t n = *r;
		n.t[0] += d[0];
		n.t[2] += d[1];
		n.t[4] += d[2];
		if (!(n.t[0] > 0.0 && n.t[2] > 0.0 && n.t[4] > 0.0))
			return;
		double rn[3];
		const double en = arc_resid(pr, n.t, n.j, 5, rn);
		if (!(en < e))
			return;
		*r = n;
		e = en;
		res[0] = rn[0];
		res[1] = rn[1];
		res[2] = rn[2];
	}
}

/* Does a motion of t after the brake, or the 3-arc profile r (brake
 * included), last far longer than T0 (by
 * 1e-4 of it, and 1e-4 s: more than the polish and cand_add()'s merging
 * of near-equal durations can move a root), so that it can never be the
 * minimum? */
static bool t_far(const otg_dof_problem_t *pr, double t, double T0)
{
	double T = t;
	for (uint8_t i = 0; i < pr->nbrake; i++)
		T += pr->tb[i];
	return T > T0 + 1e-4 * dmax(1.0, T0);
}

static bool arc3_far(const otg_dof_problem_t *pr, const arc3_t *r, double T0)
{
	return t_far(pr, r->t[0] + r->t[1] + r->t[2] + r->t[3] + r->t[4], T0);
}

/* One variant of the 3-arc root x (c: snapped peak or not) checked and,
 * if valid and on target, added to s1. */
/* arc3_accept() of profile r0 whose residual f = arc3_f(c, r0) is known
 * (and its end velocity and acceleration, va[0..1], where va is not NULL) */
static bool arc3_accept_rf(const fctx_t *c, const arc3_t *r0, double f, const double *va, otg_step1_t *s1)
{
	const arc3_t r = *r0;
	const double tol = 1e-9 * (fabs(c->arg) + c->pr->lim.vmax * (r.t[0] + r.t[1] + r.t[2] + r.t[3] + r.t[4])) +
			   10.0 * otg_dist_tol(c->pr);
	/* plateau-free profiles polished in their arc times (plateaus sit at
	 * a limit their arcs must keep); the unpolished one if that fails.
	 * A root up to 1e3 times the tolerance off is polished first and
	 * taken only if that brings it within: where an arc is sqrt(rounding)
	 * of the family's parameter (a1 = sqrt(X) with X ~ 0 from a0 = 0) the
	 * quartic's root and its polish in a2 stay far off (seed 1880677016
	 * #128001, a DOF with p0 = pt: the first arc, 1.1e-8 s, was 0 or
	 * 1.6e-8 s, 2.5e-8 and 1.3e-8 off pt, and the DOF had no profile),
	 * while the arc times themselves are well-conditioned */
	const bool polish = r.t[1] == 0.0 && r.t[3] == 0.0;
	const bool near = fabs(f) <= tol;
	if (!near && !(polish && fabs(f) <= 1e3 * tol))
		return false;
	arc3_t rn = r;
	if (polish)
		arc3_newton(c->pr, &rn, f, va);
	if (!near) {
		/* (the whole end state: the polish trades velocity and
		 * acceleration for position, seed 3518129075 #1630 took a
		 * first arc of 3.7e-7 s that ended 8.4e-10 off vt) */
		double res[3];
		(void)arc_resid(c->pr, rn.t, rn.j, 5, res);
		if (!(fabs(res[0]) <= tol && otg_end_va_within(c->pr, res[1], res[2], 1e-13)))
			return false;
	}
	for (int pass = polish ? 0 : 1; pass < (near ? 2 : 1); pass++) {
		const arc3_t *rp = pass == 0 ? &rn : &r;
		otg_prof_t pf;
		otg_prof_start(c->pr, &pf);
		const uint8_t first = pf.n;
#pragma GCC unroll 5
		for (int k = 0; k < 5; k++)
			otg_prof_add(&pf, rp->t[k], rp->j[k]);
		if (otg_prof_valid_reaches(c->pr, &pf, first)) {
			cand_add(c->pr, s1, &pf);
			return true;
		}
	}
	return false;
}

static bool arc3_accept(const fctx_t *c, double x, otg_step1_t *s1)
{
	arc3_t r;
	return arc3_make(c, x, &r) && arc3_accept_rf(c, &r, arc3_f(c, &r), NULL, s1);
}

/* The root x with its peak snapped to a ramp (c.vm1 = 1), accepted when
 * it meets the target as well. */
static bool arc3_try_snapped(const fctx_t *c0, double x, otg_step1_t *s1)
{
	fctx_t cs = *c0;
	cs.vm1 = 1.0;
	bool ok = true;
	const double f = f_arc3(&cs, x, &ok);
	return ok && fabs(f) <= c0->ftol * 1e3 && arc3_accept(&cs, x, s1);
}

/* arc3_try() of a root x whose profile r0 (arc3_make(c0, x)) and its
 * residual f0 are known. */
static void arc3_try_r(const fctx_t *c0, double x, const arc3_t *r0, double f0, const double *va, otg_step1_t *s1)
{
	/* (not snappable: snapping changes nothing, the same profile both ways) */
	if (!r0->snappable || !arc3_try_snapped(c0, x, s1))
		(void)arc3_accept_rf(c0, r0, f0, va, s1);
}

static void arc3_try(const fctx_t *c0, double x, otg_step1_t *s1)
{
	/* a peak of sqrt(rounding) is a ramp: prefer the snapped variant
	 * when it meets the target as well (c.vm1 != 0 asks for it); else,
	 * or when the snapped profile misses the target by more than the
	 * acceptance (a genuine first arc of 1e-8 s whose dip the snap
	 * drops: a fed-back state one period before the end), the root as
	 * it is */
	arc3_t r;
	const bool made = arc3_make(c0, x, &r);
	if (made && s1->min_only && s1->ncand > 0 && arc3_far(c0->pr, &r, s1->T[0]))
		return;
	const bool plain = made && !r.snappable; /* snapping changes nothing */
	if (plain || !arc3_try_snapped(c0, x, s1))
		(void)arc3_accept(c0, x, s1);
}

/* Parameter breakpoints of a 3-arc family: where a1 meets 0, a0, a2 or
 * the limit, i.e. where the validity or the clamping changes. */
static int arc3_points(const otg_dof_problem_t *pr, int fam, double *xs)
{
	const otg_lim_t *l = &pr->lim;
	const bool mir = (fam & 2) != 0;
	const double sg = mir ? -1.0 : 1.0, j = l->jmax;
	const double a0 = sg * pr->ab, at = sg * pr->at, dv = sg * (pr->vt - pr->vb);
	const double amax = mir ? -l->amin : l->amax, amin = mir ? -l->amax : l->amin;
	double b[16];
	int nb = 0;
	double lo, hi;
	const double lev[3] = {0.0, a0 * a0, amax * amax};
	if (fam & 1) {
		/* X(x) = j dv + q - j amin x, increasing in x */
		const double q = 0.5 * (a0 * a0 + 2.0 * amin * amin - at * at);
		lo = 0.0;
		hi = (l->vmax - l->vmin) / -amin;
		b[nb++] = lo;
		b[nb++] = hi;
		for (int k = 0; k < 3; k++)
			b[nb++] = (lev[k] - j * dv - q) / (-j * amin);
		for (int k = 1; k < 5; k++)
			b[nb++] = hi * (double)(k * k) / 25.0;
	} else {
		/* X(a2) = X0 + a2^2 */
		const double X0 = j * dv + 0.5 * (a0 * a0 - at * at);
		lo = amin;
		hi = at;
		b[nb++] = lo;
		b[nb++] = hi;
		b[nb++] = 0.0;
		b[nb++] = a0;
		for (int k = 0; k < 3; k++) {
			const double d = lev[k] - X0;
			if (d >= 0.0) {
				b[nb++] = sqrt(d);
				b[nb++] = -sqrt(d);
			}
		}
	}
	double x[16];
	int n = 0;
	for (int k = 0; k < nb; k++)
		n = otg_ins_sorted(x, n, b[k], lo, hi);
	int m = 0;
	for (int k = 0; k < n; k++) {
		if (m > 0 && !(x[k] > xs[m - 1]))
			continue;
		if (m > 0)
			for (int s = 1; s < NSUB; s++)
				xs[m + s - 1] = xs[m - 1] + (x[k] - xs[m - 1]) * (double)s / (double)NSUB;
		if (m > 0)
			m += NSUB - 1;
		xs[m++] = x[k];
	}
	return m;
}

static bool arc3_cb(const fctx_t *c, double x, void *user)
{
	arc3_try(c, x, (otg_step1_t *)user);
	return false;
}

static void arc3_scan(const otg_dof_problem_t *pr, double dp, otg_step1_t *s1)
{
	for (int fam = 0; fam < 4; fam++) {
		double xs[16 * NSUB];
		const int n = arc3_points(pr, fam, xs);
		const double a0m = (fam & 2) ? -pr->ab : pr->ab;
		for (int br = 0; br < 2; br++) {
			/* a negative peak needs a0 < 0 (mirrored frame) */
			if (br == 1 && a0m >= 0.0)
				continue;
			const fctx_t c = {pr, dp, fam, br, otg_dist_tol(pr), 0.0, 0.0, false, true};
			otg_scan_roots(f_arc3, &c, xs, n, arc3_cb, s1);
		}
	}
}

/*
 * The 3-arc families in closed form. In the (possibly mirrored) frame the
 * arcs are a0 -> a1 (jerk +j), [plateau tp1 at a1 = amax], a1 -> a2
 * (jerk -j), [plateau tp2 at a2 = amin], a2 -> at (jerk +j). The velocity
 * equation eliminates one unknown, the position equation leaves a
 * polynomial in the other (derivation: tools/otg_derive/arc3.py):
 *  - no plateau: a1^2 = X0 + a2^2 and A(a2) + a1 B(a2) = 0, A cubic, B
 *    quadratic; squared, Q(a2) = A^2 - (X0 + a2^2) B^2 is a quartic and
 *    a1 = -A / B picks the branch;
 *  - plateau at amax: quartic in a2; plateau at amin: quartic in a1;
 *  - both plateaus: quadratic in tp2.
 * Each root is mapped to the sampled families' parameter (a2, or tp2 with
 * a2 = amin; fam bit 0) and branch (sign of a1), polished on the unsquared
 * position residual and handed to arc3_try(), so acceptance, snapping and
 * the Newton polish are those of the sampled scan. Returns false when a
 * polynomial is degenerate (all coefficients at rounding level: e.g. a
 * DOF already at rest on its target), where the caller scans instead.
 */
#define ARC3_ROOT_SLACK 1e-9

static void arc3_root(const otg_dof_problem_t *pr, double dp, double ftol, int fam, int branch, double x,
		      double lo, double hi, otg_step1_t *s1)
{
	const double a0m = (fam & 2) ? -pr->ab : pr->ab;
	if (branch == 1 && !(a0m < 0.0))
		return;
	x = dmin(dmax(x, lo), hi);
	fctx_t c = {pr, dp, fam, branch, ftol, 0.0, 0.0, false, true};
	/* a root whose profile leaves the velocity limits by far more than a
	 * root's rounding can move it is no candidate: not worth the polish */
	const otg_lim_t *l = &pr->lim;
	arc3_t r;
	if (!arc3_make(&c, x, &r))
		return;
	if (s1->min_only && s1->ncand > 0 && arc3_far(pr, &r, s1->T[0]))
		return;
	double f, va[2];
	const double *vap = NULL; /* the end v, a where integrated here */
	if (pr->vb <= l->vmax && pr->vb >= l->vmin) {
		const double tolv = 1e-6 * (l->vmax - l->vmin);
		double p = 0.0, v = pr->vb, a = pr->ab;
#pragma GCC unroll 5
		for (int k = 0; k < 5; k++) {
			const double J = r.j[k];
			if (J != 0.0) {
				const double ts = -a / J;
				if (ts > 0.0 && ts < r.t[k]) {
					const double ve = v - a * a / (2.0 * J);
					if (ve > l->vmax + tolv || ve < l->vmin - tolv)
						return;
				}
			}
			otg_integ(r.t[k], J, &p, &v, &a);
			if (v > l->vmax + tolv || v < l->vmin - tolv)
				return;
		}
		f = p - c.arg; /* arc3_f(): the same integration */
		va[0] = v;
		va[1] = a;
		vap = va;
	} else {
		f = arc3_f(&c, &r);
	}
	const double xp = otg_root_polish(f_arc3, &c, x, f, lo, hi);
	if (xp == x)
		arc3_try_r(&c, x, &r, f, vap, s1);
	else
		arc3_try(&c, xp, s1);
}

/* Is the quartic q at x within 1e-6 of the size of the terms its
 * coefficients were summed from (m[k] for q[k]): a root of a residual
 * that the quartic's rounding may have moved off [lo, hi]? */
static inline bool poly_near_zero(const double *q, const double *m, double x)
{
	const double ax = fabs(x);
	const double v = q[0] + x * (q[1] + x * (q[2] + x * (q[3] + x * q[4])));
	const double s = m[0] + ax * (m[1] + ax * (m[2] + ax * (m[3] + ax * m[4])));
	return fabs(v) <= 1e-6 * s;
}

/* Is every coefficient q[k] at the rounding level of the terms it was
 * summed from (m[k]): the polynomial says nothing (e.g. a DOF at rest on
 * its target)? Relative to the terms, not to the limits: an acceleration
 * limit far beyond what the jerk lets the motion reach does not make the
 * polynomial small. */
static bool poly_degenerate(const double *q, const double *m, int n)
{
	for (int k = 0; k < n; k++)
		if (fabs(q[k]) > 1e-12 * m[k])
			return false;
	return true;
}

/* The time-optimal pulse from v0, a0 up to the velocity vp, ending at
 * a = 0 (jerk j, a plateau at amax where it reaches it, -j; ij = 1 / j),
 * in closed form: its displacement, and its duration in *T. */
static inline double up_pulse_disp(double j, double ij, double a0, double v0, double amax, double vp, double *T)
{
	const double ap = dmin(sqrt(j * (vp - v0) + 0.5 * a0 * a0), amax);
	const double t1 = (ap - a0) * ij, v1 = v0 + 0.5 * (ap * ap - a0 * a0) * ij;
	const double tpa = dmax((vp - v1) / ap - 0.5 * ap * ij, 0.0), t3 = ap * ij;
	const double v2 = v1 + ap * tpa;
	*T = t1 + tpa + t3;
	return t1 * (v0 + t1 * (0.5 * a0 + t1 * j * (1.0 / 6.0))) + tpa * (v1 + 0.5 * ap * tpa) +
	       t3 * (v2 + ap * ap * ij * (1.0 / 3.0));
}

/* The displacement of the motion v0, a0 -> vp, 0 -> 0, 0 (the
 * time-optimal pulse up to the peak velocity vp, then the symmetric one
 * down to rest) in the frame of arc3_closed(); false where the first
 * pulse is not one of acceleration up to vp. */
static inline bool arc3_disp_at(double j, double a0, double v0, double amax, double amin, double vp, double *D)
{
	const double ap2 = j * (vp - v0) + 0.5 * a0 * a0, a0p = dmax(a0, 0.0);
	if (!(ap2 >= a0p * a0p) || !(vp > 0.0))
		return false;
	const double ij = 1.0 / j;
	double T1;
	const double p = up_pulse_disp(j, ij, a0, v0, amax, vp, &T1);
	/* the second pulse, symmetric: vp over half its duration */
	const double an = dmin(sqrt(j * vp), -amin);
	*D = p + 0.5 * vp * (an * ij + vp / an);
	return true;
}

/*
 * The 3-arc families that cannot hold the minimum toward a target at rest
 * in one direction (vt = at = 0, the frame of arc3_closed(); bit 0: no
 * plateau, 1: plateau at amax, 2: at amin). The motion goes up to a peak
 * velocity vp and back to rest, its displacement growing with vp: the
 * first pulse has its amax plateau from vp1 = v0 + (2 amax^2 - a0^2) / 2j
 * on, the second its amin plateau from vp2 = amin^2 / j on, so d beyond
 * the displacement at min(vp1, vp2) rules out the family without a
 * plateau, beyond the one at max(vp1, vp2) every family but the one with
 * both, and short of it (or max(vp1, vp2) beyond vlim) the plateau
 * family whose limit lies higher. Only by a margin of 1e-3 of the motion,
 * far above the rounding; 0 where the first pulse is not one of
 * acceleration or the start lies beyond a limit. The first valid profile
 * is the minimum there, so the families left out would have given none.
 */
int otg_arc3_skip(double j, double a0, double v0, double d, double amax, double amin, double vlim)
{
	if (!(a0 <= amax && a0 >= amin && v0 <= vlim))
		return 0;
	const double vp1 = v0 + (2.0 * amax * amax - a0 * a0) / (2.0 * j), vp2 = amin * amin / j;
	const double vA = dmin(vp1, vp2), vB = dmax(vp1, vp2);
	/* (a bound first, without a root: the second pulse at vA <= vp2 is a
	 * triangle of vA sqrt(vA / j), the first lasts (2 ap - a0) / j <= (2
	 * amax - a0) / j and its velocity stays above v0 - a0^2 / 2j where
	 * a0 < 0, above v0 otherwise) */
	const double vm = a0 < 0.0 ? v0 - 0.5 * a0 * a0 / j : v0;
	const double e = d - dmin(vm, 0.0) * (2.0 * amax - a0) / j;
	if (vA > vlim || e <= 0.0 || e * e * j < vA * vA * vA)
		return 0;
	double D;
	if (!arc3_disp_at(j, a0, v0, amax, amin, vA, &D) || !(d > D + 1e-3 * (fabs(d) + fabs(D))))
		return 0;
	int skip = 1;
	if (vB <= vlim && arc3_disp_at(j, a0, v0, amax, amin, vB, &D)) {
		if (d > D + 1e-3 * (fabs(d) + fabs(D)))
			return 1 | 2 | 4;
		if (d < D - 1e-3 * (fabs(d) + fabs(D)) && vp2 < vp1)
			skip |= 2;
	} else if (vB > vlim && vp2 < vp1) {
		skip |= 2;
	}
	return skip;
}

static bool arc3_closed(const otg_dof_problem_t *pr, double dp, int dirs, bool first, otg_step1_t *s1)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax;
	const double ftol = otg_dist_tol(pr);
	bool good = true;
	for (int mir = 0; mir < 2; mir++) {
		if (!(dirs & (1 << mir)))
			continue;
		const double sg = mir ? -1.0 : 1.0;
		const double a0 = sg * pr->ab, at = sg * pr->at, v0 = sg * pr->vb, vt = sg * pr->vt, d = sg * dp;
		const double amax = mir ? -l->amin : l->amax, amin = mir ? -l->amax : l->amin;
		const double a02 = a0 * a0, at2 = at * at, j2 = j * j;
		const double X0 = j * (vt - v0) + 0.5 * (a02 - at2);
		/* the units of every coefficient: acceleration^4 (times a2^-k) */
		const double as = dmax(dmax(fabs(a0), fabs(at)), dmax(amax, -amin));
		const double sc = as * as * as * as + j2 * (v0 * v0 + vt * vt) + fabs(d) * j2 * as;
		const int fam0 = mir ? 2 : 0;
		double r[4], q[5];
		int n;
		/* a2^2 over [amin, at]; which families can exist at all (the
		 * peak a1^2 = X0 + a2^2, plus -j amin tp2 on an amin plateau) */
		const double s2lo = at >= 0.0 ? 0.0 : at * at, s2hi = dmax(amin * amin, at * at);
		const double amx2 = amax * amax, xs = 1e-9 * (fabs(X0) + amx2 + s2hi);
		/* (a negative peak, a0 < 0, lies in [a0, 0]: a1^2 up to a0^2,
		 * which may exceed amax^2 where amin < -amax; seed 3769857020
		 * #1180: a1 = -16.16 with amax 15.11 on the amin plateau) */
		const double a1m2 = a0 < 0.0 ? dmax(amx2, a02) : amx2;
		const bool fam_n = X0 + s2lo <= a1m2 + xs && X0 + s2hi >= -xs;
		const bool fam_p1 = X0 + s2hi >= amx2 - xs;
		const bool fam_p2 = X0 + amin * amin <= a1m2 + xs;
		/* the quartics of the families without a plateau (qn) and with
		 * one at amax (qp), both in a2 */
		const double A0 = 2.0 * (a0 * a02 - 3.0 * a0 * j * v0 - at * at2 + 3.0 * at * j * vt - 3.0 * d * j2);
		const double A1 = 6.0 * (at2 - 2.0 * j * vt);
		const double B0 = 3.0 * (2.0 * j * (v0 + vt) - a02 - at2);
		const double qn[5] = {A0 * A0 - X0 * B0 * B0, 2.0 * A0 * A1, A1 * A1 - B0 * B0 - 12.0 * B0 * X0, -12.0 * A0,
				      36.0 * X0};
		double qp[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
		if (fam_p1) {
			qp[0] = -3.0 * a02 * a02 + 8.0 * a02 * a0 * amax - 24.0 * amax * a0 * j * v0 -
				8.0 * amax * at2 * at + 24.0 * amax * at * j * vt + 3.0 * at2 * at2 -
				24.0 * amax * d * j2 + 12.0 * j * v0 * a02 + 12.0 * j * (v0 + vt) * amax * amax -
				12.0 * j2 * (v0 * v0 - vt * vt) - 6.0 * amax * amax * (a02 + at2) - 12.0 * at2 * j * vt;
			qp[1] = 24.0 * amax * (at2 - 2.0 * j * vt);
			qp[2] = 12.0 * (amax * amax - at2 + 2.0 * j * vt);
			qp[3] = -24.0 * amax;
			qp[4] = 12.0;
		}
		const double mn[5] = {A0 * A0 + fabs(X0) * B0 * B0, fabs(2.0 * A0 * A1),
				      A1 * A1 + B0 * B0 + fabs(12.0 * B0 * X0), fabs(12.0 * A0), fabs(36.0 * X0)};
		const double mp[5] = {12.0 * sc, 24.0 * amax * (at2 + 2.0 * j * fabs(vt)),
				      12.0 * (amax * amax + at2 + 2.0 * j * fabs(vt)), 24.0 * amax, 12.0};
		/* the ends of the a2 range and a2 = a0, where arcs vanish: roots
		 * the quartics can lose to rounding (at the edge of the range),
		 * and when X0 is at rounding level (the rest of the motion is
		 * one ramp: a1 = a2 on a degenerate hyperbola) the roots
		 * themselves; tried where a quartic is near zero there or X0 is */
		{
			const double ends[3] = {a0, at, 0.0};
			const bool degen = fabs(X0) <= 1e-6 * (a02 + at2 + j * fabs(vt - v0));
			for (int k = 0; k < 3; k++) {
				if (!(ends[k] >= amin && ends[k] <= at))
					continue;
				if (!degen && !poly_near_zero(qn, mn, ends[k]) && !(fam_p1 && poly_near_zero(qp, mp, ends[k])))
					continue;
				for (int br = 0; br < 2; br++) {
					if (br == 1 && !(a0 < 0.0))
						continue;
					fctx_t c = {pr, dp, fam0, br, ftol, 0.0, 0.0, false, true};
					bool ok = true;
					const double f = f_arc3(&c, ends[k], &ok);
					if (ok && fabs(f) <= 1e-4 * (fabs(dp) + c.ftol))
						arc3_try(&c, ends[k], s1);
				}
			}
		}
		/* no plateau: quartic in a2 on [amin, at] */
		if (first && s1->ncand > 0)
			return good;
		/* (one direction to a target at rest: the families that
		 * cannot hold the minimum left out, otg_arc3_skip()) */
		const int skip = first && !(fam_n && poly_degenerate(qn, mn, 5))
					 ? otg_arc3_skip(j, a0, v0, d, amax, amin, mir ? -l->vmin : l->vmax)
					 : 0;
		{
			if (!fam_n || (skip & 1)) {
				/* no such profile */
			} else if (poly_degenerate(qn, mn, 5)) {
				good = false;
			} else {
				const double lo = amin, hi = at, sl = ARC3_ROOT_SLACK * (hi - lo);
				n = otg_poly_roots_fast(qn, 4, lo - sl, hi + sl, r);
				for (int k = 0; k < n && !(first && s1->ncand > 0); k++) {
					const double a2 = r[k];
					const double A = A0 + a2 * (A1 - 6.0 * a2 * a2), B = B0 + 6.0 * a2 * a2;
					const double X = X0 + a2 * a2;
					if (X < -1e-12 * (X0 + a2 * a2 + as * as))
						continue;
					/* the branch a1 = -A / B, unless B is ~0 beside A, or
					 * |A| and sqrt(X) |B| (equal at a root: a1^2 = X)
					 * differ by more than the root's rounding: near a
					 * double root the quartic's root holds sqrt(rounding)
					 * only and -A / B any sign (seed 3612163252 #1197:
					 * A -1.7e-7, B -2.7e-7, sqrt(X) 1.66 gave a1 = -0.65
					 * for the root's +1.66); or B = 12 j v1 (v1 the
					 * velocity at the peak) within 1e-3 of the terms it
					 * is summed from: a peak at v1 ~ 0 is where A and B
					 * vanish together, a double root of the quartic,
					 * whose root's error flips the sign of B (seed
					 * 1936660386 #2237: v1 = -7.5e-12, the root 1e-6
					 * off gave A -3.5e-5, B -2.2e-5, |A| = sqrt(X) |B|
					 * to 3e-5, a1 = -1.58 for +1.58); then both
					 * branches, each checked and polished on the
					 * unsquared residual */
					const double sX = sqrt(dmax(X, 0.0)), aA = fabs(A), bX = fabs(B) * sX;
					const double mB = 3.0 * (2.0 * j * (fabs(v0) + fabs(vt)) + a02 + at2) + 6.0 * a2 * a2;
					if (bX <= 1e-9 * (aA + fabs(B) * as) || fabs(aA - bX) > 1e-3 * (aA + bX) ||
					    fabs(B) <= 1e-3 * mB) {
						arc3_root(pr, dp, ftol, fam0, 0, a2, lo, hi, s1);
						arc3_root(pr, dp, ftol, fam0, 1, a2, lo, hi, s1);
						continue;
					}
					const double a1 = -A / B;
					if (a1 > amax * (1.0 + 1e-12))
						continue; /* clamped: the amax plateau's root */
					arc3_root(pr, dp, ftol, fam0, a1 < 0.0 ? 1 : 0, a2, lo, hi, s1);
				}
			}
		}
		/* plateau at amax: quartic in a2 on [amin, at], tp1 >= 0 */
		if (first && s1->ncand > 0)
			return good;
		/* Lower bounds of the highest velocity the plateau families
		 * reach (a1 >= a0, a2 <= at, the end at vt): with the amax
		 * plateau v0 + (2 amax^2 - a0^2 - max(at, 0)^2) / 2j, with the
		 * amin plateau vt + (2 amin^2 - at^2 - min(a0, 0)^2) / 2j.
		 * Beyond the velocity limit by more than arc3_root()'s
		 * tolerance (and the tp1 >= 0 test's), every root of such a
		 * family fails arc3_root()'s velocity check: not solved. */
		const double vlim = mir ? -l->vmin : l->vmax;
		const double vmarg = 2e-6 * (l->vmax - l->vmin) + 1e-11 * (fabs(v0) + fabs(vt) + as * as / j);
		const bool vin = pr->vb <= l->vmax && pr->vb >= l->vmin;
		const double atp = dmax(at, 0.0), a0n = dmin(a0, 0.0);
		const bool over_p1 = vin && v0 + (2.0 * amx2 - a02 - atp * atp) / (2.0 * j) > vlim + vmarg;
		const bool over_p2 = vin && vt + (2.0 * amin * amin - at2 - a0n * a0n) / (2.0 * j) > vlim + vmarg;
		if (fam_p1 && !over_p1 && !(skip & 2)) {
			const double ja = j * amax;
			const double lo = amin, hi = at, sl = ARC3_ROOT_SLACK * (hi - lo);
			n = otg_poly_roots_fast(qp, 4, lo - sl, hi + sl, r);
			for (int k = 0; k < n && !(first && s1->ncand > 0); k++) {
				const double a2 = r[k];
				const double tp1 = (0.5 * (a02 - at2) + a2 * a2 - amax * amax + j * (vt - v0)) / ja;
				if (tp1 < -1e-12 * (fabs(vt) + fabs(v0) + as * as / j) / amax)
					continue;
				arc3_root(pr, dp, ftol, fam0, 0, a2, lo, hi, s1);
			}
		}
		/* plateau at amin: quartic in a1, tp2 >= 0 */
		if (first && s1->ncand > 0)
			return good;
		if (fam_p2 && !over_p2 && !(skip & 4)) {
			const double ja = j * amin;
			q[4] = -12.0;
			q[3] = 24.0 * amin;
			q[2] = 12.0 * a02 - 12.0 * amin * amin - 24.0 * j * v0;
			q[1] = 24.0 * amin * (2.0 * j * v0 - a02);
			q[0] = -3.0 * a02 * a02 + 8.0 * a02 * a0 * amin - 24.0 * amin * a0 * j * v0 - 8.0 * amin * at2 * at +
			       24.0 * amin * at * j * vt + 3.0 * at2 * at2 - 24.0 * amin * d * j2 + 12.0 * j * v0 * a02 -
			       12.0 * j2 * (v0 * v0 - vt * vt) + 6.0 * amin * amin * (a02 + at2) -
			       12.0 * j * amin * amin * (v0 + vt) - 12.0 * at2 * j * vt;
			const double xhi = (l->vmax - l->vmin) / -amin;
			n = otg_poly_roots_fast(q, 4, dmin(a0, amin) - as, amax * (1.0 + 1e-12), r);
			for (int k = 0; k < n && !(first && s1->ncand > 0); k++) {
				const double a1 = r[k];
				const double tp2 = (0.5 * (a02 - at2) - a1 * a1 + amin * amin + j * (vt - v0)) / ja;
				if (tp2 < -1e-12 * (fabs(vt) + fabs(v0) + as * as / j) / -amin)
					continue;
				arc3_root(pr, dp, ftol, fam0 | 1, a1 < 0.0 ? 1 : 0, tp2, 0.0, xhi, s1);
			}
		}
		/* both plateaus: quadratic in tp2 >= 0 */
		if (first && s1->ncand > 0)
			return good;
		if (!over_p1 && !over_p2) {
			const double amn2 = amin * amin;
			q[2] = 12.0 * j2 * amin * (amin - amax);
			q[1] = 12.0 * j * (2.0 * amax * j * vt - amax * at2 + 3.0 * amax * amn2 - 2.0 * amin * j * vt + amin * at2 -
					   amin * amx2 - 2.0 * amn2 * amin);
			q[0] = -3.0 * a02 * a02 + 8.0 * a02 * a0 * amax - 24.0 * amax * a0 * j * v0 - 48.0 * amax * amin * j * vt +
			       24.0 * amax * amin * at2 - 8.0 * amax * at2 * at + 24.0 * amax * at * j * vt + 12.0 * amn2 * amn2 +
			       3.0 * at2 * at2 - 24.0 * amax * d * j2 + 12.0 * j * v0 * a02 + 12.0 * j * (v0 + vt) * amx2 +
			       24.0 * j * vt * amn2 - 12.0 * j2 * (v0 * v0 - vt * vt) - 12.0 * vt * at2 * j -
			       24.0 * amax * amn2 * amin - 6.0 * amx2 * (a02 + at2) - 12.0 * at2 * amn2 + 12.0 * amx2 * amn2;
			const double xhi = (l->vmax - l->vmin) / -amin;
			n = otg_poly_roots_fast(q, 2, -ARC3_ROOT_SLACK * xhi, xhi, r);
			for (int k = 0; k < n && !(first && s1->ncand > 0); k++) {
				const double tp2 = r[k];
				const double tp1 = (0.5 * (a02 - at2) - amx2 + amn2 - j * (amin * tp2 + v0 - vt)) / (amax * j);
				if (tp1 < -1e-12 * (fabs(vt) + fabs(v0) + as * as / j) / amax)
					continue;
				arc3_root(pr, dp, ftol, fam0 | 1, 0, tp2, 0.0, xhi, s1);
			}
		}
	}
	return good;
}

/*
 * The directions step 1 must search (bit 0: the families that start
 * upwards, jerk +j, and the cruise at vmax; bit 1: the mirrored ones, and
 * vmin). To a target at rest from a start within the limits the
 * time-optimal motion has no blocked interval and goes where the target
 * lies from the point the start stops at when it brakes time-optimally:
 * one direction, unless the target is within rounding of that point.
 */
static int rest_direction(const otg_dof_problem_t *pr, int made1, double ds1)
{
	if (pr->velocity || pr->vt != 0.0 || pr->at != 0.0 || pr->nbrake > 0)
		return 3;
	/* made1 >= 0: the braking pulse's otg_pulse_make() answer and ds1 its
	 * displacement, known from step1()'s one-pulse test of the same
	 * arguments */
	double ds = ds1;
	if (made1 < 0) {
		pulse_t pl;
		if (!otg_pulse_make(pr->ab, 0.0, -pr->vb, &pr->lim, &pl))
			return 3;
		ds = otg_pulse_disp(&pl, pr->vb, pr->ab);
	} else if (made1 == 0) {
		return 3;
	}
	const double d = pr->pt - pr->pb - ds;
	if (fabs(d) <= 1e-6 * (fabs(ds) + fabs(pr->pt - pr->pb)) + 1e3 * otg_dist_tol(pr))
		return 3;
	return d > 0.0 ? 1 : 2;
}

/*
 * Does the motion to the velocity limit k and back to rest provably cover
 * more than dp, so that the cruise at that limit cannot be reached (tc <
 * 0 by far)? Toward a target at rest only (vt = at = 0), from a start
 * whose pulse to the limit is one of acceleration (jerk j, [plateau at
 * amax], -j; in the limit's frame): both pulses in closed form, compared
 * with a margin of 1e-3 of the motion, far above their rounding, so the
 * answer is the one otg_eval_vp()'s pulses give. Spares the pulses where
 * step 1 does not need them (step 2 prepares them itself).
 */
static bool cruise_beyond(const otg_dof_problem_t *pr, int k, double dp)
{
	const otg_lim_t *l = &pr->lim;
	if (pr->vt != 0.0 || pr->at != 0.0)
		return false;
	const double sg = k == 0 ? 1.0 : -1.0, j = l->jmax;
	const double v0 = sg * pr->vb, a0 = sg * pr->ab, d = sg * dp;
	const double vl = k == 0 ? l->vmax : -l->vmin;
	const double amax = k == 0 ? l->amax : -l->amin, amin = k == 0 ? l->amin : -l->amax;
	const double dv = vl - v0;
	/* the pulse up to vl: jerk j first, the other sign far from valid */
	if (!(a0 <= amax && a0 >= amin && dv > 0.0 && j * dv >= 0.5 * a0 * a0 * (1.0 + 1e-6) + 1e-300))
		return false;
	const double ij = 1.0 / j;
	double T1;
	const double D1 = up_pulse_disp(j, ij, a0, v0, amax, vl, &T1);
	/* the pulse down to rest, symmetric: vl over half its duration */
	const double an = dmin(sqrt(j * vl), -amin), T2 = an * ij + vl / an;
	const double D2 = 0.5 * vl * T2;
	return D1 + D2 > d + 1e-3 * (fabs(d) + fabs(D1) + D2 + (T1 + T2) * vl);
}

/*
 * cruise_beyond() toward a moving target (vt, at), for a minimum alone
 * (otg_dof_step1_min(): no step 2 follows that needs the pulses anyway):
 * the pulse down from the limit to vt, at one of deceleration (-j,
 * [plateau at amin], j), the other jerk sign far from valid, in closed
 * form as well. Out of line, so that the path toward rest keeps its code.
 */
bool otg_cruise_beyond_to(const otg_dof_problem_t *pr, int k, double dp)
{
	const otg_lim_t *l = &pr->lim;
	const double sg = k == 0 ? 1.0 : -1.0, j = l->jmax;
	const double v0 = sg * pr->vb, a0 = sg * pr->ab, vt = sg * pr->vt, at = sg * pr->at, d = sg * dp;
	const double vl = k == 0 ? l->vmax : -l->vmin;
	const double amax = k == 0 ? l->amax : -l->amin, amin = k == 0 ? l->amin : -l->amax;
	const double dv = vl - v0, dw = vl - vt;
	if (!(a0 <= amax && a0 >= amin && at <= amax && at >= amin && dv > 0.0 && dw > 0.0 &&
	      j * dv >= 0.5 * a0 * a0 * (1.0 + 1e-6) + 1e-300 && j * dw >= 0.5 * at * at * (1.0 + 1e-6) + 1e-300))
		return false;
	const double ij = 1.0 / j;
	/* up: a0 -> ap (j), plateau, ap -> 0 (-j) */
	double T1;
	const double D1 = up_pulse_disp(j, ij, a0, v0, amax, vl, &T1);
	/* down: 0 -> an (-j), plateau, an -> at (j) */
	const double an = dmax(-sqrt(j * dw + 0.5 * at * at), amin);
	const double u1 = -an * ij, w1 = vl - 0.5 * an * an * ij, u3 = (at - an) * ij;
	const double upl = dmax((vt - w1 - 0.5 * (at * at - an * an) * ij) / an, 0.0);
	const double w2 = w1 + an * upl;
	const double D2 = u1 * (vl - j * u1 * u1 * (1.0 / 6.0)) + upl * (w1 + 0.5 * an * upl) +
			  u3 * (w2 + u3 * (0.5 * an + u3 * j * (1.0 / 6.0)));
	const double T = T1 + u1 + upl + u3;
	return D1 + D2 > d + 1e-3 * (fabs(d) + fabs(D1) + fabs(D2) + T * (vl + fabs(v0) + fabs(vt)));
}

/* The cruise at a velocity limit between the time-optimal pulses, in the
 * directions dirs. */
static void step1_cruise(otg_dof_problem_t *pr, double dp, int dirs, otg_step1_t *s1)
{
	const otg_lim_t *l = &pr->lim;
	otg_prof_t pf;
	for (int k = 0; k < 2 && !pr->velocity; k++) {
		const double vl = k == 0 ? l->vmax : l->vmin;
		if (!(dirs & (1 << k)))
			continue;
		if (!(pr->prep & (1u << k)) &&
		    (s1->min_only && (pr->vt != 0.0 || pr->at != 0.0) ? otg_cruise_beyond_to(pr, k, dp)
								       : cruise_beyond(pr, k, dp)))
			continue;
		vpeval_t e;
		/* the pulses at the limit: evaluated once when not prepared yet */
		const bool have = otg_dof_prepare_vp(pr, k, &e);
		if (!pr->lim_ok[k])
			continue;
		double tc = (dp - pr->lim_D[k]) / vl;
		if (tc < -1e-12 * pr->lim_Tp[k])
			continue;
		tc = dmax(tc, 0.0);
		if (s1->min_only && s1->ncand > 0 && t_far(pr, pr->lim_Tp[k] + tc, s1->T[0]))
			continue;
		if (!have && !otg_eval_vp(pr, vl, &e))
			continue;
		if (otg_build(pr, &e.p1, vl, tc, &e.p2, &pf) && otg_prof_reaches(pr, &pf, pr->nbrake))
			cand_add(pr, s1, &pf);
	}
}

static int step1(otg_dof_problem_t *pr, otg_step1_t *s1, bool all);

/*
 * Rest to rest with the acceleration limit the same both ways (the
 * classic double-S): the time-optimal profile directly, jerk ramps of tj,
 * acceleration plateaus of ta, a cruise of tc at the velocity limit:
 *  - the limit V is reached with tj = A / J, ta = V / A - tj when V J >=
 *    A^2, else tj = sqrt(V / J); the motion to V and back covers
 *    V (2 tj + ta), the cruise the rest;
 *  - short of it: with plateaus (ta the positive root of
 *    A (tj + ta) (2 tj + ta) = d) where d >= 2 A^3 / J^2, else triangular
 *    (tj = cbrt(d / (2 J))).
 * No blocked interval. Checked like every profile (limits, target);
 * false: the general families decide. At rest on the target (d = 0): the
 * empty profile.
 */
bool otg_rest_to_rest(const otg_dof_problem_t *pr, otg_step1_t *s1)
{
	const otg_lim_t *l = &pr->lim;
	const double d = pr->pt - pr->pb;
	if (pr->velocity || pr->nbrake > 0 || pr->vb != 0.0 || pr->ab != 0.0 || pr->vt != 0.0 || pr->at != 0.0)
		return false;
	if (d == 0.0) {
		/* at rest on its target (a DOF of a primitive that does not
		 * move it): the empty profile, and any longer duration is a
		 * hold (otg_dof_step2()): no blocked interval, none of the
		 * general families (136 k instructions for a 6-DOF plan with
		 * three such DOFs, 22 k without them) */
		otg_prof_t pf;
		otg_prof_start(pr, &pf);
		s1->ncand = 0;
		s1->nblock = 0;
		cand_add(pr, s1, &pf);
		return true;
	}
	if (l->amax != -l->amin)
		return false;
	const double sg = d > 0.0 ? 1.0 : -1.0, D = fabs(d);
	const double V = d > 0.0 ? l->vmax : -l->vmin, A = l->amax, J = l->jmax;
	double tj, ta, tc = 0.0;
	if (V * J >= A * A) {
		tj = A / J;
		ta = V / A - tj;
	} else {
		tj = sqrt(V / J);
		ta = 0.0;
	}
	const double dv = V * (2.0 * tj + ta);
	if (D >= dv) {
		tc = (D - dv) / V;
	} else if (D >= 2.0 * A * A * A / (J * J)) {
		tj = A / J;
		ta = dmax(0.5 * (sqrt(tj * tj + 4.0 * D / A) - 3.0 * tj), 0.0);
	} else {
		tj = cbrt(D / (2.0 * J));
		ta = 0.0;
	}
	otg_prof_t pf;
	otg_prof_start(pr, &pf);
	const double js = sg * J;
	otg_prof_add(&pf, tj, js);
	otg_prof_add(&pf, ta, 0.0);
	otg_prof_add(&pf, tj, -js);
	otg_prof_add(&pf, tc, 0.0);
	otg_prof_add(&pf, tj, -js);
	otg_prof_add(&pf, ta, 0.0);
	otg_prof_add(&pf, tj, js);
	if (!otg_prof_valid_reaches(pr, &pf, 0))
		return false;
	s1->ncand = 0;
	s1->nblock = 0;
	cand_add(pr, s1, &pf);
	return true;
}

/* step1()'s answer when the direction it chose gave nothing: run it again
 * on both directions (a second pass, no recursion: the stack stays bounded) */
#define STEP1_BOTH_DIRECTIONS 1

int otg_dof_step1(otg_dof_problem_t *pr, otg_step1_t *s1)
{
	s1->min_only = false;
	const int rc = step1(pr, s1, false);
	return rc == STEP1_BOTH_DIRECTIONS ? step1(pr, s1, true) : rc;
}

int otg_dof_step1_min(otg_dof_problem_t *pr, otg_step1_t *s1)
{
	s1->min_only = true;
	int rc = step1(pr, s1, false);
	if (rc == STEP1_BOTH_DIRECTIONS)
		rc = step1(pr, s1, true);
	s1->nblock = 0;
	return rc;
}

static int step1(otg_dof_problem_t *pr, otg_step1_t *s1, bool all)
{
	if (!all && otg_rest_to_rest(pr, s1))
		return 0;
	if (!pr->velocity)
		otg_dof_prepare_tol(pr);
	const otg_lim_t *l = &pr->lim;
	s1->ncand = 0;
	s1->nblock = 0;
	otg_prof_t pf;
	if (pr->velocity) {
		pulse_t pl[4];
		/* the state's velocity error: relative to v, and to the DOF's
		 * velocity scale (a fed-back state near rest keeps the error
		 * of the motion it came from), that share at most 1e-7 of the
		 * pulse's own velocity scale (a0 = 1.2e-8 to rest is one ramp
		 * of dv = a0^2 / 2j = 4e-16 within 2e-14 of a 0.05 range: that
		 * ramp alone would miss vt by all its velocity change) */
		const double dvs = 0.5 * (pr->ab * pr->ab + pr->at * pr->at) / l->jmax + fabs(pr->vt - pr->vb);
		const double dvtol = 1e-12 * (fabs(pr->vb) + fabs(pr->vt)) + dmin(2e-14 * (l->vmax - l->vmin), 1e-7 * dvs);
		const int np = otg_pulse_all(pr->ab, pr->at, pr->vt - pr->vb, l, dvtol, pl);
		for (int k = 0; k < np; k++) {
			otg_prof_start(pr, &pf);
			otg_prof_pulse(&pf, &pl[k]);
			cand_add(pr, s1, &pf);
		}
	}
	const double dp = pr->pt - pr->pb;
	/* the rest of the motion is one jerk ramp to the target (a state fed
	 * back in the last period of a motion): taken as such when the
	 * velocity it needs matches to 1e-9, since the 3-arc families'
	 * arcs of -1e-11 s (the state's rounding) fail their tolerance; or
	 * to 1e-6 of the velocities and 1e-12 of the DOF's velocity range
	 * (a state fed back near rest keeps the error of the motion it came
	 * from: 1.8e-14 at vmax 0.03, 3.7e-9 of its 4.8e-6; a miss of the
	 * ramp's whole velocity change stays out: the 1e-15 of the range is
	 * at most 1e-6 of the velocities as well; seed 3518129048 #1071, a
	 * DOF at rest on pt with at = -1.6e-5, jmax 1159, vmax 442, took the
	 * ramp that ends 1.06e-13 off vt = 0, its whole velocity change) */
	if (!pr->velocity && pr->at != pr->ab) {
		const double J = pr->at > pr->ab ? l->jmax : -l->jmax;
		const double dvr = (pr->at * pr->at - pr->ab * pr->ab) / (2.0 * J);
		const double dvm = fabs(pr->vb + dvr - pr->vt), vsum = fabs(pr->vb) + fabs(pr->vt) + fabs(dvr);
		if (dvm <= 1e-9 * vsum + dmin(1e-15 * (l->vmax - l->vmin), 1e-6 * vsum) ||
		    (dvm <= 1e-6 * vsum && dvm <= 1e-12 * (l->vmax - l->vmin))) {
			otg_prof_start(pr, &pf);
			const uint8_t first = pf.n;
			otg_prof_add(&pf, (pr->at - pr->ab) / J, J);
			/* the position as well to what step 2 accepts (10
			 * otg_dist_tol(): the fed-back state carries that), not
			 * only to 1e-7 of the ramp's own small motion */
			bool ok = otg_prof_valid_reaches(pr, &pf, first);
			if (!ok && otg_prof_valid(&pf, first, l)) {
				double pe, ve, ae, je;
				otg_prof_at(&pf, pf.T, &pe, &ve, &ae, &je);
				/* or to what step 2 accepted of the motion the
				 * state came from (1e-12 of the velocity range
				 * times the duration, see step2_good()): 6.1e-9
				 * kept from a 3.8 s plan at vmax 513 is 1.3e-7 of
				 * the last period's ramp; at most 1e-6 of it */
				const double t = pf.t[first], m = fabs(pr->vb) * t +
					t * t * (0.5 * fabs(pr->ab) + t * l->jmax / 6.0);
				const double tl = (fabs(pr->ab) + fabs(pr->at) + l->amax - l->amin) / l->jmax;
				const double e = fabs(pe - pr->pt);
				ok = e <= 10.0 * otg_dist_tol(pr) ||
				     (e <= 1e-6 * m && e <= 1e-11 * (l->vmax - l->vmin) * tl);
			}
			if (ok)
				cand_add(pr, s1, &pf);
		}
	}
	/* the rest of the motion is one pulse ab -> ap -> at, the
	 * time-optimal pulse of vt - vb (a lower bound of any profile's
	 * duration), where it reaches pt by the 3-arc families' own
	 * acceptance and to 1e-10 of the positions (a state fed back along
	 * a plan keeps that plan's miss, which no exact root then has: seed
	 * 3561939090 #882, one period before the end, its 0.0447 s pulse
	 * 8.2e-8 off at p = 556 refused, 8.18 s instead; not more: from
	 * v0 = -0.432 to vt = 0.432 at p0 = pt the pulse's own 1.9e-7, 1e-7
	 * of its motion, is a miss, seed 3516878396 #112750) */
	int made1 = -1;
	double ds1 = 0.0;
	if (!pr->velocity) {
		pulse_t pl;
		/* (a coarse test of its end first: 1e-6 of a bound of its
		 * motion, tp (|vb| + tp (|ab| + tp j))) */
		const double dvp = pr->vt - pr->vb;
		const bool made = otg_pulse_make(pr->ab, pr->at, dvp, l, &pl);
		const double tp = made ? otg_pulse_time(&pl) : 0.0;
		const double dsp = made ? otg_pulse_disp(&pl, pr->vb, pr->ab) : 0.0;
		/* toward rest (at = +0, dvp = -vb to the sign of a zero): the
		 * braking pulse rest_direction() asks for */
		if (pr->at == 0.0 && !signbit(pr->at) && dvp == -pr->vb && !signbit(dvp) == !signbit(-pr->vb)) {
			made1 = made ? 1 : 0;
			ds1 = dsp;
		}
		if (made && fabs(dsp - dp) <=
				    1e-6 * tp * (fabs(pr->vb) + tp * (fabs(pr->ab) + tp * l->jmax)) +
					    1e-13 * (fabs(pr->pt) + fabs(pr->pb))) {
			otg_prof_start(pr, &pf);
			const uint8_t first = pf.n;
			otg_prof_pulse(&pf, &pl);
			double pe, ve, ae, je;
			otg_prof_at(&pf, pf.T, &pe, &ve, &ae, &je);
			if (pf.n > first && fabs(pe - pr->pt) <= 1e-10 * (fabs(pr->pt) + fabs(pr->pb)) + otg_dist_tol(pr) &&
			    otg_prof_valid_reaches(pr, &pf, first))
				cand_add(pr, s1, &pf);
		}
	}
	/* one direction (a target at rest, see rest_direction()): no blocked
	 * interval, so the first valid profile is the minimum; the cruise at
	 * the limit first (cheap: its pulses are needed anyway), then
	 * the closed forms up to the first profile */
	const int dirs = all ? 3 : rest_direction(pr, made1, ds1);
	const bool first = dirs != 3;
	/* (only the minimum wanted: the cruise first as well, a bound that
	 * spares the longer 3-arc roots) */
	const bool cruise_done = (first || s1->min_only) && s1->ncand == 0;
	if (cruise_done)
		step1_cruise(pr, dp, dirs, s1);
	/* the closed forms; the sampled scan where they are degenerate
	 * (-DOTG_STEP1_SAMPLED: the sampled scan alone, to cross-check the
	 * closed forms against it in development) */
	bool scanned = false;
	if (!(first && s1->ncand > 0)) {
#ifdef OTG_STEP1_SAMPLED
		if (!pr->velocity) {
#else
		if (!pr->velocity && !arc3_closed(pr, dp, dirs, first, s1)) {
#endif
			arc3_scan(pr, dp, s1);
			scanned = true;
		}
		if (!first && !(s1->min_only && cruise_done))
			step1_cruise(pr, dp, dirs, s1);
	}
	/* a direction that gave nothing (a state at the rounding level of
	 * the decision): the other one as well */
	if (s1->ncand == 0 && !pr->velocity && dirs != 3 && !scanned)
		return STEP1_BOTH_DIRECTIONS;
	/* nothing found in closed form (a root lost to the rounding of the
	 * squared polynomial): the bounded sampled scan as the fallback */
	if (s1->ncand == 0 && !pr->velocity && !scanned)
		arc3_scan(pr, dp, s1);
	if (s1->ncand == 0)
		return PRIMO_EINTERNAL;
	if (s1->ncand >= 3) {
		s1->block_lo[0] = s1->T[1];
		s1->block_hi[0] = s1->T[2];
		s1->nblock = 1;
	}
	if (s1->ncand >= 5) {
		s1->block_lo[1] = s1->T[3];
		s1->block_hi[1] = s1->T[4];
		s1->nblock = 2;
	}
	return 0;
}
