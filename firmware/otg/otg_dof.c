/*
 * otg_dof.c — the 1-DOF profile engine (see otg_dof.h for the families).
 *
 * Everything is bounded: fixed sample counts per family and a fixed maximum
 * of root-finding and golden-section iterations.
 */
#include "otg_dof.h"
#include "otg_poly.h"

#include <math.h>
#include <stddef.h>

/* samples per piece of the vp axis */
#define NSUB 3
/* max breakpoints on the vp axis (2 ends + 6 pulse switches) */
#define NBRK OTG_DOF_NBRK
#define NPTS (NBRK + (NBRK - 1) * (NSUB - 1))
#define ROOT_ITERS 200
/* samples of the step-2 fallback families */
#define NJX 41
/* most samples one scan takes */
#define SCAN_MAX 96

/* fmax/fmin without the NaN rules (inputs are finite): inlined */
static inline double dmax(double a, double b)
{
	return a > b ? a : b;
}

static inline double dmin(double a, double b)
{
	return a < b ? a : b;
}

typedef struct pulse {
	double t1, t2, t3, J, ap;
	double J3; /* jerk of phase 3: -J, or J for a monotone shape */
} pulse_t;

typedef struct vpeval {
	pulse_t p1, p2;
	double D, Tp;
} vpeval_t;

static void integ(double t, double J, double *p, double *v, double *a)
{
	*p += t * (*v + t * (*a * 0.5 + t * J / 6.0));
	*v += t * (*a + t * J * 0.5);
	*a += t * J;
}

/* One whole phase of a profile, as the output trajectory holds it
 * (otg.c, traj_from_prof()): phases end at a = 0 or at a limit, and an
 * acceleration within rounding of 0 is 0 there (over a long cruise after
 * it, a residue of 1e-16 would move the end by 1e-7 of the distance). */
static void integ_phase(double t, double J, double *p, double *v, double *a)
{
	integ(t, J, p, v, a);
	if (fabs(*a) <= 1e-12 * fabs(t * J))
		*a = 0.0;
}

static double pulse_time(const pulse_t *pl)
{
	return pl->t1 + pl->t2 + pl->t3;
}

/* Displacement of a pulse that starts at velocity v, acceleration a. */
static double pulse_disp(const pulse_t *pl, double v, double a)
{
	double p = 0.0;
	integ(pl->t1, pl->J, &p, &v, &a);
	integ(pl->t2, 0.0, &p, &v, &a);
	integ(pl->t3, pl->J3, &p, &v, &a);
	return p;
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
static bool pulse_make(double as, double ae, double dv, const otg_lim_t *l, pulse_t *out)
{
	const double m = 0.5 * (as * as + ae * ae);
	const double j = l->jmax, ij = 1.0 / j;
	bool found = false;
	for (int k = 0; k < 2; k++) {
		const double J = k == 0 ? j : -j, iJ = k == 0 ? ij : -ij;
		const double alim = k == 0 ? l->amax : l->amin;
		double X = J * dv + m;
		const double tolx = 1e-13 * (m + fabs(J * dv)) + 1e-300;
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
		if (found && t1 + t2 + t3 >= pulse_time(out))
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

/* One pulse variant as -> ap -> ae: jerk sign k (0: +j), root r (0: ap =
 * +sqrt, 1: -sqrt), plateau at the limit where |ap| would exceed it. */
static bool pulse_variant(double as, double ae, double dv, const otg_lim_t *l, int k, int r, double dvtol,
			  pulse_t *out)
{
	const double m = 0.5 * (as * as + ae * ae);
	const double j = l->jmax;
	const double J = k == 0 ? j : -j;
	const double alim = k == 0 ? l->amax : l->amin;
	double X = J * dv + m;
	if (X < 0.0) {
		if (X < -1e-13 * (m + fabs(J * dv)))
			return false;
		X = 0.0;
	}
	if (X < 1e-9 * (m + fabs(J * dv)))
		X = 0.0; /* see pulse_make() */
	if (r == 1 && X == 0.0)
		return false;
	double ap = r == 0 ? sqrt(X) : -sqrt(X);
	double t2 = 0.0;
	if (k == 0 ? ap > alim : ap < alim) {
		ap = alim;
		t2 = (dv - (ap * ap - m) / J) / ap;
	}
	double t1 = (ap - as) / J;
	double t3 = (ap - ae) / J;
	/* plus what a velocity error dvtol of the state does to ap = sqrt(X) */
	const double dX = j * dvtol;
	const double tolt = (1e-12 * (fabs(ap) + fabs(as) + fabs(ae)) +
			     dmin(dX / dmax(2.0 * fabs(ap), 1e-300), sqrt(dX))) / j;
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

/* Every pulse as -> ap -> ae (jerk J, 0 at a limit, -J) with velocity
 * change dv: J = +-j and both roots of the peak; up to 4. */
static int pulse_all(double as, double ae, double dv, const otg_lim_t *l, double dvtol, pulse_t *out)
{
	int n = 0;
	for (int k = 0; k < 2; k++)
		for (int r = 0; r < 2; r++)
			if (pulse_variant(as, ae, dv, l, k, r, dvtol, &out[n]))
				n++;
	return n;
}

/*
 * A pulse as -> ap -> ae of exactly duration tau with velocity change dv
 * (the plateau at ap is free, within the limits).
 */
static bool pulse_stretch(double as, double ae, double dv, double tau, const otg_lim_t *l,
			  pulse_t *out)
{
	const double j = l->jmax;
	const double m = 0.5 * (as * as + ae * ae);
	bool found = false;
	double best = INFINITY;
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
			pulse_snap_ends(as, ae, J, &ap, &t1, &t3);
			t2 = dmax(tau - t1 - t3, 0.0);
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
	if (found || ae == as)
		return found;
	/* monotone shape as -> p (hold) -> ae, jerk s, 0, s */
	const double J = ae > as ? j : -j;
	const double tr = (ae - as) / J;
	const double tp = tau - tr;
	if (!(tp > 0.0))
		return false;
	const double pl = (dv - (ae * ae - as * as) / (2.0 * J)) / tp;
	const double tolp = 1e-12 * (fabs(as) + fabs(ae));
	if (pl < dmin(as, ae) - tolp || pl > dmax(as, ae) + tolp)
		return false;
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
		integ(pl->t1, pl->J, &p, &v, &a);
		integ(pl->t2, 0.0, &p, &v, &a);
		const double ve = v - pl->ap * pl->ap / (2.0 * pl->J3);
		if (ve > l->vmax + tolv || ve < l->vmin - tolv)
			return false;
	}
	return true;
}

static double vel_tol(const otg_lim_t *l)
{
	return 2e-13 * dmax(l->vmax, -l->vmin);
}

/* A displacement error that counts as zero: relative to the distance and
 * to the rounding of the positions themselves. */
static double dist_tol(const otg_dof_problem_t *pr)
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
static bool prof_reaches(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first)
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


static bool eval_vp(const otg_dof_problem_t *pr, double vp, vpeval_t *e)
{
	if (!pulse_make(pr->ab, 0.0, vp - pr->vb, &pr->lim, &e->p1))
		return false;
	if (!pulse_make(0.0, pr->at, pr->vt - vp, &pr->lim, &e->p2))
		return false;
	e->D = pulse_disp(&e->p1, pr->vb, pr->ab) + pulse_disp(&e->p2, vp, 0.0);
	e->Tp = pulse_time(&e->p1) + pulse_time(&e->p2);
	return true;
}

static void prof_start(const otg_dof_problem_t *pr, otg_prof_t *pf)
{
	pf->n = 0;
	pf->p0 = pr->p0;
	pf->v0 = pr->v0;
	pf->a0 = pr->a0;
	pf->T = 0.0;
	for (uint8_t i = 0; i < pr->nbrake; i++) {
		pf->t[pf->n] = pr->tb[i];
		pf->j[pf->n] = pr->jb[i];
		pf->n++;
		pf->T += pr->tb[i];
	}
}

static void prof_add(otg_prof_t *pf, double t, double j)
{
	if (!(t > 0.0) || pf->n >= OTG_MAX_SEGMENTS)
		return;
	pf->t[pf->n] = t;
	pf->j[pf->n] = j;
	pf->n++;
	pf->T += t;
}

static void prof_pulse(otg_prof_t *pf, const pulse_t *pl)
{
	prof_add(pf, pl->t1, pl->J);
	prof_add(pf, pl->t2, 0.0);
	prof_add(pf, pl->t3, pl->J3);
}

/* Builds pulse1 + cruise + pulse2 and checks the velocity limits. */
static bool build(const otg_dof_problem_t *pr, const pulse_t *p1, double vp, double tc,
		  const pulse_t *p2, otg_prof_t *pf)
{
	const otg_lim_t *l = &pr->lim;
	const double tolv = vel_tol(l);
	if (!pr->velocity) {
		if (vp > l->vmax + tolv || vp < l->vmin - tolv)
			return false;
		if (!pulse_vel_ok(p1, pr->vb, pr->ab, 0.0, l, tolv) ||
		    !pulse_vel_ok(p2, vp, 0.0, pr->at, l, tolv))
			return false;
	}
	prof_start(pr, pf);
	prof_pulse(pf, p1);
	prof_add(pf, tc, 0.0);
	prof_pulse(pf, p2);
	return true;
}

void otg_prof_at(const otg_prof_t *pf, double t, double *p, double *v, double *a, double *j)
{
	double pp = pf->p0, vv = pf->v0, aa = pf->a0;
	double rem = t;
	for (uint8_t i = 0; i < pf->n; i++) {
		if (rem <= pf->t[i]) {
			integ(rem, pf->j[i], &pp, &vv, &aa);
			*p = pp;
			*v = vv;
			*a = aa;
			*j = pf->j[i];
			return;
		}
		integ_phase(pf->t[i], pf->j[i], &pp, &vv, &aa);
		rem -= pf->t[i];
	}
	integ(rem, 0.0, &pp, &vv, &aa);
	*p = pp;
	*v = vv;
	*a = aa;
	*j = 0.0;
}

/* ---- brake ------------------------------------------------------------ */

static void brake_add(otg_dof_problem_t *pr, double t, double J)
{
	if (!(t > 0.0) || pr->nbrake >= 2)
		return;
	pr->tb[pr->nbrake] = t;
	pr->jb[pr->nbrake] = J;
	pr->nbrake++;
	integ(t, J, &pr->pb, &pr->vb, &pr->ab);
}

/* Velocity brake towards vlim (s = +1: from above vmax, -1: below vmin). */
static void brake_velocity(otg_dof_problem_t *pr, double s)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax;
	const double vlim = s > 0.0 ? l->vmax : l->vmin;
	const double alim = s > 0.0 ? l->amin : l->amax; /* the braking limit */
	/* in the mirrored frame (s*v, s*a) the velocity is too high */
	const double v = s * pr->vb, a = s * pr->ab, vl = s * vlim, al = s * alim;
	const double vo = s * (s > 0.0 ? l->vmin : l->vmax); /* the other limit */
	const double disc = a * a + 2.0 * j * (v - vl);
	double tc = disc >= 0.0 ? (a + sqrt(disc)) / j : 0.0;
	/* stop braking where raising a to 0 would just reach the other limit */
	const double disc2 = 0.5 * a * a + j * (v - vo);
	if (disc2 >= 0.0)
		tc = dmin(tc, (a + sqrt(disc2)) / j);
	const double ta = (a - al) / j;
	if (tc <= ta) {
		brake_add(pr, tc, -s * j);
		return;
	}
	brake_add(pr, ta, -s * j);
	const double v1 = s * pr->vb;
	const double vend = dmax(vl, vo + al * al / (2.0 * j));
	if (v1 > vend)
		brake_add(pr, (v1 - vend) / -al, 0.0);
}

static int brk_points(const otg_dof_problem_t *pr, double *x);

/* The fields steps 1 and 2 share: the vp breakpoints, the time-optimal
 * pulses at the velocity limits. */
static void prepare(otg_dof_problem_t *pr)
{
	if (pr->velocity) {
		/* (the velocity interface has no cruise: unused) */
		pr->nbrk = 0;
		pr->lim_ok[0] = pr->lim_ok[1] = false;
		pr->lim_D[0] = pr->lim_D[1] = pr->lim_Tp[0] = pr->lim_Tp[1] = 0.0;
		return;
	}
	pr->nbrk = (uint8_t)brk_points(pr, pr->brk);
	for (int k = 0; k < 2; k++) {
		vpeval_t e;
		pr->lim_ok[k] = eval_vp(pr, k == 0 ? pr->lim.vmax : pr->lim.vmin, &e);
		pr->lim_D[k] = pr->lim_ok[k] ? e.D : 0.0;
		pr->lim_Tp[k] = pr->lim_ok[k] ? e.Tp : 0.0;
	}
}

void otg_dof_brake(otg_dof_problem_t *pr)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax;
	pr->nbrake = 0;
	pr->pb = pr->p0;
	pr->vb = pr->v0;
	pr->ab = pr->a0;
	for (int k = 0; k < 2 && pr->nbrake < 2; k++) {
		const double v = pr->vb, a = pr->ab;
		const double tolv = vel_tol(l);
		if (!pr->velocity) {
			/* where the motion goes when a is brought to 0 decides first */
			const bool over = a > 0.0 && v + a * a / (2.0 * j) > l->vmax + tolv;
			const bool under = a < 0.0 && v - a * a / (2.0 * j) < l->vmin - tolv;
			const bool high = over || (!under && v > l->vmax + tolv);
			const bool low = under || (!over && v < l->vmin - tolv);
			if (high && !(a < l->amin)) {
				brake_velocity(pr, 1.0);
				continue;
			}
			if (low && !(a > l->amax)) {
				brake_velocity(pr, -1.0);
				continue;
			}
		}
		if (a > l->amax) {
			brake_add(pr, (a - l->amax) / j, -j);
			pr->ab = l->amax;
			continue;
		}
		if (a < l->amin) {
			brake_add(pr, (l->amin - a) / j, j);
			pr->ab = l->amin;
			continue;
		}
		break;
	}
	prepare(pr);
}

/* ---- step 1 ----------------------------------------------------------- */

static int brk_points(const otg_dof_problem_t *pr, double *x)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax, a0 = pr->ab, at = pr->at;
	double c[NBRK];
	c[0] = l->vmin;
	c[1] = l->vmax;
	c[2] = pr->vb + a0 * fabs(a0) / (2.0 * j);
	c[3] = pr->vb + (2.0 * l->amax * l->amax - a0 * a0) / (2.0 * j);
	c[4] = pr->vb - (2.0 * l->amin * l->amin - a0 * a0) / (2.0 * j);
	c[5] = pr->vt - at * fabs(at) / (2.0 * j);
	c[6] = pr->vt - (2.0 * l->amax * l->amax - at * at) / (2.0 * j);
	c[7] = pr->vt + (2.0 * l->amin * l->amin - at * at) / (2.0 * j);
	int n = 0;
	for (int i = 0; i < NBRK; i++) {
		if (!(c[i] >= l->vmin && c[i] <= l->vmax))
			continue;
		/* insertion sort */
		int k = n;
		while (k > 0 && x[k - 1] > c[i]) {
			x[k] = x[k - 1];
			k--;
		}
		x[k] = c[i];
		n++;
	}
	int m = 0;
	for (int i = 0; i < n; i++)
		if (m == 0 || x[i] > x[m - 1])
			x[m++] = x[i];
	return m;
}

/* Sample points on [vmin, vmax], refined between the breakpoints. */
static int sample_points(const otg_dof_problem_t *pr, double *xs)
{
	double b[NBRK];
	const int nb = brk_points(pr, b);
	int n = 0;
	for (int i = 0; i < nb; i++) {
		if (i > 0)
			for (int s = 1; s < NSUB; s++)
				xs[n++] = b[i - 1] + (b[i] - b[i - 1]) * (double)s / (double)NSUB;
		xs[n++] = b[i];
	}
	return n;
}

/* Context of a 1-D function for the root finder. */
typedef struct fctx {
	const otg_dof_problem_t *pr;
	double arg;   /* target displacement or duration */
	int fam;      /* family-specific selector */
	int branch;
	double ftol;  /* |f| below this counts as a root */
	double am;    /* junction family: plateau acceleration */
	double vm1;   /* junction family: velocity at the plateau start */
	bool edges;   /* scan_roots: also roots next to the edges of the valid
	                 range (step 2, where a family that misses its profile
	                 fails the DOF; step 1 leaves them out for speed) */
	bool snap_ends; /* 3-arc scans: the ends of the range also with the
	                   snapped peak (vm1 = 1), see scan_roots() */
} fctx_t;

typedef double (*vp_fn)(const fctx_t *c, double x, bool *ok);

/* Where a step-2 family callback puts its profile. */
typedef struct junc_user {
	otg_prof_t *out;
} junc_user_t;

/* Bracketed root of f on [x0, x1] (f0, f1 of opposite sign): Illinois with
 * bisection steps, at most ROOT_ITERS evaluations. */
static double root_bracket(vp_fn f, const fctx_t *c, double x0, double f0, double x1, double f1)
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
static double root_polish(vp_fn f, const fctx_t *c, double x, double fx, double lo, double hi)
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

/*
 * Adds a step-1 profile, sorted by duration. Two within 1e-11 s are the
 * same extremal profile found twice (two families meet there): the one
 * that ends closer to the target stays. Keeping the first one found
 * instead could keep a root with a residual far above rounding, which
 * every state fed back from it then inherits.
 */
static void cand_add(const otg_dof_problem_t *pr, otg_step1_t *s1, const otg_prof_t *pf)
{
	const double T = pf->T;
	for (int i = 0; i < s1->ncand; i++) {
		if (fabs(s1->T[i] - T) <= 1e-11 * dmax(1.0, T)) {
			if (prof_miss(pr, pf) < prof_miss(pr, &s1->prof[i])) {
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

/* Velocity and acceleration limits over the phases after the brake. */
bool otg_prof_valid(const otg_prof_t *pf, uint8_t first, const otg_lim_t *l)
{
	const double tolv = vel_tol(l), tola = 2e-13 * (l->amax - l->amin);
	double p = pf->p0, v = pf->v0, a = pf->a0;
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
		}
		const double vs = v;
		integ_phase(t, J, &p, &v, &a);
		if (i >= first) {
			/* a start beyond the velocity limit may still be there
			 * at the end of the first phase (moving inwards) */
			const double vhi = i == first ? dmax(l->vmax, vs) : l->vmax;
			const double vlo = i == first ? dmin(l->vmin, vs) : l->vmin;
			if (v > vhi + tolv || v < vlo - tolv)
				return false;
			if (a > l->amax + tola || a < l->amin - tola)
				return false;
		}
	}
	return true;
}

typedef struct arc3 {
	double t[5], j[5];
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

static double f_arc3(const fctx_t *c, double x, bool *ok)
{
	arc3_t r;
	if (!arc3_make(c, x, &r)) {
		*ok = false;
		return 0.0;
	}
	double p = 0.0, v = c->pr->vb, a = c->pr->ab;
	for (int k = 0; k < 5; k++)
		integ(r.t[k], r.j[k], &p, &v, &a);
	return p - c->arg;
}

/* End state of phases t[0..n) with jerks jj from (v, a), and its distance
 * from (dp, vt, at) in units of position over the duration T. */
static double arc_resid(const otg_dof_problem_t *pr, const double *t, const double *jj, int n, double r[3])
{
	double p = 0.0, v = pr->vb, a = pr->ab, T = 0.0;
	for (int k = 0; k < n; k++) {
		integ(t[k], jj[k], &p, &v, &a);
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
static void arc3_newton(const otg_dof_problem_t *pr, arc3_t *r)
{
	double res[3];
	double e = arc_resid(pr, r->t, r->j, 5, res);
	if (e <= 4e-15 * (fabs(pr->pt) + fabs(pr->pb)))
		return;
	for (int it = 0; it < ARC_NEWTON_ITERS; it++) {
		if (!(r->t[0] > 0.0 && r->t[2] > 0.0 && r->t[4] > 0.0))
			return;
		double m[3][3];
		double v = pr->vb, a = pr->ab, p = 0.0, tau = 0.0;
		double ve[5], ae[5];
		for (int k = 0; k < 5; k++) {
			integ(r->t[k], r->j[k], &p, &v, &a);
			ve[k] = v;
			ae[k] = a;
		}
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

/* One variant of the 3-arc root x (c: snapped peak or not) checked and,
 * if valid and on target, added to s1. */
static bool arc3_accept(const fctx_t *c, double x, otg_step1_t *s1)
{
	arc3_t r;
	bool ok = true;
	const double f = f_arc3(c, x, &ok);
	if (!ok || !arc3_make(c, x, &r))
		return false;
	if (fabs(f) > 1e-9 * (fabs(c->arg) + c->pr->lim.vmax * (r.t[0] + r.t[1] + r.t[2] + r.t[3] + r.t[4])) + 10.0 * dist_tol(c->pr))
		return false;
	/* plateau-free profiles polished in their arc times (plateaus sit at
	 * a limit their arcs must keep); the unpolished one if that fails */
	arc3_t rn = r;
	const bool polish = r.t[1] == 0.0 && r.t[3] == 0.0;
	if (polish)
		arc3_newton(c->pr, &rn);
	for (int pass = polish ? 0 : 1; pass < 2; pass++) {
		const arc3_t *rp = pass == 0 ? &rn : &r;
		otg_prof_t pf;
		prof_start(c->pr, &pf);
		const uint8_t first = pf.n;
		for (int k = 0; k < 5; k++)
			prof_add(&pf, rp->t[k], rp->j[k]);
		if (otg_prof_valid(&pf, first, &c->pr->lim) && prof_reaches(c->pr, &pf, first)) {
			cand_add(c->pr, s1, &pf);
			return true;
		}
	}
	return false;
}

static void arc3_try(const fctx_t *c0, double x, otg_step1_t *s1)
{
	/* a peak of sqrt(rounding) is a ramp: prefer the snapped variant
	 * when it meets the target as well (c.vm1 != 0 asks for it); else,
	 * or when the snapped profile misses the target by more than the
	 * acceptance (a genuine first arc of 1e-8 s whose dip the snap
	 * drops: a fed-back state one period before the end), the root as
	 * it is */
	fctx_t cs = *c0;
	cs.vm1 = 1.0;
	bool ok = true;
	const double f = f_arc3(&cs, x, &ok);
	if (ok && fabs(f) <= c0->ftol * 1e3 && arc3_accept(&cs, x, s1))
		return;
	(void)arc3_accept(c0, x, s1);
}

static int ins_sorted(double *x, int n, double v, double lo, double hi)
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
		n = ins_sorted(x, n, b[k], lo, hi);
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

typedef bool (*root_cb)(const fctx_t *c, double x, void *user);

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
			*root = fm == 0.0 ? m : root_bracket(f, c, a, fa, m, fm);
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
static bool scan_roots(vp_fn f, const fctx_t *c, const double *xs, int n, root_cb cb, void *user)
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
			if (cb(c, root_polish(f, c, xs[best], fv[best], lo, hi), user))
				return true;
			continue;
		}
		if (i > 0 && okv[i] && okv[i - 1] && !hit[i - 1] && (fv[i] > 0.0) != (fv[i - 1] > 0.0)) {
			if (cb(c, root_bracket(f, c, xs[i - 1], fv[i - 1], xs[i], fv[i]), user))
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
		if (cb(c, root_bracket(f, c, xs[lo], fv[lo], xm, fm), user))
			return true;
		if (cb(c, root_bracket(f, c, xm, fm, xs[hi], fv[hi]), user))
			return true;
	}
	return false;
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
			const fctx_t c = {pr, dp, fam, br, dist_tol(pr), 0.0, 0.0, false, true};
			scan_roots(f_arc3, &c, xs, n, arc3_cb, s1);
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
	if (pr->vb <= l->vmax && pr->vb >= l->vmin) {
		const double tolv = 1e-6 * (l->vmax - l->vmin);
		double p = 0.0, v = pr->vb, a = pr->ab;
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
			integ(r.t[k], J, &p, &v, &a);
			if (v > l->vmax + tolv || v < l->vmin - tolv)
				return;
		}
	}
	bool ok = true;
	const double f = f_arc3(&c, x, &ok);
	if (ok)
		x = root_polish(f_arc3, &c, x, f, lo, hi);
	arc3_try(&c, x, s1);
}

/* Is the quartic q at x within 1e-6 of the size of the terms its
 * coefficients were summed from (m[k] for q[k]): a root of a residual
 * that the quartic's rounding may have moved off [lo, hi]? */
static bool poly_near_zero(const double *q, const double *m, double x)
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

static bool arc3_closed(const otg_dof_problem_t *pr, double dp, int dirs, otg_step1_t *s1)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax;
	const double ftol = dist_tol(pr);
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
		const bool fam_n = X0 + s2lo <= amx2 + xs && X0 + s2hi >= -xs;
		const bool fam_p1 = X0 + s2hi >= amx2 - xs;
		const bool fam_p2 = X0 + amin * amin <= amx2 + xs;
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
		{
			if (!fam_n) {
				/* no such profile */
			} else if (poly_degenerate(qn, mn, 5)) {
				good = false;
			} else {
				const double lo = amin, hi = at, sl = ARC3_ROOT_SLACK * (hi - lo);
				n = otg_poly_roots_fast(qn, 4, lo - sl, hi + sl, r);
				for (int k = 0; k < n; k++) {
					const double a2 = r[k];
					const double A = A0 + a2 * (A1 - 6.0 * a2 * a2), B = B0 + 6.0 * a2 * a2;
					const double X = X0 + a2 * a2;
					if (X < -1e-12 * (X0 + a2 * a2 + as * as))
						continue;
					if (fabs(B) * sqrt(dmax(X, 0.0)) <= 1e-9 * (fabs(A) + fabs(B) * as)) {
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
		if (fam_p1) {
			const double ja = j * amax;
			const double lo = amin, hi = at, sl = ARC3_ROOT_SLACK * (hi - lo);
			n = otg_poly_roots_fast(qp, 4, lo - sl, hi + sl, r);
			for (int k = 0; k < n; k++) {
				const double a2 = r[k];
				const double tp1 = (0.5 * (a02 - at2) + a2 * a2 - amax * amax + j * (vt - v0)) / ja;
				if (tp1 < -1e-12 * (fabs(vt) + fabs(v0) + as * as / j) / amax)
					continue;
				arc3_root(pr, dp, ftol, fam0, 0, a2, lo, hi, s1);
			}
		}
		/* plateau at amin: quartic in a1, tp2 >= 0 */
		if (fam_p2) {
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
			for (int k = 0; k < n; k++) {
				const double a1 = r[k];
				const double tp2 = (0.5 * (a02 - at2) - a1 * a1 + amin * amin + j * (vt - v0)) / ja;
				if (tp2 < -1e-12 * (fabs(vt) + fabs(v0) + as * as / j) / -amin)
					continue;
				arc3_root(pr, dp, ftol, fam0 | 1, a1 < 0.0 ? 1 : 0, tp2, 0.0, xhi, s1);
			}
		}
		/* both plateaus: quadratic in tp2 >= 0 */
		{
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
			for (int k = 0; k < n; k++) {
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
static int rest_direction(const otg_dof_problem_t *pr)
{
	if (pr->velocity || pr->vt != 0.0 || pr->at != 0.0 || pr->nbrake > 0)
		return 3;
	pulse_t pl;
	if (!pulse_make(pr->ab, 0.0, -pr->vb, &pr->lim, &pl))
		return 3;
	const double ds = pulse_disp(&pl, pr->vb, pr->ab);
	const double d = pr->pt - pr->pb - ds;
	if (fabs(d) <= 1e-6 * (fabs(ds) + fabs(pr->pt - pr->pb)) + 1e3 * dist_tol(pr))
		return 3;
	return d > 0.0 ? 1 : 2;
}

static int step1(const otg_dof_problem_t *pr, otg_step1_t *s1, bool all);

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
 * false: the general families decide.
 */
static bool rest_to_rest(const otg_dof_problem_t *pr, otg_step1_t *s1)
{
	const otg_lim_t *l = &pr->lim;
	const double d = pr->pt - pr->pb;
	if (pr->velocity || pr->nbrake > 0 || pr->vb != 0.0 || pr->ab != 0.0 || pr->vt != 0.0 || pr->at != 0.0 ||
	    l->amax != -l->amin || d == 0.0)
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
	prof_start(pr, &pf);
	const double js = sg * J;
	prof_add(&pf, tj, js);
	prof_add(&pf, ta, 0.0);
	prof_add(&pf, tj, -js);
	prof_add(&pf, tc, 0.0);
	prof_add(&pf, tj, -js);
	prof_add(&pf, ta, 0.0);
	prof_add(&pf, tj, js);
	if (!otg_prof_valid(&pf, 0, l) || !prof_reaches(pr, &pf, 0))
		return false;
	s1->ncand = 0;
	s1->nblock = 0;
	cand_add(pr, s1, &pf);
	return true;
}

int otg_dof_step1(const otg_dof_problem_t *pr, otg_step1_t *s1)
{
	return step1(pr, s1, false);
}

static int step1_all(const otg_dof_problem_t *pr, otg_step1_t *s1)
{
	return step1(pr, s1, true);
}

static int step1(const otg_dof_problem_t *pr, otg_step1_t *s1, bool all)
{
	if (!all && rest_to_rest(pr, s1))
		return 0;
	const otg_lim_t *l = &pr->lim;
	s1->ncand = 0;
	s1->nblock = 0;
	otg_prof_t pf;
	if (pr->velocity) {
		pulse_t pl[4];
		/* the state's velocity error: relative to v, and to the DOF's
		 * velocity scale (a fed-back state near rest keeps the error
		 * of the motion it came from) */
		const double dvtol = 1e-12 * (fabs(pr->vb) + fabs(pr->vt)) + 2e-14 * (l->vmax - l->vmin);
		const int np = pulse_all(pr->ab, pr->at, pr->vt - pr->vb, l, dvtol, pl);
		for (int k = 0; k < np; k++) {
			prof_start(pr, &pf);
			prof_pulse(&pf, &pl[k]);
			cand_add(pr, s1, &pf);
		}
	}
	const double dp = pr->pt - pr->pb;
	/* the rest of the motion is one jerk ramp to the target (a state fed
	 * back in the last period of a motion): taken as such when the
	 * velocity it needs matches to 1e-9, since the 3-arc families'
	 * arcs of -1e-11 s (the state's rounding) fail their tolerance */
	if (!pr->velocity && pr->at != pr->ab) {
		const double J = pr->at > pr->ab ? l->jmax : -l->jmax;
		const double dvr = (pr->at * pr->at - pr->ab * pr->ab) / (2.0 * J);
		if (fabs(pr->vb + dvr - pr->vt) <= 1e-9 * (fabs(pr->vb) + fabs(pr->vt) + fabs(dvr)) + vel_tol(l)) {
			prof_start(pr, &pf);
			const uint8_t first = pf.n;
			prof_add(&pf, (pr->at - pr->ab) / J, J);
			if (otg_prof_valid(&pf, first, l) && prof_reaches(pr, &pf, first))
				cand_add(pr, s1, &pf);
		}
	}
	/* the closed forms; the sampled scan where they are degenerate
	 * (-DOTG_STEP1_SAMPLED: the sampled scan alone, to cross-check the
	 * closed forms against it in development) */
	bool scanned = false;
	const int dirs = all ? 3 : rest_direction(pr);
#ifdef OTG_STEP1_SAMPLED
	if (!pr->velocity) {
#else
	if (!pr->velocity && !arc3_closed(pr, dp, dirs, s1)) {
#endif
		arc3_scan(pr, dp, s1);
		scanned = true;
	}
	/* cruise at a velocity limit */
	for (int k = 0; k < 2 && !pr->velocity; k++) {
		const double vl = k == 0 ? l->vmax : l->vmin;
		if (!pr->lim_ok[k] || !(dirs & (1 << k)))
			continue;
		double tc = (dp - pr->lim_D[k]) / vl;
		if (tc < -1e-12 * pr->lim_Tp[k])
			continue;
		tc = dmax(tc, 0.0);
		vpeval_t e;
		if (!eval_vp(pr, vl, &e))
			continue;
		if (build(pr, &e.p1, vl, tc, &e.p2, &pf) && (pr->velocity || prof_reaches(pr, &pf, pr->nbrake)))
			cand_add(pr, s1, &pf);
	}
	/* a direction that gave nothing (a state at the rounding level of
	 * the decision): the other one as well */
	if (s1->ncand == 0 && !pr->velocity && dirs != 3 && !scanned)
		return step1_all(pr, s1);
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

/* ---- step 2 ----------------------------------------------------------- */

/* family A: time-optimal pulses, cruise at vp for the rest of the time */
static double f_step2a(const fctx_t *c, double vp, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	const double tau = c->arg;
	vpeval_t e;
	if (!eval_vp(pr, vp, &e)) {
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
	if (!eval_vp(pr, vp, &e)) {
		*ok = false;
		return 0.0;
	}
	return tau - e.Tp;
}

static bool step2a_at(const otg_dof_problem_t *pr, double vp, double tau, otg_prof_t *out)
{
	vpeval_t e;
	if (!eval_vp(pr, vp, &e))
		return false;
	double tc = tau - e.Tp;
	if (tc < -1e-12 * dmax(1.0, tau))
		return false;
	tc = dmax(tc, 0.0);
	const double dp = pr->pt - pr->pb;
	const double err = e.D + vp * tc - dp;
	if (fabs(err) > 1e-9 * (fabs(dp) + fabs(e.D) + fabs(vp * tc)) + 10.0 * dist_tol(pr))
		return false;
	return build(pr, &e.p1, vp, tc, &e.p2, out) && prof_reaches(pr, out, pr->nbrake);
}

/* families B/C: one pulse time-optimal, the other stretched, no cruise */
static bool eval_bc(const otg_dof_problem_t *pr, double vp, double tau, int fam, pulse_t *p1,
		    pulse_t *p2)
{
	if (fam == 1) {
		if (!pulse_make(pr->ab, 0.0, vp - pr->vb, &pr->lim, p1))
			return false;
		const double rest = tau - pulse_time(p1);
		if (rest < 0.0)
			return false;
		return pulse_stretch(0.0, pr->at, pr->vt - vp, rest, &pr->lim, p2);
	}
	if (!pulse_make(0.0, pr->at, pr->vt - vp, &pr->lim, p2))
		return false;
	const double rest = tau - pulse_time(p2);
	if (rest < 0.0)
		return false;
	return pulse_stretch(pr->ab, 0.0, vp - pr->vb, rest, &pr->lim, p1);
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
	return pulse_disp(&p1, pr->vb, pr->ab) + pulse_disp(&p2, vp, 0.0) - (pr->pt - pr->pb);
}

static bool step2bc_at(const otg_dof_problem_t *pr, double vp, double arg, otg_prof_t *out)
{
	const double tau = fabs(arg);
	const int fam = arg >= 0.0 ? 1 : 2;
	pulse_t p1, p2;
	if (!eval_bc(pr, vp, tau, fam, &p1, &p2))
		return false;
	const double dp = pr->pt - pr->pb;
	const double d = pulse_disp(&p1, pr->vb, pr->ab) + pulse_disp(&p2, vp, 0.0);
	if (fabs(d - dp) > 1e-9 * (fabs(dp) + fabs(d)) + 10.0 * dist_tol(pr))
		return false;
	return build(pr, &p1, vp, 0.0, &p2, out) && prof_reaches(pr, out, pr->nbrake);
}

/*
 * Family A in closed form, piece by piece: between consecutive vp
 * breakpoints (brk_points()) both time-optimal pulses keep their shape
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
	if (!pulse_make(pr->ab, 0.0, vm - pr->vb, &pr->lim, &e.p1) ||
	    !pulse_make(0.0, pr->at, pr->vt - vm, &pr->lim, &e.p2))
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
		     bool *ev, double ftol, otg_prof_t *out, bool *hit)
{
	if (ev[i])
		return;
	ev[i] = true;
	const int k = b[i] == pr->lim.vmax ? 0 : (b[i] == pr->lim.vmin ? 1 : -1);
	if (k >= 0) { /* from otg_dof_brake() */
		okb[i] = pr->lim_ok[k];
		fb[i] = okb[i] ? pr->lim_D[k] + b[i] * (tau - pr->lim_Tp[k]) - (pr->pt - pr->pb) : 0.0;
	} else {
		vpeval_t e;
		okb[i] = eval_vp(pr, b[i], &e);
		fb[i] = okb[i] ? e.D + b[i] * (tau - e.Tp) - (pr->pt - pr->pb) : 0.0;
	}
	if (okb[i] && fabs(fb[i]) <= ftol && step2a_at(pr, b[i], tau, out))
		*hit = true;
}

/* The roots of piece (b[i-1], b[i]) that build a profile. */
static bool s2a_solve(const otg_dof_problem_t *pr, double tau, const fctx_t *c, double lo, double hi,
		      double flo, double fhi, otg_prof_t *out)
{
	const double dp = pr->pt - pr->pb;
	double vps[6];
	bool exact;
	const int n = s2a_piece(pr, tau, lo, hi, flo, fhi, vps, &exact);
	if (exact) /* bracketed on f itself: converged to the bracket's width */
		return step2a_at(pr, vps[0], tau, out);
	for (int k = 0; k < n; k++) {
		bool ok = true;
		const double f = f_step2a(c, vps[k], &ok);
		/* a root of the squared polynomial with the other peak's sign
		 * (not one of f), or one lost to its rounding */
		const double fs = fabs(dp) + (fabs(pr->vb) + fabs(pr->vt) + fabs(vps[k])) * tau;
		if (!ok || !(fabs(f) <= 1e-6 * fs))
			continue;
		const double v = root_polish(f_step2a, c, vps[k], f, lo, hi);
		if (step2a_at(pr, v, tau, out))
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
static bool step2a_closed(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	double fb[NBRK];
	bool okb[NBRK], ev[NBRK] = {false};
	const double *b = pr->brk;
	const int nb = pr->nbrk;
	const fctx_t c = {pr, tau, 0, 0, dist_tol(pr), 0.0, 0.0, false, false};
	bool hit = false;
	int tried = -1;
	if (nb >= 2) {
		int lo = 0, hi = nb - 1;
		s2a_eval(pr, tau, b, lo, fb, okb, ev, c.ftol, out, &hit);
		s2a_eval(pr, tau, b, hi, fb, okb, ev, c.ftol, out, &hit);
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
				s2a_eval(pr, tau, b, mid, fb, okb, ev, c.ftol, out, &hit);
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
				if (s2a_solve(pr, tau, &c, b[lo], b[hi], fb[lo], fb[hi], out))
					return true;
			}
		}
	}
	for (int i = 0; i < nb; i++) {
		s2a_eval(pr, tau, b, i, fb, okb, ev, c.ftol, out, &hit);
		if (hit)
			return true;
	}
	bool change = false;
	for (int i = 1; i < nb; i++) {
		if (!okb[i - 1] || !okb[i] || (fb[i - 1] > 0.0) == (fb[i] > 0.0))
			continue;
		change = true;
		if (i != tried && s2a_solve(pr, tau, &c, b[i - 1], b[i], fb[i - 1], fb[i], out))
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
		if (s2a_solve(pr, tau, &c, b[i - 1], b[i], fb[i - 1], fb[i], out))
			return true;
	}
	return false;
}

static bool step2_family(const otg_dof_problem_t *pr, double tau, int fam, otg_prof_t *out)
{
	double xs[NPTS];
	const int n = sample_points(pr, xs);
	const vp_fn f = fam == 0 ? f_step2a : f_step2bc;
	const double arg = fam == 2 ? -tau : tau;
	const fctx_t c = {pr, arg, fam, 0, dist_tol(pr), 0.0, 0.0, false, false};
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
			ok = eval_vp(pr, x, &e);
			if (ok) {
				fx = e.D + x * (tau - e.Tp) - (pr->pt - pr->pb);
				ok = tau - e.Tp >= 0.0;
			}
		} else {
			fx = f(&c, x, &ok);
		}
		if (ok && fabs(fx) <= c.ftol) {
			/* x itself if the polished root does not build */
			const double lo = i > 0 ? xs[i - 1] : x, hi = i + 1 < n ? xs[i + 1] : x;
			const double xp = root_polish(f, &c, x, fx, lo, hi);
			if (xp != x && (fam == 0 ? step2a_at(pr, xp, tau, out) : step2bc_at(pr, xp, arg, out)))
				return true;
			if (fam == 0 ? step2a_at(pr, x, tau, out) : step2bc_at(pr, x, arg, out))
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
				const double e = root_bracket(f_slack, &ct, lo, sl, hi, sh);
				bool oke = true;
				double fe = f(&c, e, &oke);
				bool okf = true;
				double ff = f(&c, lo, &okf);
				if (oke && fabs(fe) <= c.ftol && step2a_at(pr, e, tau, out))
					return true;
				if (oke && okf && (fe > 0.0) != (ff > 0.0)) {
					const double r = root_bracket(f, &c, lo, ff, e, fe);
					if (step2a_at(pr, r, tau, out))
						return true;
				}
			}
		} else if (ok && okprev && (fx > 0.0) != (fprev > 0.0) && fx != 0.0 && fprev != 0.0) {
			const double r = root_bracket(f, &c, xprev, fprev, x, fx);
			if (fam == 0 ? step2a_at(pr, r, tau, out) : step2bc_at(pr, r, arg, out))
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
	if (!pulse_make(c->am, pr->at, pr->vt - (c->vm1 + c->am * tm), &pr->lim, &p2)) {
		*ok = false;
		return 0.0;
	}
	return tm + pulse_time(&p2) - c->arg;
}

static bool junction_make(const otg_dof_problem_t *pr, double am, int var, double tau, double vm1,
			  junction_t *r)
{
	if (!pulse_variant(pr->ab, am, vm1 - pr->vb, &pr->lim, var >> 1, var & 1, 0.0, &r->p1))
		return false;
	const double rest = tau - pulse_time(&r->p1);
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
		tm = root_bracket(f_junc_time, &c, 0.0, k0, rest, k1);
	else
		return false;
	bool okk = true;
	if (fabs(f_junc_time(&c, tm, &okk)) > 1e-12 * dmax(1.0, tau) || !okk)
		return false;
	r->tm = tm;
	r->vm2 = vm1 + am * tm;
	return pulse_make(am, pr->at, pr->vt - r->vm2, &pr->lim, &r->p2);
}

static double f_junction(const fctx_t *c, double vm1, bool *ok)
{
	const otg_dof_problem_t *pr = c->pr;
	junction_t r;
	if (!junction_make(pr, c->am, c->branch, c->arg, vm1, &r)) {
		*ok = false;
		return 0.0;
	}
	const double d = pulse_disp(&r.p1, pr->vb, pr->ab) + r.tm * (vm1 + 0.5 * c->am * r.tm) +
			 pulse_disp(&r.p2, r.vm2, c->am);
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
	if (!ok || fabs(f) > 1e-9 * (fabs(pr->pt - pr->pb) + fabs(vm1) * c->arg) + 10.0 * dist_tol(pr))
		return false;
	prof_start(pr, out);
	const uint8_t first = out->n;
	prof_pulse(out, &r.p1);
	prof_add(out, r.tm, 0.0);
	prof_pulse(out, &r.p2);
	return otg_prof_valid(out, first, &pr->lim) && prof_reaches(pr, out, first);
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
		integ(t[k], jj[k], &p, &v, &a);
	return p - (c->pr->pt - c->pr->pb);
}

/* Accepts a step-2 arc-family root with residual f: writes the phases
 * into *out and checks the limits and the target. */
static bool arcs_accept(const fctx_t *c, double f, const double *t, const double *jj, int n,
			otg_prof_t *out)
{
	const otg_dof_problem_t *pr = c->pr;
	if (fabs(f) > 1e-9 * (fabs(pr->pt - pr->pb) + pr->lim.vmax * c->arg) + 10.0 * dist_tol(pr))
		return false;
	prof_start(pr, out);
	const uint8_t first = out->n;
	for (int k = 0; k < n; k++)
		prof_add(out, t[k], jj[k]);
	return otg_prof_valid(out, first, &pr->lim) && prof_reaches(pr, out, first);
}

static double f_arcp(const fctx_t *c, double x, bool *ok)
{
	double t[5], jj[5];
	if (!arcp_make(c, x, t, jj)) {
		*ok = false;
		return 0.0;
	}
	return arcs_residual(c, t, jj, 5);
}

static bool arcp_cb(const fctx_t *c, double x, void *user)
{
	double t[5], jj[5];
	bool ok = true;
	const double f = f_arcp(c, x, &ok);
	if (!ok || !arcp_make(c, x, t, jj))
		return false;
	return arcs_accept(c, f, t, jj, 5, ((junc_user_t *)user)->out);
}

/* Samples of an acceleration parameter: uniform over the limits and dense
 * around a0, at and 0. */
static int acc_samples(const otg_dof_problem_t *pr, double *xs)
{
	const otg_lim_t *l = &pr->lim;
	int n = 0;
	for (int k = 0; k < NJX; k++)
		n = ins_sorted(xs, n, l->amin + (l->amax - l->amin) * (double)k / (double)(NJX - 1), l->amin, l->amax);
	const double rg = 0.1 * (l->amax - l->amin);
	const double lo = dmin(dmin(pr->ab, pr->at), 0.0) - rg, hi = dmax(dmax(pr->ab, pr->at), 0.0) + rg;
	for (int k = 0; k <= 30; k++)
		n = ins_sorted(xs, n, lo + (hi - lo) * (double)k / 30.0, l->amin, l->amax);
	return n;
}

static bool step2_arcp(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	double xs[SCAN_MAX];
	const int n = acc_samples(pr, xs);
	junc_user_t u = {out};
	for (int fam = 0; fam < 4; fam++) {
		const fctx_t c = {pr, tau, fam, 0, dist_tol(pr), 0.0, 0.0, true, false};
		if (scan_roots(f_arcp, &c, xs, n, arcp_cb, &u))
			return true;
	}
	return false;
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
	double p, v, a, j;
	otg_prof_at(pf, pf->T, &p, &v, &a, &j);
	return fabs(p - pr->pt) + (fabs(v - pr->vt) + fabs(a - pr->at)) * pf->T;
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
			n = ins_sorted(xs, n, l->amin + (l->amax - l->amin) * (double)k / (double)(NJX - 1), l->amin,
				       l->amax);
		/* denser where the junction usually is: around a0, at, 0 */
		const double rg = 0.1 * (l->amax - l->amin);
		const double lo = dmin(dmin(pr->ab, pr->at), 0.0) - rg, hi = dmax(dmax(pr->ab, pr->at), 0.0) + rg;
		for (int k = 0; k <= 30; k++)
			n = ins_sorted(xs, n, lo + (hi - lo) * (double)k / 30.0, l->amin, l->amax);
		const double d = 2.0 * cc * cc - K;
		if (d >= 0.0) {
			const double e[2] = {cc - sqrt(d), cc + sqrt(d)};
			for (int q = 0; q < 2; q++)
				for (int k = -2; k <= 2; k++) {
					const double m = e[q] + (double)k * 1e-3 * (l->amax - l->amin);
					n = ins_sorted(xs, n, sg * m, l->amin, l->amax);
				}
		}
		const fctx_t c = {pr, tau, fam, 0, dist_tol(pr), 0.0, 0.0, true, false};
		if (scan_roots(f_arc4, &c, xs, n, arc4_cb, &u))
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
			const fctx_t c = {pr, tau, 0, var, dist_tol(pr), ams[m], 0.0, true, false};
			if (scan_roots(f_junction, &c, xs, NJX, junction_cb, &u))
				return true;
		}
	}
	return false;
}

/*
 * Step 2 from rest to rest with the acceleration limit the same both ways
 * (see rest_to_rest()): the cruise velocity vp of family A in closed form.
 * Pulses to vp and back of duration Tp and displacement vp Tp / 2 each:
 * d = vp (tau - Tp(vp)), with Tp = vp / A + A / J where vp >= A^2 / J (a
 * quadratic in vp; its smaller root), else Tp = 2 sqrt(vp / J) (with
 * x = sqrt(vp), the cubic 2 x^3 / sqrt(J) - tau x^2 + d = 0; its root below
 * A / sqrt(J) whose cruise is >= 0). Checked by step2a_at() like every
 * family-A root; false: the general families.
 */
static bool rest_to_rest_step2(const otg_dof_problem_t *pr, double tau, otg_prof_t *out)
{
	const otg_lim_t *l = &pr->lim;
	const double d = pr->pt - pr->pb;
	if (pr->velocity || pr->nbrake > 0 || pr->vb != 0.0 || pr->ab != 0.0 || pr->vt != 0.0 || pr->at != 0.0 ||
	    l->amax != -l->amin || d == 0.0)
		return false;
	const double sg = d > 0.0 ? 1.0 : -1.0, D = fabs(d);
	const double A = l->amax, J = l->jmax, va = A * A / J;
	const double b = tau - A / J, disc = b * b - 4.0 * D / A;
	if (disc >= 0.0 && b > 0.0) {
		const double vp = 2.0 * D / (b + sqrt(disc)); /* the smaller root, A (b - sqrt) / 2 */
		if (vp >= va && step2a_at(pr, sg * vp, tau, out))
			return true;
	}
	const double sj = sqrt(J), c[4] = {D, 0.0, -tau, 2.0 / sj};
	double r[4];
	const int n = otg_poly_roots_fast(c, 3, 0.0, A / sj * (1.0 + 1e-9), r);
	for (int k = 0; k < n; k++) {
		const double vp = r[k] * r[k];
		if (tau - 4.0 * r[k] / sj >= -1e-12 * tau && step2a_at(pr, sg * vp, tau, out))
			return true;
	}
	return false;
}

int otg_dof_step2(const otg_dof_problem_t *pr, double T, otg_prof_t *out)
{
	double tb = 0.0;
	for (uint8_t i = 0; i < pr->nbrake; i++)
		tb += pr->tb[i];
	const double tau = T - tb;
	if (!(tau >= 0.0))
		return PRIMO_EINTERNAL;
	if (pr->velocity) {
		pulse_t pl;
		if (!pulse_stretch(pr->ab, pr->at, pr->vt - pr->vb, tau, &pr->lim, &pl))
			return PRIMO_EINTERNAL;
		prof_start(pr, out);
		prof_pulse(out, &pl);
		return 0;
	}
	const double tol = 1e-9 * dmax(1.0, T);
	const double good = step2_good(pr, tau);
	if (rest_to_rest_step2(pr, tau, out) && fabs(out->T - T) <= tol && step2_miss(pr, out) <= good)
		return 0;
	otg_prof_t best;
	double best_miss = HUGE_VAL;
	for (int fam = 0; fam < 6; fam++) {
		bool ok;
		if (fam == 0)
			ok = step2a_closed(pr, tau, out) || step2_family(pr, tau, 0, out);
		else if (fam < 3)
			ok = step2_family(pr, tau, fam, out);
		else if (fam == 3)
			ok = step2_arcp(pr, tau, out);
		else if (fam == 4)
			ok = step2_arc4(pr, tau, out);
		else
			ok = step2_junction(pr, tau, out);
		/* a family may only answer with the asked duration; one that
		 * misses the target by more than rounding (within the loose
		 * acceptance of prof_reaches()) is kept while the later
		 * families are asked for a better one (see arc4_cb()) */
		if (ok && fabs(out->T - T) <= tol) {
			const double miss = step2_miss(pr, out);
			if (miss <= good)
				return 0;
			if (miss < best_miss) {
				best = *out;
				best_miss = miss;
			}
		}
	}
	if (best_miss < HUGE_VAL) {
		*out = best;
		return 0;
	}
	return PRIMO_EINTERNAL;
}
