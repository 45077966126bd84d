/*
 * otg_dof_util.c — the shared helpers of the 1-DOF profile engine: integration,
 * pulses, profile building and checking, root finding (see otg_dof_impl.h).
 *
 * Everything is bounded: fixed sample counts per family and a fixed maximum
 * of root-finding iterations.
 */
#include "otg_dof_impl.h"

/* One whole phase of a profile, as the output trajectory holds it
 * (otg.c, traj_from_prof()): phases end at a = 0 or at a limit, and an
 * acceleration within rounding of 0 is 0 there (over a long cruise after
 * it, a residue of 1e-16 would move the end by 1e-7 of the distance). */
static void integ_phase(double t, double J, double *p, double *v, double *a)
{
	otg_integ(t, J, p, v, a);
	if (fabs(*a) <= 1e-12 * fabs(t * J))
		*a = 0.0;
}

/*
 * Ramp times t1 = (ap - as) / J, t3 = (ap - ae) / J of a pulse, within
 * tolerance of 0 but negative: the peak is that end (ap = as or ae), and
 * the other ramp is recomputed from it. Clamping the time alone would keep
 * the peak beyond the end: the pulse would end at ae plus that error, and
 * over a long ramp or plateau miss the velocity by far more than rounding
 * (an error every later fed-back state inherits).
 */
static void pulse_snap_ends(double as, double ae, double J, double *ap, double *t1, double *t3)
{
	if (*t1 < 0.0) {
		*ap = as;
		*t1 = 0.0;
		*t3 = (as - ae) / J;
	}
	if (*t3 < 0.0) {
		*ap = ae;
		*t3 = 0.0;
		*t1 = dmax((ae - as) / J, 0.0);
	}
}

/*
 * The time-optimal pulse as -> ap -> ae with velocity change dv: jerk J,
 * then (at an acceleration limit) 0, then -J. Unique for given dv when
 * one of as, ae is zero.
 */
bool otg_pulse_make(double as, double ae, double dv, const otg_lim_t *l, pulse_t *out)
{
	const double m = 0.5 * (as * as + ae * ae);
	const double j = l->jmax, ij = 1.0 / j;
	bool found = false;
	/* both signs unrolled, each with its constants (the same operations:
	 * 1.5 % of every calculation's instructions) */
#pragma GCC unroll 2
	for (int k = 0; k < 2; k++) {
		const double J = k == 0 ? j : -j, iJ = k == 0 ? ij : -ij;
		const double alim = k == 0 ? l->amax : l->amin;
		double X = J * dv + m;
		/* relative only: an absolute floor would let the wrong jerk
		 * sign through as a zero pulse where |J dv| is below it
		 * (dv = 1e-304 dropped, the start velocity kept to the end) */
		const double tolx = 1e-13 * (m + fabs(J * dv));
		if (X < 0.0) {
			if (X < -tolx)
				continue;
			X = 0.0;
		}
		/* a peak of sqrt(rounding) is a single ramp: sqrt would blow a
		 * 1e-16 inconsistency of the state up to 1e-8 in time */
		if (X < 1e-9 * (m + fabs(J * dv)))
			X = 0.0;
		double ap = k == 0 ? sqrt(X) : -sqrt(X);
		double t2 = 0.0;
		if (k == 0 ? ap > alim : ap < alim) {
			ap = alim;
			t2 = (dv - (ap * ap - m) * iJ) / ap;
		}
		double t1 = (ap - as) * iJ;
		double t3 = (ap - ae) * iJ;
		const double tolt = 1e-12 * (fabs(ap) + fabs(as) + fabs(ae)) * ij;
		if (t1 < -tolt || t3 < -tolt || t2 < -tolt * 4.0)
			continue;
		pulse_snap_ends(as, ae, J, &ap, &t1, &t3);
		t2 = dmax(t2, 0.0);
		if (found && t1 + t2 + t3 >= otg_pulse_time(out))
			continue;
		out->t1 = t1;
		out->t2 = t2;
		out->t3 = t3;
		out->J = J;
		out->J3 = -J;
		out->ap = ap;
		found = true;
	}
	return found;
}

/* The squared peak X = J dv + m of a pulse with jerk J (m = (as^2 +
 * ae^2) / 2): false where it is negative beyond rounding; a value at the
 * rounding level of its terms is 0 (see otg_pulse_make()). */
static bool pulse_peak2(double J, double dv, double m, double *X)
{
	double x = J * dv + m;
	if (x < 0.0) {
		if (x < -1e-13 * (m + fabs(J * dv)))
			return false;
		x = 0.0;
	}
	if (x < 1e-9 * (m + fabs(J * dv)))
		x = 0.0;
	*X = x;
	return true;
}

/* The pulse of peak ap (+-sqrt(X)) and jerk J (limit alim on that side),
 * plateau at the limit where |ap| exceeds it; sdx = sqrt(j dvtol), the
 * peak's share of the state's velocity error dvtol. */
static bool pulse_at_peak(double as, double ae, double dv, double m, double j, double J, double alim,
			  double ap, double dvtol, double sdx, pulse_t *out)
{
	double t2 = 0.0;
	if (J > 0.0 ? ap > alim : ap < alim) {
		ap = alim;
		t2 = (dv - (ap * ap - m) / J) / ap;
	}
	double t1 = (ap - as) / J;
	double t3 = (ap - ae) / J;
	/* plus what a velocity error dvtol of the state does to ap = sqrt(X) */
	const double dX = j * dvtol;
	const double tolt = (1e-12 * (fabs(ap) + fabs(as) + fabs(ae)) +
			     dmin(dX / dmax(2.0 * fabs(ap), 1e-300), sdx)) / j;
	if (t1 < -tolt || t3 < -tolt || t2 < -tolt * 4.0)
		return false;
	double t1c = t1, t3c = t3;
	pulse_snap_ends(as, ae, J, &ap, &t1c, &t3c);
	out->t1 = t1c;
	out->t2 = dmax(t2, 0.0);
	out->t3 = t3c;
	out->J = J;
	out->J3 = -J;
	out->ap = ap;
	return true;
}

/* One pulse variant as -> ap -> ae: jerk sign k (0: +j), root r (0: ap =
 * +sqrt, 1: -sqrt), plateau at the limit where |ap| would exceed it. */
bool otg_pulse_variant(double as, double ae, double dv, const otg_lim_t *l, int k, int r, double dvtol,
			  pulse_t *out)
{
	const double m = 0.5 * (as * as + ae * ae);
	const double j = l->jmax;
	const double J = k == 0 ? j : -j;
	double X;
	if (!pulse_peak2(J, dv, m, &X) || (r == 1 && X == 0.0))
		return false;
	const double ap = r == 0 ? sqrt(X) : -sqrt(X);
	return pulse_at_peak(as, ae, dv, m, j, J, k == 0 ? l->amax : l->amin, ap, dvtol, sqrt(j * dvtol), out);
}

/* Every pulse as -> ap -> ae (jerk J, 0 at a limit, -J) with velocity
 * change dv: J = +-j and both roots of the peak; up to 4, in the order
 * of otg_pulse_variant()'s (k, r). The square roots once per jerk sign. */
int otg_pulse_all(double as, double ae, double dv, const otg_lim_t *l, double dvtol, pulse_t *out)
{
	const double m = 0.5 * (as * as + ae * ae);
	const double j = l->jmax;
	const double sdx = sqrt(j * dvtol);
	int n = 0;
	for (int k = 0; k < 2; k++) {
		const double J = k == 0 ? j : -j;
		const double alim = k == 0 ? l->amax : l->amin;
		double X;
		if (!pulse_peak2(J, dv, m, &X))
			continue;
		const double s = sqrt(X);
		if (pulse_at_peak(as, ae, dv, m, j, J, alim, s, dvtol, sdx, &out[n]))
			n++;
		if (X != 0.0 && pulse_at_peak(as, ae, dv, m, j, J, alim, -s, dvtol, sdx, &out[n]))
			n++;
	}
	return n;
}

/*
 * A pulse as -> ap -> ae of exactly duration tau with velocity change dv
 * (the plateau at ap is free, within the limits).
 */
bool otg_pulse_stretch(double as, double ae, double dv, double tau, const otg_lim_t *l,
			  pulse_t *out)
{
	const double j = l->jmax;
	const double m = 0.5 * (as * as + ae * ae);
	bool found = false, have_alt = false;
	double best = INFINITY;
	pulse_t alt = {0};
	for (int k = 0; k < 2; k++) {
		const double J = k == 0 ? j : -j;
		const double B = J * tau + as + ae;
		const double C = m + J * dv;
		double disc = B * B - 4.0 * C;
		const double told = 1e-13 * (B * B + 4.0 * fabs(C)) + 1e-300;
		if (disc < 0.0) {
			if (disc < -told)
				continue;
			disc = 0.0;
		}
		const double s = sqrt(disc);
		const double r1 = 0.5 * (B + copysign(s, B));
		double roots[2];
		roots[0] = r1;
		roots[1] = r1 != 0.0 ? C / r1 : 0.0;
		for (int r = 0; r < 2; r++) {
			double ap = roots[r];
			/* one Newton step on the original equation */
			const double f = ap * ap - B * ap + C;
			const double df = 2.0 * ap - B;
			if (df != 0.0 && fabs(f / df) < 1e-6 * (fabs(ap) + l->amax))
				ap -= f / df;
			const double tola = 1e-12 * (l->amax - l->amin);
			if (ap > l->amax + tola || ap < l->amin - tola)
				continue;
			ap = dmin(dmax(ap, l->amin), l->amax);
			double t1 = (ap - as) / J;
			double t3 = (ap - ae) / J;
			double t2 = tau - t1 - t3;
			const double tolt = 1e-12 * (tau + (fabs(ap) + fabs(as) + fabs(ae)) / j);
			if (t1 < -tolt || t3 < -tolt || t2 < -tolt)
				continue;
			const bool snapped = t1 < 0.0 || t3 < 0.0;
			pulse_snap_ends(as, ae, J, &ap, &t1, &t3);
			t2 = dmax(tau - t1 - t3, 0.0);
			/* a ramp within the time tolerance of 0 (1e-12 tau) but
			 * negative is the other jerk sign where dv is tiny
			 * (|ap| = |dv| / tau): snapped, it would drop dv, an end
			 * velocity miss a fed-back state never loses */
			const double dvs = (ap * ap - as * as) / (2.0 * J) + ap * t2 + (ap * ap - ae * ae) / (2.0 * J);
			const double dvm = fabs(dvs - dv);
			if (dvm > 1e-9 * fabs(dv) + 1e-12 * tau * (fabs(as) + fabs(ae) + fabs(ap)) + 1e-300)
				continue;
			/* a ramp of up to -1e-12 tau s snapped to 0 moves the
			 * plateau by j 1e-12 tau, which a long plateau turns into
			 * up to ~1e-12 of dv (seen: 2e-12 of vmax, ending above
			 * vt = vmax): where the miss is beyond dv's rounding, the
			 * monotone shape below (dv exact by construction) is the
			 * pulse, and this one only where that shape does not fit */
			if (snapped && dvm > 1e-14 * (fabs(dv) + fabs(ap) * t2 + (ap * ap + as * as + ae * ae) / j)) {
				if (!have_alt || fabs(ap) < fabs(alt.ap)) {
					alt = (pulse_t){ .t1 = t1, .t2 = t2, .t3 = t3, .J = J, .J3 = -J, .ap = ap };
					have_alt = true;
				}
				continue;
			}
			if (found && fabs(ap) >= best)
				continue;
			best = fabs(ap);
			out->t1 = t1;
			out->t2 = t2;
			out->t3 = t3;
			out->J = J;
			out->J3 = -J;
			out->ap = ap;
			found = true;
		}
	}
	if (found)
		return true;
	if (ae == as) {
		if (have_alt)
			*out = alt;
		return have_alt;
	}
	/* monotone shape as -> p (hold) -> ae, jerk s, 0, s */
	const double J = ae > as ? j : -j;
	const double tr = (ae - as) / J;
	const double tp = tau - tr;
	const double pl = tp > 0.0 ? (dv - (ae * ae - as * as) / (2.0 * J)) / tp : 0.0;
	const double tolp = 1e-12 * (fabs(as) + fabs(ae));
	if (!(tp > 0.0) || pl < dmin(as, ae) - tolp || pl > dmax(as, ae) + tolp) {
		if (have_alt)
			*out = alt;
		return have_alt;
	}
	const double pc = dmin(dmax(pl, dmin(as, ae)), dmax(as, ae));
	out->t1 = (pc - as) / J;
	out->t2 = tp;
	out->t3 = (ae - pc) / J;
	out->J = J;
	out->J3 = J;
	out->ap = pc;
	return true;
}

/* Does the velocity stay within the limits inside the pulse as -> ae? */
static bool pulse_vel_ok(const pulse_t *pl, double v, double as, double ae, const otg_lim_t *l,
			 double tolv)
{
	/* phase 1: a from as to ap with jerk J; crosses zero if signs differ */
	if (as * pl->ap < 0.0) {
		const double ve = v - as * as / (2.0 * pl->J);
		if (ve > l->vmax + tolv || ve < l->vmin - tolv)
			return false;
	}
	if (ae * pl->ap < 0.0) {
		double p = 0.0, a = as;
		otg_integ(pl->t1, pl->J, &p, &v, &a);
		otg_integ(pl->t2, 0.0, &p, &v, &a);
		const double ve = v - pl->ap * pl->ap / (2.0 * pl->J3);
		if (ve > l->vmax + tolv || ve < l->vmin - tolv)
			return false;
	}
	return true;
}

/* A displacement error that counts as zero: relative to the distance and
 * to the rounding of the positions themselves (otg_dof_brake() keeps it in
 * pr->dist_tol for otg_dist_tol()). */
double otg_dist_tol_of(const otg_dof_problem_t *pr)
{
	/* plus 1e-12 of a rough motion scale: states fed back from a cycle
	 * carry rounding errors of that size relative to their motion */
	const otg_lim_t *l = &pr->lim;
	const double tau = (fabs(pr->ab) + fabs(pr->at) + (l->amax - l->amin)) / l->jmax;
	const double ms = (fabs(pr->vb) + fabs(pr->vt)) * tau + 0.5 * fabs(pr->ab) * tau * tau;
	return 1e-11 * fabs(pr->pt - pr->pb) + 1e-12 * ms + 1.2e-14 * (fabs(pr->pt) + fabs(pr->pb)) + 1e-300;
}

/* Does the built profile reach the target position well enough? Relative
 * to the magnitude of its motion: the sum of |v| t + |a| t^2/2 + |j| t^3/6
 * over the phases after the brake (one pass for both). */
bool otg_prof_reaches(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first)
{
	double p = pf->p0, v = pf->v0, a = pf->a0, M = 0.0;
	for (uint8_t i = 0; i < pf->n; i++) {
		const double t = pf->t[i], J = pf->j[i];
		if (i >= first)
			M += t * (fabs(v) + t * (0.5 * fabs(a) + t * fabs(J) / 6.0));
		integ_phase(t, J, &p, &v, &a);
	}
	return fabs(p - pr->pt) <= 1e-7 * M + 1.4e-14 * (fabs(pr->pt) + fabs(pr->p0)) + 1e-300;
}

/* otg_prof_reaches() and, in the same pass, the state at pf->T as
 * otg_prof_at() gives it (the same integration: end[] = p, v, a). */
bool otg_prof_reaches_end(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first, double end[3])
{
	double p = pf->p0, v = pf->v0, a = pf->a0, M = 0.0, rem = pf->T;
	bool stopped = false;
	for (uint8_t i = 0; i < pf->n; i++) {
		const double t = pf->t[i], J = pf->j[i];
		if (!stopped && rem <= t) {
			double pe = p, ve = v, ae = a;
			otg_integ(rem, J, &pe, &ve, &ae);
			end[0] = pe;
			end[1] = ve;
			end[2] = ae;
			stopped = true;
		}
		if (i >= first)
			M += t * (fabs(v) + t * (0.5 * fabs(a) + t * fabs(J) / 6.0));
		integ_phase(t, J, &p, &v, &a);
		rem -= t;
	}
	if (!stopped) {
		double pe = p, ve = v, ae = a;
		otg_integ(rem, 0.0, &pe, &ve, &ae);
		end[0] = pe;
		end[1] = ve;
		end[2] = ae;
	}
	return fabs(p - pr->pt) <= 1e-7 * M + 1.4e-14 * (fabs(pr->pt) + fabs(pr->p0)) + 1e-300;
}

/*
 * otg_pulse_make() from and to a = 0 (a target at rest, a start at a = 0),
 * with the same arithmetic: only the jerk sign of dv gives a pulse (the
 * other one's X = -|j dv| is far below its tolerance). A velocity change
 * at the underflow level goes to otg_pulse_make().
 */
bool otg_pulse_make_00(double dv, const otg_lim_t *l, pulse_t *out)
{
	const double j = l->jmax, ij = 1.0 / j;
	if (!(fabs(j * dv) > 1e-290))
		return otg_pulse_make(0.0, 0.0, dv, l, out);
	const bool up = dv > 0.0;
	const double J = up ? j : -j, iJ = up ? ij : -ij;
	const double X = J * dv;
	double ap = up ? sqrt(X) : -sqrt(X), t2 = 0.0;
	if (up ? ap > l->amax : ap < l->amin) {
		ap = up ? l->amax : l->amin;
		t2 = (dv - ap * ap * iJ) / ap;
	}
	const double tolt = 1e-12 * fabs(ap) * ij;
	if (t2 < -tolt * 4.0)
		return false;
	out->t1 = ap * iJ;
	out->t2 = dmax(t2, 0.0);
	out->t3 = ap * iJ;
	out->J = J;
	out->J3 = -J;
	out->ap = ap;
	return true;
}

bool otg_eval_vp(const otg_dof_problem_t *pr, double vp, vpeval_t *e)
{
	if (!(pr->ab == 0.0 ? otg_pulse_make_00(vp - pr->vb, &pr->lim, &e->p1)
			    : otg_pulse_make(pr->ab, 0.0, vp - pr->vb, &pr->lim, &e->p1)))
		return false;
	if (!(pr->at == 0.0 ? otg_pulse_make_00(pr->vt - vp, &pr->lim, &e->p2)
			    : otg_pulse_make(0.0, pr->at, pr->vt - vp, &pr->lim, &e->p2)))
		return false;
	e->D = otg_pulse_disp(&e->p1, pr->vb, pr->ab) + otg_pulse_disp(&e->p2, vp, 0.0);
	e->Tp = otg_pulse_time(&e->p1) + otg_pulse_time(&e->p2);
	return true;
}

/* Builds pulse1 + cruise + pulse2 and checks the velocity limits. */
bool otg_build(const otg_dof_problem_t *pr, const pulse_t *p1, double vp, double tc,
		  const pulse_t *p2, otg_prof_t *pf)
{
	const otg_lim_t *l = &pr->lim;
	const double tolv = otg_vel_tol(l);
	if (!pr->velocity) {
		if (vp > l->vmax + tolv || vp < l->vmin - tolv)
			return false;
		if (!pulse_vel_ok(p1, pr->vb, pr->ab, 0.0, l, tolv) ||
		    !pulse_vel_ok(p2, vp, 0.0, pr->at, l, tolv))
			return false;
	}
	otg_prof_start(pr, pf);
	otg_prof_pulse(pf, p1);
	otg_prof_add(pf, tc, 0.0);
	otg_prof_pulse(pf, p2);
	return true;
}

void otg_prof_at(const otg_prof_t *pf, double t, double *p, double *v, double *a, double *j)
{
	double pp = pf->p0, vv = pf->v0, aa = pf->a0;
	double rem = t;
	for (uint8_t i = 0; i < pf->n; i++) {
		if (rem <= pf->t[i]) {
			otg_integ(rem, pf->j[i], &pp, &vv, &aa);
			*p = pp;
			*v = vv;
			*a = aa;
			*j = pf->j[i];
			return;
		}
		integ_phase(pf->t[i], pf->j[i], &pp, &vv, &aa);
		rem -= pf->t[i];
	}
	otg_integ(rem, 0.0, &pp, &vv, &aa);
	*p = pp;
	*v = vv;
	*a = aa;
	*j = 0.0;
}

/* Bracketed root of f on [x0, x1] (f0, f1 of opposite sign): Illinois with
 * bisection steps, at most ROOT_ITERS evaluations. */
double otg_root_bracket(vp_fn f, const fctx_t *c, double x0, double f0, double x1, double f1)
{
	int side = 0;
	double width = fabs(x1 - x0);
	bool bisect = false;
	int slow = 0;
	for (int it = 0; it < ROOT_ITERS; it++) {
		double x;
		if (bisect)
			x = 0.5 * (x0 + x1);
		else
			x = (x0 * f1 - x1 * f0) / (f1 - f0);
		if (!(x > dmin(x0, x1) && x < dmax(x0, x1)))
			x = 0.5 * (x0 + x1);
		if (x == x0 || x == x1)
			break;
		bool ok = true;
		const double fx = f(c, x, &ok);
		if (!ok || fx == 0.0)
			return x;
		if ((fx > 0.0) == (f0 > 0.0)) {
			x0 = x;
			f0 = fx;
			if (side == -1)
				f1 *= 0.5;
			side = -1;
		} else {
			x1 = x;
			f1 = fx;
			if (side == 1)
				f0 *= 0.5;
			side = 1;
		}
		/* Illinois steps that do not halve the bracket give way to
		 * bisection: at most twice the bisection count */
		const double w = fabs(x1 - x0);
		if (bisect) {
			bisect = false;
			slow = 0;
		} else if (w > 0.5 * width) {
			slow++;
			bisect = slow >= 2;
		} else {
			slow = 0;
		}
		width = w;
		if (w <= 4e-16 * (fabs(x0) + fabs(x1)))
			break;
	}
	return fabs(f0) < fabs(f1) ? x0 : x1;
}

#define POLISH_ITERS 6

/*
 * A sample accepted as a root because |f| <= ftol, moved to where f is at
 * rounding level: secant steps within (lo, hi) (the neighbouring samples),
 * kept only while |f| decreases; at most POLISH_ITERS evaluations (none
 * when |f| is at the rounding level of the positions).
 * Why: ftol is relative to the distance and the motion, but the residual
 * of an accepted profile becomes an absolute inconsistency of every state
 * fed back from it (the cycle API), while later calculations measure it
 * against their own, shrinking distance: near the end it exceeds their
 * tolerance and the exact profile is missed.
 */
double otg_root_polish(vp_fn f, const fctx_t *c, double x, double fx, double lo, double hi)
{
	const otg_dof_problem_t *pr = c->pr;
	if (fabs(fx) <= 4e-15 * (fabs(pr->pt) + fabs(pr->pb)) || !(hi > lo))
		return x; /* at rounding level already */
	double best = x, fbest = fabs(fx);
	double x0 = x, f0 = fx;
	double x1 = x + 1e-6 * (hi - lo);
	if (!(x1 < hi))
		x1 = x - 1e-6 * (hi - lo);
	bool ok = true;
	double f1 = f(c, x1, &ok);
	for (int it = 0; it < POLISH_ITERS && ok; it++) {
		if (fabs(f1) < fbest) {
			best = x1;
			fbest = fabs(f1);
		}
		if (f1 == 0.0 || f1 == f0)
			break;
		const double xn = x1 - f1 * (x1 - x0) / (f1 - f0);
		if (!(xn > lo && xn < hi) || xn == x1)
			break;
		x0 = x1;
		f0 = f1;
		x1 = xn;
		f1 = f(c, x1, &ok);
	}
	return best;
}

/* The velocity and acceleration limits over the phases from first on (a
 * start beyond the velocity limit may still be there at the end of the
 * first phase, moving inwards); with M, also the end position (*p_end)
 * and the motion's size M (the scale of its rounding) from first on.
 * Inline: otg_prof_valid() without M keeps no sum. */
static inline bool prof_scan(const otg_prof_t *pf, uint8_t first, const otg_lim_t *l, double *p_end, double *M)
{
	const double tolv = otg_vel_tol(l), tola = 2e-13 * (l->amax - l->amin);
	double p = pf->p0, v = pf->v0, a = pf->a0, m = 0.0;
	for (uint8_t i = 0; i < pf->n; i++) {
		const double J = pf->j[i], t = pf->t[i];
		if (i >= first) {
			if (J != 0.0) {
				const double ts = -a / J;
				if (ts > 0.0 && ts < t) {
					const double ve = v - a * a / (2.0 * J);
					if (ve > l->vmax + tolv || ve < l->vmin - tolv)
						return false;
				}
			}
			if (M)
				m += t * (fabs(v) + t * (0.5 * fabs(a) + t * fabs(J) / 6.0));
		}
		const double vs = v;
		integ_phase(t, J, &p, &v, &a);
		if (i >= first) {
			const double vhi = i == first ? dmax(l->vmax, vs) : l->vmax;
			const double vlo = i == first ? dmin(l->vmin, vs) : l->vmin;
			if (v > vhi + tolv || v < vlo - tolv)
				return false;
			if (a > l->amax + tola || a < l->amin - tola)
				return false;
		}
	}
	if (M) {
		*p_end = p;
		*M = m;
	}
	return true;
}

/* otg_prof_valid() && otg_prof_reaches() in one pass (the same
 * integration, the same tests). */
bool otg_prof_valid_reaches(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first)
{
	double p, M;
	return prof_scan(pf, first, &pr->lim, &p, &M) &&
	       fabs(p - pr->pt) <= 1e-7 * M + 1.4e-14 * (fabs(pr->pt) + fabs(pr->p0)) + 1e-300;
}

/* Velocity and acceleration limits over the phases after the brake. */
bool otg_prof_valid(const otg_prof_t *pf, uint8_t first, const otg_lim_t *l)
{
	return prof_scan(pf, first, l, NULL, NULL);
}

int otg_ins_sorted(double *x, int n, double v, double lo, double hi)
{
	if (!(v >= lo && v <= hi))
		return n;
	int k = n;
	while (k > 0 && x[k - 1] > v) {
		x[k] = x[k - 1];
		k--;
	}
	x[k] = v;
	return n + 1;
}

#define GOLD_ITERS 32

/* Minimum of s * f on [x0, x1] by golden section (bounded). */
static double golden_min(vp_fn f, const fctx_t *c, double s, double x0, double x1, double *fmin_out)
{
	const double g = 0.6180339887498949;
	double a = x0, b = x1;
	double xc = b - g * (b - a), xd = a + g * (b - a);
	bool ok = true;
	double fc = s * f(c, xc, &ok), fd = s * f(c, xd, &ok);
	for (int it = 0; it < GOLD_ITERS && ok; it++) {
		if (fc < fd) {
			b = xd;
			xd = xc;
			fd = fc;
			xc = b - g * (b - a);
			fc = s * f(c, xc, &ok);
		} else {
			a = xc;
			xc = xd;
			fc = fd;
			xd = a + g * (b - a);
			fd = s * f(c, xd, &ok);
		}
	}
	if (!ok) {
		*fmin_out = INFINITY;
		return x0;
	}
	*fmin_out = fc < fd ? fc : fd;
	return fc < fd ? xc : xd;
}

/*
 * At the end i of a valid range (neighbour i + d): could f dip through
 * zero between the two? Judged from the parabola through i, i + d, i + 2d
 * (no third point: yes).
 */
static bool end_dip(const double *xs, const double *fv, const bool *okv, int n, int i, int d, double sg)
{
	const int k1 = i + d, k2 = i + 2 * d;
	if (k2 < 0 || k2 >= n || !okv[k2])
		return true;
	const double x0 = xs[i], x1 = xs[k1], x2 = xs[k2];
	const double d0 = (fv[k1] - fv[i]) / (x1 - x0), d1 = (fv[k2] - fv[k1]) / (x2 - x1);
	const double c2 = (d1 - d0) / (x2 - x0);
	if (c2 == 0.0)
		return false;
	/* f(x) = fv[i] + b (x - x0) + c2 (x - x0)^2 */
	const double b = d0 - c2 * (x1 - x0);
	const double xv = x0 - b / (2.0 * c2);
	if (!((xv - x0) * (xv - x1) < 0.0))
		return false;
	const double fmin_est = fv[i] - b * b / (4.0 * c2);
	return sg * fmin_est < 0.5 * sg * fv[i];
}

#define EDGE_ITERS 48

/*
 * Between a valid sample xv (f = fv) and an invalid one xi: a root before
 * the edge of the valid range. Bisects towards the edge (an invalid
 * midpoint moves the far end, a valid one of the same sign the near end)
 * until a valid midpoint changes the sign, then brackets the root there;
 * or the edge itself, if f is within ftol there. At most EDGE_ITERS +
 * ROOT_ITERS evaluations.
 */
static bool edge_root(vp_fn f, const fctx_t *c, double xv, double fv, double xi, double *root)
{
	double a = xv, fa = fv, b = xi;
	for (int it = 0; it < EDGE_ITERS; it++) {
		const double m = 0.5 * (a + b);
		if (m == a || m == b)
			break;
		bool ok = true;
		const double fm = f(c, m, &ok);
		if (!ok) {
			b = m;
			continue;
		}
		if (fm == 0.0 || (fm > 0.0) != (fv > 0.0)) {
			*root = fm == 0.0 ? m : otg_root_bracket(f, c, a, fa, m, fm);
			return true;
		}
		a = m;
		fa = fm;
	}
	if (a != xv && fabs(fa) <= c->ftol) {
		*root = a;
		return true;
	}
	return false;
}

/*
 * Calls cb at every root of f found on the sample points xs: sign changes
 * between valid neighbours, plus pairs of roots hidden between samples
 * near a local extremum that approaches zero. Stops when cb returns true.
 */
bool otg_scan_roots(vp_fn f, const fctx_t *c, const double *xs, int n, root_cb cb, void *user)
{
	double fv[SCAN_MAX];
	bool okv[SCAN_MAX];
	bool hit[SCAN_MAX];
	for (int i = 0; i < n; i++) {
		okv[i] = true;
		fv[i] = f(c, xs[i], &okv[i]);
		hit[i] = okv[i] && fabs(fv[i]) <= c->ftol;
	}
	for (int i = 0; i < n; i++) {
		/* a sample on a root (within rounding) is the root; the bracket
		 * next to it would be the same root smeared by that rounding,
		 * and a run of such samples is one root (the best of them) */
		/* a 3-arc root at an end of the range (t1 or t3 = 0) can be a
		 * single ramp whose peak sqrt(rounding) only the snapped variant
		 * has: the unsnapped function misses it by that sqrt, e.g. a
		 * state fed back one period before the end */
		if (c->snap_ends && !hit[i] && okv[i] && (i == 0 || i == n - 1) &&
		    fabs(fv[i]) <= 1e-4 * (fabs(c->arg) + c->ftol)) {
			fctx_t cs = *c;
			cs.vm1 = 1.0;
			bool oks = true;
			const double fs = f(&cs, xs[i], &oks);
			if (oks && fabs(fs) <= c->ftol && cb(c, xs[i], user))
				return true;
		}
		if (hit[i]) {
			int best = i;
			while (i + 1 < n && hit[i + 1]) {
				i++;
				if (fabs(fv[i]) < fabs(fv[best]))
					best = i;
			}
			const double lo = best > 0 ? xs[best - 1] : xs[best];
			const double hi = best + 1 < n ? xs[best + 1] : xs[best];
			if (cb(c, otg_root_polish(f, c, xs[best], fv[best], lo, hi), user))
				return true;
			continue;
		}
		if (i > 0 && okv[i] && okv[i - 1] && !hit[i - 1] && (fv[i] > 0.0) != (fv[i - 1] > 0.0)) {
			if (cb(c, otg_root_bracket(f, c, xs[i - 1], fv[i - 1], xs[i], fv[i]), user))
				return true;
		}
		/* a root between the last valid sample and the edge of the
		 * valid range (no sign change between samples shows it): looked
		 * for where the trend of the valid side crosses zero before the
		 * invalid sample, or where one valid sample gives no trend */
		if (c->edges && i > 0 && okv[i] != okv[i - 1]) {
			const int v = okv[i] ? i : i - 1, w = okv[i] ? i - 1 : i, v2 = 2 * v - w;
			bool look = !hit[v];
			if (look && v2 >= 0 && v2 < n && okv[v2]) {
				const double fe = fv[v] + (fv[v] - fv[v2]) / (xs[v] - xs[v2]) * (xs[w] - xs[v]);
				look = (fe > 0.0) != (fv[v] > 0.0) || fabs(fe) <= c->ftol;
			}
			double r;
			if (look && edge_root(f, c, xs[v], fv[v], xs[w], &r) && cb(c, r, user))
				return true;
		}
	}
	for (int i = 0; i < n; i++) {
		if (!okv[i] || fv[i] == 0.0)
			continue;
		const double sg = fv[i] > 0.0 ? 1.0 : -1.0;
		const bool lok = i > 0 && okv[i - 1] && sg * fv[i - 1] > 0.0;
		const bool rok = i + 1 < n && okv[i + 1] && sg * fv[i + 1] > 0.0;
		const bool lend = i == 0 || !okv[i - 1];
		const bool rend = i + 1 >= n || !okv[i + 1];
		int lo, hi;
		if (lok && rok && sg * fv[i] < sg * fv[i - 1] && sg * fv[i] <= sg * fv[i + 1]) {
			lo = i - 1;
			hi = i + 1;
			/* the parabola through the three samples must dip well
			 * below the middle one to be worth a search */
			const double h0 = xs[i] - xs[i - 1], h1 = xs[i + 1] - xs[i];
			const double d0 = (fv[i] - fv[i - 1]) / h0, d1 = (fv[i + 1] - fv[i]) / h1;
			const double c2 = (d1 - d0) / (h0 + h1);
			if (c2 != 0.0) {
				const double b = d0 + c2 * h0; /* slope at xs[i] */
				const double fmin_est = fv[i] - b * b / (4.0 * c2);
				if (sg * fmin_est > 0.5 * sg * fv[i])
					continue;
			}
		} else if (lend && rok && sg * fv[i] < sg * fv[i + 1]) {
			lo = i;
			hi = i + 1;
			if (!end_dip(xs, fv, okv, n, i, 1, sg))
				continue;
		} else if (rend && lok && sg * fv[i] < sg * fv[i - 1]) {
			lo = i - 1;
			hi = i;
			if (!end_dip(xs, fv, okv, n, i, -1, sg))
				continue;
		} else {
			continue;
		}
		double fm;
		const double xm = golden_min(f, c, sg, xs[lo], xs[hi], &fm);
		if (!(fm < 0.0))
			continue;
		fm *= sg;
		if (cb(c, otg_root_bracket(f, c, xs[lo], fv[lo], xm, fm), user))
			return true;
		if (cb(c, otg_root_bracket(f, c, xm, fm, xs[hi], fv[hi]), user))
			return true;
	}
	return false;
}
