/*
 * otg.c — the public OTG API: input checking, multi-DOF synchronization,
 * trajectory output and evaluation, the cycle API.
 */
#include "otg/otg.h"

#include <math.h>

#include "otg_dof.h"

/* Working storage of one calculation (lives on the caller's stack). */
typedef struct otg_work {
	otg_dof_problem_t pr[OTG_MAX_DOF];
	otg_step1_t s1[OTG_MAX_DOF];
	otg_prof_t prof[OTG_MAX_DOF];
	/* DOF i's profile: a step-1 candidate (s1[i].prof[c]) or prof[i] (a
	 * step-2 or phase-synchronized one); no copies of the candidates */
	const otg_prof_t *pp[OTG_MAX_DOF];
	/* DOFs whose output calculate() wrote in the input's units already
	 * (traj_out()), and those of them that held a value not finite */
	uint32_t made, nonfin;
} otg_work_t;

void otg_input_init(otg_input_t *in, uint8_t ndof)
{
	in->ndof = ndof;
	in->iface = OTG_IFACE_POSITION;
	in->sync = OTG_SYNC_TIME;
	in->has_vmin = false;
	in->has_amin = false;
	in->min_duration_s = 0.0;
	for (int i = 0; i < OTG_MAX_DOF; i++) {
		in->selected[i] = true;
		in->p0[i] = in->v0[i] = in->a0[i] = 0.0;
		in->pt[i] = in->vt[i] = in->at[i] = 0.0;
		in->vmax[i] = in->amax[i] = in->jmax[i] = 0.0;
		in->vmin[i] = in->amin[i] = 0.0;
	}
}

static bool fin(double x)
{
	return isfinite(x) != 0;
}

static double dmax_(double a, double b)
{
	return a > b ? a : b;
}

/* fmax(1.0, x) without the library call: 1.0 for a NaN x too */
static double max1(double x)
{
	return x > 1.0 ? x : 1.0;
}

static int imax_(int a, int b)
{
	return a > b ? a : b;
}

static int imin_(int a, int b)
{
	return a < b ? a : b;
}

static void dof_limits(const otg_input_t *in, int i, otg_lim_t *l)
{
	l->vmax = in->vmax[i];
	l->amax = in->amax[i];
	l->jmax = in->jmax[i];
	l->vmin = in->has_vmin ? in->vmin[i] : -in->vmax[i];
	l->amin = in->has_amin ? in->amin[i] : -in->amax[i];
}

static int check_dof(const otg_input_t *in, int i)
{
	const bool pos = in->iface == OTG_IFACE_POSITION;
	/* x - x: 0 for a finite x, NaN otherwise (see dof_finite()) */
	double z = (in->p0[i] - in->p0[i]) + (in->v0[i] - in->v0[i]) + (in->a0[i] - in->a0[i]);
	if (!in->selected[i])
		return z == 0.0 ? 0 : PRIMO_ENONFINITE;
	z += (in->vt[i] - in->vt[i]) + (in->at[i] - in->at[i]) + (in->vmax[i] - in->vmax[i]) +
	     (in->amax[i] - in->amax[i]) + (in->jmax[i] - in->jmax[i]);
	if (pos)
		z += in->pt[i] - in->pt[i];
	if (in->has_vmin)
		z += in->vmin[i] - in->vmin[i];
	if (in->has_amin)
		z += in->amin[i] - in->amin[i];
	if (z != 0.0)
		return PRIMO_ENONFINITE;
	/* dof_limits()' vmin, amin: -vmax, -amax (< 0 where vmax, amax > 0)
	 * or the given ones */
	if (!(in->vmax[i] > 0.0) || !(in->amax[i] > 0.0) || !(in->jmax[i] > 0.0) ||
	    (in->has_vmin && !(in->vmin[i] < 0.0)) || (in->has_amin && !(in->amin[i] < 0.0)))
		return PRIMO_ELIMITS;
	return 0;
}

/* The feasibility of a selected DOF's target (vt, at) within its limits
 * l, on the scaled input (see scale_input()): its squares stay
 * representable there. pos: the position interface. */
static int check_target(const otg_lim_t *l, double vt, double at, bool pos)
{
	if (at > l->amax || at < l->amin)
		return PRIMO_EINFEASIBLE;
	if (pos) {
		if (vt > l->vmax || vt < l->vmin)
			return PRIMO_EINFEASIBLE;
		/* arriving with at < 0 means the velocity was higher just before */
		if (at < 0.0 && vt + at * at / (2.0 * l->jmax) > l->vmax * (1.0 + 1e-12))
			return PRIMO_EINFEASIBLE;
		if (at > 0.0 && vt - at * at / (2.0 * l->jmax) < l->vmin * (1.0 + 1e-12))
			return PRIMO_EINFEASIBLE;
	}
	return 0;
}

static void traj_hold(double p, double v, double a, otg_dof_traj_t *d);

/* ---- scaling ---------------------------------------------------------- */

/*
 * The problem is invariant under a change of the units of time (common to
 * all DOFs) and of each DOF's position. The OTG solves it in units of
 * powers of two (exact: no rounding is added) in which each DOF's jerk
 * limit is in [1, 2) and the time unit is the natural one of the slowest
 * DOF: the shorter of its jerk time amax / jmax and the time its motion
 * needs at that jerk. Limits beyond any reach of the motion (more than
 * 2^20 times what it can use) are lowered to that bound there (a profile
 * within the lower limit keeps the original one, and none reaches it).
 * What still lies beyond 2^+-OTG_RANGE_EXP there (the limits and the state
 * span too many orders of magnitude for double precision) is refused with
 * PRIMO_ERANGE.
 */
/* in_range(), lim_in_range(): 2^OTG_RANGE_EXP = 0x1p64 as a literal */
#if OTG_RANGE_EXP != 64
#error "in_range() and lim_in_range() use 0x1p64 for 2^OTG_RANGE_EXP"
#endif

typedef struct otg_scale {
	int t;                 /* time unit 2^t s */
	int l[OTG_MAX_DOF];    /* DOF i's position unit 2^l[i] */
	double off[OTG_MAX_DOF]; /* DOF i's position origin (0, or p0 where
	                            the positions are beyond 2^64 there) */
	/* the common case of a selected DOF i: its time, position, velocity,
	 * acceleration and jerk units within 2^+-960 and off[i] 0, where its
	 * output is the scaled one times the powers of two fp[i] = 2^l[i]
	 * (0 otherwise) and ft = 2^t, itf = 2^-t (see out_factors()) */
	double ft, itf;
	double fp[OTG_MAX_DOF];
} otg_scale_t;

/* ilogb(x) (x finite), from the IEEE 754 bits where x is normal: no
 * library call on the common path. */
static int exp2_of(double x)
{
	union {
		double x;
		uint64_t b;
	} u;
	u.x = x;
	const int be = (int)((u.b >> 52) & 0x7ffu);
	if (be != 0 && be != 0x7ff)
		return be - 1023;
	return x != 0.0 ? ilogb(x) : INT32_MIN / 4;
}

/* log2 of DOF i's natural time (rounded), from its limits l and motion;
 * ej = exp2_of(l->jmax). */
static int dof_time_exp(const otg_input_t *in, int i, const otg_lim_t *l, int ej)
{
	const int etj = exp2_of(dmax_(l->amax, -l->amin)) - ej;
	int em = INT32_MIN / 4;
	const double v0 = in->v0[i], vt = in->vt[i], a0 = in->a0[i], at = in->at[i];
	if (v0 != 0.0)
		em = imax_(em, (exp2_of(v0) - ej) / 2);
	if (a0 != 0.0)
		em = imax_(em, exp2_of(a0) - ej);
	if (vt != 0.0)
		em = imax_(em, (exp2_of(vt) - ej) / 2);
	if (at != 0.0)
		em = imax_(em, exp2_of(at) - ej);
	if (in->iface == OTG_IFACE_POSITION && in->pt[i] != in->p0[i]) {
		const double d = in->pt[i] - in->p0[i];
		/* pt - p0 may overflow: the larger exponent then */
		const int ed = fin(d) ? exp2_of(d) : imax_(exp2_of(in->pt[i]), exp2_of(in->p0[i])) + 1;
		em = imax_(em, (ed - ej) / 3);
	}
	return em == INT32_MIN / 4 ? etj : imin_(etj, em);
}

/* 2^e for a normal e (-1022..1023), built from its IEEE 754 bits. */
static double pow2(int e)
{
	union {
		uint64_t b;
		double x;
	} u;
	u.b = (uint64_t)(e + 1023) << 52;
	return u.x;
}

static bool exp_ok(int e)
{
	return e >= -960 && e <= 960;
}

static bool in_range(double x)
{
	const double ax = fabs(x);
	return ax <= 0x1p64;
}

static bool lim_in_range(double x)
{
	const double ax = fabs(x);
	return ax >= 0x1p-64 && ax <= 0x1p64;
}

/* x * 2^e: a multiplication by f = 2^e where e is within 2^+-960 (exact
 * but for results below 2^-1022, rounded as ldexp() rounds them, and
 * overflows, which traj_sanitize() catches), else ldexp(). */
static double scale2(double x, int e, double f)
{
	return exp_ok(e) ? x * f : ldexp(x, e);
}

/* Lowers a limit (> 0) far beyond the reach bound b to 2^20 b. */
static double lim_clamp(double x, double b)
{
	const double c = dmax_(b, 1.0) * 0x1p20;
	return x > c ? c : x;
}

/*
 * The scaled input of a checked one (check_dof() passed for every DOF).
 * Returns 0, or PRIMO_ERANGE (DOF in *dof) or PRIMO_EINFEASIBLE from
 * check_target() on the scaled values.
 */
static int scale_input(const otg_input_t *in, otg_input_t *sc, otg_scale_t *xf, int *dof)
{
	*dof = -1;
	/* the scalars; the selection and the DOFs' values below (a copy of
	 * the whole input would cost more than the 1-DOF problem's scaling) */
	sc->ndof = in->ndof;
	sc->iface = in->iface;
	sc->sync = in->sync;
	int err = 0;
	int et = INT32_MIN / 4;
	/* each selected DOF's limits and exp2_of(jmax), for both passes */
	otg_lim_t lims[OTG_MAX_DOF];
	int ejs[OTG_MAX_DOF];
	for (int i = 0; i < in->ndof; i++)
		if (in->selected[i]) {
			dof_limits(in, i, &lims[i]);
			ejs[i] = exp2_of(lims[i].jmax);
			et = imax_(et, dof_time_exp(in, i, &lims[i], ejs[i]));
		}
	if (et == INT32_MIN / 4)
		et = 0;
	xf->t = et;
	sc->min_duration_s = scale2(in->min_duration_s, -et, exp_ok(-et) ? pow2(-et) : 0.0);
	sc->has_vmin = true;
	sc->has_amin = true;
	const bool pos = in->iface == OTG_IFACE_POSITION;
	for (int i = 0; i < in->ndof; i++) {
		xf->l[i] = 0;
		xf->off[i] = 0.0;
		xf->fp[i] = 0.0;
		sc->selected[i] = in->selected[i];
		if (!in->selected[i]) {
			/* kept as given (hold_still(), traj_hold() read them) */
			sc->p0[i] = in->p0[i];
			sc->v0[i] = in->v0[i];
			sc->a0[i] = in->a0[i];
			sc->pt[i] = in->pt[i];
			sc->vt[i] = in->vt[i];
			sc->at[i] = in->at[i];
			sc->vmax[i] = in->vmax[i];
			sc->amax[i] = in->amax[i];
			sc->jmax[i] = in->jmax[i];
			sc->vmin[i] = in->vmin[i];
			sc->amin[i] = in->amin[i];
			continue;
		}
		const otg_lim_t *l = &lims[i];
		const int el = ejs[i] + 3 * et;
		xf->l[i] = el;
		const int ev = et - el, ea = 2 * et - el, ej = 3 * et - el;
		double p0, pt, v0, vt, a0, at, j, vmax, vmin, amax, amin;
		const bool mul = exp_ok(el) && exp_ok(ev) && exp_ok(ea) && exp_ok(ej) && exp_ok(et);
		if (mul) {
			/* products of normal numbers with powers of two within
			 * 2^+-960 and results checked below: exact unless they
			 * leave the range, which the checks refuse */
			const double fp = pow2(-el), fv = pow2(ev), fa = pow2(ea);
			p0 = in->p0[i] * fp;
			pt = pos ? in->pt[i] * fp : 0.0;
			v0 = in->v0[i] * fv;
			vt = in->vt[i] * fv;
			a0 = in->a0[i] * fa;
			at = in->at[i] * fa;
			j = l->jmax * pow2(ej);
			vmax = l->vmax * fv;
			vmin = l->vmin * fv;
			amax = l->amax * fa;
			amin = l->amin * fa;
		} else {
			p0 = ldexp(in->p0[i], -el);
			pt = pos ? ldexp(in->pt[i], -el) : 0.0;
			v0 = ldexp(in->v0[i], ev);
			vt = ldexp(in->vt[i], ev);
			a0 = ldexp(in->a0[i], ea);
			at = ldexp(in->at[i], ea);
			j = ldexp(l->jmax, ej);
			vmax = ldexp(l->vmax, ev);
			vmin = ldexp(l->vmin, ev);
			amax = ldexp(l->amax, ea);
			amin = ldexp(l->amin, ea);
		}
		/* positions far beyond the motion's scale (a DOF almost at rest
		 * far from 0, or the velocity interface): relative to p0 */
		xf->off[i] = 0.0;
		if (!in_range(p0) || !in_range(pt)) {
			xf->off[i] = in->p0[i];
			p0 = 0.0;
			pt = pos ? scale2(in->pt[i] - in->p0[i], -el, exp_ok(el) ? pow2(-el) : 0.0) : 0.0;
		}
		if (mul && xf->off[i] == 0.0) {
			xf->ft = pow2(et);
			xf->itf = pow2(-et);
			xf->fp[i] = pow2(el);
		}
		/* reach bounds: velocity of the jerk-limited motion, then the
		 * acceleration a velocity range allows */
		const double aa = (a0 * a0 + at * at) / j;
		const double dp = pos ? pt - p0 : 0.0;
		/* (a limit within 2^20 is never lowered: the bounds are >= 1) */
		if (pos && dmax_(vmax, -vmin) > 0x1p20) {
			const double vb = 16.0 * (fabs(v0) + fabs(vt) + aa + cbrt(j * dp * dp));
			vmax = lim_clamp(vmax, vb);
			vmin = -lim_clamp(-vmin, vb);
		}
		if (dmax_(amax, -amin) > 0x1p20) {
			const double w = pos ? vmax - vmin + fabs(v0) + fabs(vt) + aa : fabs(vt - v0) + aa;
			const double ab = 16.0 * (fabs(a0) + fabs(at) + sqrt(j * w));
			amax = lim_clamp(amax, ab);
			amin = -lim_clamp(-amin, ab);
		}
		sc->p0[i] = p0;
		sc->pt[i] = pt;
		sc->v0[i] = v0;
		sc->vt[i] = vt;
		sc->a0[i] = a0;
		sc->at[i] = at;
		sc->jmax[i] = j;
		sc->vmax[i] = vmax;
		sc->vmin[i] = vmin;
		sc->amax[i] = amax;
		sc->amin[i] = amin;
		const bool ok = in_range(dp) && in_range(v0) && in_range(vt) &&
				in_range(a0) && in_range(at) && lim_in_range(amax) && lim_in_range(amin) &&
				(!pos || (lim_in_range(vmax) && lim_in_range(vmin)));
		const otg_lim_t ls = {vmax, vmin, amax, amin, j};
		const int rc = ok ? check_target(&ls, vt, at, pos) : PRIMO_ERANGE;
		if (rc != 0 && err == 0) {
			*dof = i;
			err = rc;
		}
	}
	if (err == 0 && !in_range(sc->min_duration_s))
		err = PRIMO_ERANGE;
	return err;
}

/* Every value finite: x - x is 0 for a finite x and NaN for an infinite
 * or NaN one, so the sum of them is 0 exactly when all are finite. */
static bool dof_finite(const otg_dof_traj_t *d)
{
	double z = (d->end_s - d->end_s) + (d->p_end - d->p_end) + (d->v_end - d->v_end) + (d->a_end - d->a_end);
	for (int k = 0; k < d->nseg && k < OTG_MAX_SEGMENTS; k++) {
		const otg_segment_t *s = &d->seg[k];
		z += (s->t0_s - s->t0_s) + (s->p - s->p) + (s->v - s->v) + (s->a - s->a) + (s->j - s->j);
	}
	return z == 0.0;
}

/* The output factors of DOF i where xf->fp[i] != 0: 2^t, 2^l[i],
 * 2^(l[i] - t), 2^(l[i] - 2t), 2^(l[i] - 3t), exact products of powers of
 * two within 2^+-960. */
static void out_factors(const otg_scale_t *xf, int i, double *ft, double *fp, double *fv, double *fa,
			double *fj)
{
	*ft = xf->ft;
	*fp = xf->fp[i];
	*fv = *fp * xf->itf;
	*fa = *fv * xf->itf;
	*fj = *fa * xf->itf;
}

/* DOF i's trajectory in the input's units; returns dof_finite() of it. */
static bool dof_unscale(const otg_scale_t *xf, int i, otg_dof_traj_t *d)
{
	if (xf->fp[i] != 0.0) {
		/* the common case: scale2() is the multiplication throughout,
		 * and dof_finite()'s sum in the same pass */
		double ft, fp, fv, fa, fj;
		out_factors(xf, i, &ft, &fp, &fv, &fa, &fj);
		double z = 0.0;
		for (int k = 0; k < d->nseg && k < OTG_MAX_SEGMENTS; k++) {
			otg_segment_t *s = &d->seg[k];
			const double t0 = s->t0_s * ft, p = s->p * fp, v = s->v * fv, a = s->a * fa, j = s->j * fj;
			s->t0_s = t0;
			s->p = p;
			s->v = v;
			s->a = a;
			s->j = j;
			z += (t0 - t0) + (p - p) + (v - v) + (a - a) + (j - j);
		}
		const double te = d->end_s * ft, pe = d->p_end * fp, ve = d->v_end * fv, ae = d->a_end * fa;
		d->end_s = te;
		d->p_end = pe;
		d->v_end = ve;
		d->a_end = ae;
		return z + (te - te) + (pe - pe) + (ve - ve) + (ae - ae) == 0.0;
	}
	const int et = xf->t;
	const double ft = exp_ok(et) ? pow2(et) : 0.0;
	const int el = xf->l[i], ev = el - et, ea = el - 2 * et, ej = el - 3 * et;
	const double fp = exp_ok(el) ? pow2(el) : 0.0, fv = exp_ok(ev) ? pow2(ev) : 0.0;
	const double fa = exp_ok(ea) ? pow2(ea) : 0.0, fj = exp_ok(ej) ? pow2(ej) : 0.0;
	const double off = xf->off[i];
	for (int k = 0; k < d->nseg && k < OTG_MAX_SEGMENTS; k++) {
		otg_segment_t *s = &d->seg[k];
		s->t0_s = scale2(s->t0_s, et, ft);
		s->p = off != 0.0 ? off + scale2(s->p, el, fp) : scale2(s->p, el, fp);
		s->v = scale2(s->v, ev, fv);
		s->a = scale2(s->a, ea, fa);
		s->j = scale2(s->j, ej, fj);
	}
	d->end_s = scale2(d->end_s, et, ft);
	d->p_end = off != 0.0 ? off + scale2(d->p_end, el, fp) : scale2(d->p_end, el, fp);
	d->v_end = scale2(d->v_end, ev, fv);
	d->a_end = scale2(d->a_end, ea, fa);
	return dof_finite(d);
}

/* The trajectory of the scaled problem in the input's units; unselected
 * DOFs as the input holds them. Sanitized as traj_sanitize() does it, in
 * the same pass; returns false where a value was not finite. The DOFs in
 * the mask made are in the input's units already (those in nonfin were
 * not finite). */
static bool traj_unscale(const otg_input_t *in, const otg_scale_t *xf, otg_traj_t *tr, uint32_t made,
			 uint32_t nonfin)
{
	const int et = xf->t;
	const double ft = exp_ok(et) ? pow2(et) : 0.0;
	tr->duration_s = scale2(tr->duration_s, et, ft);
	bool ok = fin(tr->duration_s);
	if (!ok)
		tr->duration_s = 0.0;
	for (int i = 0; i < in->ndof; i++) {
		otg_dof_traj_t *d = &tr->dof[i];
		tr->dof_min_duration_s[i] = scale2(tr->dof_min_duration_s[i], et, ft);
		if (!fin(tr->dof_min_duration_s[i])) {
			tr->dof_min_duration_s[i] = 0.0;
			ok = false;
		}
		bool f;
		if (!in->selected[i]) {
			traj_hold(in->p0[i], in->v0[i], in->a0[i], d);
			f = dof_finite(d);
		} else if (made & (1u << i)) {
			f = !(nonfin & (1u << i));
		} else {
			f = dof_unscale(xf, i, d);
		}
		if (!f) {
			traj_hold(fin(in->p0[i]) ? in->p0[i] : 0.0, 0.0, 0.0, d);
			ok = false;
		}
	}
	return ok;
}

/* A DOF whose trajectory holds a value that is not finite keeps its start
 * position at rest instead. Returns false if there was one. */
static bool traj_sanitize(const otg_input_t *in, otg_traj_t *tr)
{
	bool ok = fin(tr->duration_s);
	if (!ok)
		tr->duration_s = 0.0;
	for (int i = 0; i < tr->ndof && i < OTG_MAX_DOF; i++) {
		if (!fin(tr->dof_min_duration_s[i])) {
			tr->dof_min_duration_s[i] = 0.0;
			ok = false;
		}
		if (!dof_finite(&tr->dof[i])) {
			traj_hold(fin(in->p0[i]) ? in->p0[i] : 0.0, 0.0, 0.0, &tr->dof[i]);
			ok = false;
		}
	}
	return ok;
}

/* The checks of the input as given (enums, finite numbers, limits). */
static int check_basic(const otg_input_t *in, int *dof_out)
{
	*dof_out = -1;
	if (in->ndof < 1 || in->ndof > OTG_MAX_DOF)
		return PRIMO_EINVAL;
	if (in->iface != OTG_IFACE_POSITION && in->iface != OTG_IFACE_VELOCITY)
		return PRIMO_EINVAL;
	if (in->sync != OTG_SYNC_TIME && in->sync != OTG_SYNC_PHASE &&
	    in->sync != OTG_SYNC_TIME_IF_NECESSARY && in->sync != OTG_SYNC_NONE)
		return PRIMO_EINVAL;
	if (!fin(in->min_duration_s))
		return PRIMO_ENONFINITE;
	if (in->min_duration_s < 0.0 || in->min_duration_s > OTG_MAX_DURATION_S)
		return PRIMO_EINVAL;
	for (int i = 0; i < in->ndof; i++) {
		const int rc = check_dof(in, i);
		if (rc != 0) {
			*dof_out = i;
			return rc;
		}
	}
	return 0;
}

int otg_input_check(const otg_input_t *in, int *dof_out)
{
	int dof = -1;
	int rc = check_basic(in, &dof);
	if (rc == 0) {
		otg_input_t sc;
		otg_scale_t xf;
		rc = scale_input(in, &sc, &xf, &dof);
	}
	if (dof_out)
		*dof_out = dof;
	return rc;
}

/* ---- output ----------------------------------------------------------- */

/*
 * The end time of a segment as stored (absolute). Whoever extrapolates the
 * segment over (t_end - t0) must not overshoot its end acceleration (which
 * may be a limit): move t_end down by an ulp or two where it would.
 */
/* nextafter(t, -INFINITY), from the IEEE 754 bits for t > 0 (a finite
 * or infinite positive double is one step above its bits minus one). */
static double next_down(double t)
{
	if (!(t > 0.0))
		return nextafter(t, -INFINITY);
	union {
		double x;
		uint64_t b;
	} u;
	u.x = t;
	u.b -= 1u;
	return u.x;
}

static inline double seg_end_time(double t0, double a0, double j, double t_end, double a_end)
{
	double t = t_end;
	for (int k = 0; k < 2 && j != 0.0; k++) {
		const double ax = a0 + j * (t - t0);
		/* (t0 >= 0: the segments start at 0 and follow each other, so
		 * t > t0 is t > 0, which lets next_down() take the bits) */
		if (!((ax - a_end) * j > 0.0) || !(t > t0) || !(t > 0.0))
			break;
		t = next_down(t);
	}
	return t;
}

/*
 * The segments of profile pf from t = 0, every value written times its
 * unit's factor (time ft, position fp, velocity fv, acceleration fa, jerk
 * fj: powers of two, so the products are exact; 1 in the profile's own
 * units); the motion is integrated in the profile's units. *te: the end
 * there. Returns whether every value written is finite.
 */
static inline bool traj_build(const otg_prof_t *pf, double ft, double fp, double fv, double fa, double fj,
			      otg_dof_traj_t *d, double *te)
{
	double p = pf->p0, v = pf->v0, a = pf->a0, t = 0.0, z = 0.0;
	const uint8_t n = pf->n < OTG_MAX_SEGMENTS ? pf->n : OTG_MAX_SEGMENTS;
	d->nseg = n;
	for (uint8_t k = 0; k < n; k++) {
		otg_segment_t *s = &d->seg[k];
		const double J = pf->j[k], dt = pf->t[k];
		const double t0 = t * ft, ps = p * fp, vs = v * fv, as = a * fa, js = J * fj;
		s->t0_s = t0;
		s->p = ps;
		s->v = vs;
		s->a = as;
		s->j = js;
		z += (t0 - t0) + (ps - ps) + (vs - vs) + (as - as) + (js - js);
		const double ts = t, a_s = a;
		p += dt * (v + dt * (a * 0.5 + dt * J / 6.0));
		v += dt * (a + dt * J * 0.5);
		a += dt * J;
		/* phases end at a = 0 or at a limit; a rounding residue of a
		 * would make a long cruise drift */
		if (fabs(a) <= 1e-12 * fabs(dt * J))
			a = 0.0;
		t = seg_end_time(ts, a_s, J, t + dt, a);
	}
	*te = t;
	const double tu = t * ft, pe = p * fp, ve = v * fv, ae = a * fa;
	d->end_s = tu;
	d->p_end = pe;
	d->v_end = ve;
	d->a_end = ae;
	return z + (tu - tu) + (pe - pe) + (ve - ve) + (ae - ae) == 0.0;
}

static void traj_from_prof(const otg_prof_t *pf, otg_dof_traj_t *d)
{
	double te;
	(void)traj_build(pf, 1.0, 1.0, 1.0, 1.0, 1.0, d, &te);
}

/* traj_from_prof() of selected DOF i's scaled profile, written in the
 * input's units as dof_unscale() makes them, in the same pass where the
 * scaling is the multiplication (the products of the same values); *te:
 * the end in the scaled units. Returns dof_finite() of the result. */
static bool traj_out(const otg_prof_t *pf, const otg_scale_t *xf, int i, otg_dof_traj_t *d, double *te)
{
	if (xf->fp[i] == 0.0) {
		traj_from_prof(pf, d);
		*te = d->end_s;
		return dof_unscale(xf, i, d);
	}
	double ft, fp, fv, fa, fj;
	out_factors(xf, i, &ft, &fp, &fv, &fa, &fj);
	return traj_build(pf, ft, fp, fv, fa, fj, d, te);
}

static void traj_hold(double p, double v, double a, otg_dof_traj_t *d)
{
	d->nseg = 0;
	d->end_s = 0.0;
	d->p_end = p;
	d->v_end = v;
	d->a_end = a;
}

static void traj_clear(otg_traj_t *out, uint8_t ndof)
{
	out->ndof = ndof;
	out->duration_s = 0.0;
	out->sync_used = OTG_SYNC_NONE;
	out->flags = 0;
	for (int i = 0; i < OTG_MAX_DOF; i++) {
		out->dof_min_duration_s[i] = 0.0;
		traj_hold(0.0, 0.0, 0.0, &out->dof[i]);
	}
}

/* Velocity interface to rest (brake included), never fails on valid limits. */
static bool to_rest(const otg_input_t *in, int i, otg_dof_problem_t *pr, otg_prof_t *pf)
{
	otg_step1_t s1;
	dof_limits(in, i, &pr->lim);
	pr->p0 = in->p0[i];
	pr->v0 = in->v0[i];
	pr->a0 = in->a0[i];
	pr->pt = 0.0;
	pr->vt = 0.0;
	pr->at = 0.0;
	pr->velocity = true;
	otg_dof_brake(pr);
	if (otg_dof_step1(pr, &s1) != 0)
		return false;
	*pf = s1.prof[0];
	return true;
}

static void hold_still(const otg_input_t *in, otg_traj_t *out)
{
	const uint8_t n = in->ndof <= OTG_MAX_DOF ? in->ndof : OTG_MAX_DOF;
	traj_clear(out, n);
	for (int i = 0; i < n; i++) {
		const double p = fin(in->p0[i]) ? in->p0[i] : 0.0;
		const double v = fin(in->v0[i]) ? in->v0[i] : 0.0;
		otg_lim_t l;
		dof_limits(in, i, &l);
		const bool lim_ok = fin(l.amax) && fin(l.jmax) && fin(l.amin) && l.amax > 0.0 &&
				    l.jmax > 0.0 && l.amin < 0.0 && fin(in->a0[i]);
		otg_dof_problem_t pr;
		otg_prof_t pf;
		if (in->selected[i] && lim_ok && fin(in->p0[i]) && fin(in->v0[i]) &&
		    to_rest(in, i, &pr, &pf)) {
			traj_from_prof(&pf, &out->dof[i]);
			if (out->dof[i].end_s > out->duration_s)
				out->duration_s = out->dof[i].end_s;
		} else {
			traj_hold(p, in->selected[i] ? 0.0 : v, 0.0, &out->dof[i]);
			out->dof[i].v_end = v;
		}
	}
}

/* Within the snap distance of an extremal duration (see sync_all) a DOF
 * is served by that extremal profile: the edges of a blocked interval are
 * feasible within it. A state fed back along a profile that ends in such
 * an edge has its new edge a rounding error below the remaining duration. */
static double snap_tol(double T)
{
	return 1e-10 * max1(T);
}

/* Width above a blocked interval's lower edge where step 2 is asked
 * before the duration counts as blocked: the edge is a double root of its
 * family, known to the square root of the state's rounding only (a state
 * fed back along a profile that ends at that edge moved it 2.2e-10 past
 * the remaining duration; step 2 still meets that duration). */
static double soft_tol(double T)
{
	return 1e-7 * max1(T);
}

/* Is T in a blocked interval of DOF i (step 2 asked near a lower edge)? */
static inline bool in_block(otg_work_t *w, int i, double T)
{
	const otg_step1_t *s1 = &w->s1[i];
	const double tol = snap_tol(T);
	for (int b = 0; b < s1->nblock; b++) {
		if (!(T > s1->block_lo[b] + tol && T < s1->block_hi[b] - tol))
			continue;
		otg_prof_t pf;
		if (T <= s1->block_lo[b] + soft_tol(T) && otg_dof_step2(&w->pr[i], T, &pf) == 0)
			continue;
		return true;
	}
	return false;
}

/* Is the duration c in no selected DOF's blocked interval? */
static bool sync_free(const otg_input_t *in, otg_work_t *w, double c)
{
	for (int k = 0; k < in->ndof; k++)
		if (in->selected[k] && in_block(w, k, c))
			return false;
	return true;
}

/* Smallest T >= lower bound that is in no DOF's blocked interval: the
 * lower bound, else the upper edges of the blocked intervals (in that
 * order: DOF by DOF, interval by interval). */
static double sync_duration(const otg_input_t *in, otg_work_t *w, double lower)
{
	double best = INFINITY;
	if (!(lower >= best) && sync_free(in, w, lower))
		best = lower;
	for (int i = 0; i < in->ndof; i++) {
		if (!in->selected[i])
			continue;
		const otg_step1_t *s1 = &w->s1[i];
		for (int b = 0; b < 2 && b < s1->nblock; b++) {
			const double c = s1->block_hi[b];
			if (c < lower || c >= best)
				continue;
			if (sync_free(in, w, c))
				best = c;
		}
	}
	return best;
}

static bool dof_synced(const otg_input_t *in, int i)
{
	if (!in->selected[i] || in->sync == OTG_SYNC_NONE)
		return false;
	if (in->sync == OTG_SYNC_TIME_IF_NECESSARY)
		return in->vt[i] != 0.0 || in->at[i] != 0.0;
	return true;
}

/* The vectors over the selected DOFs that must be collinear: pt - p0
 * (position interface), v0, a0, vt, at; with each one's sum of squares
 * (s2) and whether it has a non-zero element (nz). */
static int phase_vectors(const otg_input_t *in, double vec[5][OTG_MAX_DOF], double s2[5], bool nz[5])
{
	const int n = in->ndof;
	int nv = 0;
	if (in->iface == OTG_IFACE_POSITION) {
		double q = 0.0;
		bool z = false;
		for (int i = 0; i < n; i++) {
			const double x = in->selected[i] ? in->pt[i] - in->p0[i] : 0.0;
			vec[nv][i] = x;
			q += x * x;
			z = z || x != 0.0;
		}
		s2[nv] = q;
		nz[nv] = z;
		nv++;
	}
	const double *const src[4] = {in->v0, in->a0, in->vt, in->at};
	for (int k = 0; k < 4; k++) {
		const double *xs = src[k];
		double q = 0.0;
		bool z = false;
		for (int i = 0; i < n; i++) {
			const double x = in->selected[i] ? xs[i] : 0.0;
			vec[nv][i] = x;
			q += x * x;
			z = z || x != 0.0;
		}
		s2[nv] = q;
		nz[nv] = z;
		nv++;
	}
	return nv;
}

/*
 * Phase synchronization: when all input vectors are collinear, every DOF
 * follows the limiting DOF's profile scaled by its share of the direction
 * (a straight line in DOF space), if the scaled profiles keep every DOF's
 * limits. Returns false (time synchronization stays) otherwise.
 */
/* phase_sync() of the one selected DOF i: its own scaled copy (ratio 1)
 * is its profile, which stays in w->pp[i]; the same arithmetic as
 * phase_sync() on the one coordinate (the direction, collinearity and
 * jerk checks) decides */
static bool phase_sync_one(const otg_input_t *in, const otg_work_t *w, int i)
{
	double x[5];
	int nv = 0;
	if (in->iface == OTG_IFACE_POSITION)
		x[nv++] = in->pt[i] - in->p0[i];
	x[nv++] = in->v0[i];
	x[nv++] = in->a0[i];
	x[nv++] = in->vt[i];
	x[nv++] = in->at[i];
	double best = 0.0;
	int kb = -1;
	for (int k = 0; k < nv; k++)
		if (x[k] * x[k] > best) {
			best = x[k] * x[k];
			kb = k;
		}
	if (kb < 0)
		return false;
	const double u = x[kb] / sqrt(best);
	if (u == 0.0)
		return false;
	/* (u = +-1, as where x[kb]^2 neither underflows nor overflows: every
	 * x[k] * u * u is x[k], its residual 0) */
	for (int k = 0; k < nv && u != 1.0 && u != -1.0; k++) {
		const double e = x[k] - x[k] * u * u;
		if (e * e > 1e-24 * (x[k] * x[k]))
			return false;
	}
	const otg_prof_t *pf = w->pp[i];
	for (uint8_t k = 0; k < pf->n; k++)
		if (fabs(pf->j[k]) > w->pr[i].lim.jmax * (1.0 + 1e-12))
			return false;
	return true;
}

static bool phase_sync(const otg_input_t *in, otg_work_t *w, uint32_t flags)
{
	const int n = in->ndof;
	if (flags & OTG_FLAG_BRAKING)
		return false;
	int nsel = 0, one = -1;
	for (int i = 0; i < n; i++)
		if (in->selected[i]) {
			nsel++;
			one = i;
		}
	if (nsel == 1)
		return phase_sync_one(in, w, one);
	double vec[5][OTG_MAX_DOF], s2v[5];
	bool nz[5];
	const int nv = phase_vectors(in, vec, s2v, nz);
	/* the direction: the vector of largest norm */
	double best = 0.0;
	int kb = -1;
	for (int k = 0; k < nv; k++)
		if (s2v[k] > best) {
			best = s2v[k];
			kb = k;
		}
	if (kb < 0)
		return false;
	double u[OTG_MAX_DOF];
	const double nrm = sqrt(best);
	for (int i = 0; i < n; i++)
		u[i] = vec[kb][i] / nrm;
	/* (a vector of zeros has dot 0 and residual 0: collinear) */
	for (int k = 0; k < nv; k++) {
		if (!nz[k])
			continue;
		double dot = 0.0;
		for (int i = 0; i < n; i++)
			dot += vec[k][i] * u[i];
		double r2 = 0.0;
		for (int i = 0; i < n; i++) {
			const double e = vec[k][i] - dot * u[i];
			r2 += e * e;
		}
		if (r2 > 1e-24 * s2v[k])
			return false;
	}
	/* reference: the selected DOF with the longest own minimum that moves */
	int ref = -1;
	for (int i = 0; i < n; i++) {
		if (!in->selected[i] || u[i] == 0.0)
			continue;
		if (ref < 0 || w->s1[i].T[0] > w->s1[ref].T[0])
			ref = i;
	}
	if (ref < 0)
		return false;
	/* every DOF's copy of the reference's profile scaled by its share
	 * (its own start, the jerks times r) must keep its limits: checked
	 * first on one scratch copy, then written (only where all pass) */
	const otg_prof_t *rp = w->pp[ref];
	const uint8_t np = rp->n <= OTG_MAX_SEGMENTS ? rp->n : OTG_MAX_SEGMENTS;
	otg_prof_t pf;
	pf.n = np;
	pf.T = rp->T;
	for (uint8_t k = 0; k < np; k++)
		pf.t[k] = rp->t[k];
	for (int i = 0; i < n; i++) {
		if (!in->selected[i])
			continue;
		const double r = u[i] / u[ref];
		const double jl = w->pr[i].lim.jmax * (1.0 + 1e-12);
		for (uint8_t k = 0; k < np; k++) {
			pf.j[k] = rp->j[k] * r;
			if (fabs(pf.j[k]) > jl)
				return false;
		}
		if (i == ref)
			continue;
		pf.p0 = in->p0[i];
		pf.v0 = in->v0[i];
		pf.a0 = in->a0[i];
		if (!otg_prof_valid(&pf, 0, &w->pr[i].lim))
			return false;
	}
	for (int i = 0; i < n; i++) {
		if (!in->selected[i] || i == ref)
			continue;
		const double r = u[i] / u[ref];
		otg_prof_t *q = &w->prof[i];
		q->n = np;
		q->T = rp->T;
		q->p0 = in->p0[i];
		q->v0 = in->v0[i];
		q->a0 = in->a0[i];
		for (uint8_t k = 0; k < np; k++) {
			q->t[k] = rp->t[k];
			q->j[k] = rp->j[k] * r;
		}
		w->pp[i] = q;
	}
	/* (r = 1 exactly for the reference: its own profile, from its start,
	 * which calculate() gave it: pr->p0 = in->p0 and so on, no brake) */
	if (rp->p0 != in->p0[ref] || rp->v0 != in->v0[ref] || rp->a0 != in->a0[ref]) {
		w->prof[ref] = *rp;
		w->prof[ref].p0 = in->p0[ref];
		w->prof[ref].v0 = in->v0[ref];
		w->prof[ref].a0 = in->a0[ref];
		w->pp[ref] = &w->prof[ref];
	}
	return true;
}

static int nearest_cand(const otg_step1_t *s1, double T)
{
	int c = 0;
	for (int k = 1; k < s1->ncand; k++)
		if (fabs(s1->T[k] - T) < fabs(s1->T[c] - T))
			c = k;
	return c;
}

static bool synced_ok(const otg_work_t *w, int i, double T)
{
	return fabs(w->pp[i]->T - T) <= 1e-9 * max1(T);
}

/*
 * Every synchronized DOF gets a profile of duration T: its extremal profile
 * within 1e-10 s (step 2 is ill-conditioned there), else step 2.
 * Returns the first DOF for which T is infeasible, or -1. fresh: every
 * selected DOF's profile is still its step-1 minimum (s1->prof[0]).
 */
static int sync_all(const otg_input_t *in, otg_work_t *w, double T, bool fresh)
{
	int bad = -1;
	for (int i = 0; i < in->ndof; i++) {
		if (!dof_synced(in, i))
			continue;
		const otg_step1_t *s1 = &w->s1[i];
		const int c = nearest_cand(s1, T);
		const double gap = fabs(s1->T[c] - T);
		if (gap <= snap_tol(T)) {
			/* an extremal profile 1e-11 T off T or more: step 2's
			 * profile of T itself where it has one (seed 3612163478
			 * #323: a DOF snapped to its minimum 2.9e-10 s below T
			 * ended early, and the states fed back along it had T
			 * 1.9e-10 s inside a blocked interval; once the snap
			 * distance shrank below that with the rest, step 2 had no
			 * profile there and the plan failed); only one that ends
			 * on the target to rounding and nearer T, else the
			 * extremal one. Not below 1e-11 T: from 1e-13 T on, DOFs
			 * 1.3e-12 T off their minimum took step 2's profiles,
			 * and the last period then failed, seeds 1936660424
			 * #197 (18.06 s planned) and 1936660444 #2088) */
			if (gap > 1e-11 * max1(T) && otg_dof_step2_exact(&w->pr[i], T, &w->prof[i]) == 0 &&
			    fabs(w->prof[i].T - T) < gap) {
				w->pp[i] = &w->prof[i];
				continue;
			}
			if (!fresh || c != 0)
				w->pp[i] = &s1->prof[c];
		} else if (otg_dof_step2(&w->pr[i], T, &w->prof[i]) == 0) {
			w->pp[i] = &w->prof[i];
		} else {
			w->pp[i] = &s1->prof[c];
			if (gap > 1e-8 * max1(T) && bad < 0)
				bad = i;
		}
	}
	return bad;
}

static int calculate(const otg_input_t *in, const otg_scale_t *xf, otg_traj_t *out, otg_work_t *w, double tmax)
{
	w->made = w->nonfin = 0;
	const uint8_t n = in->ndof;
	traj_clear(out, n);
	double lower = in->min_duration_s;
	/* one selected DOF and no min_duration: nothing to synchronize, the
	 * answer is its time-optimal profile (step 1's minimum alone) */
	int nsel = 0;
	for (int i = 0; i < n; i++)
		nsel += in->selected[i] ? 1 : 0;
	const bool min_only = nsel == 1 && !(in->min_duration_s > 0.0);
	for (int i = 0; i < n; i++) {
		if (!in->selected[i])
			continue;
		otg_dof_problem_t *pr = &w->pr[i];
		dof_limits(in, i, &pr->lim);
		pr->p0 = in->p0[i];
		pr->v0 = in->v0[i];
		pr->a0 = in->a0[i];
		pr->pt = in->pt[i];
		pr->vt = in->vt[i];
		pr->at = in->at[i];
		pr->velocity = in->iface == OTG_IFACE_VELOCITY;
		otg_dof_brake(pr);
		if (pr->nbrake > 0)
			out->flags |= OTG_FLAG_BRAKING;
		/* a lower bound of the duration: the brake, then the distance
		 * left at the velocity limit */
		double tlow = 0.0;
		for (uint8_t k = 0; k < pr->nbrake; k++)
			tlow += pr->tb[k];
		if (!pr->velocity)
			tlow += fabs(pr->pt - pr->pb) / dmax_(pr->lim.vmax, -pr->lim.vmin);
		if (!(tlow <= tmax))
			return PRIMO_EINFEASIBLE;
		if ((min_only ? otg_dof_step1_min(pr, &w->s1[i]) : otg_dof_step1(pr, &w->s1[i])) != 0)
			return PRIMO_EINTERNAL;
		out->dof_min_duration_s[i] = w->s1[i].T[0];
		w->pp[i] = &w->s1[i].prof[0];
		if (w->s1[i].T[0] > lower)
			lower = w->s1[i].T[0];
	}
	/* beyond the duration cap (in the scaled time unit): no such motion */
	if (!(lower <= tmax))
		return PRIMO_EINFEASIBLE;
	enum otg_sync used = in->sync;
	if (used == OTG_SYNC_PHASE)
		used = OTG_SYNC_TIME;
	out->sync_used = used;
	double T = 0.0;
	bool any_sync = false;
	for (int i = 0; i < n; i++)
		any_sync = any_sync || dof_synced(in, i);
	/* min_only: the DOF's minimum T[0] is the duration (step 1 left it no
	 * blocked interval, and its other candidates lie above T[0]), which
	 * sync_duration() and sync_all() would find and keep */
	if (any_sync) {
		T = min_only ? lower : sync_duration(in, w, lower);
		if (!(T <= tmax))
			return PRIMO_EINFEASIBLE;
	}
	for (int i = 0; i < n; i++)
		if (!in->selected[i])
			traj_hold(in->p0[i], in->v0[i], in->a0[i], &out->dof[i]);
	/* phase synchronization first where the limiting DOF's own minimum is
	 * the duration: every DOF a scaled copy of its step-1 profile, no
	 * step 2 (else, or where that fails, step 2 for every DOF and phase
	 * synchronization after it) */
	bool phased = false;
	if (in->sync == OTG_SYNC_PHASE && phase_sync(in, w, out->flags)) {
		phased = true;
		for (int i = 0; i < n && phased; i++)
			phased = !in->selected[i] || fabs(w->pp[i]->T - T) <= snap_tol(T);
		if (!phased)
			for (int i = 0; i < n; i++)
				if (in->selected[i])
					w->pp[i] = &w->s1[i].prof[0];
	}
	/* (w->pp holds the step-1 minima here: phase_sync() writes only
	 * where it succeeds, and they are restored where it was not used) */
	int bad = phased || min_only ? -1 : sync_all(in, w, T, true);
	if (bad >= 0) {
		/* a duration infeasible for DOF bad: most likely a blocked
		 * interval that step 1 missed. Its end is the smallest
		 * duration above that works: bracket it, then bisect. */
		double lo = T, hi = T;
		bool found = false;
		/* (step 2 below writes DOF bad's profile in place) */
		if (w->pp[bad] != &w->prof[bad]) {
			w->prof[bad] = *w->pp[bad];
			w->pp[bad] = &w->prof[bad];
		}
		for (int k = 0; k < 24 && !found; k++) {
			hi = hi * 1.5 + 1e-3;
			if (hi > tmax)
				break;
			found = otg_dof_step2(&w->pr[bad], hi, &w->prof[bad]) == 0;
			if (!found)
				lo = hi;
		}
		for (int k = 0; k < 48 && found && hi - lo > 1e-11 * max1(hi); k++) {
			const double mid = 0.5 * (lo + hi);
			if (otg_dof_step2(&w->pr[bad], mid, &w->prof[bad]) == 0)
				hi = mid;
			else
				lo = mid;
		}
		if (found) {
			T = hi;
			bad = sync_all(in, w, T, false);
		}
	}
	int rc = 0;
	if (bad >= 0) {
		/* every DOF at its own nearest extremal profile, flagged */
		for (int i = 0; i < n; i++)
			if (in->selected[i] && dof_synced(in, i) && !synced_ok(w, i, T))
				w->pp[i] = &w->s1[i].prof[nearest_cand(&w->s1[i], T)];
		out->flags |= OTG_FLAG_FALLBACK;
		rc = PRIMO_EINTERNAL;
	}
	if (in->sync == OTG_SYNC_PHASE) {
		if (rc == 0 && (phased || phase_sync(in, w, out->flags)))
			out->sync_used = OTG_SYNC_PHASE;
		else
			out->flags |= OTG_FLAG_PHASE_FALLBACK;
	}
	for (int i = 0; i < n; i++) {
		if (!in->selected[i])
			continue;
		double te;
		if (!traj_out(w->pp[i], xf, i, &out->dof[i], &te))
			w->nonfin |= 1u << i;
		w->made |= 1u << i;
		if (te > T)
			T = te;
	}
	/* min_duration also where no DOF is synchronized (as ruckig) */
	out->duration_s = fmax(T, in->min_duration_s);
	return rc;
}

int otg_calculate(const otg_input_t *in, otg_traj_t *out)
{
	int dof;
	int rc = check_basic(in, &dof);
	if (rc != 0) {
		hold_still(in, out);
		(void)traj_sanitize(in, out);
		return rc;
	}
	otg_input_t sc;
	otg_scale_t xf;
	rc = scale_input(in, &sc, &xf, &dof);
	if (rc != 0) {
		hold_still(&sc, out);
		(void)traj_unscale(in, &xf, out, 0, 0);
		return rc;
	}
	otg_work_t w;
	rc = calculate(&sc, &xf, out, &w, scale2(OTG_MAX_DURATION_S, -xf.t, exp_ok(-xf.t) ? pow2(-xf.t) : 0.0));
	if (rc == PRIMO_EINFEASIBLE) {
		hold_still(&sc, out);
		w.made = 0;
	} else if (rc != 0 && !(out->flags & OTG_FLAG_FALLBACK)) {
		/* nothing usable: every selected DOF brakes to rest */
		const uint32_t fl = out->flags;
		hold_still(&sc, out);
		w.made = 0;
		out->flags = fl | OTG_FLAG_FALLBACK;
		out->sync_used = OTG_SYNC_NONE;
	}
	if (!traj_unscale(in, &xf, out, w.made, w.nonfin)) {
		out->flags |= OTG_FLAG_FALLBACK;
		rc = PRIMO_EINTERNAL;
	}
	return rc;
}

void otg_traj_at(const otg_traj_t *tr, double t_s, otg_state_t *out)
{
	const double t = t_s > 0.0 ? t_s : 0.0;
	for (int i = 0; i < OTG_MAX_DOF; i++) {
		out->p[i] = out->v[i] = out->a[i] = out->j[i] = 0.0;
		if (i >= tr->ndof)
			continue;
		const otg_dof_traj_t *d = &tr->dof[i];
		double p, v, a, j = 0.0, dt;
		if (t >= d->end_s || d->nseg == 0) {
			p = d->p_end;
			v = d->v_end;
			a = d->a_end;
			dt = t - d->end_s;
			if (dt < 0.0)
				dt = 0.0;
		} else {
			int k = 0;
			for (int s = 1; s < d->nseg && s < OTG_MAX_SEGMENTS; s++)
				if (d->seg[s].t0_s <= t)
					k = s;
			p = d->seg[k].p;
			v = d->seg[k].v;
			a = d->seg[k].a;
			j = d->seg[k].j;
			dt = t - d->seg[k].t0_s;
		}
		out->p[i] = p + dt * (v + dt * (a * 0.5 + dt * j / 6.0));
		out->v[i] = v + dt * (a + dt * j * 0.5);
		out->a[i] = a + dt * j;
		out->j[i] = j;
		if (j != 0.0 && t < d->end_s) {
			/* a is linear in a segment: keep it between its ends */
			int k = 0;
			for (int s = 1; s < d->nseg && s < OTG_MAX_SEGMENTS; s++)
				if (d->seg[s].t0_s <= t)
					k = s;
			const double an = k + 1 < d->nseg ? d->seg[k + 1].a : d->a_end;
			out->a[i] = fmin(fmax(out->a[i], fmin(a, an)), fmax(a, an));
		}
	}
}

int otg_cycle(const otg_input_t *in, double dt_s, otg_traj_t *scratch, otg_state_t *next)
{
	const int rc = otg_calculate(in, scratch);
	otg_traj_at(scratch, fin(dt_s) ? dt_s : 0.0, next);
	return rc;
}
