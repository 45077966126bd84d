/*
 * otg_dof_impl.h — private to the 1-DOF profile engine (otg_dof.h), which
 * is split by step and family:
 *   otg_dof_util.c  the shared helpers: constant-jerk integration, the
 *                   pulses (time-optimal, every variant, stretched), the
 *                   profile builders and checks, the bracketed and sampled
 *                   root finding (scan_roots) the sampled families use;
 *   otg_brake.c     the brake from beyond the limits and the breakpoints of
 *                   the cruise-velocity axis;
 *   otg_step1.c     step 1: rest to rest in closed form, the 3-arc families
 *                   (quartics, sampled scan as fallback), the cruise at a
 *                   velocity limit, the velocity interface's pulses;
 *   otg_step2.c     step 2: family A (cruise at a free velocity, closed
 *                   form per piece), B/C (one pulse stretched), the plateau
 *                   families, four arcs through a junction, the junction
 *                   family, rest to rest in closed form.
 */
#ifndef OTG_DOF_IMPL_H
#define OTG_DOF_IMPL_H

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

/* Context of a 1-D function for the root finder. */
typedef struct fctx {
	const otg_dof_problem_t *pr;
	double arg;   /* target displacement or duration */
	int fam;      /* family-specific selector */
	int branch;
	double ftol;  /* |f| below this counts as a root */
	double am;    /* junction family: plateau acceleration */
	double vm1;   /* junction family: velocity at the plateau start */
	bool edges;   /* otg_scan_roots: also roots next to the edges of the valid
	                 range (step 2, where a family that misses its profile
	                 fails the DOF; step 1 leaves them out for speed) */
	bool snap_ends; /* 3-arc scans: the ends of the range also with the
	                   snapped peak (vm1 = 1), see otg_scan_roots() */
} fctx_t;

typedef double (*vp_fn)(const fctx_t *c, double x, bool *ok);

/* Where a step-2 family callback puts its profile. */
typedef struct junc_user {
	otg_prof_t *out;
} junc_user_t;

typedef bool (*root_cb)(const fctx_t *c, double x, void *user);

/* One phase of constant jerk J for t from (p, v, a). Inline: every
 * family's residual and check integrates its phases, and a call kept p, v
 * and a in memory around each (the same operations in the same order:
 * the results are the same). */
static inline void otg_integ(double t, double J, double *p, double *v, double *a)
{
	*p += t * (*v + t * (*a * 0.5 + t * J / 6.0));
	*v += t * (*a + t * J * 0.5);
	*a += t * J;
}

/* otg_dof_util.c */
/* the small helpers every family calls, inline (the same operations) */
static inline double otg_pulse_time(const pulse_t *pl)
{
	return pl->t1 + pl->t2 + pl->t3;
}

/* Displacement of a pulse that starts at velocity v, acceleration a.
 * Without a plateau (t2 = 0) its phase adds only zeros: p, which starts
 * at +0, keeps its value (a signed zero of v or a only reaches p through
 * a zero product), so the phase is left out. */
static inline double otg_pulse_disp(const pulse_t *pl, double v, double a)
{
	double p = 0.0;
	otg_integ(pl->t1, pl->J, &p, &v, &a);
	if (pl->t2 != 0.0)
		otg_integ(pl->t2, 0.0, &p, &v, &a);
	otg_integ(pl->t3, pl->J3, &p, &v, &a);
	return p;
}

bool otg_pulse_make(double as, double ae, double dv, const otg_lim_t *l, pulse_t *out);
/* otg_pulse_make(0, 0, dv, ...) by the one jerk sign that can give the
 * pulse: the same pulse (see otg_eval_vp()) */
bool otg_pulse_make_00(double dv, const otg_lim_t *l, pulse_t *out);
bool otg_pulse_variant(double as, double ae, double dv, const otg_lim_t *l, int k, int r, double dvtol,
			  pulse_t *out);
int otg_pulse_all(double as, double ae, double dv, const otg_lim_t *l, double dvtol, pulse_t *out);
bool otg_pulse_stretch(double as, double ae, double dv, double tau, const otg_lim_t *l,
			  pulse_t *out);
static inline double otg_vel_tol(const otg_lim_t *l)
{
	return 2e-13 * dmax(l->vmax, -l->vmin);
}

double otg_dist_tol_of(const otg_dof_problem_t *pr);
/* otg_dist_tol_of() of the problem, as otg_dof_prepare_tol() left it (the
 * first thing steps 1 and 2 do where they need it) */
static inline double otg_dist_tol(const otg_dof_problem_t *pr)
{
	return pr->dist_tol;
}

/* Do an end velocity miss dv and an end acceleration miss da lie within
 * rel of the DOF's velocity scale (|vb| + |vt| + the velocity range) and
 * acceleration scale (|ab| + |at| + the acceleration range)? */
static inline bool otg_end_va_within(const otg_dof_problem_t *pr, double dv, double da, double rel)
{
	const otg_lim_t *l = &pr->lim;
	return fabs(dv) <= rel * (fabs(pr->vb) + fabs(pr->vt) + l->vmax - l->vmin) &&
	       fabs(da) <= rel * (fabs(pr->ab) + fabs(pr->at) + l->amax - l->amin);
}
bool otg_prof_reaches(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first);
bool otg_prof_reaches_end(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first, double end[3]);
bool otg_prof_valid_reaches(const otg_dof_problem_t *pr, const otg_prof_t *pf, uint8_t first);
bool otg_eval_vp(const otg_dof_problem_t *pr, double vp, vpeval_t *e);
static inline void otg_prof_start(const otg_dof_problem_t *pr, otg_prof_t *pf)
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

static inline void otg_prof_add(otg_prof_t *pf, double t, double j)
{
	if (!(t > 0.0) || pf->n >= OTG_MAX_SEGMENTS)
		return;
	pf->t[pf->n] = t;
	pf->j[pf->n] = j;
	pf->n++;
	pf->T += t;
}

static inline void otg_prof_pulse(otg_prof_t *pf, const pulse_t *pl)
{
	otg_prof_add(pf, pl->t1, pl->J);
	otg_prof_add(pf, pl->t2, 0.0);
	otg_prof_add(pf, pl->t3, pl->J3);
}

bool otg_build(const otg_dof_problem_t *pr, const pulse_t *p1, double vp, double tc,
		  const pulse_t *p2, otg_prof_t *pf);
double otg_root_bracket(vp_fn f, const fctx_t *c, double x0, double f0, double x1, double f1);
double otg_root_polish(vp_fn f, const fctx_t *c, double x, double fx, double lo, double hi);
int otg_ins_sorted(double *x, int n, double v, double lo, double hi);
bool otg_scan_roots(vp_fn f, const fctx_t *c, const double *xs, int n, root_cb cb, void *user);

/* otg_step1.c: the 3-arc families that cannot hold the minimum toward a
 * target at rest (an out-of-line call: inlined, its registers cost the
 * families' polynomials more than it saves) */
int otg_arc3_skip(double j, double a0, double v0, double d, double amax, double amin, double vlim);
/* otg_step1.c: is the cruise at the velocity limit k out of reach (a minimum
 * alone, any target state)? */
bool otg_cruise_beyond_to(const otg_dof_problem_t *pr, int k, double dp);

/* otg_brake.c */
int otg_brk_points(const otg_dof_problem_t *pr, double *x);
void otg_dof_prepare(otg_dof_problem_t *pr, int k);
/* otg_dof_prepare() of a velocity limit k (0, 1) that also hands out its
 * evaluation: true when this call prepared k and e holds otg_eval_vp() at
 * the limit (false: prepared before, or no pulses there; e undefined) */
bool otg_dof_prepare_vp(otg_dof_problem_t *pr, int k, vpeval_t *e);
int otg_sample_points(const otg_dof_problem_t *pr, double *xs);
/* pr->dist_tol = otg_dist_tol_of(pr), once per otg_dof_brake() (prep bit 3) */
void otg_dof_prepare_tol(otg_dof_problem_t *pr);

/* otg_step1.c */
bool otg_rest_to_rest(const otg_dof_problem_t *pr, otg_step1_t *s1);

#endif /* OTG_DOF_IMPL_H */
