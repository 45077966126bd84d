/*
 * otg/otg.h — On-Line Trajectory Generation: time-optimal, jerk-limited,
 * synchronized multi-DOF motion from any state of motion (Kröger & Wahl
 * 2010; Type IV and beyond: non-zero target acceleration, asymmetric
 * limits, velocity interface, phase synchronization).
 *
 * C99, no heap, no global state, re-entrant. All storage is caller-owned:
 * an otg_input_t in, an otg_traj_t out. Times in seconds; p, v, a, j in
 * the DOF's own unit (m or rad) per s^0..3.
 *
 * Two ways to use it:
 *  - otg_calculate() once, then otg_traj_at() at any t in [0, inf):
 *    the whole trajectory (after its duration the motion continues with
 *    the target velocity and acceleration, jerk 0).
 *  - otg_cycle() every control period: computes from the current state
 *    and returns the state one cycle later, from which the next call
 *    starts (memoryless, as in the paper). The controller may change the
 *    target, limits or selection between any two calls.
 */
#ifndef OTG_OTG_H
#define OTG_OTG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "primo/err.h"

#ifndef OTG_MAX_DOF
#define OTG_MAX_DOF 8
#endif

/* constant-jerk segments per DOF: up to 2 braking segments (initial state
 * beyond the limits) + 7 of the time-optimal profile + 1 spare */
#define OTG_MAX_SEGMENTS 10

/* The OTG solves each problem in units of powers of two in which every
 * DOF's jerk limit is 1 and the time unit is the slowest DOF's own (its
 * jerk time amax/jmax, or the shorter time its motion needs), exactly
 * (scale invariance); a limit far beyond the motion's reach is lowered
 * there to a bound it never reaches. A selected DOF whose limits, state
 * or target then lie beyond 2^+-OTG_RANGE_EXP (limits, both ways) or
 * above 2^OTG_RANGE_EXP (state, target, min_duration) is refused with
 * PRIMO_ERANGE: double precision cannot represent its motion. */
#define OTG_RANGE_EXP 64

/* No duration cap short of this. */
#define OTG_MAX_DURATION_S 1e5

enum otg_sync {
	OTG_SYNC_TIME = 0,              /* all selected DOFs end together (default) */
	OTG_SYNC_PHASE = 1,             /* straight line in DOF space if collinear */
	OTG_SYNC_TIME_IF_NECESSARY = 2, /* time-sync only DOFs with non-zero target v/a */
	OTG_SYNC_NONE = 3               /* every DOF at its own minimum time */
};

enum otg_interface {
	OTG_IFACE_POSITION = 0, /* reach (pt, vt, at) */
	OTG_IFACE_VELOCITY = 1  /* reach (vt, at); position free */
};

typedef struct otg_input {
	uint8_t ndof;                  /* 1..OTG_MAX_DOF */
	enum otg_interface iface;
	enum otg_sync sync;
	bool selected[OTG_MAX_DOF];    /* selection vector; unselected DOFs keep
	                                  moving with their current acceleration,
	                                  jerk 0, and are not synchronized */
	double p0[OTG_MAX_DOF], v0[OTG_MAX_DOF], a0[OTG_MAX_DOF];
	double pt[OTG_MAX_DOF], vt[OTG_MAX_DOF], at[OTG_MAX_DOF];
	double vmax[OTG_MAX_DOF], amax[OTG_MAX_DOF], jmax[OTG_MAX_DOF];
	bool has_vmin, has_amin;       /* false: vmin = -vmax, amin = -amax */
	double vmin[OTG_MAX_DOF], amin[OTG_MAX_DOF]; /* < 0 */
	double min_duration_s;         /* 0: none */
} otg_input_t;

/* One constant-jerk piece: starts at t0_s with state (p, v, a). */
typedef struct otg_segment {
	double t0_s;
	double p, v, a, j;
} otg_segment_t;

typedef struct otg_dof_traj {
	uint8_t nseg;                       /* 0 for unselected DOFs */
	otg_segment_t seg[OTG_MAX_SEGMENTS];
	double end_s;                       /* this DOF's end (<= duration) */
	double p_end, v_end, a_end;         /* state at end_s */
} otg_dof_traj_t;

#define OTG_FLAG_FALLBACK 0x01u      /* internal failure: fallback motion */
#define OTG_FLAG_PHASE_FALLBACK 0x02u /* phase sync impossible: time used */
#define OTG_FLAG_BRAKING 0x04u       /* some DOF started beyond its limits */

typedef struct otg_traj {
	uint8_t ndof;
	double duration_s;                /* synchronized duration */
	double dof_min_duration_s[OTG_MAX_DOF]; /* each DOF's own minimum */
	enum otg_sync sync_used;
	uint32_t flags;                   /* OTG_FLAG_* */
	otg_dof_traj_t dof[OTG_MAX_DOF];
} otg_traj_t;

/* State of all DOFs at one instant. */
typedef struct otg_state {
	double p[OTG_MAX_DOF], v[OTG_MAX_DOF], a[OTG_MAX_DOF], j[OTG_MAX_DOF];
} otg_state_t;

/* Sets defaults: ndof, sync time, position interface, all selected,
 * symmetric limits, zeros elsewhere. */
void otg_input_init(otg_input_t *in, uint8_t ndof);

/*
 * Checks an input without calculating.
 * @retval 0
 * @retval PRIMO_EINVAL       ndof out of range, unknown enum value
 * @retval PRIMO_ENONFINITE   a NaN or infinity in a used field
 * @retval PRIMO_ELIMITS      vmax, amax, jmax <= 0, vmin/amin >= 0
 * @retval PRIMO_ERANGE       a DOF's limits and state span more than
 *                            OTG_RANGE_EXP binary orders of magnitude in
 *                            its natural units (see OTG_RANGE_EXP), or
 *                            min_duration_s that many beyond the motion
 * @retval PRIMO_EINFEASIBLE  target beyond the limits: vt outside
 *                            [vmin, vmax], at outside [amin, amax], or a
 *                            target acceleration that must overshoot vmax
 * When dof_out != NULL it receives the index of the offending DOF.
 */
int otg_input_check(const otg_input_t *in, int *dof_out);

/*
 * Computes the trajectory. On success (0, or PRIMO_EINTERNAL with
 * OTG_FLAG_FALLBACK set) *out is a valid, jerk-limited trajectory.
 * On an input error (see otg_input_check) *out holds a hold-still
 * trajectory: every selected DOF brakes to rest with its limits where they
 * are valid, or keeps its state (j = 0, a = 0) where they are not.
 *
 * Durations: dof_min_duration_s[i] is DOF i's own minimum (brake included);
 * the synchronized duration is the smallest T >= every selected DOF's
 * minimum and >= min_duration_s that lies in no DOF's blocked interval
 * (durations above its minimum that DOF cannot meet). duration_s is
 * max(last DOF end, min_duration_s), also for OTG_SYNC_NONE.
 * OTG_SYNC_PHASE: used (sync_used = OTG_SYNC_PHASE) when p_t - p_0, v_0,
 * a_0, v_t, a_t are collinear over the selected DOFs, no DOF brakes, and
 * the scaled profile keeps every DOF's limits; else time synchronization
 * with OTG_FLAG_PHASE_FALLBACK.
 * PRIMO_EINFEASIBLE also when the input passes otg_input_check() but the
 * motion takes longer than OTG_MAX_DURATION_S (a hold-still trajectory,
 * as for an input error).
 * PRIMO_EINTERNAL (OTG_FLAG_FALLBACK): no profile of the synchronized
 * duration was found for some DOF; every DOF then follows its own
 * time-optimal profile (not synchronized), or, if even that failed, brakes
 * to rest. Bounded time in every case (no unbounded iteration).
 */
int otg_calculate(const otg_input_t *in, otg_traj_t *out);

/* Evaluates the trajectory at t (clamped to t >= 0). */
void otg_traj_at(const otg_traj_t *tr, double t_s, otg_state_t *out);

/*
 * The cycle API: calculates from in (p0, v0, a0 = the current state) and
 * writes the state after dt_s into *next. scratch is caller storage for
 * the trajectory (may be read afterwards). Same return codes as
 * otg_calculate(). The caller feeds next back as the new p0, v0, a0.
 */
int otg_cycle(const otg_input_t *in, double dt_s, otg_traj_t *scratch, otg_state_t *next);

#endif /* OTG_OTG_H */
