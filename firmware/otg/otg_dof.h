/*
 * otg_dof.h — private: the 1-DOF profile engine of the OTG.
 *
 * A profile is a start state plus up to OTG_MAX_SEGMENTS constant-jerk
 * phases: up to 2 brake phases (start beyond the limits), then the motion.
 *
 * Step 1 (all extremal profiles; the shortest is the minimum, the others
 * bound the blocked intervals):
 *  - three bang arcs, jerk s, -s, s (s = +-j), with a plateau at an
 *    acceleration limit after the first and/or second arc: in closed form,
 *    a quartic or quadratic per family (otg_poly_roots_fast) whose roots
 *    are polished on the position residual; the ends of the trough range
 *    where a quartic is near zero; the rest as one jerk ramp; the sampled
 *    one-parameter scan (between the analytic breakpoints, bracketed root
 *    finding) only where the polynomials are degenerate or find nothing;
 *  - cruise at a velocity limit between two time-optimal pulses;
 *  - velocity interface: every 2-arc pulse (both jerk signs, both roots).
 * Step 2 (a profile of exactly a given duration), tried in order: cruise at
 * a free velocity between time-optimal pulses (in closed form per piece of
 * the velocity axis, the sampled scan as fallback); one pulse time-optimal
 * and the other stretched; three arcs with a free plateau at peak or
 * trough; four arcs through a free junction acceleration; a pulse to a free
 * plateau acceleration, the plateau, a pulse (these sampled).
 * Every loop has a compile-time bound.
 */
#ifndef OTG_DOF_H
#define OTG_DOF_H

#include <stdbool.h>
#include <stdint.h>

#include "otg/otg.h"

/* Limits of one DOF (vmin, amin < 0). */
typedef struct otg_lim {
	double vmax, vmin, amax, amin, jmax;
} otg_lim_t;

/* One DOF profile: start state and constant-jerk phases. */
typedef struct otg_prof {
	uint8_t n;
	double p0, v0, a0;
	double t[OTG_MAX_SEGMENTS];
	double j[OTG_MAX_SEGMENTS];
	double T; /* sum of t */
} otg_prof_t;

/* Maximum valid step-1 profiles kept per DOF (min + blocked intervals). */
#define OTG_MAX_CAND 6

/* Result of step 1 for one DOF. */
typedef struct otg_step1 {
	uint8_t ncand;              /* sorted, distinct durations */
	double T[OTG_MAX_CAND];
	otg_prof_t prof[OTG_MAX_CAND];
	uint8_t nblock;             /* blocked open intervals (lo, hi) */
	double block_lo[2], block_hi[2];
	/* otg_dof_step1_min(): only the minimum (T[0], prof[0]) is exact; the
	 * roots far above it were skipped, so no blocked interval */
	bool min_only;
} otg_step1_t;

/* Most breakpoints of the cruise-velocity axis (2 ends + 6 pulse switches). */
#define OTG_DOF_NBRK 8

/* Kinematic problem of one DOF after an optional brake pre-profile. */
typedef struct otg_dof_problem {
	otg_lim_t lim;
	double p0, v0, a0;          /* original start */
	uint8_t nbrake;
	double tb[2], jb[2];        /* brake phases */
	double pb, vb, ab;          /* state after the brake */
	double pt, vt, at;
	bool velocity;              /* velocity interface */
	double dist_tol;            /* otg_dist_tol(), on first use (prep bit 3) */
	/* filled on first use by steps 1 and 2 (otg_dof_brake() clears
	 * prep): the breakpoints of the cruise velocity vp (ascending, vmin
	 * and vmax included; prep bit 2) and, at vp = vmax [0] and vmin [1]
	 * (prep bits 0, 1), whether the time-optimal pulses exist and their
	 * displacement and duration. A DOF whose step-1 profile is its
	 * answer (the limiting one, phase synchronization) never needs the
	 * breakpoints, and toward a target at rest only one limit. */
	uint8_t prep;
	uint8_t nbrk;
	double brk[OTG_DOF_NBRK];
	bool lim_ok[2];
	double lim_D[2], lim_Tp[2];
} otg_dof_problem_t;

/* Fills the brake phases and the after-brake state of pr; before
 * otg_dof_step1/2(). */
void otg_dof_brake(otg_dof_problem_t *pr);

/* Step 1: all valid extremal profiles, min duration and blocked intervals.
 * @retval 0, PRIMO_EINTERNAL (no valid profile found) */
int otg_dof_step1(otg_dof_problem_t *pr, otg_step1_t *s1);

/* Step 1 for a DOF whose answer is its time-optimal profile (the only
 * selected DOF, no min_duration): the same T[0] and prof[0] as
 * otg_dof_step1(), without the roots whose duration is far above the
 * shortest found so far; nblock 0.
 * @retval 0, PRIMO_EINTERNAL */
int otg_dof_step1_min(otg_dof_problem_t *pr, otg_step1_t *s1);

/* Step 2: a profile of exactly duration T (total, brake included).
 * @retval 0, PRIMO_EINTERNAL */
int otg_dof_step2(otg_dof_problem_t *pr, double T, otg_prof_t *out);

/* otg_dof_step2() that answers only with a profile whose end state misses
 * by rounding (the velocity interface: as otg_dof_step2()).
 * @retval 0, PRIMO_EINTERNAL */
int otg_dof_step2_exact(otg_dof_problem_t *pr, double T, otg_prof_t *out);

/* Do the phases from index first on keep the velocity and acceleration
 * limits (the first of them may start beyond the velocity limit)? */
bool otg_prof_valid(const otg_prof_t *pf, uint8_t first, const otg_lim_t *l);

/* State of a profile at t (after its end: constant acceleration). */
void otg_prof_at(const otg_prof_t *pf, double t, double *p, double *v, double *a, double *j);

#endif /* OTG_DOF_H */
