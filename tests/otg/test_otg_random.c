/*
 * tests/otg/test_otg_random.c — seeded randomized property test of the OTG
 * (firmware/otg) through its public API (otg/otg.h).
 *
 * Environment: OTG_RANDOM_SEED (default 20260314), OTG_RANDOM_CASES (default
 * 120000, also in the -m32 build), OTG_RANDOM_PRINT (failing cases printed,
 * default 10), OTG_RANDOM_FIRST (index of the first case, default 0: one
 * case alone is OTG_RANDOM_FIRST=i OTG_RANDOM_CASES=1). Every case is generated from (seed, case index) alone, so a
 * failure is reproducible; it is printed as ONE JSON line in otg-solve's
 * input format (extra keys "case", "seed", "reason" are ignored by otg-solve).
 * OTG_RANDOM_REPLAY=FILE instead checks every otg-solve input line of FILE
 * (such failure lines, or those of tests/py/test_otg_oracle.py) with the
 * same property checks.
 *
 * Cases: 1..8 DOFs; per case a position scale s = 10^U(-3,3) and per DOF
 * limits vmax, amax, jmax = s * 10^U(-1,1) (jmax up to 10^1.5 s); 25% of the
 * cases asymmetric vmin/amin; zero and non-zero (feasible) target v/a; 20% of
 * the cases start beyond the limits in some DOFs; all four sync modes (half
 * of the phase cases collinear); selection vectors; min_duration; 15%
 * velocity interface.
 *
 * Checks for every case (tolerances, with mag_v = max(vmax, |vmin|, |v0|,
 * |vt|), mag_a likewise for a, and for a segment of length dt starting at
 * (p, v, a, j) the rounding scale m_p = |p| + |v| dt + |a| dt^2/2 + |j| dt^3/6,
 * m_v = |v| + |a| dt + |j| dt^2/2, m_a = |a| + |j| dt):
 *  - otg_calculate returns 0 (fallbacks and errors are failures);
 *  - segments start at 0, times non-decreasing, the first one at the start
 *    state (1e-12 relative);
 *  - continuity of p, v, a across segment boundaries and into the end state:
 *    1e-10 (m_p + mag_p), 1e-10 (m_v + mag_v), 1e-10 (m_a + mag_a), with
 *    mag_p = max(|p0|, |pt|) + mag_v * (the DOF's end time) (as strict as
 *    the issue's 1e-10 for the final acceleration, far stricter than its
 *    1e-8 for the final p and v);
 *  - |j| <= jmax (1 + 1e-12);
 *  - a within [amin, amax] +- 1e-12 mag_a at every segment boundary (a is
 *    linear in a segment); v within [vmin, vmax] +- 1e-12 mag_v at every
 *    boundary and at the interior extremum (a = 0) of each segment (position
 *    interface only), from the first segment that starts inside the limits
 *    (with no unavoidable velocity overshoot) on; before that (a DOF that
 *    starts beyond its limits) a monotone approach: see check_braking_segment();
 *  - final state: |p - pt| <= 1e-8 max(1, |p0|, |pt|), |v - vt| <= 1e-8
 *    max(1, mag_v), |a - at| <= 1e-10 max(1, mag_a) (the issue's absolute
 *    figures at unit scale, relative beyond it); and the jerk sequence,
 *    integrated here from the start state, ends there within 1e-6 of the
 *    motion's own magnitude (see check_dof);
 *  - synchronization: time/phase: every selected DOF ends at the duration
 *    (1e-9 max(1, T)); none: every end = its DOF's
 *    minimum; time_if_necessary: DOFs with a non-zero target v/a end at the
 *    duration, the others at their own minimum; always dof_min <= end <=
 *    duration, and duration = max(last end, min_duration) (ruckig's rule);
 *  - phase used: the motion is on a straight line (deviation <= 1e-8 of the
 *    displacement norm);
 *  - otg_traj_at() at 48 times in [0, T], after T, and otg_cycle() agree with
 *    the segments (1e-9 of the case's magnitudes); the samples keep the limits
 *    as above (after the braking prefix, up to the DOF's end); unselected
 *    DOFs keep moving with a0, j = 0.
 *  - the braking flag is set when a selected DOF is clearly beyond its
 *    limits and clear when every selected DOF is clearly inside;
 *  - every 64th case: the same input gives a bit-identical trajectory after
 *    another calculation in between, into storage filled with garbage.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "otg/otg.h"
#include "problem.h" /* tools/otg_solve: otg-solve input lines, for the replay mode */

#define DEFAULT_SEED 20260314u
#define DEFAULT_CASES 120000ul
#define MAX_PRINTED 10
#define NSAMPLES 48

typedef struct rng {
	uint64_t s;
} rng_t;

static uint64_t rng_next(rng_t *r)
{
	/* splitmix64 */
	uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
	return z ^ (z >> 31);
}

static double rng_u01(rng_t *r)
{
	return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

static double uni(rng_t *r, double lo, double hi)
{
	return lo + (hi - lo) * rng_u01(r);
}

static bool chance(rng_t *r, double p)
{
	return rng_u01(r) < p;
}

static unsigned below(rng_t *r, unsigned n)
{
	return (unsigned)(rng_next(r) % n);
}

typedef struct gen_case {
	otg_input_t in;
	bool beyond[OTG_MAX_DOF];   /* designed to start beyond the limits */
	bool collinear;
} gen_case_t;

static double vlo(const otg_input_t *in, int i)
{
	return in->has_vmin ? in->vmin[i] : -in->vmax[i];
}

static double alo(const otg_input_t *in, int i)
{
	return in->has_amin ? in->amin[i] : -in->amax[i];
}

/* Velocity peak reached from (v, a) when the acceleration is brought to 0
 * with full jerk: v + a|a| / (2 jmax) (in this order: no overflow or
 * underflow at scales 1e-300 to 1e300). */
static double v_peak(double v, double a, double j)
{
	return v + a * (fabs(a) / (2.0 * j));
}

/* Feasible target (vt, at) for limits: at^2/(2 jmax) <= min(vmax - vt, vt - vmin). */
static void gen_target_va(rng_t *r, const otg_input_t *in, int i, double *vt, double *at)
{
	const double vh = in->vmax[i], vl = vlo(in, i);
	*vt = chance(r, 0.5) ? 0.0 : uni(r, vl, vh);
	if (chance(r, 0.05)) {
		*vt = chance(r, 0.5) ? vh : vl;
	}
	*at = 0.0;
	if (chance(r, 0.5)) {
		const double room = fmin(vh - *vt, *vt - vl);
		const double amag = sqrt(2.0 * in->jmax[i] * fmax(room, 0.0));
		*at = uni(r, fmax(alo(in, i), -amag), fmin(in->amax[i], amag));
	}
}

static void gen(uint64_t seed, unsigned long idx, gen_case_t *g)
{
	rng_t r = { seed * 0x100000001B3ull ^ (uint64_t)idx * 0x9E3779B97F4A7C15ull };
	(void)rng_next(&r);
	const uint8_t ndof = (uint8_t)(1u + below(&r, OTG_MAX_DOF));
	memset(g, 0, sizeof *g);
	otg_input_t *in = &g->in;
	otg_input_init(in, ndof);
	const double s = pow(10.0, uni(&r, -3.0, 3.0));
	const bool per_dof_scale = chance(&r, 0.2);
	in->has_vmin = chance(&r, 0.25);
	in->has_amin = chance(&r, 0.25);
	const bool beyond_case = chance(&r, 0.2);
	const unsigned u = below(&r, 100);
	in->sync = u < 55 ? OTG_SYNC_TIME : u < 70 ? OTG_SYNC_PHASE : u < 85 ? OTG_SYNC_TIME_IF_NECESSARY
								: OTG_SYNC_NONE;
	in->iface = chance(&r, 0.15) ? OTG_IFACE_VELOCITY : OTG_IFACE_POSITION;
	g->collinear = in->sync == OTG_SYNC_PHASE && chance(&r, 0.5);
	for (int i = 0; i < ndof; i++) {
		const double si = per_dof_scale ? s * pow(10.0, uni(&r, -1.0, 1.0)) : s;
		in->vmax[i] = si * pow(10.0, uni(&r, -1.0, 1.0));
		in->amax[i] = si * pow(10.0, uni(&r, -1.0, 1.0));
		in->jmax[i] = si * pow(10.0, uni(&r, -1.0, 1.5));
		in->vmin[i] = in->has_vmin ? -in->vmax[i] * uni(&r, 0.2, 2.0) : 0.0;
		in->amin[i] = in->has_amin ? -in->amax[i] * uni(&r, 0.2, 2.0) : 0.0;
		const double vh = in->vmax[i], vl = vlo(in, i), ah = in->amax[i], al = alo(in, i);
		const double j = in->jmax[i];
		in->p0[i] = si * uni(&r, -5.0, 5.0);
		in->pt[i] = chance(&r, 0.15) ? in->p0[i] : in->p0[i] + si * uni(&r, -10.0, 10.0);
		in->v0[i] = chance(&r, 0.3) ? 0.0 : uni(&r, vl, vh);
		in->a0[i] = chance(&r, 0.4) ? 0.0 : uni(&r, al, ah);
		/* inside means also: no unavoidable velocity overshoot */
		if (v_peak(in->v0[i], in->a0[i], j) > vh) {
			in->a0[i] = sqrt(2.0 * j * (vh - in->v0[i])) * uni(&r, 0.0, 1.0);
		} else if (v_peak(in->v0[i], in->a0[i], j) < vl) {
			in->a0[i] = -sqrt(2.0 * j * (in->v0[i] - vl)) * uni(&r, 0.0, 1.0);
		}
		if (beyond_case && chance(&r, 0.6)) {
			g->beyond[i] = true;
			unsigned kind = below(&r, 4);
			/* keep braking physically sensible (durations well below the 1e5 s
			 * cap): the velocity swing of bringing a0 to 0 stays within
			 * 20 (vmax - vmin) */
			if ((kind == 1 || kind == 2) && 9.0 * fmax(ah, -al) * fmax(ah, -al) / (2.0 * j) > 20.0 * (vh - vl)) {
				kind = 0;
			}
			switch (kind) {
			case 0: in->v0[i] = chance(&r, 0.5) ? vh * uni(&r, 1.05, 3.0) : vl * uni(&r, 1.05, 3.0); break;
			case 1: in->a0[i] = chance(&r, 0.5) ? ah * uni(&r, 1.05, 3.0) : al * uni(&r, 1.05, 3.0); break;
			case 2:
				in->v0[i] = chance(&r, 0.5) ? vh * uni(&r, 1.05, 3.0) : vl * uni(&r, 1.05, 3.0);
				in->a0[i] = chance(&r, 0.5) ? ah * uni(&r, 1.05, 3.0) : al * uni(&r, 1.05, 3.0);
				break;
			default: /* inside v and a, but the velocity must overshoot */
				in->v0[i] = uni(&r, 0.5, 0.99) * vh;
				in->a0[i] = fmin(ah, sqrt(2.0 * j * (vh - in->v0[i])) * uni(&r, 1.2, 3.0));
				if (v_peak(in->v0[i], in->a0[i], j) <= vh * 1.01) {
					in->v0[i] = vh * uni(&r, 1.05, 2.0);
				}
				break;
			}
		}
		gen_target_va(&r, in, i, &in->vt[i], &in->at[i]);
	}
	if (g->collinear) {
		/* state = base + k * d along one direction d (scaled per DOF) */
		const double kp0 = uni(&r, -2.0, 2.0), kpt = uni(&r, -5.0, 5.0);
		const double kv0 = chance(&r, 0.5) ? 0.0 : uni(&r, -0.5, 0.5);
		const double ka0 = chance(&r, 0.5) ? 0.0 : uni(&r, -0.3, 0.3);
		const double kvt = chance(&r, 0.6) ? 0.0 : uni(&r, -0.3, 0.3);
		for (int i = 0; i < ndof; i++) {
			const double d = s * uni(&r, -1.0, 1.0);
			in->p0[i] = kp0 * d + s * 0.1 * (double)i;
			in->pt[i] = in->p0[i] + kpt * d;
			in->v0[i] = fmin(fmax(kv0 * d, vlo(in, i)), in->vmax[i]);
			in->a0[i] = 0.0;
			in->vt[i] = 0.0;
			in->at[i] = 0.0;
			g->beyond[i] = false;
		}
		/* one common velocity/acceleration factor keeps them collinear */
		double fv = 1.0;
		for (int i = 0; i < ndof; i++) {
			const double d = in->pt[i] - in->p0[i];
			const double cap = fmin(in->vmax[i], -vlo(in, i));
			const double kv = fmax(fabs(kv0), fabs(kvt));
			if (kv * fabs(d) > 0.0) {
				fv = fmin(fv, 0.9 * cap / (kv * fabs(d)));
			}
		}
		double fa = 1.0;
		for (int i = 0; i < ndof; i++) {
			const double d = in->pt[i] - in->p0[i];
			in->v0[i] = kv0 * fv * d;
			if (fabs(ka0 * d) > 0.0) {
				fa = fmin(fa, 0.5 * fmin(in->amax[i], -alo(in, i)) / fabs(ka0 * d));
			}
		}
		for (int i = 0; i < ndof; i++) {
			const double d = in->pt[i] - in->p0[i];
			in->a0[i] = ka0 * fa * d;
			if (v_peak(in->v0[i], in->a0[i], in->jmax[i]) > in->vmax[i] ||
			    v_peak(in->v0[i], in->a0[i], in->jmax[i]) < vlo(in, i)) {
				g->beyond[i] = true; /* allowed: braking, then phase may fall back */
			}
			in->vt[i] = kvt * fv * d;
		}
	}
	if (ndof > 1 && chance(&r, 0.2)) {
		bool any = false;
		for (int i = 0; i < ndof; i++) {
			in->selected[i] = chance(&r, 0.7);
			any = any || in->selected[i];
		}
		if (!any) {
			in->selected[below(&r, ndof)] = true;
		}
	}
	if (chance(&r, 0.1)) {
		in->min_duration_s = -1.0; /* marker: set from the first result */
	}
}

/* ---- checks ---- */

typedef struct checker {
	const otg_input_t *in;
	const gen_case_t *g;
	const otg_traj_t *tr;
	char why[320];
	bool failed;
	double t_inside[OTG_MAX_DOF]; /* per DOF: from here on within the limits */
} checker_t;

static bool cfail(checker_t *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static bool cfail(checker_t *c, const char *fmt, ...)
{
	if (!c->failed) {
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(c->why, sizeof c->why, fmt, ap);
		va_end(ap);
		c->failed = true;
	}
	return false;
}

static void seg_eval(const otg_segment_t *s, double dt, double *p, double *v, double *a)
{
	*p = s->p + dt * (s->v + dt * (s->a / 2.0 + dt * s->j / 6.0));
	*v = s->v + dt * (s->a + dt * s->j / 2.0);
	*a = s->a + dt * s->j;
}

static double seg_end(const otg_dof_traj_t *d, int k)
{
	return k + 1 < d->nseg ? d->seg[k + 1].t0_s : d->end_s;
}

static bool beyond_now(const otg_input_t *in, int i, double margin)
{
	const double v = in->v0[i], a = in->a0[i];
	const double vh = in->vmax[i] * (1.0 + margin), vl = vlo(in, i) * (1.0 + margin);
	const double ah = in->amax[i] * (1.0 + margin), al = alo(in, i) * (1.0 + margin);
	if (a > ah || a < al) {
		return true;
	}
	if (in->iface == OTG_IFACE_VELOCITY) {
		return false;
	}
	const double pk = v_peak(v, a, in->jmax[i]);
	return v > vh || v < vl || pk > vh || pk < vl;
}

/* Opposite signs (no product: it underflows at 1e-300 scales). */
static bool opposite(double x, double y)
{
	return (x < 0.0 && y > 0.0) || (x > 0.0 && y < 0.0);
}

/* Excess of x beyond [lo, hi] (0 inside). */
static double excess(double x, double lo, double hi)
{
	return x > hi ? x - hi : x < lo ? lo - x : 0.0;
}

/* Inside the limits, and no unavoidable velocity overshoot from here. */
static bool state_inside(const otg_input_t *in, int i, double v, double a, double tol_v, double tol_a)
{
	const double vh = in->vmax[i], vl = vlo(in, i);
	if (excess(a, alo(in, i) - tol_a, in->amax[i] + tol_a) > 0.0) {
		return false;
	}
	if (in->iface == OTG_IFACE_VELOCITY) {
		return true;
	}
	const double pk = v_peak(v, a, in->jmax[i]);
	return excess(v, vl - tol_v, vh + tol_v) == 0.0 &&
		excess(pk, vl - 1e-9 * (vh - vl), vh + 1e-9 * (vh - vl)) == 0.0;
}

/*
 * A segment of the braking prefix (before the state is first inside the
 * limits): the acceleration excess never grows and, while there is one, the
 * jerk points inwards; the velocity excess grows only while the
 * acceleration still points outwards and the jerk inwards (the unavoidable
 * overshoot while the acceleration is brought to 0).
 */
static bool check_braking_segment(checker_t *c, int i, int k, const otg_segment_t *s, double v1, double a1,
	double tol_v, double tol_a)
{
	const otg_input_t *in = c->in;
	const double ah = in->amax[i], al = alo(in, i), vh = in->vmax[i], vl = vlo(in, i);
	const double ea0 = excess(s->a, al, ah), ea1 = excess(a1, al, ah);
	if (ea1 > ea0 + tol_a) {
		return cfail(c, "dof %d: braking segment %d: acceleration excess grows from %.17g to %.17g", i, k,
			ea0, ea1);
	}
	if (ea0 > tol_a && !(opposite(s->j, s->a))) {
		return cfail(c, "dof %d: braking segment %d: a=%.17g beyond its limit, but j=%.17g", i, k, s->a,
			s->j);
	}
	if (in->iface == OTG_IFACE_VELOCITY) {
		return true;
	}
	const double ev0 = excess(s->v, vl, vh), ev1 = excess(v1, vl, vh);
	const bool a_out = (s->a > 0.0 && v1 > vh) || (s->a < 0.0 && v1 < vl);
	if (ev1 > ev0 + tol_v && !(a_out && opposite(s->j, s->a))) {
		return cfail(c, "dof %d: braking segment %d: velocity excess grows from %.17g to %.17g (a=%.17g, "
			"j=%.17g)", i, k, ev0, ev1, s->a, s->j);
	}
	return true;
}

/* The case's natural time: over the selected DOFs the largest of the
 * shorter of its jerk time (amax / jmax) and the time its motion takes at
 * that jerk (cbrt(|dp| / j), sqrt(|v| / j), |a| / j). Durations are
 * compared relative to max(T, this): a DOF that ends 1e-10 of it before
 * a short remaining duration is synchronized at any scale. */
static double t_natural(const otg_input_t *in)
{
	double tn = 0.0;
	for (int i = 0; i < in->ndof; i++) {
		if (!in->selected[i]) {
			continue;
		}
		const double j = in->jmax[i];
		const double tj = fmax(in->amax[i], -alo(in, i)) / j;
		double tm = fmax(fmax(sqrt(fabs(in->v0[i]) / j), sqrt(fabs(in->vt[i]) / j)),
			fmax(fabs(in->a0[i]) / j, fabs(in->at[i]) / j));
		if (in->iface == OTG_IFACE_POSITION) {
			tm = fmax(tm, cbrt(fabs(in->pt[i] - in->p0[i]) / j));
		}
		tn = fmax(tn, tm > 0.0 ? fmin(tj, tm) : tj);
	}
	return tn;
}

static bool check_dof(checker_t *c, int i)
{
	const otg_input_t *in = c->in;
	const otg_traj_t *tr = c->tr;
	const otg_dof_traj_t *d = &tr->dof[i];
	const double vh = in->vmax[i], vl = vlo(in, i), ah = in->amax[i], al = alo(in, i);
	const double jm = in->jmax[i];
	const double mag_v = fmax(fmax(vh, -vl), fmax(fabs(in->v0[i]), fabs(in->vt[i])));
	const double mag_a = fmax(fmax(ah, -al), fmax(fabs(in->a0[i]), fabs(in->at[i])));
	const double tol_v = 1e-12 * mag_v, tol_a = 1e-12 * mag_a;
	const double mag_p = fmax(fabs(in->p0[i]), fabs(in->pt[i])) + mag_v * d->end_s;
	bool inside = !beyond_now(in, i, -1e-9);
	c->t_inside[i] = inside ? 0.0 : d->end_s;
	const bool check_v = in->iface == OTG_IFACE_POSITION;
	if (d->nseg > OTG_MAX_SEGMENTS) {
		return cfail(c, "dof %d: nseg %u", i, (unsigned)d->nseg);
	}
	if (d->nseg == 0) {
		/* allowed for a DOF that needs no motion: ends at 0 in its start state */
		if (d->end_s != 0.0 || fabs(d->p_end - in->p0[i]) > 1e-12 * fabs(in->p0[i]) ||
		    fabs(d->v_end - in->v0[i]) > 1e-12 * mag_v || fabs(d->a_end - in->a0[i]) > 1e-12 * mag_a) {
			return cfail(c, "dof %d: no segments, but end %.17g at (%.17g, %.17g, %.17g)", i, d->end_s,
				d->p_end, d->v_end, d->a_end);
		}
	} else if (d->seg[0].t0_s != 0.0) {
		return cfail(c, "dof %d: first segment starts at %.17g", i, d->seg[0].t0_s);
	}
	const otg_segment_t *s0 = &d->seg[0];
	if (d->nseg > 0 && (fabs(s0->p - in->p0[i]) > 1e-12 * fmax(1e-300, fabs(in->p0[i])) ||
	    fabs(s0->v - in->v0[i]) > 1e-12 * mag_v || fabs(s0->a - in->a0[i]) > 1e-12 * mag_a)) {
		return cfail(c, "dof %d: first segment (%.17g, %.17g, %.17g) is not the start state", i, s0->p,
			s0->v, s0->a);
	}
	for (int k = 0; k < d->nseg; k++) {
		const otg_segment_t *s = &d->seg[k];
		const double t1 = seg_end(d, k);
		const double dt = t1 - s->t0_s;
		if (!(dt >= 0.0) || !isfinite(dt)) {
			return cfail(c, "dof %d: segment %d has length %.17g", i, k, dt);
		}
		if (!(fabs(s->j) <= jm * (1.0 + 1e-12))) {
			return cfail(c, "dof %d: segment %d jerk %.17g beyond jmax %.17g", i, k, s->j, jm);
		}
		double p1, v1, a1;
		seg_eval(s, dt, &p1, &v1, &a1);
		const double mp = fabs(s->p) + fabs(s->v) * dt + fabs(s->a) * dt * dt / 2.0 +
			fabs(s->j) * dt * dt * dt / 6.0 + 1e-300;
		const double mv = fabs(s->v) + fabs(s->a) * dt + fabs(s->j) * dt * dt / 2.0 + 1e-300;
		const double ma = fabs(s->a) + fabs(s->j) * dt + 1e-300;
		double pn, vn, an;
		if (k + 1 < d->nseg) {
			pn = d->seg[k + 1].p;
			vn = d->seg[k + 1].v;
			an = d->seg[k + 1].a;
		} else {
			pn = d->p_end;
			vn = d->v_end;
			an = d->a_end;
		}
		/* plus what the rounding of the absolute segment times (a few
		 * ulps of t1) does to a segment's end: a 1e-5 s jerk ramp at
		 * t = 316 s is known to 1e-8 of its length only */
		const double ut = 4.0 * 2.220446049250313e-16 * fabs(t1);
		const double up = ut * (fabs(v1) + fabs(vn)), uv = ut * (fabs(a1) + fabs(an)), ua = ut * fabs(s->j);
		if (fabs(p1 - pn) > 1e-10 * (mp + mag_p) + up || fabs(v1 - vn) > 1e-10 * (mv + mag_v) + uv ||
		    fabs(a1 - an) > 1e-10 * (ma + mag_a) + ua) {
			return cfail(c, "dof %d: discontinuity after segment %d at t=%.17g: (%.17g, %.17g, %.17g) "
				"vs (%.17g, %.17g, %.17g)", i, k, t1, p1, v1, a1, pn, vn, an);
		}
		if (!inside) {
			inside = state_inside(in, i, s->v, s->a, tol_v, tol_a);
			c->t_inside[i] = inside ? s->t0_s : d->end_s;
		}
		if (!inside) {
			if (!check_braking_segment(c, i, k, s, v1, a1, tol_v, tol_a)) {
				return false;
			}
			continue;
		}
		const double a_ends[2] = { s->a, a1 };
		for (int e = 0; e < 2; e++) {
			if (a_ends[e] > ah + tol_a || a_ends[e] < al - tol_a) {
				return cfail(c, "dof %d: segment %d: a=%.17g outside [%.17g, %.17g]", i, k, a_ends[e],
					al, ah);
			}
		}
		if (!check_v) {
			continue;
		}
		double vx[3] = { s->v, v1, s->v };
		int nv = 2;
		if (s->j != 0.0) {
			const double tx = -s->a / s->j;
			if (tx > 0.0 && tx < dt) {
				vx[nv++] = s->v - s->a * (s->a / (2.0 * s->j));
			}
		}
		for (int e = 0; e < nv; e++) {
			if (vx[e] > vh + tol_v || vx[e] < vl - tol_v) {
				return cfail(c, "dof %d: segment %d: v=%.17g outside [%.17g, %.17g]", i, k, vx[e], vl,
					vh);
			}
		}
	}
	/* The jerk sequence itself, integrated here from the start state, reaches
	 * the target relative to the motion's own magnitude (M: the sums of the
	 * per-segment terms without the offsets; 1e-6 M + 64 eps |offsets|):
	 * this can tell where the issue's figures at unit scale cannot, e.g. a
	 * 1e-11 motion at p = 0.03 (a gross error there passes the 1e-8).
	 * Segments are given by absolute start times, so each duration is known
	 * to a few ulps of those times only (a 5e-11 s ramp after 2.3 s carries
	 * 1e-5 of its length): that rounding, u, times the rates it multiplies,
	 * is allowed on top. */
	double Mp = 0.0, Mv = 0.0, Ma = 0.0;
	if (d->nseg > 0) {
		double p = in->p0[i], v = in->v0[i], a = in->a0[i];
		double ea = 0.0, ev = 0.0;
		for (int k = 0; k < d->nseg; k++) {
			const double dt = seg_end(d, k) - d->seg[k].t0_s, j = d->seg[k].j;
			const double u = 4.0 * 2.220446049250313e-16 * fmax(fabs(seg_end(d, k)), fabs(d->seg[k].t0_s));
			Mp += fabs(v) * dt + fabs(a) * dt * dt / 2.0 + fabs(j) * dt * dt * dt / 6.0;
			Mv += fabs(a) * dt + fabs(j) * dt * dt / 2.0;
			Ma += fabs(j) * dt;
			/* (dt + u: a segment shorter than u, e.g. a 2e-16 s pulse
			 * at t = 5.8 s, is dt = 0 here, and still changes v by
			 * up to j u^2 / 2) */
			Mp += 1e6 * u * (fabs(v) + fabs(a) * (dt + u) + fabs(j) * (dt + u) * (dt + u) / 2.0);
			Mv += 1e6 * u * (fabs(a) + fabs(j) * (dt + u));
			Ma += 1e6 * u * fabs(j);
			/* and the rounding of this integration itself: the error of
			 * a (a few eps of the accelerations summed so far) grows
			 * over a long segment like dt in v and dt^2 / 2 in p */
			ea += 4.0 * 2.220446049250313e-16 * (fabs(a) + fabs(j) * dt);
			ev += ea * dt + 4.0 * 2.220446049250313e-16 * (fabs(v) + fabs(a) * dt);
			Mp += 1e6 * (ev * dt + ea * dt * dt / 2.0);
			Mv += 1e6 * ea * dt;
			p += dt * (v + dt * (a / 2.0 + dt * j / 6.0));
			v += dt * (a + dt * j / 2.0);
			a += dt * j;
		}
		const double eps8 = 64.0 * 2.220446049250313e-16;
		const bool pos = in->iface == OTG_IFACE_POSITION;
		if ((pos && fabs(p - in->pt[i]) > 1e-6 * Mp + eps8 * (fabs(in->p0[i]) + fabs(in->pt[i]))) ||
		    fabs(v - in->vt[i]) > 1e-6 * Mv + eps8 * (fabs(in->v0[i]) + fabs(in->vt[i])) ||
		    fabs(a - in->at[i]) > 1e-6 * Ma + eps8 * (fabs(in->a0[i]) + fabs(in->at[i]))) {
			return cfail(c, "dof %d: the jerk sequence integrated from the start ends at (%.17g, %.17g, %.17g), "
				"target (%.17g, %.17g, %.17g)", i, pos ? p : in->pt[i], v, a, in->pt[i], in->vt[i], in->at[i]);
		}
	}
	/* target */
	/* relative to the DOF's values and to the motion's own magnitude (no
	 * absolute floor: at any scale, 1e-300 to 1e300) */
	/* plus 1e-10 of the DOF's own scales mag_p, mag_v (1e-12 of mag_a) and
	 * the rounding of the absolute segment times (a few ulps of the end
	 * time) times the rates: a DOF with almost no motion of its own,
	 * synchronized to a long duration, keeps the rounding of its limits'
	 * scale (seed 77896560 #144151: 2.2e-11 in v at vmax 10.6, jmax 2697) */
	const double ue = 8.0 * 2.220446049250313e-16 * d->end_s;
	if (in->iface == OTG_IFACE_POSITION) {
		const double tp = 1e-8 * (fmax(fabs(in->p0[i]), fabs(in->pt[i])) + Mp) + 1e-10 * mag_p + ue * mag_v;
		if (!(fabs(d->p_end - in->pt[i]) <= tp)) {
			return cfail(c, "dof %d: ends at p=%.17g, target %.17g", i, d->p_end, in->pt[i]);
		}
	}
	if (!(fabs(d->v_end - in->vt[i]) <= 1e-8 * (fmax(fabs(in->v0[i]), fabs(in->vt[i])) + Mv) + 1e-10 * mag_v +
		ue * mag_a)) {
		return cfail(c, "dof %d: ends at v=%.17g, target %.17g", i, d->v_end, in->vt[i]);
	}
	if (!(fabs(d->a_end - in->at[i]) <= 1e-10 * (fmax(fabs(in->a0[i]), fabs(in->at[i])) + Ma) + 1e-12 * mag_a +
		ue * jm)) {
		return cfail(c, "dof %d: ends at a=%.17g, target %.17g", i, d->a_end, in->at[i]);
	}
	const double T = tr->duration_s, tolT = 1e-9 * T + 1e-8 * t_natural(in);
	if (!(d->end_s <= T + tolT) || !(d->end_s >= tr->dof_min_duration_s[i] - tolT)) {
		return cfail(c, "dof %d: end %.17g outside [own minimum %.17g, duration %.17g]", i, d->end_s,
			tr->dof_min_duration_s[i], T);
	}
	bool must_end_at_T = false;
	switch (tr->sync_used) {
	case OTG_SYNC_TIME:
	case OTG_SYNC_PHASE: must_end_at_T = true; break;
	case OTG_SYNC_TIME_IF_NECESSARY:
		must_end_at_T = in->vt[i] != 0.0 || in->at[i] != 0.0;
		if (!must_end_at_T && fabs(d->end_s - tr->dof_min_duration_s[i]) > tolT) {
			return cfail(c, "dof %d: time_if_necessary with a resting target, but ends at %.17g, its "
				"minimum is %.17g", i, d->end_s, tr->dof_min_duration_s[i]);
		}
		break;
	case OTG_SYNC_NONE:
		if (fabs(d->end_s - tr->dof_min_duration_s[i]) > tolT) {
			return cfail(c, "dof %d: sync none, but ends at %.17g, its minimum is %.17g", i, d->end_s,
				tr->dof_min_duration_s[i]);
		}
		break;
	default: return cfail(c, "sync_used %d unknown", (int)tr->sync_used);
	}
	const bool resting = d->nseg == 0 && in->vt[i] == 0.0 && in->at[i] == 0.0 && d->v_end == 0.0 &&
		d->a_end == 0.0;
	if (must_end_at_T && fabs(d->end_s - T) > tolT && !resting) {
		return cfail(c, "dof %d: ends at %.17g, not at the duration %.17g", i, d->end_s, T);
	}
	return true;
}

/* Own evaluation from the segments at t (after end: target motion, j = 0). */
static void own_at(const otg_input_t *in, const otg_traj_t *tr, int i, double t, double *p, double *v,
	double *a, double *j)
{
	const otg_dof_traj_t *d = &tr->dof[i];
	if (!in->selected[i] || d->nseg == 0) {
		*p = in->p0[i] + t * (in->v0[i] + t * in->a0[i] / 2.0);
		*v = in->v0[i] + t * in->a0[i];
		*a = in->a0[i];
		*j = 0.0;
		return;
	}
	if (t >= d->end_s) {
		const double dt = t - d->end_s;
		*p = d->p_end + dt * (d->v_end + dt * d->a_end / 2.0);
		*v = d->v_end + dt * d->a_end;
		*a = d->a_end;
		*j = 0.0;
		return;
	}
	int k = d->nseg - 1;
	while (k > 0 && d->seg[k].t0_s > t) {
		k--;
	}
	seg_eval(&d->seg[k], t - d->seg[k].t0_s, p, v, a);
	*j = d->seg[k].j;
}

static bool close_to(double x, double y, double scale)
{
	return fabs(x - y) <= 1e-9 * scale + 1e-300;
}

static bool check_samples(checker_t *c)
{
	const otg_input_t *in = c->in;
	const otg_traj_t *tr = c->tr;
	const double T = tr->duration_s;
	for (int n = 0; n <= NSAMPLES + 1; n++) {
		const double t = n <= NSAMPLES ? T * (double)n / NSAMPLES : T * 1.25 + 0.01;
		otg_state_t st;
		otg_traj_at(tr, t, &st);
		for (int i = 0; i < in->ndof; i++) {
			double p, v, a, j;
			own_at(in, tr, i, t, &p, &v, &a, &j);
			const double sp = fabs(in->p0[i]) + fabs(in->pt[i]) + (fabs(in->v0[i]) + in->vmax[i] +
				fabs(in->vt[i])) * (t + 1.0) + (fabs(in->a0[i]) + in->amax[i]) * (t + 1.0) * (t + 1.0);
			const double sv = fabs(in->v0[i]) + in->vmax[i] + fabs(in->vt[i]) +
				(fabs(in->a0[i]) + in->amax[i] + fabs(in->at[i])) * (t + 1.0);
			const double sa = fabs(in->a0[i]) + in->amax[i] + fabs(in->at[i]) + in->jmax[i];
			if (!close_to(st.p[i], p, sp) || !close_to(st.v[i], v, sv) || !close_to(st.a[i], a, sa) ||
			    !(st.j[i] == j || (t > 0.0 && fabs(st.j[i] - j) <= in->jmax[i] * 1e-12) ||
				    n == 0 || n == NSAMPLES)) {
				return cfail(c, "otg_traj_at(%.17g) dof %d: (%.17g, %.17g, %.17g, %.17g) vs segments "
					"(%.17g, %.17g, %.17g, %.17g)", t, i, st.p[i], st.v[i], st.a[i], st.j[i], p, v, a, j);
			}
			if (!in->selected[i]) {
				continue;
			}
			if (fabs(st.j[i]) > in->jmax[i] * (1.0 + 1e-12)) {
				return cfail(c, "otg_traj_at(%.17g) dof %d: |j| %.17g > jmax", t, i, st.j[i]);
			}
			if (t >= c->t_inside[i] && t <= tr->dof[i].end_s) {
				const double vh = in->vmax[i], vl = vlo(in, i), ah = in->amax[i], al = alo(in, i);
				const double tv = 1e-12 * fmax(fmax(vh, -vl), fmax(fabs(in->v0[i]), fabs(in->vt[i])));
				const double ta = 1e-12 * fmax(fmax(ah, -al), fmax(fabs(in->a0[i]), fabs(in->at[i])));
				if (st.a[i] > ah + ta || st.a[i] < al - ta ||
				    (in->iface == OTG_IFACE_POSITION && (st.v[i] > vh + tv || st.v[i] < vl - tv))) {
					return cfail(c, "otg_traj_at(%.17g) dof %d: v=%.17g a=%.17g beyond the limits", t, i,
						st.v[i], st.a[i]);
				}
			}
		}
	}
	return true;
}

static bool check_phase_line(checker_t *c)
{
	const otg_input_t *in = c->in;
	const otg_traj_t *tr = c->tr;
	double dir[OTG_MAX_DOF], norm = 0.0;
	for (int i = 0; i < in->ndof; i++) {
		dir[i] = in->selected[i] ? in->pt[i] - in->p0[i] : 0.0;
		norm += dir[i] * dir[i];
	}
	norm = sqrt(norm);
	if (!(norm > 0.0)) {
		return true;
	}
	for (int n = 1; n < NSAMPLES; n++) {
		otg_state_t st;
		otg_traj_at(tr, tr->duration_s * (double)n / NSAMPLES, &st);
		double dot = 0.0;
		for (int i = 0; i < in->ndof; i++) {
			dot += (st.p[i] - in->p0[i]) * dir[i] / norm;
		}
		double dev = 0.0;
		for (int i = 0; i < in->ndof; i++) {
			if (in->selected[i]) {
				const double e = st.p[i] - in->p0[i] - dot * dir[i] / norm;
				dev += e * e;
			}
		}
		if (sqrt(dev) > 1e-8 * norm) {
			return cfail(c, "phase sync used, but off the straight line by %.3g (displacement %.3g)",
				sqrt(dev), norm);
		}
	}
	return true;
}

static bool check_case(checker_t *c, int rc)
{
	const otg_input_t *in = c->in;
	const otg_traj_t *tr = c->tr;
	if (rc != 0) {
		return cfail(c, "otg_calculate returned %d (%s), flags 0x%x", rc, primo_strerror(rc),
			(unsigned)tr->flags);
	}
	if (tr->flags & OTG_FLAG_FALLBACK) {
		return cfail(c, "fallback flag set");
	}
	if (tr->ndof != in->ndof) {
		return cfail(c, "ndof %u, expected %u", (unsigned)tr->ndof, (unsigned)in->ndof);
	}
	const double T = tr->duration_s;
	if (!(T >= 0.0) || !(T <= OTG_MAX_DURATION_S)) {
		return cfail(c, "duration %.17g", T);
	}
	bool clearly_beyond = false, all_inside = true;
	double max_end = 0.0;
	for (int i = 0; i < in->ndof; i++) {
		if (!in->selected[i]) {
			if (tr->dof[i].nseg != 0) {
				return cfail(c, "dof %d unselected but has %u segments", i, (unsigned)tr->dof[i].nseg);
			}
			continue;
		}
		clearly_beyond = clearly_beyond || beyond_now(in, i, 1e-6);
		all_inside = all_inside && !beyond_now(in, i, -1e-6);
		if (!check_dof(c, i)) {
			return false;
		}
		max_end = fmax(max_end, tr->dof[i].end_s);
	}
	if (clearly_beyond && !(tr->flags & OTG_FLAG_BRAKING)) {
		return cfail(c, "a DOF starts beyond its limits, but the braking flag is clear");
	}
	if (all_inside && (tr->flags & OTG_FLAG_BRAKING)) {
		return cfail(c, "every DOF starts inside its limits, but the braking flag is set");
	}
	/* the duration is the last end, or min_duration when that is longer (as
	 * in ruckig, also where the DOFs are not synchronized) */
	const double tolT = 1e-9 * T + 1e-8 * t_natural(in);
	if (fabs(max_end - T) > tolT && !(T > max_end && fabs(T - in->min_duration_s) <= tolT)) {
		return cfail(c, "duration %.17g, but the last DOF ends at %.17g (min_duration %.17g)", T, max_end,
			in->min_duration_s);
	}
	if (T < in->min_duration_s - tolT) {
		return cfail(c, "duration %.17g below min_duration %.17g", T, in->min_duration_s);
	}
	if (in->sync != OTG_SYNC_PHASE && tr->sync_used != in->sync) {
		return cfail(c, "sync_used %d, asked for %d", (int)tr->sync_used, (int)in->sync);
	}
	if (in->sync == OTG_SYNC_PHASE) {
		const bool fell_back = (tr->flags & OTG_FLAG_PHASE_FALLBACK) != 0;
		if (fell_back != (tr->sync_used == OTG_SYNC_TIME) ||
		    (tr->sync_used != OTG_SYNC_PHASE && tr->sync_used != OTG_SYNC_TIME)) {
			return cfail(c, "phase asked: sync_used %d with flags 0x%x", (int)tr->sync_used,
				(unsigned)tr->flags);
		}
		if (tr->sync_used == OTG_SYNC_PHASE && in->iface == OTG_IFACE_POSITION && !check_phase_line(c)) {
			return false;
		}
	} else if (tr->flags & OTG_FLAG_PHASE_FALLBACK) {
		return cfail(c, "phase_fallback flag without phase sync");
	}
	return check_samples(c);
}

/* ---- reporting ---- */

static void put_arr(const char *key, const double *x, int n)
{
	printf(",\"%s\":[", key);
	for (int i = 0; i < n; i++) {
		printf("%s%.17g", i ? "," : "", x[i]);
	}
	putchar(']');
}

static const char *sync_str(enum otg_sync s)
{
	static const char *const names[] = { "time", "phase", "time_if_necessary", "none" };
	return (unsigned)s < 4u ? names[s] : "?";
}

static void print_case(const otg_input_t *in, uint64_t seed, unsigned long idx, const char *why)
{
	const int n = in->ndof;
	printf("{\"case\":%lu,\"seed\":%llu", idx, (unsigned long long)seed);
	put_arr("p0", in->p0, n);
	put_arr("v0", in->v0, n);
	put_arr("a0", in->a0, n);
	put_arr("pt", in->pt, n);
	put_arr("vt", in->vt, n);
	put_arr("at", in->at, n);
	put_arr("vmax", in->vmax, n);
	put_arr("amax", in->amax, n);
	put_arr("jmax", in->jmax, n);
	if (in->has_vmin) {
		put_arr("vmin", in->vmin, n);
	}
	if (in->has_amin) {
		put_arr("amin", in->amin, n);
	}
	printf(",\"selected\":[");
	for (int i = 0; i < n; i++) {
		printf("%s%s", i ? "," : "", in->selected[i] ? "true" : "false");
	}
	printf("],\"sync\":\"%s\",\"interface\":\"%s\",\"min_duration\":%.17g,\"reason\":\"", sync_str(in->sync),
		in->iface == OTG_IFACE_VELOCITY ? "velocity" : "position", in->min_duration_s);
	for (const char *p = why; *p != '\0'; p++) {
		if (*p == '"' || *p == '\\') {
			putchar('\\');
		}
		putchar(*p);
	}
	printf("\"}\n");
}

static unsigned long env_ulong(const char *name, unsigned long dflt)
{
	const char *s = getenv(name);
	if (s == NULL || *s == '\0') {
		return dflt;
	}
	char *end = NULL;
	const unsigned long v = strtoul(s, &end, 0);
	return (end != NULL && *end == '\0') ? v : dflt;
}

#define MAX_KINDS 12

/* Failure reasons with the numbers taken out, counted (for the summary). */
typedef struct kinds {
	char text[MAX_KINDS][96];
	unsigned long count[MAX_KINDS];
	unsigned long other;
	int n;
} kinds_t;

static void kinds_add(kinds_t *k, const char *why)
{
	char buf[96];
	size_t o = 0;
	for (size_t i = 0; why[i] != '\0' && o + 2u < sizeof buf; i++) {
		const char ch = why[i];
		const bool starts_num = (ch >= '0' && ch <= '9') ||
			((ch == '-' || ch == '.') && why[i + 1] >= '0' && why[i + 1] <= '9');
		if (starts_num && (i == 0 || !((why[i - 1] >= 'a' && why[i - 1] <= 'z') || why[i - 1] == '_'))) {
			while (why[i + 1] != '\0' && strchr("0123456789.eE+-", why[i + 1]) != NULL) {
				i++;
			}
			buf[o++] = '#';
			continue;
		}
		buf[o++] = ch;
	}
	buf[o] = '\0';
	for (int i = 0; i < k->n; i++) {
		if (strcmp(k->text[i], buf) == 0) {
			k->count[i]++;
			return;
		}
	}
	if (k->n < MAX_KINDS) {
		memcpy(k->text[k->n], buf, o + 1u);
		k->count[k->n++] = 1;
	} else {
		k->other++;
	}
}

static void kinds_print(const kinds_t *k)
{
	for (int i = 0; i < k->n; i++) {
		printf("  %6lu x %s\n", k->count[i], k->text[i]);
	}
	if (k->other > 0u) {
		printf("  %6lu x (other kinds)\n", k->other);
	}
}

typedef struct stats {
	unsigned long cases, failed, beyond, velocity, phase_used, min_dur, sel;
	unsigned long max_printed;
	kinds_t kinds;
} stats_t;

/* Bit-identical results (doubles compared as values, padding ignored). */
static bool traj_equal(const otg_traj_t *x, const otg_traj_t *y)
{
	if (x->ndof != y->ndof || x->duration_s != y->duration_s || x->sync_used != y->sync_used ||
	    x->flags != y->flags) {
		return false;
	}
	for (int i = 0; i < x->ndof; i++) {
		const otg_dof_traj_t *a = &x->dof[i], *b = &y->dof[i];
		if (x->dof_min_duration_s[i] != y->dof_min_duration_s[i] || a->nseg != b->nseg ||
		    a->end_s != b->end_s || a->p_end != b->p_end || a->v_end != b->v_end || a->a_end != b->a_end) {
			return false;
		}
		for (int k = 0; k < a->nseg; k++) {
			const otg_segment_t *u = &a->seg[k], *w = &b->seg[k];
			if (u->t0_s != w->t0_s || u->p != w->p || u->v != w->v || u->a != w->a || u->j != w->j) {
				return false;
			}
		}
	}
	return true;
}

/* otg_calculate, the checks and (every 16th case) the cycle API; returns rc. */
static int calc_and_check(checker_t *c, unsigned long idx, otg_traj_t *tr)
{
	const otg_input_t *in = c->in;
	const int rc = otg_calculate(in, tr);
	bool ok = check_case(c, rc);
	if (ok && idx % 64u == 3u) {
		/* no hidden state: the same input gives the same trajectory, also
		 * after another calculation in between, into dirty storage */
		static otg_traj_t other, again;
		otg_input_t moved = *in;
		moved.pt[0] += 1.0;
		(void)otg_calculate(&moved, &other);
		memset(&again, 0xA5, sizeof again);
		const int rc2 = otg_calculate(in, &again);
		if (rc2 != rc || !traj_equal(tr, &again)) {
			ok = cfail(c, "a second calculation of the same input differs (rc %d vs %d)", rc2, rc);
		}
	}
	if (ok && idx % 16u == 0u) {
		/* the cycle API gives the trajectory's state one cycle later */
		const double dt = 0.001 * (1.0 + fmod((double)idx, 7.0));
		static otg_traj_t scratch;
		otg_state_t next, want;
		const int rc2 = otg_cycle(in, dt, &scratch, &next);
		otg_traj_at(tr, dt, &want);
		for (int i = 0; ok && i < in->ndof; i++) {
			const double sc = fabs(want.p[i]) + fabs(want.v[i]) + fabs(want.a[i]) + 1e-300;
			if (rc2 != 0 || fabs(next.p[i] - want.p[i]) > 1e-9 * sc ||
			    fabs(next.v[i] - want.v[i]) > 1e-9 * sc || fabs(next.a[i] - want.a[i]) > 1e-9 * sc) {
				ok = cfail(c, "otg_cycle(dt=%g) rc %d, dof %d: (%.17g, %.17g, %.17g) vs "
					"otg_traj_at (%.17g, %.17g, %.17g)", dt, rc2, i, next.p[i], next.v[i], next.a[i],
					want.p[i], want.v[i], want.a[i]);
			}
		}
	}
	return rc;
}

static void run_one(uint64_t seed, unsigned long idx, otg_traj_t *tr, stats_t *st)
{
	gen_case_t g;
	gen(seed, idx, &g);
	otg_input_t *in = &g.in;
	int rc;
	if (in->min_duration_s < 0.0) {
		in->min_duration_s = 0.0;
		rc = otg_calculate(in, tr);
		if (rc == 0) {
			rng_t r = { seed ^ idx };
			in->min_duration_s = fmin(tr->duration_s * uni(&r, 0.5, 3.0) + 1e-3, 0.5 * OTG_MAX_DURATION_S);
			st->min_dur++;
		}
	}
	checker_t c = { in, &g, tr, "", false, { 0.0 } };
	rc = calc_and_check(&c, idx, tr);
	st->cases++;
	for (int i = 0; i < in->ndof; i++) {
		if (g.beyond[i]) {
			st->beyond++;
			break;
		}
	}
	st->velocity += in->iface == OTG_IFACE_VELOCITY;
	st->phase_used += rc == 0 && tr->sync_used == OTG_SYNC_PHASE;
	for (int i = 0; i < in->ndof; i++) {
		if (!in->selected[i]) {
			st->sel++;
			break;
		}
	}
	if (c.failed) {
		st->failed++;
		kinds_add(&st->kinds, c.why);
		if (st->failed <= st->max_printed) {
			printf("FAIL case %lu (seed %llu): %s\n", idx, (unsigned long long)seed, c.why);
			print_case(in, seed, idx, c.why);
		}
	}
}

/*
 * OTG_RANDOM_REPLAY=FILE: checks the otg-solve input lines of FILE (e.g. the
 * failure lines printed by this test or by test_otg_oracle.py) instead of
 * the random cases.
 */
static unsigned long replay(const char *path, otg_traj_t *tr)
{
	FILE *f = fopen(path, "r");
	if (f == NULL) {
		printf("OTG_RANDOM_REPLAY: cannot open %s\n", path);
		return 1;
	}
	enum { LINE_MAX_BYTES = 1 << 20, TOKENS = 4096 };
	char *line = malloc(LINE_MAX_BYTES);
	json_tok_t *tok = malloc(TOKENS * sizeof *tok);
	unsigned long n = 0, failed = 0;
	while (line != NULL && tok != NULL && fgets(line, LINE_MAX_BYTES, f) != NULL) {
		n++;
		size_t len = strlen(line);
		while (len > 0u && (line[len - 1u] == '\n' || line[len - 1u] == '\r')) {
			line[--len] = '\0';
		}
		if (len == 0u) {
			continue;
		}
		gen_case_t g;
		memset(&g, 0, sizeof g);
		char msg[300];
		if (otg_problem_parse(line, len, tok, TOKENS, &g.in, msg, sizeof msg) != 0) {
			printf("REPLAY line %lu: %s\n", n, msg);
			failed++;
			continue;
		}
		checker_t c = { &g.in, &g, tr, "", false, { 0.0 } };
		(void)calc_and_check(&c, 0, tr);
		printf("REPLAY line %lu: %s\n", n, c.failed ? c.why : "ok");
		failed += c.failed;
	}
	free(line);
	free(tok);
	fclose(f);
	return failed;
}

static void test_random_cases(void **state)
{
	(void)state;
	const char *rp = getenv("OTG_RANDOM_REPLAY");
	if (rp != NULL && *rp != '\0') {
		static otg_traj_t rtr;
		const unsigned long failed = replay(rp, &rtr);
		assert_int_equal(failed, 0);
		return;
	}
	const uint64_t seed = env_ulong("OTG_RANDOM_SEED", DEFAULT_SEED);
	const unsigned long n = env_ulong("OTG_RANDOM_CASES", DEFAULT_CASES);
	const unsigned long first = env_ulong("OTG_RANDOM_FIRST", 0u);
	static otg_traj_t tr; /* test-local storage, too big for some stacks */
	stats_t st;
	memset(&st, 0, sizeof st);
	st.max_printed = env_ulong("OTG_RANDOM_PRINT", MAX_PRINTED);
	for (unsigned long idx = first; idx < first + n; idx++) {
		run_one(seed, idx, &tr, &st);
	}
	printf("otg random: seed %llu, %lu cases (%lu beyond limits, %lu velocity interface, %lu phase used, "
		"%lu min_duration, %lu with deselected DOFs): %lu failed\n", (unsigned long long)seed, st.cases,
		st.beyond, st.velocity, st.phase_used, st.min_dur, st.sel, st.failed);
	if (st.failed > 0u) {
		printf("failures by kind (# = a number):\n");
		kinds_print(&st.kinds);
		printf("(replay: OTG_RANDOM_SEED=%llu; each JSON line above is otg-solve input)\n",
			(unsigned long long)seed);
	}
	assert_int_equal(st.failed, 0);
}

/*
 * The cycle API in closed loop, as the controller uses it: every period the
 * state returned by otg_cycle() is fed back as the new start, with the same
 * target. Random cases that start inside the limits (time sync, both
 * interfaces, no min_duration; with sync none a DOF that has reached a target
 * acceleration keeps it and leaves its limits, by definition); dt = T/160,
 * 159 cycles. By the principle of
 * optimality each newly computed duration must be the previous one minus dt
 * (1e-7 max(1, T), plus the sensitivity of a jerk ramp to the rounding
 * errors of the fed-back state, see tolT); every step stays within the limits (1e-9 relative; the
 * full checks of check_case() on every 8th step); the trajectory computed
 * one period before the end lasts one period and passes check_case(), so it
 * reaches the target. (The end itself is left out: a state a rounding error
 * past a moving target needs a long way back, for ruckig as well.)
 * Each case runs twice: with its targets, and with every target at rest
 * (vt = at = 0: the controller's common case). Then the closed-loop cases
 * a soak found (closed_loop_regressions[]).
 * OTG_CYCLE_CASES overrides the count (default 400 per mode),
 * OTG_CYCLE_FIRST the first case index (default 0); OTG_CYCLE_TRACE=1 prints
 * every step's input as an otg-solve line ("reason": "step k").
 */
/* One closed-loop run of case idx of seed (at_rest: its targets' v and a
 * set to 0). Returns -1 when the case is not one for the closed loop (not
 * time sync, or starting beyond the limits), 0 when it passes, 1 when it
 * fails (printed); *steps counts the cycles. */
static int closed_loop_case(uint64_t seed, unsigned long idx, bool at_rest, unsigned long *steps, bool print)
{
	static otg_traj_t tr;
	gen_case_t g;
	gen(seed, idx, &g);
	otg_input_t in = g.in;
	bool skip = in.sync != OTG_SYNC_TIME;
	for (int i = 0; i < in.ndof; i++) {
		skip = skip || beyond_now(&in, i, 1e-6);
		if (at_rest) {
			in.vt[i] = 0.0;
			in.at[i] = 0.0;
		}
	}
	if (skip) {
		return -1;
	}
	g.in = in;
	in.min_duration_s = 0.0;
	const otg_input_t start = in;
	int rc = otg_calculate(&in, &tr);
	const double T0 = tr.duration_s;
	if (rc != 0 || !(T0 > 0.0)) {
		return 0; /* the random test reports calculation failures */
	}
	const double dt = T0 / 160.0;
	const int nsteps = 159; /* the last period is checked by a plain calculation */
	/* The fed-back state and the computed profiles carry rounding errors
	 * (taken as 1e-14 relative); where the rest of a profile is a short
	 * jerk pulse, the remaining time depends on them like
	 * cbrt(6 dp / j) + sqrt(4 dv / j) + da / j: allowed 4 times that. */
	double tolT = 1e-7 * T0;
	{
		double worst = 0.0;
		for (int i = 0; i < in.ndof; i++) {
			const double j = in.jmax[i];
			const double dp = in.iface == OTG_IFACE_POSITION ? 1e-14 * (fabs(in.p0[i]) + fabs(in.pt[i])) : 0.0;
			const double dv = 1e-14 * fmax(fmax(in.vmax[i], -vlo(&in, i)), fabs(in.vt[i]));
			const double da = 1e-14 * fmax(fmax(in.amax[i], -alo(&in, i)), fabs(in.at[i]));
			worst = fmax(worst, cbrt(6.0 * dp / j) + sqrt(4.0 * dv / j) + da / j);
		}
		tolT += 4.0 * worst;
	}
	double T_prev = T0;
	char why[400] = "";
	const bool trace = print && getenv("OTG_CYCLE_TRACE") != NULL;
	for (int k = 0; k < nsteps && why[0] == '\0'; k++) {
		otg_state_t next;
		if (trace) {
			char stepname[32];
			snprintf(stepname, sizeof stepname, "step %d", k);
			print_case(&in, seed, idx, stepname);
		}
		rc = otg_cycle(&in, dt, &tr, &next);
		(*steps)++;
		if (rc != 0) {
			snprintf(why, sizeof why, "step %d: otg_cycle returned %d", k, rc);
			break;
		}
		const double T = tr.duration_s;
		if (k > 0 && fabs(T - (T_prev - dt)) > tolT) {
			snprintf(why, sizeof why, "step %d: duration %.17g, expected %.17g - %.17g", k, T, T_prev, dt);
			break;
		}
		if (k % 8 == 0) {
			checker_t c = { &in, &g, &tr, "", false, { 0.0 } };
			if (!check_case(&c, rc)) {
				snprintf(why, sizeof why, "step %d: %s", k, c.why);
				break;
			}
		}
		for (int i = 0; i < in.ndof; i++) {
			if (!in.selected[i]) {
				continue;
			}
			const double vh = in.vmax[i], vl = vlo(&in, i), ah = in.amax[i], al = alo(&in, i);
			const double tv = 1e-9 * fmax(vh, -vl), ta = 1e-9 * fmax(ah, -al);
			if (next.a[i] > ah + ta || next.a[i] < al - ta ||
			    (in.iface == OTG_IFACE_POSITION && (next.v[i] > vh + tv || next.v[i] < vl - tv))) {
				snprintf(why, sizeof why, "step %d: dof %d leaves the limits: v=%.17g a=%.17g", k, i,
					next.v[i], next.a[i]);
				break;
			}
		}
		for (int i = 0; i < in.ndof; i++) {
			in.p0[i] = next.p[i];
			in.v0[i] = next.v[i];
			in.a0[i] = next.a[i];
		}
		T_prev = T;
	}
	if (why[0] == '\0') {
		/* one period before the end: the rest is one period long and
		 * reaches the target (check_case) */
		rc = otg_calculate(&in, &tr);
		checker_t c = { &in, &g, &tr, "", false, { 0.0 } };
		if (!check_case(&c, rc)) {
			snprintf(why, sizeof why, "last period: %s", c.why);
		} else if (fabs(tr.duration_s - (T_prev - dt)) > tolT) {
			snprintf(why, sizeof why, "last period: duration %.17g, expected %.17g", tr.duration_s,
				T_prev - dt);
		}
	}
	if (why[0] == '\0') {
		return 0;
	}
	if (print) {
		printf("FAIL closed loop%s, case %lu (dt %.17g): %s\n", at_rest ? " (targets at rest)" : "", idx, dt, why);
		print_case(&start, seed, idx, why);
		printf("input of the failing step (otg-solve line):\n");
		print_case(&in, seed, idx, why);
	}
	return 1;
}

/* Closed-loop cases a soak found (seed, case index; the seed as the
 * closed-loop test derives it, OTG_RANDOM_SEED ^ 0xC1C1E). */
static const struct {
	uint64_t seed;
	unsigned long idx;
	bool at_rest;
} closed_loop_regressions[] = {
	/* issue 11: seed 7 #6982, the remaining duration jumped from 1.99 s
	 * to 12.39 s at step 98 (a lower block edge 2.2e-10 s below it) */
	{ 7u ^ 0xC1C1Eu, 6982u, false },
	/* soak, seeds 161803 #548 and 31337 #278 (-m32): one period before the
	 * end a DOF ends 8.5e-10 s and 3.7e-11 s before the 0.2 s and 0.03 s
	 * left, its extremal profile within 1e-8 of the case's natural time */
	{ 161803u ^ 0xC1C1Eu, 548u, false },
	{ 31337u ^ 0xC1C1Eu, 278u, false },
	/* soak, seed 583425382 #316 (both modes): a DOF fed back at its
	 * target with v = -5e-14 cruised at it for 83 s and ended there; seed
	 * 3125397421 #2111 (targets at rest, velocity interface): a DOF ended
	 * 1.75e-11 off vt (the stretched pulse of the wrong jerk sign, its
	 * velocity change snapped away, see otg_pulse_stretch()) */
	{ 583425382u ^ 0xC1C1Eu, 316u, false },
	{ 583425382u ^ 0xC1C1Eu, 316u, true },
	{ 3125397421u ^ 0xC1C1Eu, 2111u, true },
	/* seed 583425379 #1760: at step 128 the duration jumped from 11.68 s
	 * to 11.76 s (a 3-arc root with an arc dropped, 5.8e-9 off, stood as
	 * a blocked interval's lower edge beside the exact one; Ruckig gives
	 * 11.6789 s); one period before the end, a DOF whose rest is one jerk
	 * ramp refused it by the fed-back state's rounding (position 1e-7 of
	 * the ramp's motion, velocity 4e-9 of its velocities) and took 3 arcs
	 * beyond the period, which the other DOFs' single ramps cannot meet:
	 * seeds 3125397415 #2218 (8.79 s instead of 0.079 s), 3125397424
	 * #3488 and 2048110749 #1678 (-m32: PRIMO_EINTERNAL), 2048110743
	 * #1685 (0.98 s instead of 0.021 s); seed 2048110743 #105 (targets at
	 * rest): a pulse of 2e-16 s at t = 5.8 s, dt = 0 in absolute time, the
	 * check's own rounding (see check_dof) */
	{ 583425379u ^ 0xC1C1Eu, 1760u, false },
	{ 3125397415u ^ 0xC1C1Eu, 2218u, false },
	{ 3125397424u ^ 0xC1C1Eu, 3488u, false },
	{ 2048110749u ^ 0xC1C1Eu, 1678u, false },
	{ 2048110743u ^ 0xC1C1Eu, 1685u, false },
	{ 2048110743u ^ 0xC1C1Eu, 105u, true },
	/* the soak after a first, looser merge of near-duplicate step-1
	 * candidates (see cand_add()): a DOF's minimum moved to the longer of
	 * two candidates 1.5 otg_dist_tol apart, beyond another DOF's single
	 * ramp that cannot stretch (seeds 202816249 #316, 202816255 #1662,
	 * 202816273 #624, 202816276 #1432, 202816287 #1028) */
	{ 202816249u ^ 0xC1C1Eu, 316u, false },
	{ 202816255u ^ 0xC1C1Eu, 1662u, false },
	{ 202816273u ^ 0xC1C1Eu, 624u, false },
	{ 202816276u ^ 0xC1C1Eu, 1432u, false },
	{ 202816287u ^ 0xC1C1Eu, 1028u, false },
	/* soak, seed 3159693881 #1427: at step 120 the duration jumped from
	 * 4.78 s to 34.89 s (vt = vmin, at = 0: the last pulse of family C
	 * made from the real velocity did not build; see step2bc_at()) */
	{ 3159693881u ^ 0xC1C1Eu, 1427u, false },
	/* soak, seeds 3830768777 #932 (targets at rest) and 3830768789 #800
	 * (-m32): a DOF fed back at its target with v = 1.8e-304 / 1.8e-307
	 * kept that velocity to the end (see the edge cases) */
	{ 3830768777u ^ 0xC1C1Eu, 932u, true },
	{ 3830768789u ^ 0xC1C1Eu, 800u, false },
	/* soak, seeds 1007118276 #805 and 3137440124 #481 (-m32, native as
	 * well): the last period planned 15.05 s instead of 0.061 s, and
	 * PRIMO_EINTERNAL: a one-ramp rest that misses pt by what step 2
	 * accepted earlier in the motion (see the edge cases) */
	{ 1007118276u ^ 0xC1C1Eu, 805u, false },
	{ 3137440124u ^ 0xC1C1Eu, 481u, false },
	/* soak, seeds 202816253 #590 (step 109) and 1007118309 #444 (step
	 * 158): PRIMO_EINTERNAL, no step-2 profile for a duration inside a
	 * DOF's valid range (see the edge cases) */
	{ 202816253u ^ 0xC1C1Eu, 590u, false },
	{ 1007118309u ^ 0xC1C1Eu, 444u, false },
	/* soak, seed 1903673129 #1178: at step 155 the duration jumped from
	 * 1.30 s to 17.59 s (a DOF's 3-arc minimum lost by the quartic's
	 * closed form, see the edge cases) */
	{ 1903673129u ^ 0xC1C1Eu, 1178u, false },
	/* soak, seed 3561939090 #882: the last period planned 10.28 s (a
	 * one-pulse rest the 3-arc closed forms lost, see the edge cases) */
	{ 3561939090u ^ 0xC1C1Eu, 882u, false },
	/* soak, seed 3769857020 #1180: at step 69 the duration jumped from
	 * 7.07 s to 7.64 s (a 3-arc family skipped, see the edge cases) */
	{ 3769857020u ^ 0xC1C1Eu, 1180u, false },
	/* soak, seed 3516878384 #1566: at step 18 the duration jumped from
	 * 10.2135 s to 10.2143 s (a step-2 sample lost, see the edge cases) */
	{ 3516878384u ^ 0xC1C1Eu, 1566u, false },
	/* soak, seed 3047665365 #637: at step 152 the duration jumped from
	 * 1.49 s to 45.93 s (a quartic root lost, see the edge cases) */
	{ 3047665365u ^ 0xC1C1Eu, 637u, false },
	/* soak of 1cbe247, seed 3612163252 #1197 (1 DOF, native and -m32): at
	 * step 69 the duration jumped from 0.174 s to 0.225 s (a 3-arc root
	 * near a double root given the wrong peak sign, see arc3_closed()) */
	{ 3612163252u ^ 0xC1C1Eu, 1197u, false },
	/* soak of 1cbe247 (native and -m32): the remaining duration jumped
	 * from 0.75 s to 46.7 s (seed 3612163120 #1296, step 156), 1.95 s to
	 * 32.05 s (3612163189 #2198, step 134), 5.32 s to 37.69 s (3612163332
	 * #382, step 118), 4.21 s to 35.12 s (3612163531 #897, step 127): a
	 * step-2 plateau-pulse root just outside its range, an arc clamped,
	 * ended 1e-12 off in v and a (see arcs5_cb()) */
	{ 3612163120u ^ 0xC1C1Eu, 1296u, false },
	{ 3612163189u ^ 0xC1C1Eu, 2198u, false },
	{ 3612163332u ^ 0xC1C1Eu, 382u, false },
	{ 3612163531u ^ 0xC1C1Eu, 897u, false },
	/* soak of 1cbe247, seed 3612163478 #323 (8 DOF, asymmetric
	 * acceleration limits): PRIMO_EINTERNAL at step 157 (a DOF snapped to
	 * its minimum 2.9e-10 s below the duration, then inside a blocked
	 * interval by 1.9e-10 s, see sync_all()) */
	{ 3612163478u ^ 0xC1C1Eu, 323u, false },
	/* soak of f1909a1, seed 1577948729 #58 (native and -m32): the
	 * last period PRIMO_EINTERNAL (a near-duplicate step-1 profile 2.2e-13
	 * off vt kept as a blocked interval's edge at step 138, see
	 * cand_add()); see the edge cases */
	{ 1577948729u ^ 0xC1C1Eu, 58u, false },
	/* soak of caf84c2, seed 3518129075 #1630 (native and -m32): the last
	 * period missed pt by 3.3e-8 and vt by 1.1e-7 (a 3-arc root polished
	 * in its arc times was taken by its position alone, 8.4e-10 off vt,
	 * see arc3_accept_rf()) */
	{ 3518129075u ^ 0xC1C1Eu, 1630u, false },
	/* soak of a2e4979 (native): the last period planned 18.06 s instead
	 * of 0.075 s (seed 1936660424 #197) and PRIMO_EINTERNAL (1936660444
	 * #2088), and (-m32) a DOF ended 1.5e-8 s before the last period's
	 * duration (1936660511 #1096): sync_all() took step 2's profile for
	 * DOFs 1e-12 T off their minimum (see sync_all()) */
	{ 1936660424u ^ 0xC1C1Eu, 197u, false },
	{ 1936660444u ^ 0xC1C1Eu, 2088u, false },
	{ 1936660511u ^ 0xC1C1Eu, 1096u, false },
	/* soak of a2e4979, seed 1936660386 #2237 (native): at step 69 the
	 * duration jumped from 6.87 s to 8.23 s (a 3-arc root at a peak of
	 * v ~ 0 given the wrong peak sign, see arc3_closed()) */
	{ 1936660386u ^ 0xC1C1Eu, 2237u, false },
	/* soak of a2e4979, seed 1936660487 #1870 (-m32 and native): at step
	 * 110 the duration jumped from 1.27 s to 7.16 s (a step-2 4-arc root
	 * next to the edge where an arc vanishes, lost between the samples,
	 * see step2_arc4()) */
	{ 1936660487u ^ 0xC1C1Eu, 1870u, false },
	/* soak of ead9424, seed 265692569 #615 (-m32 and native): at step
	 * 158 the duration jumped from 0.52 s to 64.6 s (Ruckig's own closed
	 * loop breaks at step 128, 5.57 s to 48.96 s): at step 102 a step-2
	 * plateau at a0 taken a rounding beyond its edge, 3.4e-13 off vt,
	 * which a later pulse peaking near 0 made a miss of 1.6e-10 that the
	 * end of the motion refused (see acc_samples()) */
	{ 265692569u ^ 0xC1C1Eu, 615u, false },
	/* soak of 3487dca, seed 2251913111 #644 (native; main too): the last
	 * period planned 34.54 s instead of 0.137 s; at step 33 DOF 7's rest
	 * was a plateau at its current acceleration, then a pulse, which the
	 * scan missed (see acc_samples()): it took another valid profile, 4
	 * arcs 9.6e-13 off pt, whose later states its last period refused */
	{ 2251913111u ^ 0xC1C1Eu, 644u, false },
	/* soak of s8-step2, seed 2221010614 #385 (native and -m32): at step
	 * 88 DOF 1 (vt = vmax) ended 1.07e-14 (2e-12 rel.) above vmax: family
	 * C's stretched pulse from a0 to 0 had a first ramp of -4e-12 s,
	 * snapped to 0, which dropped 2e-12 of its velocity change (see
	 * otg_pulse_stretch(); the edge cases) */
	{ 2221010614u ^ 0xC1C1Eu, 385u, false },
};

static void test_cycle_closed_loop(void **state)
{
	(void)state;
	const uint64_t seed = env_ulong("OTG_RANDOM_SEED", DEFAULT_SEED) ^ 0xC1C1Eu;
	const unsigned long n = env_ulong("OTG_CYCLE_CASES", 400u);
	const unsigned long first = env_ulong("OTG_CYCLE_FIRST", 0u);
	unsigned long failed = 0, steps = 0, done[2] = { 0, 0 }, nfail[2] = { 0, 0 };
	for (int mode = 0; mode < 2; mode++) {
		for (unsigned long idx = first; done[mode] < n && idx < first + 20u * n; idx++) {
			const int r = closed_loop_case(seed, idx, mode == 1, &steps, failed < MAX_PRINTED);
			if (r < 0) {
				continue;
			}
			done[mode]++;
			nfail[mode] += (unsigned long)r;
			failed += (unsigned long)r;
		}
	}
	unsigned long nreg = 0;
	for (size_t k = 0; k < sizeof closed_loop_regressions / sizeof closed_loop_regressions[0]; k++) {
		const int r = closed_loop_case(closed_loop_regressions[k].seed, closed_loop_regressions[k].idx,
			closed_loop_regressions[k].at_rest, &steps, true);
		nreg += r >= 0;
		failed += r > 0 ? 1u : 0u;
	}
	printf("otg cycle closed loop: %lu cases (%lu failed), %lu with targets at rest (%lu failed), %lu regression "
		"cases, %lu cycles: %lu failed\n", done[0], nfail[0], done[1], nfail[1], nreg, steps, failed);
	assert_int_equal(failed, 0);
}

/* 0 -> 1 at rest with all limits 1 (and the same problem scaled by s in p,
 * v, a, j): T = 4 (1/2)^(1/3) */
#define T_UNIT 3.1748021039363987

/* Deterministic edge cases in otg-solve's input format (the edge list of
 * tests/py/test_otg_oracle.py plus extreme scales, beyond-limit
 * combinations, 8 mixed DOFs, selection with phase, a long min_duration),
 * with the exact duration where it is known (-1: not checked). */
static const struct {
	const char *json;
	double duration_s;
} edge_cases[] = {
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", 0.0 },
	{ "{\"p0\":[1.0],\"pt\":[1.0],\"v0\":[0.5],\"vt\":[0.5],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", 0.0 },
	{ "{\"p0\":[1.0],\"pt\":[1.0],\"v0\":[0.5],\"vt\":[0.5],\"a0\":[0.2],\"at\":[0.2],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", 0.0 },
	{ "{\"p0\":[0.0],\"pt\":[2.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", 4.0 },
	{ "{\"p0\":[0.0],\"pt\":[1e-12],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[10000.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[5.0],\"v0\":[1.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[5.0],\"v0\":[1.0],\"vt\":[1.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[5.0],\"vt\":[-1.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[5.0],\"a0\":[1.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"v0\":[0.5],\"a0\":[1.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[3.0],\"v0\":[3.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[3.0],\"v0\":[-3.0],\"a0\":[-2.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[3.0],\"a0\":[3.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[3.0],\"v0\":[0.9],\"a0\":[0.9],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.001],\"vmax\":[0.001],\"amax\":[0.001],\"jmax\":[0.001]}", T_UNIT },
	{ "{\"p0\":[0.0],\"pt\":[1000.0],\"vmax\":[1000.0],\"amax\":[1000.0],\"jmax\":[1000.0]}", T_UNIT },
	{ "{\"p0\":[0.0],\"pt\":[1e-06],\"vmax\":[1000.0],\"amax\":[1000.0],\"jmax\":[10000.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[900.0],\"vmax\":[0.01],\"amax\":[0.1],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[1.0],\"vmax\":[1000000.0],\"amax\":[1000000.0],\"jmax\":[1000000.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[1.0],\"vmax\":[1.0],\"amax\":[1000000.0],\"jmax\":[1000000000.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[1.0],\"vmax\":[1000000.0],\"amax\":[1000000.0],\"jmax\":[0.001]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[2.0],\"vmax\":[1.0],\"vmin\":[-0.5],\"amax\":[1.0],\"amin\":[-2.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[-2.0],\"vmax\":[1.0],\"vmin\":[-0.5],\"amax\":[1.0],\"amin\":[-2.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"vt\":[0.5],\"at\":[0.5],\"interface\":\"velocity\",\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"v0\":[0.5],\"vt\":[-0.5],\"interface\":\"velocity\",\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"v0\":[-0.5],\"a0\":[3.0],\"vt\":[0.0],\"interface\":\"velocity\",\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,2.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"sync\":\"phase\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,2.0],\"v0\":[0.2,0.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"sync\":\"phase\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0,0.0],\"pt\":[1.0,0.0,-1.0],\"vmax\":[1.0,1.0,1.0],\"amax\":[1.0,1.0,1.0],\"jmax\":[1.0,1.0,1.0]}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,1e-09],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0]}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,3.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"min_duration\":10.0}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,3.0],\"vt\":[0.5,0.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"sync\":\"time_if_necessary\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,3.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"sync\":\"none\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,3.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"selected\":[false,true]}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[0.3,4.0],\"v0\":[1.0,0.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0]}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[0.05,1.5],\"v0\":[0.8,0.0],\"a0\":[0.5,0.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[2.0,2.0]}", -1.0 },
	{ "{\"p0\":[0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0],\"pt\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"vmax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"amax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"jmax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795]}", -1.0 },
	{ "{\"p0\":[0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0],\"pt\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"vmax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"amax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"jmax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"sync\":\"phase\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0],\"pt\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"vmax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"amax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"jmax\":[0.00031622776601683794,0.0031622776601683794,0.03162277660168379,0.31622776601683794,3.1622776601683795,31.622776601683793,316.22776601683796,3162.2776601683795],\"sync\":\"none\"}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[1e-06],\"vmax\":[1e-06],\"amax\":[1e-06],\"jmax\":[1e-06]}", T_UNIT },
	{ "{\"p0\":[0.0],\"pt\":[1000000.0],\"vmax\":[1000000.0],\"amax\":[1000000.0],\"jmax\":[1000000.0]}", T_UNIT },
	{ "{\"p0\":[1000000.0],\"pt\":[-1000000.0],\"v0\":[500000.0],\"vmax\":[1000000.0],\"amax\":[100000.0],\"jmax\":[10000.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"v0\":[2.0],\"a0\":[-3.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"v0\":[-2.0],\"a0\":[3.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[0.0],\"v0\":[2.0],\"a0\":[3.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[1.0],\"v0\":[1.0],\"a0\":[0.0],\"vt\":[1.0],\"at\":[0.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0],\"pt\":[1.0],\"vt\":[0.5],\"at\":[1.0],\"vmax\":[1.0],\"amax\":[1.0],\"jmax\":[1.0]}", -1.0 },
	{ "{\"p0\":[0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0],\"pt\":[1.0,-1.0,2.0,-2.0,0.0,0.001,1000.0,5.0],\"v0\":[0.1,-0.1,0,0,0.5,0,0,-0.2],\"vmax\":[1.0,1.0,1.0,1.0,1.0,1.0,1.0,2.0],\"amax\":[1.0,1.0,1.0,1.0,1.0,1.0,1.0,1.0],\"jmax\":[1.0,1.0,1.0,1.0,1.0,1.0,1.0,1.0],\"sync\":\"time\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0,0.0],\"pt\":[1.0,2.0,3.0],\"vmax\":[1.0,1.0,1.0],\"amax\":[1.0,1.0,1.0],\"jmax\":[1.0,1.0,1.0],\"selected\":[false,false,true],\"sync\":\"phase\"}", -1.0 },
	{ "{\"p0\":[0.0,0.0],\"pt\":[1.0,2.0],\"vmax\":[1.0,1.0],\"amax\":[1.0,1.0],\"jmax\":[1.0,1.0],\"min_duration\":50000.0}", -1.0 },	/* soak, seed 987654321 #383160 and #467300: DOFs with almost no motion
	 * of their own synchronized to several seconds end 3e-12 and 2e-14
	 * off in v, rounding of their velocity limits (see check_dof) */
	{ "{\"p0\":[451.3192476826294,1663.666955370221,44.332377969393654,-554.3940566455227,-577.9437637916351,-132.70321261322118,-1642.3098397720553,-2279.65074001695],\"v0\":[-144.04272556441657,0,216.1622638593837,0,-28.854075646755547,0,0,0],\"a0\":[-118.06064511086848,8412.659743904256,0,-0.26250565605378995,406.5595210113945,-16.92449160155695,0,-1839.3025865126708],\"pt\":[-1728.6021936705924,8322.054127188036,1576.0485472571147,-554.3940566455227,-224.82309394000458,-692.2343411241418,-2639.321664017184,-1672.3022382318545],\"vt\":[261.60976850062644,-5109.157397422028,0,0,0,-0.4202946648609318,-1871.9055928835771,-164.46827105458743],\"at\":[3.2890607102702063,-10610.679526965425,7.22080308127272,0,0,-23.540993330305817,0,0],\"vmax\":[350.13992080286306,17255.887111988755,261.9831001939441,29.53538459059074,185.64569702211227,7.158547141492369,1871.9055928835771,249.50598881027761],\"amax\":[2583.590735228122,23997.91539892257,19.10560785537944,57.096214434299014,794.0298964076528,626.3908000660789,220.30557873854025,2069.5646698632195],\"jmax\":[133.68454504463378,7648.742274682844,225.59945290368591,6868.299585386254,540.4494458909649,366.4921365293958,501.7353219705194,12996.763935034063],\"selected\":[true,true,true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[-0.15151056847538377,0.15563557037497025,0.07946603248366033,-0.202918976165877,0.34374272965227753,-0.33062110106925835,-0.06994516962264745],\"v0\":[0.013807917795415812,0.17117320746747894,-0.03613082726607318,0.27585157532488197,-0.11397773659862005,0.008656296389379986,0],\"a0\":[-0.012646993809300289,0.008273615234616893,0,0,0,7.833639093263811e-05,-0.00021074679485094672],\"pt\":[0.35979476768102747,-0.210581436487268,-0.29209592032279785,-0.8862594217938429,0.051665219951110564,-0.8478077450101655,-0.06994516962264745],\"vt\":[0,0.0020950459412470424,0,-0.3675309858554716,0.17866295912004032,-0.008817645139380104,0],\"at\":[0,0,0,0,-0.005491814598972289,0,0],\"vmax\":[0.016880450650644564,0.3999392945354184,0.05869732528155523,0.48533894446869,0.19891965001364992,0.009122826598437021,0.030396181604032516],\"amax\":[0.15564685976052722,0.12574245140924184,0.6541411807418032,0.09253914673922456,0.011516387849358288,0.02069015309626628,0.038841824102485496],\"jmax\":[0.978080793860834,0.031958460376339204,0.06785400632494248,0.012754229184150522,0.31384036694506373,0.017691145531058654,1.6199798435145059],\"selected\":[true,true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":138.99337225889917}", -1.0 },
	/* soak, seed 77896560 #144151: a DOF stopping from a0 = 0.2, synchronized
	 * to 20 s, ends 2.2e-11 off in v (vmax 10.6, jmax 2697) */
	{ "{\"p0\":[-358.8735401088857,-390.81287544849175,491.3771525323249,121.44281998199979,-162.1063954933307,-45.50064769130237,-424.9265731296516],\"v0\":[0,0,0,-18.045875216791494,-27.992268754672,39.86901866638411,118.95527550261897],\"a0\":[-8.168288406124136,26.180577037825515,0.19888737542781953,-240.17324410788706,0,4.516223616709048,0],\"pt\":[-770.0206135645606,83.14169143203628,491.3771525323249,1122.2301345486956,102.5255699601492,-45.50064769130237,-1020.3674443242879],\"vt\":[0.7313395361007089,0,0,36.18855658503892,0,14.258963456533039,0],\"at\":[3.251169173054521,0,0,0,0,0,0],\"vmax\":[20.56451829911637,18.644193750159456,10.586058236374678,98.71716261856969,24.656645986920623,107.88648464119673,476.0365728341828],\"amax\":[222.1294881478112,151.05973680191678,11.961880001296434,573.0472979994216,87.42776683968675,19.53507766313344,10.383676394464876],\"jmax\":[30.103534958063,918.0492815270107,2697.022996281689,1027.817259644917,460.94426345969424,200.26907532847727,3077.155094901257],\"vmin\":[-16.862428486975357,-29.882688007303724,-4.340132261865439,-46.68002566989019,-36.699336938836474,-100.62667980834652,-488.65497150066324],\"selected\":[true,true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	/* soak, seed 3081500412 #3302: a DOF at rest on its position with a
	 * target acceleration took "the rest is one jerk ramp" with the ramp's
	 * own velocity change (3e-11) left over, within 2e-13 vmax */
	{ "{\"p0\":[108.7259248792554,495.1413024860256],\"v0\":[0,0],\"a0\":[0,0],\"pt\":[108.7259248792554,495.1413024860256],\"vt\":[0,0],\"at\":[0,-0.00035406792456171843],\"vmax\":[168.38105150596692,560.0192782857631],\"amax\":[587.7626395622442,22.081412216254744],\"jmax\":[129.3656237058563,2118.384982081079],\"selected\":[true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	/* soak, seeds 2230877203 #208847, 2230877208 #66423, 583425380 #335604,
	 * 583425383 #223320, 3125397409 #176558, 3125397416 #146134 (were
	 * open-cases.jsonl): a stretched pulse ramps from a large acceleration
	 * to a small plateau held for 600..1900 s, then a pulse to vt at a
	 * velocity limit; the plateau as integrated carried eps |ab| and the
	 * end overshot the limit by 1e-12..4e-12 of it */
	{ "{\"p0\":[-0.014726927792999868,-0.012134480852534862,-0.0035636769213423843,-0.015820796292953375,-0.0021187331098230728],\"v0\":[0.001978414341307782,0,-0.008710155361170265,-0.006519810826415,0.0007782217934241758],\"a0\":[0.00030025100356943546,0.022566250285042444,-0.0005563437094021884,0.0023148574759172774,-0.02272423470289563],\"pt\":[-0.03135306579522231,-0.05069662360909437,0.01134191857626239,-0.04721066446723489,-0.020042252174732454],\"vt\":[-0.008922858086616508,0,-0.0019856159751451942,0,0.0006786666141484609],\"at\":[-0.0002157863334080438,0,0,0.001948359614327549,0],\"vmax\":[0.01164547427423579,0.011470723761402166,0.004510909772565464,0.01350395255448234,0.0006786666141484609],\"amax\":[0.00044213822011463503,0.007731719036954334,0.0028702112309060023,0.03268979373750512,0.0078108985731646305],\"jmax\":[0.03453726967617864,0.0006506542914452639,0.008838903551883891,0.0007736965034257328,0.09038512313612634],\"selected\":[true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[1176.96906563688,-1415.0607922942054,-1245.175964447299,60.485759080077656,82.19682264586075,-683.7623858818778,261.02091556256534,-0.8862862334731847],\"v0\":[504.4876660786731,79.80278621808093,2.8497299983487707,-443.797586965757,-1817.6286607803997,-100.52347280904445,32.797886404365734,276.93943222368074],\"a0\":[1757.6250660790072,-7.648488428311531,0,0,-4055.186637473193,0,654.1981809606758,-81.36860478359912],\"pt\":[1176.96906563688,366.9543475554892,-3657.554565217373,2267.3418158119625,-1364.717949366642,-3806.2250521506307,3491.6842581615106,-1974.5667357931645],\"vt\":[0,0,-45.64083475031879,270.8246350241548,0,0,-77.25125605888891,0],\"at\":[0,0,0,7.422369075570657,0,0,0,25.77988396859665],\"vmax\":[1326.6082472039338,183.38514001882268,109.51416934678674,345.1382496267928,815.3145957267701,39.686013652400014,62.1880656748504,400.82417689268004],\"amax\":[716.9092202116726,70.3973400159542,1933.3741751777793,65.34677457522075,1722.1865107556982,316.6151603749171,654.1981809606758,83.32584275364638],\"jmax\":[79.49357023833578,5396.35943677101,539.3290401541094,74.67244633390106,6962.35460300245,3924.0449398047163,1651.5513663276233,56.0074968457633],\"vmin\":[-702.5845603457651,-67.1441770834932,-49.828512076596176,-309.8074747557651,-999.5831417054599,-35.341998281270335,-77.25125605888891,-377.4315016278096],\"selected\":[true,true,true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":1691.7931137252544}", -1.0 },
	{ "{\"p0\":[12.062239410942624,0.8612659379897547,4.9083457174312475,-12.299003660955137,-21.680065034012273],\"v0\":[27.94595589046314,0.7410913835713027,39.94947000581245,48.91032930888509,0],\"a0\":[-22.335050471335745,22.563835994866984,2.6321428178140422,1.0389975387768446,-2.0376562294467107],\"pt\":[0.04865753940262252,-27.184082081640703,-34.90264265569782,-7.088829502615026,19.729626048436273],\"vt\":[-16.813315508823376,0.6553302039288117,-19.289271742793954,0,19.1893154505658],\"at\":[0,0,0,0,0],\"vmax\":[35.163784653813146,0.6553302039288117,37.35765698804255,24.449705372240487,23.434446019296814],\"amax\":[11.194847460920416,11.591302164236298,2.6321428178140422,2.1576824069953173,19.04418888573945],\"jmax\":[0.5203159678448793,63.356640144116874,24.81742842509,43.95885556526871,13.102317218841975],\"selected\":[true,true,true,true,true],\"sync\":\"phase\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[0.07399008086640149,-0.6455284366943685,-0.458953552634596,-0.016127982269232136,-0.039952233013582625],\"v0\":[-0.007430157652800908,0.21602551676335074,0.010127311293643533,0.005191962668469805,0],\"a0\":[-0.040929625086404534,0.2817599211653973,0,-0.008638318675846229,0.03096121847088973],\"pt\":[0.09102617385443129,-0.6455284366943685,0.8951254291786097,-0.007808118957778455,-0.01930791929615908],\"vt\":[0.002622575780049676,0,0,0,-0.0029212194895536212],\"at\":[0,-0.11796054188229921,-0.0009824511818399273,0,0],\"vmax\":[0.012795452912617421,0.09084557560585012,0.029453808149046218,0.009430368292329025,0.0029212194895536212],\"amax\":[0.014876404479101069,0.2416708391643254,0.1328898639092704,0.016033124175962345,0.07028926050317587],\"jmax\":[0.002681427565560101,7.642882817801791,0.5797517804326231,0.010691973674045605,0.2260301695045325],\"selected\":[true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[3.641895378659981,-0.05820957291995051,1.5518575666107974,-1.4272001268528125,-0.13786279816713476,-0.0016495030199680427,0.0011114378212193864,6.099247409700438],\"v0\":[-36.46837263522706,0.03041774751383103,-0.4619982348880642,0.06506728411760956,-0.01737004084313647,0,0.026185253285288076,8.665793805182382],\"a0\":[-0.12887827277348007,0.22728710202983182,0.020576828579290468,0.03083506236931894,0,8.517457282508564,-0.12510342347659578,3.5494312418064267],\"pt\":[9.330054516971185,-1.2958263544793045,3.9855186500380184,-1.4237245090998085,0.1565767614551451,-5.7014757115710335,0.07187531929170457,-6.730717529825218],\"vt\":[0,0.025682088584041363,-0.19967273351657358,0,0,0.9913973468050283,0,-0.8138656908161139],\"at\":[0,0,0,0,-0.00936644518808663,-2.054863140349445,0,0],\"vmax\":[14.286880501549255,0.025682088584041363,0.19967273351657358,0.07706486376736349,0.010183812304701105,1.6019686545139664,0.03171360666902501,2.926567923120093],\"amax\":[1.4948458945569014,0.22728710202983182,0.14575540798312808,0.045149094570193046,0.19803522694051992,2.99927924552338,0.026014533028443098,1.949904559601534],\"jmax\":[1.9063436355233496,5.026127773036665,0.37450525519060907,0.05644288286912888,0.2737921634160615,8.261179483063815,0.006688583669782678,0.3868052463011919],\"amin\":[-2.695731481756477,-0.4401122844417686,-0.16525390083336897,-0.06237783438447927,-0.07605802156225992,-2.2910889170695103,-0.04295167203398367,-2.4984303764705245],\"selected\":[true,true,true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[-0.0923911714178216,0.047496623608776115,0.030757040830390762,0.025622213364485894,0.05941302430169701,-0.017060402848287404,0.050495634112109423,-0.0038285323578522777],\"v0\":[0.122969057027837,0.034511492836555045,-0.00478257644501031,-0.0011563114366252025,0.04538684399384326,0.08629147280420094,-0.03236318441384413,-0.04292450835916551],\"a0\":[0.05994494719185045,0.019510191683956637,-0.014400700999919887,0.03337859983388925,0,-0.12632152349871562,-0.2696906224097974,-0.190295798639621],\"pt\":[-0.011406276923609363,-0.03889075072340403,-0.04565678387433637,-0.07832059166930273,-0.02971480962102696,-0.04362500235644659,0.2206933802527085,-0.02043830671314313],\"vt\":[-0.008317109515458419,0.010163978114488818,0,-0.002142876502759542,0.009967241130765738,0,0,-0.04550219731671575],\"at\":[0.005589028771222027,0,0,0,0,-0.022280024934041187,0.04769217343005449,0],\"vmax\":[0.0653306578826797,0.03536893124243455,0.004024838963277833,0.001974642192447588,0.01571785239080089,0.0636251296081366,0.041629646833383736,0.039488682703741125],\"amax\":[0.02329091870396472,0.1774587189096388,0.023807408228560294,0.013114099785961427,0.10448426190039545,0.0720070139257129,0.10560073824076685,0.06362176238998031],\"jmax\":[0.006209862378190738,0.10129035565737489,0.06092954963305565,0.19607516820644172,0.18563287924899527,0.06261742509876891,0.11030597953716746,0.016055920350021624],\"vmin\":[-0.03140078638088637,-0.04244687384174244,-0.002453695482315655,-0.002142876502759542,-0.011648906484966437,-0.026052179962436296,-0.013561115872391177,-0.07322049047301633],\"selected\":[true,true,true,true,true,true,true,true],\"sync\":\"time_if_necessary\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	/* soak, closed loop: the inputs of seeds 3830768777 #932 step 24 (targets
	 * at rest) and 3830768789 #800's last period (were open-cases.jsonl):
	 * a DOF at its target with v0 = -1.8e-304 / 1.8e-307 kept v0 to the
	 * end: otg_pulse_make()'s 1e-300 floor on its tolerance let the pulse
	 * of the wrong jerk sign through as a zero pulse that drops dv */
	{ "{\"p0\":[-0.010722435240423572,-0.005871488141666696,0.05173639718309461,-0.4131413458846789],\"v0\":[0.0019338044418948366,8.129840536207533e-06,-1.8227805048890994e-304,-0.02804127031830612],\"a0\":[0,0,0,0.001761534960061699],\"pt\":[0.09593145201040283,-0.005422047669849047,0.051736397183094605,-0.01033452187452858],\"vt\":[0,0,0,0],\"at\":[0,0,0,0],\"vmax\":[0.005453697437385311,0.011694603597799537,0.003844436217694937,0.07875787427490986],\"amax\":[0.03780305305651513,0.01388019098615308,0.006597082203709874,0.001761534960061699],\"jmax\":[0.08582541415479003,0.02104370933420325,0.04035784756235305,0.045223618172915585],\"amin\":[-0.06505137102603335,-0.008341952997074105,-0.007568537146337115,-0.0014921657140658533],\"selected\":[true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[10.062787089002743,11.822568529986373],\"v0\":[1.7800590868057611e-307,0.010513937812051484],\"a0\":[0,-0.22878307284388846],\"pt\":[10.062787089002745,11.822806578672573],\"vt\":[0,0],\"at\":[0,0.1418263466473604],\"vmax\":[4.220394744260022,0.341726190507301],\"amax\":[0.4712347943160147,0.22878307284388846],\"jmax\":[41.431342370652466,22.695612437859992],\"selected\":[true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	/* soak, seed 3159693872 #154258 (was open-cases.jsonl): velocity
	 * interface, a0 = 1.2e-8 to rest: the single ramp a0 -> 0 (dv 4e-16,
	 * within 2e-14 of the velocity range) ended all its dv off vt; now
	 * the two-ramp pulse of 1.6167e-7 s that Ruckig gives */
	{ "{\"p0\":[0.007133543649573378],\"v0\":[0],\"a0\":[1.1881210424506195e-08],\"pt\":[0.006630379422699557],\"vt\":[0],\"at\":[0],\"vmax\":[0.04241929398403864],\"amax\":[0.059017906242976],\"jmax\":[0.177423024025843],\"vmin\":[-0.008824874246655113],\"amin\":[-0.05639890449637765],\"selected\":[true],\"sync\":\"phase\",\"interface\":\"velocity\",\"min_duration\":0}", -1.0 },
	/* soak, the last periods of seeds 1007118276 #805 (was open-cases.jsonl)
	 * and 3137440124 #481 (-m32; both native as well): the rest of a DOF
	 * is one jerk ramp whose end misses pt by 6.1e-9 (3.6e-10), what step
	 * 2 accepted 100 periods before, 1.3e-7 (1.1e-7) of the ramp's own
	 * motion; refused, that DOF took 0.06148 s (3 arcs) and another DOF,
	 * a single ramp as well, 15.05 s; PRIMO_EINTERNAL for #481 */
	{ "{\"p0\":[257.0084161364052,69.63184338250203,1072.854802870603,-982.3931746311443,1575.5546512863268],\"v0\":[-659.2123455048056,0.3194108871715282,0.48252636784168357,8.906297019206045,6.165439737689493],\"a0\":[-5.767863309693759,-10.4020411306208,-15.714114097189281,20.22496850774565,-127.75866909388078],\"pt\":[216.51687959306003,69.63838204918505,1072.8646806867791,-981.8096208830486,1575.7071033281104],\"vt\":[-659.3894567384272,0,0,9.936775693025961,0],\"at\":[0,0,0,0.9630422864353925,0],\"vmax\":[1484.4151095799411,513.3486115271921,923.762075983025,25.36793496787114,543.2230000305663],\"amax\":[565.650450035666,226.65500945505926,135.329632264409,20.22496850774565,127.75866909388078],\"jmax\":[93.91907695213852,169.37816466007894,255.8755316978871,876.7068508021183,4856.03315012985],\"selected\":[true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 0.061413117514275153 },
	{ "{\"p0\":[-254.56163705099576,-21.122002695021752,-127.28379971719254],\"v0\":[0.7753775261291668,-14.82389054333413,-0.03192761355420784],\"a0\":[-18.107961209677455,-7.008887164116198,1.510993684623303],\"pt\":[-254.54518182922436,-21.75471808270377,-127.28424947495259],\"vt\":[0,-15.115173134859006,0],\"at\":[-18.58725071480711,-4.766075395033292,0],\"vmax\":[55.57116446062337,17.40295892078409,94.95465787669768],\"amax\":[176.88400999911102,7.008887164116198,13.691585259040405],\"jmax\":[11.341333331980044,511.62383936242253,35.75434648592144],\"selected\":[true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 0.042260419588942819 },
	/* soak, closed loop (were open-cases.jsonl): the inputs of seeds
	 * 202816253 #590 step 109 and 1007118309 #444 step 158, PRIMO_EINTERNAL:
	 * a DOF's only profile for the sync duration is a pulse to the
	 * acceleration limit and the ramp back paused at a free acceleration
	 * (step2_rpause(); Ruckig's duration for #590), and #444's DOF 3
	 * alone with min_duration in (its minimum 0.488129, 0.492290), where
	 * only that family exists (those ended at 0.492290 before) */
	{ "{\"p0\":[3.388412120879381,4.861693570624166,4.73519073584826],\"v0\":[-0.047680659681776434,-0.2506096483432533,0.7937394991536828],\"a0\":[0,-0.7252919863824412,0.32890339105874794],\"pt\":[3.3120800576507663,4.313760861897297,5.802523220415143],\"vt\":[-0.23734721560088423,-0.42063253150367963,0.929167299356479],\"at\":[0,0.671026769471475,0],\"vmax\":[1.8181737810208651,10.58781467409421,1.1113075137313315],\"amax\":[1.3075966931231269,0.7978211850205691,0.32890339105874794],\"jmax\":[14.567691236959268,1.504946668728912,16.27279240350091],\"selected\":[true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 1.1338828328611013 },
	{ "{\"p0\":[0.38919339689436966,-0.3136731623467947,-0.8776571380334883,0.11734483858880101,-0.5989524599651903,0.14389041762196975],\"v0\":[-0.08553598878825042,-0.048198528039604414,-0.08848068817525558,0.003656276100473656,0.15186926190868275,-0.0005535154900969505],\"a0\":[-0.23985161755172568,-0.1635098117640054,0.1760481718767436,-0.013369016161772973,0.11830944398286045,0.005328582637940203],\"pt\":[0.3205600413011517,-0.35184507349342053,-0.8994593568684391,0.11794746832664066,-0.5113418380886516,0.14392190073074118],\"vt\":[-0.17909613741810398,-0.09353179823449018,0,0,0.20183370289682845,0],\"at\":[-0.0222099242089267,0,0.1864803893891841,0,0.052737732404214976,-0.0030606846545152555],\"vmax\":[0.5491276262497116,0.11077677177538929,0.9284183215054458,0.044018168369762176,0.34268662644628056,0.338639672422027],\"amax\":[0.23985161755172568,0.1646487675521439,0.26219642478280764,0.013374283618845632,0.11830944398286045,0.3335175129619341],\"jmax\":[1.007021054413323,0.3868854617257028,0.021371764187159286,0.031142582459225597,0.27611240100407336,0.01718651303637822],\"selected\":[true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 0.48813085442464477 },
	{ "{\"p0\":[0.11734483858880101],\"v0\":[0.003656276100473656],\"a0\":[-0.013369016161772973],\"pt\":[0.11794746832664066],\"vt\":[0],\"at\":[0],\"vmax\":[0.044018168369762176],\"amax\":[0.013374283618845632],\"jmax\":[0.031142582459225597],\"min_duration\":0.4882}", 0.4882 },
	{ "{\"p0\":[0.11734483858880101],\"v0\":[0.003656276100473656],\"a0\":[-0.013369016161772973],\"pt\":[0.11794746832664066],\"vt\":[0],\"at\":[0],\"vmax\":[0.044018168369762176],\"amax\":[0.013374283618845632],\"jmax\":[0.031142582459225597],\"min_duration\":0.489}", 0.489 },
	/* soak, seed 1903673129 #1178 (closed loop, step 155): the duration
	 * jumped from 1.30 s to 17.59 s; DOF 1's minimum, 3 arcs -j, +j, -j
	 * of 1.2205 s (Ruckig's), was missed for 1.3068 s: the step-1 quartic
	 * has a root at 1.2e7 and Ferrari's closed form lost the one at
	 * a2 = -17.32 (see otg_poly_roots_fast()); the step input, and DOF 1
	 * alone */
	{ "{\"p0\":[552.5501550247178,-352.9383810364018,-128.61856437554587,379.28621005675063,928.6829135664617,-779.4247302863554],\"v0\":[9.969254025130335,-15.01596764027803,-62.10391481669352,17.635301242741463,15.430603471421286,-0.41013355876613566],\"a0\":[0,0,-1.405723508798367,0,0,51.248786997310084],\"pt\":[562.4052869559956,-376.3552176524344,-207.76121627955246,400.4595928532456,947.3550722816083,-726.2085752998794],\"vt\":[0,-17.931067909169496,-57.59791018725808,13.664454342464673,0,66.60489744313952],\"at\":[-13.916703614072985,15.960401568788953,8.3411568642368,0,0,0],\"vmax\":[74.44002209338154,42.00543226466178,66.80547410197418,17.635301242741463,31.832531334041054,371.3651477089414],\"amax\":[16.73917761640757,86.67614016067299,32.27065838939634,607.6650115620813,169.20259272649082,195.08608687260187],\"jmax\":[48.5450537060705,43.689135702530415,7.500973124730901,20.627820909370616,1933.995690603265,96.06983080818718],\"selected\":[true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 1.2994154506302151 },
	{ "{\"p0\":[-352.9383810364018],\"v0\":[-15.01596764027803],\"a0\":[0],\"pt\":[-376.3552176524344],\"vt\":[-17.931067909169496],\"at\":[15.960401568788953],\"vmax\":[42.00543226466178],\"amax\":[86.67614016067299],\"jmax\":[43.689135702530415]}", 1.2205050027342392 },
	/* soak, seed 3561939090 #882 (-m32 and native), the last period: a
	 * DOF's rest is the pulse -4.06 -> 1.15 -> 0 of its velocity change,
	 * within the 3-arc families' acceptance, and their closed forms lost
	 * it (8.18 s, 10.28 s in all); the input, and that DOF alone */
	{ "{\"p0\":[213.10426797639698,269.96486973705896,155.26864501794896,569.193085176426],\"v0\":[-127.65000083028302,85.5383911754586,0.731629771160073,-295.9375859929619],\"a0\":[-1.8848421686190084,43.83215622832253,-23.729130737003654,-4.05968537901346],\"pt\":[207.39661924924803,273.8179274324991,155.28183685790154,555.9616941529407],\"vt\":[-127.69213028744353,86.51811509022829,0,-295.9863106899024],\"at\":[0,0,-6.514912594135154,0],\"vmax\":[130.93301222589542,91.54405590572387,14.971749184017863,299.57268695843413],\"amax\":[78.33813345338284,317.6850506813395,23.729130737003654,323.05590568988265],\"jmax\":[42.16325393258275,980.5098613295042,450.151701822335,142.1265702543944],\"selected\":[true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 0.044703432598861337 },
	{ "{\"p0\":[569.193085176426],\"v0\":[-295.9375859929619],\"a0\":[-4.05968537901346],\"pt\":[555.9616941529407],\"vt\":[-295.9863106899024],\"at\":[0],\"vmax\":[299.57268695843413],\"amax\":[323.05590568988265],\"jmax\":[142.1265702543944]}", -1.0 },
	/* soak, seed 3769857020 #1180 (-m32 and native), closed loop step 69:
	 * 7.64 s instead of 6.99 s; DOF 0's minimum, +j, -j to the amin
	 * plateau (amin -19.39, amax 15.11), +j, of 6.7292 s (Ruckig's), was
	 * skipped: its negative peak a1 = -16.16 exceeds amax in magnitude,
	 * and the family's existence test bounded a1^2 by amax^2; the step
	 * input, and DOF 0 alone */
	{ "{\"p0\":[243.869675753945,14.884023662493401,30.327089773440488],\"v0\":[21.889088124295977,-0.8224006178343642,7.17749340138711],\"a0\":[-16.23256067644155,0,0],\"pt\":[55.108736359118254,15.752964531690502,66.57634821861498],\"vt\":[-55.001968525073174,3.2912648069454553,0],\"at\":[0,-0.8911577390163914,0.2346437721761241],\"vmax\":[65.07449171142078,6.602292974777019,7.177493401387111],\"amax\":[15.114566926461599,1.307183949133255,77.721597162994],\"jmax\":[3.6098052956223694,52.15853431021454,2.1503216048350207],\"vmin\":[-57.81537349036884,-5.63059826730727,-3.2250839494866517],\"amin\":[-19.390445485292094,-2.512563236574227,-88.74386833501228],\"selected\":[true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 6.9915304817587431 },
	{ "{\"p0\":[243.869675753945],\"v0\":[21.889088124295977],\"a0\":[-16.23256067644155],\"pt\":[55.108736359118254],\"vt\":[-55.001968525073174],\"at\":[0],\"vmax\":[65.07449171142078],\"amax\":[15.114566926461599],\"jmax\":[3.6098052956223694],\"vmin\":[-57.81537349036884],\"amin\":[-19.390445485292094]}", 6.7292196810727329 },
	/* soak, seed 3516878396 #112750 (a regression of the one-pulse rest
	 * rule, caught by its soak): v0 = -0.432 to vt = 0.432 at p0 = pt, the
	 * pulse alone misses pt by 1.9e-7 (1e-7 of its motion); the 4 phases
	 * of 3.43820236505 s (Ruckig: 3.43820236476) reach it */
	{ "{\"p0\":[0.6683127565992509],\"v0\":[-0.43243344978795084],\"a0\":[0],\"pt\":[0.6683127565992509],\"vt\":[0.43243356038632197],\"at\":[0],\"vmax\":[0.9786520094662746],\"amax\":[0.27778593658881073],\"jmax\":[0.8553256466304064],\"selected\":[true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 3.4382023650493716 },
	/* soak, seed 3516878384 #1566 (-m32 and native), closed loop step 18:
	 * 10.2143 s instead of 10.2135; DOF 0's step-2 profile for 6e-5 s
	 * above its minimum has its plateau 1.3e-6 below amax, and the
	 * acceleration samples had lost amax itself to rounding (no sample
	 * in that last valid interval); the step input, and DOF 0 alone with
	 * that min_duration (Ruckig's durations) */
	{ "{\"p0\":[-0.005883958267690483,-5.799295541510384e-05,0.01267648063203284,-0.012076903669516505,0.008469281880341564,-0.009794002836603763],\"v0\":[-0.003318925442590168,-0.002353929696187271,0.0012597285400317462,-0.0018640399998140866,-4.6896508271808557e-07,-0.00011659078446463158],\"a0\":[0.00012135437901765413,0,0,0,0,0],\"pt\":[-0.02254080874068758,-0.02326859954296539,0.024982890564146078,-0.030325364889363427,0.008482552556223205,-0.011434445028814385],\"vt\":[0,0.0009737542297719327,-0.0002443181303278662,0,0.00011022429768627913,-0.0016482669877518796],\"at\":[0,-0.0017290083931613513,0,0,0,0],\"vmax\":[0.003816385582801353,0.002701485744812455,0.0012597285400317462,0.002068009841427427,0.0002809779890407534,0.004162185477409558],\"amax\":[0.0003424648833154583,0.022378458700900338,0.003339375672006009,0.0023837774636823184,0.00035381773862948226,0.0025148195390341664],\"jmax\":[0.0004895126384611484,0.06757351163446056,0.01085405723858926,0.036314555510724024,0.026283252650358337,0.020395017253979134],\"amin\":[-0.0005223463573807406,-0.01188795480985744,-0.004241648376557205,-0.0027640532652082085,-0.0006620358096907332,-0.0038406824416454943],\"selected\":[true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 10.213542650149368 },
	{ "{\"p0\":[-0.005883958267690483],\"v0\":[-0.003318925442590168],\"a0\":[0.00012135437901765413],\"pt\":[-0.02254080874068758],\"vt\":[0],\"at\":[0],\"vmax\":[0.003816385582801353],\"amax\":[0.0003424648833154583],\"jmax\":[0.0004895126384611484],\"amin\":[-0.0005223463573807406],\"min_duration\":10.213542650149368}", 10.213542650149368 },
	/* soak, seed 3047665365 #637 (native and -m32), closed loop step 152:
	 * 45.93 s instead of 1.49 s; DOF 4's 3-arc minimum (mirrored, Ruckig's
	 * 1.4670674458 s) lost by the quartic's closed form (leading term
	 * 3.9e-5 of the sum, see otg_poly_roots_fast()); the step input, and
	 * DOF 4 alone */
	{ "{\"p0\":[2135.68519507845,1657.4455737500512,-437.892739981869,-3324.9951302478144,252.3893299398086],\"v0\":[-15.646220378613425,74.51909194064112,1129.6061795819335,115.55062648220887,-15.094928483064296],\"a0\":[0,-4.39185758670388,96.42562141896317,26.16360998411147,0],\"pt\":[2115.0791802077174,1711.8007743974208,1354.2871215829327,-3123.534366390485,208.88948056652066],\"vt\":[0,0,1272.2219584717466,154.50235648631894,-26.881064956939397],\"at\":[0,0,0,0,48.55067992096514],\"vmax\":[1237.0813765259486,609.9303851305435,1873.668178335941,154.50235648631894,76.37614289196412],\"amax\":[47.815688508701314,269.70859905096074,96.42562141896317,26.16360998411147,462.8182477553843],\"jmax\":[2174.2917888776633,128.1532602127809,3833.0984942746622,4628.005752209352,99.98982884859035],\"amin\":[-47.97636441146828,-159.71109422295254,-108.07930696771957,-51.02917090634803,-127.40361832373746],\"selected\":[true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 1.4916017205941616 },
	{ "{\"p0\":[252.3893299398086],\"v0\":[-15.094928483064296],\"a0\":[0],\"pt\":[208.88948056652066],\"vt\":[-26.881064956939397],\"at\":[48.55067992096514],\"vmax\":[76.37614289196412],\"amax\":[462.8182477553843],\"jmax\":[99.98982884859035],\"amin\":[-127.40361832373746]}", 1.4670674458153203 },
	/* soak of 523b765, seed 1880677016 #128001 (native; main too): DOF 4,
	 * p0 = pt, a0 = 0, had no step-1 profile (PRIMO_EINTERNAL): its
	 * 3-arc minimum's first arc, 1.1e-8 s, is sqrt-sensitive in the
	 * quartic's parameter, the root and its polish 2.5e-8 off pt (see
	 * arc3_accept_rf()); the input (Ruckig's duration) and DOF 4 alone */
	{ "{\"p0\":[-0.3111310923363247,-0.504817545088392,-0.9603624882251495,0.7469804697016558,-1.4489759840843748,-0.3522676105320357,0.4131826378808652,0.7850627128365388],\"v0\":[0,-0.13184477312189538,0,0.33686766337550805,0.0369686752867241,-0.8895938070364398,0.5595655102033129,0.4335079148269375],\"a0\":[0.0843606967702933,0,0.005712268558103568,0.2843035617481519,0,0,-0.691029739236312,0.005686037229144314],\"pt\":[1.10739861900704,1.4294884444517837,-0.04272107144305226,3.920631090810285,-1.4489759840843748,2.343248712831037,2.377280641441942,0.7850627128365388],\"vt\":[-0.09290690889445517,-0.023942153736000796,0,-0.014960634689910587,-0.006757038438325563,0.16112873282297902,0,0.31301005773983426],\"at\":[0,0.08375071822826699,0.03148243704709041,-0.12500010726043315,0.08771242342143268,0,0,0],\"vmax\":[0.21775651098860624,0.04860439110634651,0.37713527625122095,0.11893128103297827,0.04369756893788191,0.4803281161992601,0.36176108670320706,0.4575362041456259],\"amax\":[0.2317561601867037,0.7053308775378441,0.03875092098389509,1.008263242755102,1.4047970671694123,0.4280095809316843,0.2530340039876375,0.06563586626747696],\"jmax\":[0.0424805520859832,0.49282763878376884,0.05027591632759936,0.426952778853494,0.2287258083083755,0.07657980172798695,0.540694127758908,0.04700045572175945],\"amin\":[-0.27796474410191724,-1.1382691028741108,-0.014049989423900311,-1.2556102829819125,-1.4113119533421785,-0.2921154203651304,-0.3255015616325607,-0.11307924296360718],\"selected\":[true,true,true,true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 42.97265314428951 },
	{ "{\"p0\":[-1.4489759840843748],\"v0\":[0.0369686752867241],\"a0\":[0],\"pt\":[-1.4489759840843748],\"vt\":[-0.006757038438325563],\"at\":[0.08771242342143268],\"vmax\":[0.04369756893788191],\"amax\":[1.4047970671694123],\"jmax\":[0.2287258083083755],\"amin\":[-1.4113119533421785]}", 1.4124637567961822 },
	/* soak of caf84c2, seed 3518129048 #1071 (native; main too): DOF 0, at
	 * rest on pt with at = -1.6e-5 (jmax 1159, vmax 442), took the one
	 * jerk ramp that ends 1.06e-13 off vt = 0, its whole velocity change
	 * (see step1(); the duration: DOF 5's, Ruckig's) */
	{ "{\"p0\":[161.62475669743185,-2255.6179768215193,944.0089072435036,-3593.60212711966,-14885.855875612697,2145.575614504353],\"v0\":[0,0,-2223.1314737439047,0,0,0],\"a0\":[0,0,543.7264255776045,0,0,-223.31226028277806],\"pt\":[161.62475669743185,-6030.411400795499,-13339.375973995913,-7880.118090112857,-14885.855875612697,3568.001352962941],\"vt\":[0,0,1529.6174996498926,0,0,-163.59824375721502],\"at\":[-1.5702178068011108e-05,0,392.2081029262836,-1467.654363031882,-309.54835599231313,0],\"vmax\":[441.8052978175258,2223.926027553879,1769.0470417239464,405.0655403032138,517.2226861445905,678.5277295325441],\"amax\":[13.336458959322902,4420.72577177039,5890.138710211347,5706.730955284771,635.6682359754319,4855.805614193163],\"jmax\":[1159.4725616408502,14717.28911696351,3460.147213742635,3262.382807924405,24925.614038534204,160.77685190750046],\"vmin\":[-783.5645579713618,-1376.7174415821958,-2805.5116716150865,-739.7687832596938,-726.5526287516826,-219.8284138179624],\"selected\":[true,true,true,true,true,true],\"sync\":\"none\",\"interface\":\"position\",\"min_duration\":0}", 9.706863695763118 },	/* soak of a2e4979, seed 1936660386 #2237 (native; main too), closed
	 * loop step 69: 8.23 s instead of 6.79 s; DOF 1's 3-arc minimum
	 * (+j, -j, +j of 6.7914 s, Ruckig's) peaks at v1 = -7.5e-12, a double
	 * root of the no-plateau quartic whose root's error gave the peak
	 * the wrong sign (see arc3_closed()); the step input, and DOF 1
	 * alone */
	{ "{\"p0\":[1.0001337408327355,-1.6508960116337519],\"v0\":[0.08100672033230583,-0.13977191548492732],\"a0\":[0,0.14311697740562354],\"pt\":[1.5502672500120132,-0.5385481027930455],\"vt\":[0.08035512331072495,0],\"at\":[-0.015548498647005443,-0.19719203802973637],\"vmax\":[0.24286398076085816,1.0281488323560335],\"amax\":[0.08466148342031557,0.7588231030438383],\"jmax\":[0.5461666483749515,0.06612685502130244],\"amin\":[-0.1270593328024307,-1.4133457436969559],\"selected\":[true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 6.791358226765225 },
	{ "{\"p0\":[-1.6508960116337519],\"v0\":[-0.13977191548492732],\"a0\":[0.14311697740562354],\"pt\":[-0.5385481027930455],\"vt\":[0],\"at\":[-0.19719203802973637],\"vmax\":[1.0281488323560335],\"amax\":[0.7588231030438383],\"jmax\":[0.06612685502130244],\"amin\":[-1.4133457436969559],\"selected\":[true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 6.791358226765225 },
	/* soak of a2e4979, seed 1936660487 #1870 (-m32 and native; main
	 * too), closed loop step 110: 7.16 s instead of 1.25 s; DOF 2 (DOF 1
	 * deselected) has no profile for 1.2473 s in its valid range (its
	 * minimum 1.1969 s, a blocked interval from 1.2561 s to 7.1578 s):
	 * the 4-arc root lay 0.016 of the acceleration range below the edge
	 * where the first arc vanishes, beyond the last sample (see
	 * step2_arc4()); the step input (Ruckig's duration), and DOF 2 alone
	 * with min_duration 1.2473 s */
	{ "{\"p0\":[0.06166315313429257,-0.019350203310749953,0.06705551535844259],\"v0\":[0.006852284502446966,-0.025035561796876653,0.0032781992527885894],\"a0\":[0,-0.009123908165571695,0.0012832358679169648],\"pt\":[0.06259633368639747,0.1025769363199639,0.071740181042342],\"vt\":[-0.0011774249549733884,-0.12903124547840097,0.004087355873204378],\"at\":[0.029030573251840226,-8.052498870769753e-05,0],\"vmax\":[0.006852284502446967,0.14634509288669778,0.033936072905191406],\"amax\":[0.03740012017080486,0.02864526111712468,0.0997444981429227],\"jmax\":[0.09786013907693787,0.011169794716130997,0.002479810336545101],\"selected\":[true,false,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 1.247250696768683 },
	{ "{\"p0\":[0.06705551535844259],\"v0\":[0.0032781992527885894],\"a0\":[0.0012832358679169648],\"pt\":[0.071740181042342],\"vt\":[0.004087355873204378],\"at\":[0],\"vmax\":[0.033936072905191406],\"amax\":[0.0997444981429227],\"jmax\":[0.002479810336545101],\"selected\":[true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":1.2473}", 1.2473 },
	/* soak of s8-step2, seed 2221010614 #385, closed loop step 88: DOF 1
	 * (vt = vmax) ended 1.07e-14 above vmax (a stretched pulse's snapped
	 * ramp, see otg_pulse_stretch()); the step input (5.0601762246554918 s:
	 * DOF 0 ends at its own minimum, 3.1e-12 s before; Ruckig, whose DOF 0
	 * has no profile 3.1e-12 s beyond its minimum, gives 15.305 s: not
	 * checked), and DOF 1 alone at that duration (Ruckig's) */
	{ "{\"p0\":[-0.008540497640501273,-0.026582319564375106,-0.003014814340112802,-0.1580907094821442,-0.002049889636492197,0.0010751429798898083,0.007959475251831456,0.001251035976166625],\"v0\":[0.00016629347018567097,-0.0002047452238808886,-0.0007007167277164106,-0.051642950245071276,0,0.000709900740009256,0,0.0012993539526820579],\"a0\":[0.0026324785385963825,0.001450263357653095,1.534403087911767e-05,-0.008269337504789986,0,0,0,0],\"pt\":[0.0032547555918688146,-0.01023118944118644,-0.00227246926061339,0.006571033099236128,-0.002049889636492197,-0.013335148161201571,0.017971495082950307,0.006123482728188263],\"vt\":[0,0.005531601217113922,0.0009747135715614088,-0.0059423174066817255,0,0,0,-0.0007229872206299888],\"at\":[-0.0026982048938863482,0,0,0.009275497917414367,0.00016457831797081805,0.00019412943930236588,0,0.001796777670697313],\"vmax\":[0.015468462318916468,0.005531601217113922,0.0009747135715614088,0.008466750337362182,0.0039602838803861375,0.0018891028400972133,0.0019625844213593375,0.0013456848019583344],\"amax\":[0.0059038174499385695,0.011470249836764708,0.005542927157478917,0.016057150492930525,0.00021237407114159607,0.010228237460401033,0.012257967924747303,0.017800851738597804],\"jmax\":[0.0010534580607118877,0.000656350343129372,0.0002557022811794556,0.04582457343839926,0.008712946991926275,0.0003599783592803889,0.010446573568174876,0.007721793204200771],\"amin\":[-0.007160245581915026,-0.01859242509761985,-0.002010635658491322,-0.008332797965165915,-0.0003495801120758405,-0.005406663446414888,-0.012191790778656538,-0.03547446336850163],\"selected\":[true,true,true,false,false,false,false,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", -1.0 },
	{ "{\"p0\":[-0.026582319564375106],\"v0\":[-0.0002047452238808886],\"a0\":[0.001450263357653095],\"pt\":[-0.01023118944118644],\"vt\":[0.005531601217113922],\"at\":[0],\"vmax\":[0.005531601217113922],\"amax\":[0.011470249836764708],\"jmax\":[0.000656350343129372],\"amin\":[-0.01859242509761985],\"selected\":[true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":5.060176224655492}", 5.060176224655492 },
	/* soak of f1909a1, seed 1577948729 #58 (native and -m32), closed
	 * loop step 138: DOF 0 had beside its one-pulse minimum
	 * (1.3460985933518925 s) the same profile 1.4e-11 s longer, 2.2e-13
	 * off vt, from the plateau family's edge with two arcs clamped; it
	 * stood as a blocked interval's lower edge, the plan took it and the
	 * last period failed (see cand_add()); the duration is DOF 2's
	 * minimum (Ruckig's 7.2343 s: it misses DOF 0's one-pulse profile
	 * and takes 1.4198 s, with a blocked interval) */
	{ "{\"p0\":[0.30645313922940814,-0.028380777970569693,-0.18132878715238795,-0.35869488312836556,0.25471642759787066],\"v0\":[0.010458723793125117,0.0002599246427520568,-0.021326699145885072,-0.01840428743516445,-0.00020490497247100151],\"a0\":[-0.015274603569072995,0,-0.05812573974597695,0.013785899421239856,0],\"pt\":[0.31120851658950405,-0.0281942005199145,-0.2510832139549178,-0.37097965064834443,0.2556225475013138],\"vt\":[0,-0.00032006611023399807,-0.06748143512858737,0,0.007310982932519552],\"at\":[-0.00020690920019420488,0.010326812498129372,0,-0.009168373602887263,0],\"vmax\":[0.10604396632025406,0.008556293287318554,0.1254706452598256,0.059255244342909644,0.011165762832158272],\"amax\":[0.015274603569072995,0.02259504178863046,0.06023641129689353,0.013785899421239856,0.42341918335025636],\"jmax\":[0.011236708375686251,0.1240144500417706,0.05200316748613454,1.7231029985913813,0.3039123899136981],\"selected\":[true,true,true,true,true],\"sync\":\"time\",\"interface\":\"position\",\"min_duration\":0}", 1.3460985933635352 },
};

/* Every edge case passes the property checks (and, where known, has the exact duration). */
static void test_edge_cases(void **state)
{
	(void)state;
	static otg_traj_t tr;
	json_tok_t tok[256];
	unsigned failed = 0;
	for (size_t k = 0; k < sizeof edge_cases / sizeof edge_cases[0]; k++) {
		gen_case_t g;
		memset(&g, 0, sizeof g);
		char msg[300];
		const char *line = edge_cases[k].json;
		if (otg_problem_parse(line, strlen(line), tok, 256, &g.in, msg, sizeof msg) != 0) {
			printf("FAIL edge case %zu: %s\n", k, msg);
			failed++;
			continue;
		}
		checker_t c = { &g.in, &g, &tr, "", false, { 0.0 } };
		(void)calc_and_check(&c, 0, &tr);
		const double want = edge_cases[k].duration_s;
		if (!c.failed && want >= 0.0 && fabs(tr.duration_s - want) > 1e-9 * want) {
			cfail(&c, "duration %.17g, expected %.17g", tr.duration_s, want);
		}
		if (c.failed) {
			printf("FAIL edge case %zu: %s\n%s\n", k, c.why, line);
			failed++;
		}
	}
	printf("otg edge cases: %zu cases, %u failed\n", sizeof edge_cases / sizeof edge_cases[0], failed);
	assert_int_equal(failed, 0);
}

/*
 * Metamorphic checks on random cases (OTG_INVARIANCE_CASES, default 20000)
 * that the calculation solves: the duration is unchanged (1e-9 max(1, T))
 * under
 *  - scaling every position, velocity, acceleration, jerk and limit by 2^k
 *    (k in -20..20: exact in floating point),
 *  - time scaling: v, vmax x 2^m, a, amax x 4^m, j, jmax x 8^m, min_duration
 *    / 2^m (then T / 2^m),
 *  - mirroring: negated states and targets, vmax <-> -vmin, amax <-> -amin,
 *  - reversing the DOF order (and the per-DOF minima follow),
 *  - appending an unselected DOF (when there is room).
 */
static bool same_T(double a, double b)
{
	return fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b));
}

static void test_invariances(void **state)
{
	(void)state;
	const uint64_t seed = env_ulong("OTG_RANDOM_SEED", DEFAULT_SEED) ^ 0x1A7A11u;
	const unsigned long n = env_ulong("OTG_INVARIANCE_CASES", 20000u);
	static otg_traj_t tr, tr2;
	unsigned long failed = 0, done = 0;
	for (unsigned long idx = 0; done < n && idx < 3u * n; idx++) {
		gen_case_t g;
		gen(seed, idx, &g);
		otg_input_t in = g.in;
		if (in.min_duration_s < 0.0) {
			in.min_duration_s = 0.0;
		}
		if (otg_calculate(&in, &tr) != 0) {
			continue; /* reported by the random test */
		}
		done++;
		const double T = tr.duration_s;
		rng_t r = { seed ^ (idx * 0x9E3779B97F4A7C15ull) };
		char why[200] = "";
		const int nd = in.ndof;
		/* position scale */
		otg_input_t x = in;
		const double sc = ldexp(1.0, (int)below(&r, 41) - 20);
		for (int i = 0; i < nd; i++) {
			x.p0[i] *= sc, x.v0[i] *= sc, x.a0[i] *= sc, x.pt[i] *= sc, x.vt[i] *= sc, x.at[i] *= sc;
			x.vmax[i] *= sc, x.amax[i] *= sc, x.jmax[i] *= sc, x.vmin[i] *= sc, x.amin[i] *= sc;
		}
		int rc = otg_calculate(&x, &tr2);
		if (rc != 0 || !same_T(tr2.duration_s, T)) {
			snprintf(why, sizeof why, "scaled by %g: rc %d, duration %.17g instead of %.17g", sc, rc,
				tr2.duration_s, T);
		}
		/* time scale */
		if (why[0] == '\0') {
			x = in;
			const int m = (int)below(&r, 9) - 4;
			const double k1 = ldexp(1.0, m), k2 = ldexp(1.0, 2 * m), k3 = ldexp(1.0, 3 * m);
			for (int i = 0; i < nd; i++) {
				x.v0[i] *= k1, x.vt[i] *= k1, x.vmax[i] *= k1, x.vmin[i] *= k1;
				x.a0[i] *= k2, x.at[i] *= k2, x.amax[i] *= k2, x.amin[i] *= k2;
				x.jmax[i] *= k3;
			}
			x.min_duration_s /= k1;
			rc = otg_calculate(&x, &tr2);
			/* a duration scaled beyond OTG_MAX_DURATION_S is
			 * PRIMO_EINFEASIBLE, as documented (seed 3516878390
			 * #4776: 6500 s times 16); right at the cap either */
			const double Tk = T / k1;
			if (Tk > OTG_MAX_DURATION_S * (1.0 + 1e-9)) {
				if (rc != PRIMO_EINFEASIBLE) {
					snprintf(why, sizeof why, "time scaled by 2^%d: rc %d for %.17g s, beyond "
						"OTG_MAX_DURATION_S", m, rc, Tk);
				}
			} else if (Tk < OTG_MAX_DURATION_S * (1.0 - 1e-9) && (rc != 0 || !same_T(tr2.duration_s * k1, T))) {
				snprintf(why, sizeof why, "time scaled by 2^%d: rc %d, duration %.17g instead of %.17g", m, rc,
					tr2.duration_s, Tk);
			}
		}
		/* mirror */
		if (why[0] == '\0') {
			x = in;
			x.has_vmin = x.has_amin = true;
			for (int i = 0; i < nd; i++) {
				x.p0[i] = -in.p0[i], x.v0[i] = -in.v0[i], x.a0[i] = -in.a0[i];
				x.pt[i] = -in.pt[i], x.vt[i] = -in.vt[i], x.at[i] = -in.at[i];
				x.vmax[i] = -vlo(&in, i), x.vmin[i] = -in.vmax[i];
				x.amax[i] = -alo(&in, i), x.amin[i] = -in.amax[i];
			}
			rc = otg_calculate(&x, &tr2);
			if (rc != 0 || !same_T(tr2.duration_s, T)) {
				snprintf(why, sizeof why, "mirrored: rc %d, duration %.17g instead of %.17g", rc,
					tr2.duration_s, T);
			}
		}
		/* reversed DOF order */
		if (why[0] == '\0') {
			x = in;
			for (int i = 0; i < nd; i++) {
				const int j = nd - 1 - i;
				x.selected[i] = in.selected[j];
				x.p0[i] = in.p0[j], x.v0[i] = in.v0[j], x.a0[i] = in.a0[j];
				x.pt[i] = in.pt[j], x.vt[i] = in.vt[j], x.at[i] = in.at[j];
				x.vmax[i] = in.vmax[j], x.amax[i] = in.amax[j], x.jmax[i] = in.jmax[j];
				x.vmin[i] = in.vmin[j], x.amin[i] = in.amin[j];
			}
			rc = otg_calculate(&x, &tr2);
			bool same = rc == 0 && same_T(tr2.duration_s, T);
			for (int i = 0; same && i < nd; i++) {
				same = same_T(tr2.dof_min_duration_s[i], tr.dof_min_duration_s[nd - 1 - i]);
			}
			if (!same) {
				snprintf(why, sizeof why, "DOFs reversed: rc %d, duration %.17g instead of %.17g", rc,
					tr2.duration_s, T);
			}
		}
		/* an unselected extra DOF */
		if (why[0] == '\0' && nd < OTG_MAX_DOF) {
			x = in;
			x.ndof = (uint8_t)(nd + 1);
			x.selected[nd] = false;
			x.p0[nd] = 1.0, x.v0[nd] = 0.5, x.a0[nd] = 0.25, x.pt[nd] = -3.0, x.vt[nd] = 0.0, x.at[nd] = 0.0;
			x.vmax[nd] = 1.0, x.amax[nd] = 1.0, x.jmax[nd] = 1.0, x.vmin[nd] = -1.0, x.amin[nd] = -1.0;
			rc = otg_calculate(&x, &tr2);
			if (rc != 0 || !same_T(tr2.duration_s, T)) {
				snprintf(why, sizeof why, "with an unselected extra DOF: rc %d, duration %.17g instead of %.17g",
					rc, tr2.duration_s, T);
			}
		}
		if (why[0] != '\0') {
			failed++;
			if (failed <= MAX_PRINTED) {
				printf("FAIL invariance, case %lu: %s\n", idx, why);
				print_case(&in, seed, idx, why);
			}
		}
	}
	/* soak, seed 3516878390 #4776 (sync none, 6500.096 s): time scaled
	 * by 2^-4 it takes 104 001.5 s, beyond OTG_MAX_DURATION_S, and is
	 * PRIMO_EINFEASIBLE; by 2^-3 (52 000.8 s) the same motion */
	{
		static const char line[] = "{\"p0\":[53.709909572535416,45.74913233876171,3.9052067345541954,-83.33011087917953,103.70067475702668,-102.63187379326557],\"v0\":[8.946602940874273,-378.42552439441,-239.654065157919,5.942073833180135,204.22178513316936,14.77654752021403],\"a0\":[30.59823974847451,254.2583075009658,0,12.697586299976875,0,0],\"pt\":[-204.6510182518586,274.3025566844513,3.9052067345541954,101.38896491983556,-97.48514451854659,-15.76992966253458],\"vt\":[0,-88.03637165495667,-30.375506239300137,0,0,25.57900002279785],\"at\":[-9.92052691547829,-9.678421719031672,-20.02862604236944,0,0,0],\"vmax\":[16.096215758694168,250.62415312807778,104.86963645162767,7.942481794966057,263.5570480487267,35.24583726042555],\"amax\":[33.328682683205194,85.39338873409395,48.43352142625521,12.697586299976875,125.34761996637282,73.2528593874452],\"jmax\":[14.23890030137329,3.529327197079263,16.518407298922284,37.02090282580388,425.81147407869054,389.1476664582302],\"amin\":[-42.48044352342484,-35.40828212963092,-85.26755598355395,-9.257877371655997,-182.91570025479294,-19.15322461484199],\"selected\":[true,true,true,true,true,true],\"sync\":\"none\",\"interface\":\"position\",\"min_duration\":0}";
		json_tok_t tok[256];
		char msg[300];
		otg_input_t in;
		if (otg_problem_parse(line, strlen(line), tok, 256, &in, msg, sizeof msg) != 0 ||
		    otg_calculate(&in, &tr) != 0) {
			printf("FAIL invariance regression case: %s\n", msg);
			failed++;
		} else {
			const double T = tr.duration_s;
			for (int m = -4; m <= -3; m++) {
				otg_input_t x = in;
				const double k1 = ldexp(1.0, m), k2 = ldexp(1.0, 2 * m), k3 = ldexp(1.0, 3 * m);
				for (int i = 0; i < x.ndof; i++) {
					x.v0[i] *= k1, x.vt[i] *= k1, x.vmax[i] *= k1, x.vmin[i] *= k1;
					x.a0[i] *= k2, x.at[i] *= k2, x.amax[i] *= k2, x.amin[i] *= k2;
					x.jmax[i] *= k3;
				}
				const int rc = otg_calculate(&x, &tr2);
				if (m == -4 ? rc != PRIMO_EINFEASIBLE : rc != 0 || !same_T(tr2.duration_s * k1, T)) {
					printf("FAIL invariance regression case, time scaled by 2^%d: rc %d, %.17g s\n", m,
						rc, tr2.duration_s);
					failed++;
				}
			}
		}
	}
	printf("otg invariances: %lu cases x 5 transformations (and 1 regression case): %lu failed\n", done, failed);
	assert_int_equal(failed, 0);
}


/*
 * The problem is scale-invariant: the OTG solves it in units of its own
 * (otg.h, OTG_RANGE_EXP), so every scale from 1e-300 to 1e308 gives the
 * right trajectory, and what double precision cannot represent is an input
 * error (PRIMO_ERANGE), never "ok" with a trajectory that misses its target
 * or its limits (the sweep of issue 11):
 *  - 0 -> s at rest with every limit s: T_UNIT for every s = 10^e,
 *    e = -300..308;
 *  - random cases with every p, v, a, j and limit times 10^e, e = -300..300
 *    step 20: the unscaled case's rc and its duration (1e-9);
 *  - limits 1e308, pt = 1: (32 / 1e308)^(1/3);
 *  - one quantity of 0 -> 1 at rest (pt, vmax, amax, v0, a0) at 10^e,
 *    e = -300..300 step 5, the rest 1: ok and checked, or PRIMO_ERANGE, or
 *    (only where the motion takes beyond 1e5 s) PRIMO_EINFEASIBLE; ok for
 *    every |e| <= 12 that takes less than 1e4 s.
 * Every ok is checked with check_case().
 */
static void test_scale_sweep(void **state)
{
	(void)state;
	static otg_traj_t tr;
	unsigned long failed = 0, n = 0, nrange = 0, ncap = 0;
	for (int e = -300; e <= 308; e++) {
		gen_case_t g;
		memset(&g, 0, sizeof g);
		const double s = pow(10.0, (double)e);
		otg_input_init(&g.in, 1);
		g.in.pt[0] = s;
		g.in.vmax[0] = g.in.amax[0] = g.in.jmax[0] = s;
		checker_t c = { &g.in, &g, &tr, "", false, { 0.0 } };
		n++;
		const int rc = calc_and_check(&c, 1, &tr);
		if (!c.failed && fabs(tr.duration_s - T_UNIT) > 1e-12 * T_UNIT) {
			cfail(&c, "duration %.17g, expected %.17g", tr.duration_s, T_UNIT);
		}
		if (c.failed || rc != 0) {
			failed++;
			printf("FAIL scale sweep, s = 1e%d (rc %d): %s\n", e, rc, c.why);
		}
	}
	for (unsigned long idx = 0; idx < 20u; idx++) {
		gen_case_t g0;
		gen(DEFAULT_SEED ^ 0x5CA1Eu, idx, &g0);
		g0.in.min_duration_s = fmax(g0.in.min_duration_s, 0.0);
		const int rc0 = otg_calculate(&g0.in, &tr);
		const double T0 = tr.duration_s;
		for (int e = -300; e <= 300; e += 20) {
			gen_case_t g = g0;
			otg_input_t *in = &g.in;
			const double s = pow(10.0, (double)e);
			for (int i = 0; i < in->ndof; i++) {
				in->p0[i] *= s;
				in->pt[i] *= s;
				in->v0[i] *= s;
				in->vt[i] *= s;
				in->a0[i] *= s;
				in->at[i] *= s;
				in->vmax[i] *= s;
				in->vmin[i] *= s;
				in->amax[i] *= s;
				in->amin[i] *= s;
				in->jmax[i] *= s;
			}
			checker_t c = { in, &g, &tr, "", false, { 0.0 } };
			n++;
			const int rc = rc0 == 0 ? calc_and_check(&c, 1, &tr) : otg_calculate(in, &tr);
			if (rc != rc0) {
				cfail(&c, "rc %d, unscaled %d", rc, rc0);
			} else if (!c.failed && rc == 0 && fabs(tr.duration_s - T0) > 1e-9 * T0) {
				cfail(&c, "duration %.17g, unscaled %.17g", tr.duration_s, T0);
			}
			if (c.failed) {
				failed++;
				printf("FAIL scale sweep, random case %lu x 1e%d: %s\n", idx, e, c.why);
				print_case(in, DEFAULT_SEED ^ 0x5CA1Eu, idx, c.why);
			}
		}
	}
	{
		gen_case_t g;
		memset(&g, 0, sizeof g);
		otg_input_init(&g.in, 1);
		g.in.pt[0] = 1.0;
		g.in.vmax[0] = g.in.amax[0] = g.in.jmax[0] = 1e308;
		checker_t c = { &g.in, &g, &tr, "", false, { 0.0 } };
		n++;
		const int rc = calc_and_check(&c, 1, &tr);
		const double want = cbrt(32.0 / 1e308);
		if (!c.failed && fabs(tr.duration_s - want) > 1e-12 * want) {
			cfail(&c, "duration %.17g, expected %.17g", tr.duration_s, want);
		}
		if (c.failed || rc != 0) {
			failed++;
			printf("FAIL scale sweep, limits 1e308 (rc %d): %s\n", rc, c.why);
		}
	}
	/* almost at rest far from 0 (soak seed 583425380 #267402: a0 = 5.9e-6
	 * at p0 = -0.31, velocity interface, was PRIMO_ERANGE: the positions
	 * are 1.5e19 in the motion's units): no range error, and in the
	 * position interface a checked trajectory */
	for (int q = 0; q < 4; q++) {
		gen_case_t g;
		memset(&g, 0, sizeof g);
		otg_input_t *in = &g.in;
		otg_input_init(in, 1);
		in->iface = q < 2 ? OTG_IFACE_VELOCITY : OTG_IFACE_POSITION;
		in->vmax[0] = 14.0;
		in->amax[0] = 1.2;
		in->jmax[0] = 99.0;
		in->p0[0] = q % 2 == 0 ? -0.3076656688633149 : 1e6;
		in->pt[0] = in->p0[0];
		in->a0[0] = q % 2 == 0 ? 5.9232224800129508e-06 : 1e-9;
		checker_t c = { in, &g, &tr, "", false, { 0.0 } };
		n++;
		const int rc = otg_calculate(in, &tr);
		if (rc != 0) {
			cfail(&c, "rc %d", rc);
		} else if (in->iface == OTG_IFACE_POSITION) {
			(void)check_case(&c, rc);
		}
		if (c.failed) {
			failed++;
			printf("FAIL scale sweep, at rest far from 0, case %d: %s\n", q, c.why);
			print_case(in, 0, 0, c.why);
		}
	}
	static const char *const names[5] = { "pt", "vmax", "amax", "v0", "a0" };
	for (int q = 0; q < 5; q++) {
		for (int e = -300; e <= 300; e += 5) {
			gen_case_t g;
			memset(&g, 0, sizeof g);
			otg_input_t *in = &g.in;
			otg_input_init(in, 1);
			in->pt[0] = 1.0;
			in->vmax[0] = in->amax[0] = in->jmax[0] = 1.0;
			const double x = pow(10.0, (double)e);
			double est; /* a rough duration */
			switch (q) {
			case 0: in->pt[0] = x; est = x > 1.0 ? x + 2.0 : cbrt(x); break;
			case 1: in->vmax[0] = x; est = 1.0 / fmin(x, 1.0) + 1.0 / sqrt(fmin(x, 1.0)); break;
			case 2: in->amax[0] = x; est = 1.0 / fmin(x, 1.0); break;
			case 3: in->v0[0] = x; in->vmax[0] = fmax(1.0, x); est = x > 1.0 ? x + 2.0 : 4.0; break;
			default: in->a0[0] = x; in->amax[0] = fmax(1.0, x); est = x > 1.0 ? x * x : 4.0; break;
			}
			checker_t c = { in, &g, &tr, "", false, { 0.0 } };
			n++;
			const int rc = otg_calculate(in, &tr);
			if (rc == 0) {
				(void)check_case(&c, rc);
			} else if (rc == PRIMO_ERANGE) {
				nrange++;
				if (abs(e) <= 12 && est < 1e4) {
					cfail(&c, "PRIMO_ERANGE");
				}
			} else if (rc == PRIMO_EINFEASIBLE && est > 1e5) {
				ncap++;
			} else {
				cfail(&c, "rc %d", rc);
			}
			if (c.failed) {
				failed++;
				printf("FAIL scale sweep, %s = 1e%d: %s\n", names[q], e, c.why);
				print_case(in, 0, 0, c.why);
			}
		}
	}
	printf("otg scale sweep: %lu cases (%lu PRIMO_ERANGE, %lu beyond 1e5 s): %lu failed\n", n, nrange, ncap,
		failed);
	assert_int_equal(failed, 0);
}

/*
 * Long synchronized durations (issue 11: a 2-DOF case reported 53 000 s
 * while DOF 0 ended at 1.68 s; 18 of 100 durations from 1 000 to 100 000 s
 * failed, and 21 of 100 min_durations): DOF 0 moves from (0.3, 0.2) to 1
 * at rest while DOF 1 takes D (its distance at vmax 1, D + 2 s), and the
 * same with min_duration D instead, for 100 D from 1e3 to 1e5 (log
 * spaced): every case ok and checked (D + 2 > 1e5: PRIMO_EINFEASIBLE).
 */
static void test_long_durations(void **state)
{
	(void)state;
	static otg_traj_t tr;
	unsigned long failed = 0, n = 0;
	for (int mode = 0; mode < 2; mode++) {
		for (int k = 0; k < 100; k++) {
			const double D = 1e3 * pow(10.0, 2.0 * (double)k / 99.0);
			gen_case_t g;
			memset(&g, 0, sizeof g);
			otg_input_t *in = &g.in;
			otg_input_init(in, 2);
			for (int i = 0; i < 2; i++) {
				in->vmax[i] = in->amax[i] = in->jmax[i] = 1.0;
			}
			in->pt[0] = 1.0;
			in->v0[0] = 0.3;
			in->a0[0] = 0.2;
			if (mode == 0) {
				in->pt[1] = D;
			} else {
				in->pt[1] = -0.5;
				in->v0[1] = 0.1;
				in->vt[1] = 0.2;
				in->min_duration_s = D;
			}
			checker_t c = { in, &g, &tr, "", false, { 0.0 } };
			n++;
			if (mode == 0 && D + 2.0 > OTG_MAX_DURATION_S) {
				const int rc = otg_calculate(in, &tr);
				if (rc != PRIMO_EINFEASIBLE) {
					cfail(&c, "rc %d beyond the duration cap", rc);
				}
			} else {
				(void)calc_and_check(&c, 1, &tr);
			}
			if (c.failed) {
				failed++;
				printf("FAIL long duration %s %.17g: %s\n", mode == 0 ? "distance" : "min_duration", D, c.why);
				print_case(in, 0, (unsigned long)k, c.why);
			}
		}
	}
	printf("otg long durations: %lu cases: %lu failed\n", n, failed);
	assert_int_equal(failed, 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_random_cases),
		cmocka_unit_test(test_cycle_closed_loop),
		cmocka_unit_test(test_edge_cases),
		cmocka_unit_test(test_invariances),
		cmocka_unit_test(test_scale_sweep),
		cmocka_unit_test(test_long_durations),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
