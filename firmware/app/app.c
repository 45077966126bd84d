/*
 * The control cycle: boot, enable, the moves program, the safe stop.
 */
#include "app/app.h"

#include <math.h>

#include "primo/finite.h"

#define NJ PRIMO_MAX_AXES
/* the step of the central differences that convert a plan's state of
 * motion into the other space at a switch, as a fraction of the cycle */
#define SWITCH_H_FRACTION 0.25
/* the joint-limit check of a Cartesian plan: instants sampled, the share of
 * a joint limit it may use, and the slow-down passes */
#define APP_CART_SAMPLES 16
#define APP_CART_MARGIN 0.95
#define APP_CART_SCALE_ITER 4
#define APP_CART_MIN_SCALE 0.25

/* ---------- configuration ---------- */

void app_cfg_default(app_cfg_t *cfg, const kin_model_t *km, enum co_profile profile, uint32_t cycle_us)
{
	/* what the drives can follow with the rotor inertia every joint carries
	 * through its gear (1.2 kg m^2; the wrist's 12..25 N m give a few rad/s^2) */
	static const double vmax[NJ] = {1.0, 1.0, 1.2, 1.5, 1.5, 2.0};
	static const double amax[NJ] = {3.0, 3.0, 3.0, 4.0, 4.0, 4.0};
	static const double jmax[NJ] = {30.0, 30.0, 30.0, 40.0, 40.0, 40.0};
	const double margin = 0.02; /* rad inside the URDF limits */
	co_master_cfg_default(&cfg->bus, profile, cycle_us);
	cfg->cycle_s = (double)cycle_us * 1e-6;
	for (int i = 0; i < NJ; i++) {
		cfg->q_min_rad[i] = km->joint[i].lower_rad + margin;
		cfg->q_max_rad[i] = km->joint[i].upper_rad - margin;
		cfg->vmax[i] = vmax[i];
		cfg->amax[i] = amax[i];
		cfg->jmax[i] = jmax[i];
		cfg->stop_amax[i] = amax[i];
		cfg->stop_jmax[i] = jmax[i];
		cfg->bus.q_min_rad[i] = km->joint[i].lower_rad;
		cfg->bus.q_max_rad[i] = km->joint[i].upper_rad;
	}
	/* Cartesian limits the rx60's joints follow within their own limits
	 * over the workspace in front of the base (the demo checks it) */
	cfg->cart_vmax[0] = 0.2;
	cfg->cart_amax[0] = 0.5;
	cfg->cart_jmax[0] = 4.0;
	cfg->cart_vmax[1] = 0.6;
	cfg->cart_amax[1] = 1.5;
	cfg->cart_jmax[1] = 10.0;
	cfg->ik_sigma_dls = 0.02;
	cfg->enable_timeout_cycles = (uint32_t)(2.0 / cfg->cycle_s);
	cfg->arrive_tol_rad = 2e-3;
	cfg->settle_cycles = (uint32_t)(0.2 / cfg->cycle_s);
	mpc_cfg_default(&cfg->mpc, cfg->cycle_s);
}

/* the MP controller's limits are the cycle's */
static void mpc_limits(app_cfg_t *c)
{
	c->mpc.cycle_s = c->cycle_s;
	for (int i = 0; i < NJ; i++) {
		c->mpc.q_min_rad[i] = c->q_min_rad[i];
		c->mpc.q_max_rad[i] = c->q_max_rad[i];
		c->mpc.vmax[i] = c->vmax[i];
		c->mpc.amax[i] = c->amax[i];
		c->mpc.jmax[i] = c->jmax[i];
	}
	for (int g = 0; g < 2; g++) {
		c->mpc.cart_vmax[g] = c->cart_vmax[g];
		c->mpc.cart_amax[g] = c->cart_amax[g];
		c->mpc.cart_jmax[g] = c->cart_jmax[g];
	}
	c->mpc.ik_sigma_dls = c->ik_sigma_dls;
}

static bool positive3(const double *v, int n)
{
	for (int i = 0; i < n; i++)
		if (!(v[i] > 0) || !isfinite(v[i]))
			return false;
	return true;
}

static int check_cfg(const app_cfg_t *c)
{
	if (!(c->cycle_s > 0) || !isfinite(c->cycle_s))
		return PRIMO_EINVAL;
	if (!positive3(c->vmax, NJ) || !positive3(c->amax, NJ) || !positive3(c->jmax, NJ) ||
	    !positive3(c->stop_amax, NJ) || !positive3(c->stop_jmax, NJ) || !positive3(c->cart_vmax, 2) ||
	    !positive3(c->cart_amax, 2) || !positive3(c->cart_jmax, 2))
		return PRIMO_ELIMITS;
	for (int i = 0; i < NJ; i++)
		if (!isfinite(c->q_min_rad[i]) || !isfinite(c->q_max_rad[i]) || !(c->q_min_rad[i] < c->q_max_rad[i]))
			return PRIMO_ELIMITS;
	return 0;
}

int app_init(app_t *a, const app_cfg_t *cfg, const kin_model_t *km, const app_program_t *prog)
{
	int rc = check_cfg(cfg);
	if (rc)
		return rc;
	if (!prog || prog->n > APP_MAX_MOVES)
		return PRIMO_EINVAL;
	for (uint16_t k = 0; k < prog->n; k++) {
		const app_move_t *mv = &prog->move[k];
		if (!(mv->speed > 0 && mv->speed <= 1))
			return PRIMO_ERANGE;
		if (mv->kind == APP_MOVE_JOINT) {
			for (int i = 0; i < NJ; i++)
				if (!isfinite(mv->q_rad[i]) || mv->q_rad[i] < cfg->q_min_rad[i] ||
				    mv->q_rad[i] > cfg->q_max_rad[i])
					return PRIMO_ERANGE;
		} else if (!primo_finite_n(mv->pose.p, 3) || !kin_rot_valid(mv->pose.r, 1e-6)) {
			return PRIMO_EINVAL;
		}
	}
	rc = co_master_init(&a->m, &cfg->bus);
	if (rc)
		return rc;
	a->cfg = *cfg;
	a->km = km;
	a->prog = prog;
	a->st = APP_BOOT;
	a->cycle = 0;
	a->state_cycles = 0;
	a->cyclic = false;
	a->have_inputs = false;
	for (int i = 0; i < NJ; i++) {
		a->q[i] = a->dq[i] = a->ddq[i] = 0.0;
		a->q_target[i] = 0.0;
	}
	for (int i = 0; i < 6; i++)
		a->x[i] = a->dx[i] = a->ddx[i] = a->x_target[i] = 0.0;
	for (int i = 0; i < 9; i++)
		a->rref[i] = (i % 4 == 0) ? 1.0 : 0.0;
	a->space = APP_SPACE_JOINT;
	a->have_plan = false;
	a->plan_k = 0;
	a->cart_scale = 1.0;
	a->checking = false;
	a->check_k = 0;
	a->check_it = 0;
	a->check_ratio = 0.0;
	a->move = -1;
	a->move_cycles = 0;
	a->arrived = true;
	a->dwell_cycles = 0;
	a->stop_requested = false;
	a->quick_stop_sent = false;
	a->fault.cause = APP_CAUSE_NONE;
	a->fault.axis = 0;
	a->fault.move = 0xFFFFu;
	a->fault.time_us = 0;
	a->fault.cycle = 0;
	a->ev_head = a->ev_n = 0;
	a->ev_dropped = 0;
	app_stats_t z = {0};
	a->stats = z;
	app_trace_t tz = {0};
	a->trace = tz;
	a->trace.move = -1;
	a->net = (const mp_net_t *)0;
	a->mpc = (mpc_t *)0;
	a->mp_running = false;
	a->dout = 0;
	mpc_limits(&a->cfg);
	return 0;
}

int app_init_mp(app_t *a, const app_cfg_t *cfg, const kin_model_t *km, const mp_net_t *net, mpc_t *mpc)
{
	static const app_program_t no_moves = {0};
	if (!net || !mpc || net->n_prims == 0)
		return PRIMO_EINVAL;
	int rc = app_init(a, cfg, km, &no_moves);
	if (rc)
		return rc;
	a->net = net;
	a->mpc = mpc;
	return 0;
}

const mpc_trace_t *app_mp_trace(const app_t *a)
{
	return a->mp_running ? mpc_trace(a->mpc) : (const mpc_trace_t *)0;
}

/* ---------- events and faults ---------- */

static void ev_push(app_t *a, const co_event_t *ev)
{
	if (a->ev_n == APP_EVQ_LEN) {
		a->ev_head = (uint8_t)((a->ev_head + 1u) % APP_EVQ_LEN); /* keep the newest */
		a->ev_n--;
		a->ev_dropped++;
	}
	a->evq[(a->ev_head + a->ev_n) % APP_EVQ_LEN] = *ev;
	a->ev_n++;
}

int app_event_pop(app_t *a, co_event_t *ev)
{
	if (a->ev_n == 0)
		return PRIMO_EAGAIN;
	*ev = a->evq[a->ev_head];
	a->ev_head = (uint8_t)((a->ev_head + 1u) % APP_EVQ_LEN);
	a->ev_n--;
	return 0;
}

static void set_state(app_t *a, enum app_state s)
{
	a->st = s;
	a->state_cycles = 0;
}

static void plan_to_joint(app_t *a);

/* A fault: the arm is brought to rest in joint space from the commanded
 * state of motion (the first fault is the one reported). */
static void fault(app_t *a, enum app_fault_cause cause, const co_event_t *ev, uint8_t axis, uint64_t now_us)
{
	if (a->fault.cause == APP_CAUSE_NONE) {
		a->fault.cause = cause;
		if (ev)
			a->fault.ev = *ev;
		a->fault.axis = axis;
		a->fault.move = a->move < 0 ? 0xFFFFu : (uint16_t)a->move;
		a->fault.time_us = now_us;
		a->fault.cycle = a->cycle;
	}
	switch (a->st) {
	case APP_BOOT:
		set_state(a, APP_FAULT);
		break;
	case APP_ENABLE:
		/* nothing moves yet: hold and quick-stop */
		set_state(a, APP_STOPPING);
		break;
	case APP_RUN:
	case APP_DONE:
		plan_to_joint(a);
		a->have_plan = false; /* the stop is a new plan from the commanded state */
		set_state(a, APP_STOPPING);
		break;
	case APP_STOPPING:
	case APP_FAULT:
		break;
	}
}

void app_request_stop(app_t *a, uint64_t now_us)
{
	a->stop_requested = true;
	if (a->st == APP_BOOT) {
		fault(a, APP_CAUSE_COMMAND, (const co_event_t *)0, 0, now_us);
		return;
	}
	if (a->st == APP_ENABLE || a->st == APP_RUN)
		fault(a, APP_CAUSE_COMMAND, (const co_event_t *)0, 0, now_us);
}

int app_request_reset(app_t *a)
{
	if (a->st != APP_FAULT || a->fault.cause == APP_CAUSE_BOOT)
		return PRIMO_ESTATE;
	if (co_master_phase(&a->m) != CO_PHASE_OPERATIONAL)
		return PRIMO_ESTATE;
	a->fault.cause = APP_CAUSE_NONE;
	a->quick_stop_sent = false;
	a->stop_requested = false;
	a->move = -1;
	co_master_drive_cmd(&a->m, CO_DRIVE_CMD_FAULT_RESET);
	set_state(a, APP_ENABLE);
	return 0;
}

/* ---------- poses of a plan, and the state conversion at a switch ---------- */

static void task_pose(const app_t *a, const double *x, kin_frame_t *pose)
{
	double r[9];
	kin_rotvec_to_rot(x + 3, r);
	for (int i = 0; i < 3; i++) {
		pose->p[i] = x[i];
		for (int j = 0; j < 3; j++) {
			double s = 0;
			for (int k = 0; k < 3; k++)
				s += r[3 * i + k] * a->rref[3 * k + j];
			pose->r[3 * i + j] = s;
		}
	}
}

/* the time of the commanded state in the active plan */
static double plan_now(const app_t *a)
{
	return (double)a->plan_k * a->cfg.cycle_s;
}

/* The commanded tool pose at time t of the active plan. */
static int plan_pose_at(const app_t *a, double t, kin_frame_t *pose)
{
	otg_state_t s;
	otg_traj_at(&a->tr, t, &s);
	if (a->space == APP_SPACE_JOINT)
		return kin_fk(a->km, s.p, pose);
	task_pose(a, s.p, pose);
	return 0;
}

/* rotation vector of r * ref^T */
static void rel_rotvec(const double *r, const double *ref, double v[3])
{
	double m[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			double s = 0;
			for (int k = 0; k < 3; k++)
				s += r[3 * i + k] * ref[3 * j + k];
			m[3 * i + j] = s;
		}
	kin_rot_to_rotvec(m, v);
}

/* Enters task space: the task state of the commanded motion, re-anchored at
 * the commanded orientation (rotation vector 0, its derivatives the angular
 * velocity and acceleration), from central differences of the last plan. */
static int plan_to_cart(app_t *a)
{
	const double h = SWITCH_H_FRACTION * a->cfg.cycle_s, tn = plan_now(a);
	kin_frame_t pm, p0, pp;
	int rc;
	/* at rest the task state is at rest exactly (differences of equal poses
	 * would carry rounding into v0 and a0, and a straight line from rest —
	 * phase synchronization — needs them zero) */
	bool rest = true;
	for (int i = 0; i < 6; i++)
		rest = rest && (a->space == APP_SPACE_CART ? a->dx[i] == 0.0 && a->ddx[i] == 0.0
							    : a->dq[i] == 0.0 && a->ddq[i] == 0.0);
	rest = rest || a->arrived; /* the commanded motion reached its target: at rest */
	if (a->have_plan && !rest) {
		rc = plan_pose_at(a, tn - h, &pm);
		rc = rc ? rc : plan_pose_at(a, tn, &p0);
		rc = rc ? rc : plan_pose_at(a, tn + h, &pp);
	} else {
		rc = kin_fk(a->km, a->q, &p0);
		pm = pp = p0;
	}
	if (rc)
		return rc;
	if (a->space == APP_SPACE_JOINT && a->have_plan && !rest) {
		/* the plan's state at dt is the commanded state: take its pose exactly */
		rc = kin_fk(a->km, a->q, &p0);
		if (rc)
			return rc;
	}
	for (int i = 0; i < 9; i++)
		a->rref[i] = p0.r[i];
	double vm[3], vp[3];
	rel_rotvec(pm.r, p0.r, vm);
	rel_rotvec(pp.r, p0.r, vp);
	for (int i = 0; i < 3; i++) {
		a->x[i] = p0.p[i];
		a->dx[i] = (pp.p[i] - pm.p[i]) / (2 * h);
		a->ddx[i] = (pp.p[i] - 2 * p0.p[i] + pm.p[i]) / (h * h);
		a->x[3 + i] = 0.0;
		a->dx[3 + i] = (vp[i] - vm[i]) / (2 * h);
		a->ddx[3 + i] = (vp[i] + vm[i]) / (h * h);
	}
	if (!primo_finite_n(a->dx, 6) || !primo_finite_n(a->ddx, 6))
		return PRIMO_ENONFINITE;
	a->space = APP_SPACE_CART;
	a->have_plan = false;
	return 0;
}

/* Enters joint space: in joint space already nothing changes (the OTG's
 * state is the commanded one); from task space the joint velocity and
 * acceleration come from central differences of the IK of the last plan,
 * or, where the IK fails there, from the commanded sequence itself. */
static void plan_to_joint(app_t *a)
{
	if (a->arrived) {
		/* the commanded motion reached its target: at rest exactly */
		for (int i = 0; i < NJ; i++)
			a->dq[i] = a->ddq[i] = 0.0;
	}
	if (a->space == APP_SPACE_JOINT)
		return;
	const double h = SWITCH_H_FRACTION * a->cfg.cycle_s, tn = plan_now(a);
	double qm[NJ], qp[NJ];
	kin_frame_t pm, pp;
	kin_ik_info_t info;
	bool ok = a->have_plan && !a->arrived && plan_pose_at(a, tn - h, &pm) == 0 && plan_pose_at(a, tn + h, &pp) == 0 &&
		  kin_ik(a->km, &pm, a->q, qm, &info) == 0 && !(info.flags & KIN_IK_WRIST_SINGULAR) &&
		  kin_ik(a->km, &pp, a->q, qp, &info) == 0 && !(info.flags & KIN_IK_WRIST_SINGULAR);
	if (ok) {
		double dq[NJ], ddq[NJ];
		for (int i = 0; i < NJ; i++) {
			dq[i] = (qp[i] - qm[i]) / (2 * h);
			ddq[i] = (qp[i] - 2 * a->q[i] + qm[i]) / (h * h);
		}
		/* trust the differences only where they agree with the commanded
		 * sequence (a configuration change would not) */
		for (int i = 0; i < NJ && ok; i++)
			ok = isfinite(dq[i]) && isfinite(ddq[i]) && fabs(dq[i] - a->dq[i]) <= 0.5 * a->cfg.vmax[i] &&
			     fabs(ddq[i] - a->ddq[i]) <= 2 * a->cfg.amax[i];
		if (ok)
			for (int i = 0; i < NJ; i++) {
				a->dq[i] = dq[i];
				a->ddq[i] = ddq[i];
			}
	}
	/* else: a->dq, a->ddq (backward differences of what was sent) */
	a->space = APP_SPACE_JOINT;
	a->have_plan = false;
}

/* ---------- moves ---------- */

static int start_move(app_t *a, int16_t k, uint64_t now_us)
{
	const app_move_t *mv = &a->prog->move[k];
	if (!a->arrived)
		a->stats.switches++; /* a switch mid-motion */
	a->trace.switched = true;
	int rc = 0;
	if (mv->kind == APP_MOVE_JOINT) {
		/* (the conversion sees whether the previous move had arrived) */
		plan_to_joint(a);
		for (int i = 0; i < NJ; i++)
			a->q_target[i] = mv->q_rad[i];
	} else {
		/* Cartesian: reachable from here? */
		double qt[NJ];
		kin_ik_info_t info;
		rc = kin_ik(a->km, &mv->pose, a->q, qt, &info);
		if (rc == 0)
			rc = plan_to_cart(a);
		if (rc == 0) {
			double v[3];
			rel_rotvec(mv->pose.r, a->rref, v);
			for (int i = 0; i < 3; i++) {
				a->x_target[i] = mv->pose.p[i];
				a->x_target[3 + i] = v[i];
			}
		}
	}
	a->move = k;
	a->move_cycles = 0;
	a->arrived = false;
	a->dwell_cycles = 0;
	a->have_plan = false;
	if (rc) {
		fault(a, APP_CAUSE_IK, (const co_event_t *)0, 0, now_us);
		return rc;
	}
	return 0;
}

/* next move due? */
static void schedule(app_t *a, uint64_t now_us)
{
	const int16_t next = (int16_t)(a->move + 1);
	if (next >= (int16_t)a->prog->n)
		return;
	const app_move_t *mv = &a->prog->move[next];
	bool go;
	if (a->move < 0)
		go = true;
	else if (mv->after_s >= 0)
		go = (double)a->move_cycles * a->cfg.cycle_s >= mv->after_s - 1e-9 || a->arrived;
	else
		go = a->arrived && (double)a->dwell_cycles * a->cfg.cycle_s >= a->prog->move[a->move].dwell_s - 1e-9;
	if (go && a->arrived && a->move >= 0 && mv->after_s >= 0 &&
	    (double)a->dwell_cycles * a->cfg.cycle_s < a->prog->move[a->move].dwell_s - 1e-9)
		go = false;
	if (go)
		(void)start_move(a, next, now_us);
}

/* the OTG input of the active plan, from the commanded state */
static void set_otg(app_t *a, bool stop)
{
	otg_input_t *in = &a->oin;
	const double sp = (a->move >= 0 && !stop) ? a->prog->move[a->move].speed : 1.0;
	otg_input_init(in, 6);
	if (a->space == APP_SPACE_JOINT) {
		for (int i = 0; i < NJ; i++) {
			in->p0[i] = a->q[i];
			in->v0[i] = a->dq[i];
			in->a0[i] = a->ddq[i];
			in->pt[i] = a->q_target[i];
			in->vmax[i] = a->cfg.vmax[i] * sp;
			in->amax[i] = (stop ? a->cfg.stop_amax[i] : a->cfg.amax[i]) * sp;
			in->jmax[i] = (stop ? a->cfg.stop_jmax[i] : a->cfg.jmax[i]) * sp;
		}
	} else {
		/* from rest a straight line in (position, rotation vector): the
		 * tool moves along a line turning about one axis; mid-motion the
		 * OTG falls back to time synchronization */
		in->sync = OTG_SYNC_PHASE;
		for (int i = 0; i < 6; i++) {
			const int g = i < 3 ? 0 : 1;
			in->p0[i] = a->x[i];
			in->v0[i] = a->dx[i];
			in->a0[i] = a->ddx[i];
			in->pt[i] = a->x_target[i];
			const double c = a->cart_scale;
			in->vmax[i] = a->cfg.cart_vmax[g] * sp * c;
			in->amax[i] = a->cfg.cart_amax[g] * sp * c * c;
			in->jmax[i] = a->cfg.cart_jmax[g] * sp * c * c * c;
		}
	}
	if (stop) {
		in->iface = OTG_IFACE_VELOCITY;
		for (int i = 0; i < 6; i++)
			in->vt[i] = in->at[i] = 0.0;
		/* a stop is never slower than needed: the velocity limit is at
		 * least the current speed (no braking prefix to a lower one) */
		for (int i = 0; i < NJ; i++)
			if (fabs(a->dq[i]) > in->vmax[i])
				in->vmax[i] = fabs(a->dq[i]);
		/* a commanded acceleration beyond the stop's limit (a state the
		 * drives could not have followed: e.g. after the naive switcher's
		 * jump) is cut to the limit: braking it at the jerk limit would let
		 * the speed run away for seconds (600 rad/s^2 at 30 rad/s^3: 20 s) */
		if (a->space == APP_SPACE_JOINT)
			for (int i = 0; i < NJ; i++)
				if (fabs(in->a0[i]) > in->amax[i])
					in->a0[i] = in->a0[i] > 0 ? in->amax[i] : -in->amax[i];
	}
}

/* One instant (k of 0..APP_CART_SAMPLES) of the joint-limit check of the
 * Cartesian plan from rest: the largest of |v|/vmax and sqrt(|a|/amax) over
 * the joints there (central differences of three closed-form IKs, the
 * configuration followed from the previous instant's in check_q); 1e9 when
 * the pose is out of reach (slowing down cannot help). */
static double cart_check_sample(app_t *a, unsigned k)
{
	const double T = a->tr.duration_s, h = 2e-3;
	const double t = T * (double)k / (double)APP_CART_SAMPLES;
	double q[3][NJ];
	for (int m = 0; m < 3; m++) {
		otg_state_t s;
		kin_frame_t pose;
		otg_traj_at(&a->tr, t + (double)(m - 1) * h, &s);
		task_pose(a, s.p, &pose);
		if (kin_ik(a->km, &pose, a->check_q, q[m], (kin_ik_info_t *)0) != 0)
			return 1e9;
	}
	/* a configuration change between the three (a wrist flip at a
	 * singularity) is no joint motion: that instant is skipped */
	for (int m = 0; m < 2; m++)
		for (int i = 0; i < NJ; i++)
			if (fabs(q[m + 1][i] - q[m][i]) > 10.0 * a->cfg.vmax[i] * h)
				return 0.0;
	double ratio = 0.0;
	for (int i = 0; i < NJ; i++) {
		a->check_q[i] = q[1][i];
		const double v = (q[2][i] - q[0][i]) / (2 * h);
		const double ac = (q[2][i] - 2 * q[1][i] + q[0][i]) / (h * h);
		const double rv = fabs(v) / a->cfg.vmax[i];
		const double ra = sqrt(fabs(ac) / a->cfg.amax[i]);
		const double r = rv > ra ? rv : ra;
		if (r > ratio)
			ratio = r;
	}
	return ratio;
}

static void cart_check_start(app_t *a)
{
	a->check_k = 0;
	a->check_ratio = 0.0;
	for (int i = 0; i < NJ; i++)
		a->check_q[i] = a->q[i];
}

/* one cycle of the OTG in the active space; commanded joint state updated */
static int advance(app_t *a, bool stop, uint64_t now_us, bool *done)
{
	const double dt = a->cfg.cycle_s;
	int rc = 0;
	if (!a->have_plan) {
		/* a new plan from the commanded state of motion, then sampled: the
		 * OTG's trajectory from any state is the one it would compute again
		 * from any later state on it */
		a->cart_scale = 1.0;
		set_otg(a, stop);
		rc = otg_calculate(&a->oin, &a->tr);
		a->have_plan = true;
		a->plan_k = 0;
		/* a Cartesian plan from rest is checked against the joint limits
		 * first, one instant per cycle while the arm holds still (the
		 * cycle stays cheap), and slowed down where it would exceed one:
		 * time scaling by c scales the joints' v, a, j by c, c^2, c^3 (exact
		 * for the straight line from rest; mid-motion the start velocity
		 * cannot be scaled, so plans there are not checked) */
		bool from_rest = true;
		for (int i = 0; i < 6; i++)
			from_rest = from_rest && a->oin.v0[i] == 0.0 && a->oin.a0[i] == 0.0;
		a->checking = a->space == APP_SPACE_CART && from_rest && (rc == 0 || rc == PRIMO_EINTERNAL);
		a->check_it = 0;
		cart_check_start(a);
		if (rc == PRIMO_EINTERNAL) {
			a->stats.otg_errors++;
			rc = 0; /* the fallback is a valid jerk-limited motion */
		}
		if (rc) {
			a->stats.otg_errors++;
			fault(a, APP_CAUSE_OTG, (const co_event_t *)0, 0, now_us);
			/* the hold-still trajectory otg_calculate filled is still valid */
		}
	}
	if (a->checking) {
		const double r = cart_check_sample(a, a->check_k);
		if (r > a->check_ratio)
			a->check_ratio = r;
		a->check_k++;
		if (a->check_ratio >= 1e8) {
			a->checking = false; /* out of reach on the way: the cycle IK reports it */
		} else if (a->check_k > APP_CART_SAMPLES) {
			if (a->check_ratio > APP_CART_MARGIN && a->check_it + 1 < APP_CART_SCALE_ITER &&
			    a->cart_scale > APP_CART_MIN_SCALE) {
				a->cart_scale *= APP_CART_MARGIN / a->check_ratio;
				if (a->cart_scale < APP_CART_MIN_SCALE)
					a->cart_scale = APP_CART_MIN_SCALE;
				a->stats.cart_slowed++;
				set_otg(a, stop);
				rc = otg_calculate(&a->oin, &a->tr);
				if (rc && rc != PRIMO_EINTERNAL)
					fault(a, APP_CAUSE_OTG, (const co_event_t *)0, 0, now_us);
				a->check_it++;
				cart_check_start(a);
			} else {
				a->checking = false;
			}
		}
		if (a->checking) {
			*done = false;
			return 0; /* holding still, the commanded state unchanged */
		}
	}
	a->plan_k++;
	const double t = plan_now(a);
	otg_state_t s;
	otg_traj_at(&a->tr, t, &s);
	*done = t >= a->tr.duration_s - 1e-12;
	double qn[NJ];
	if (a->space == APP_SPACE_JOINT) {
		for (int i = 0; i < NJ; i++)
			qn[i] = s.p[i];
	} else {
		for (int i = 0; i < 6; i++) {
			a->x[i] = s.p[i];
			a->dx[i] = s.v[i];
			a->ddx[i] = s.a[i];
		}
		kin_frame_t pose;
		task_pose(a, a->x, &pose);
		double dq_max[NJ];
		for (int i = 0; i < NJ; i++)
			dq_max[i] = a->cfg.vmax[i] * dt;
		kin_ik_info_t info;
		rc = kin_ik_step(a->km, &pose, a->q, dq_max, a->cfg.ik_sigma_dls, qn, &info);
		a->trace.ik_flags = info.flags;
		if (info.flags & (KIN_IK_DLS | KIN_IK_LIMITED))
			a->stats.ik_dls_cycles++;
		/* PRIMO_ERANGE is a safe step toward a target cut by a joint limit;
		 * a path that leaves the reach or needs another configuration
		 * cannot be followed: stop */
		const bool lost = rc == PRIMO_ERANGE && (info.flags & (KIN_IK_UNREACHABLE | KIN_IK_RECONFIGURE));
		if ((rc && rc != PRIMO_ERANGE) || lost || !primo_finite_n(qn, NJ)) {
			fault(a, APP_CAUSE_IK, (const co_event_t *)0, 0, now_us);
			for (int i = 0; i < NJ; i++)
				qn[i] = a->q[i];
		}
	}
	for (int i = 0; i < NJ; i++) {
		if (!isfinite(qn[i]) || qn[i] < a->cfg.bus.q_min_rad[i] || qn[i] > a->cfg.bus.q_max_rad[i]) {
			fault(a, APP_CAUSE_LIMIT, (const co_event_t *)0, (uint8_t)i, now_us);
			qn[i] = a->q[i];
		}
	}
	if (a->space == APP_SPACE_JOINT) {
		for (int i = 0; i < NJ; i++) {
			a->q[i] = qn[i];
			a->dq[i] = s.v[i];
			a->ddq[i] = s.a[i];
		}
	} else {
		for (int i = 0; i < NJ; i++) {
			const double dqn = (qn[i] - a->q[i]) / dt;
			a->ddq[i] = (dqn - a->dq[i]) / dt;
			a->dq[i] = dqn;
			a->q[i] = qn[i];
		}
	}
	for (int i = 0; i < NJ; i++) {
		if (fabs(a->dq[i]) > a->stats.max_abs_dq[i])
			a->stats.max_abs_dq[i] = fabs(a->dq[i]);
		if (fabs(a->ddq[i]) > a->stats.max_abs_ddq[i])
			a->stats.max_abs_ddq[i] = fabs(a->ddq[i]);
	}
	return 0;
}

static void hold(app_t *a)
{
	for (int i = 0; i < NJ; i++)
		a->dq[i] = a->ddq[i] = 0.0;
}

/* ---------- the state machine of one cycle ---------- */

static void take_actual(app_t *a)
{
	for (int i = 0; i < NJ; i++) {
		a->q[i] = a->inb.drive[i].q_rad;
		a->dq[i] = a->ddq[i] = 0.0;
		a->q_target[i] = a->q[i];
	}
	a->space = APP_SPACE_JOINT;
	a->have_plan = false;
}

/* ---------- an MP net ---------- */

static void mp_inputs(const app_t *a, mpc_in_t *in)
{
	for (int i = 0; i < NJ; i++) {
		in->q_act[i] = a->inb.drive[i].q_rad;
		in->dq_act[i] = a->inb.drive[i].dq_rad_s;
	}
	for (int i = 0; i < 6; i++)
		in->wrench[i] = a->inb.wrench[i];
	/* 0x2002 / 0x2101: bit 0 a fault; the distance's bit 1: no target in range */
	in->ft_ok = a->inb.ft_fresh && !(a->inb.ft_status & 1u);
	in->dist_m = a->inb.dist_m;
	in->dist_ok = a->inb.dist_fresh && !(a->inb.dist_status & 1u);
	in->dist_in_range = !(a->inb.dist_status & 2u);
	in->din = a->inb.din;
	in->din_ok = a->inb.din_valid;
	in->enc_pos_m = a->inb.enc_pos_m;
	in->enc_vel_m_s = a->inb.enc_vel_m_s;
	in->enc_age_cycles = a->inb.enc_age_cycles;
	in->enc_ok = a->inb.enc_valid;
}

static void mp_begin(app_t *a, uint64_t now_us)
{
	mpc_in_t in;
	mp_inputs(a, &in);
	if (mpc_start(a->mpc, &a->cfg.mpc, a->km, a->net, a->q, &in) != 0) {
		fault(a, APP_CAUSE_OTG, (const co_event_t *)0, 0, now_us);
		return;
	}
	a->mp_running = true;
	a->arrived = false;
	a->space = APP_SPACE_JOINT;
	a->have_plan = false;
}

static void mp_cycle(app_t *a, uint64_t now_us)
{
	mpc_in_t in;
	mp_inputs(a, &in);
	const enum mpc_status s = mpc_step(a->mpc, &in, a->q, a->dq, a->ddq, &a->dout);
	a->space = APP_SPACE_JOINT; /* a stop plans from the commanded joint state */
	a->have_plan = false;
	a->arrived = false;
	for (int i = 0; i < NJ; i++) {
		if (fabs(a->dq[i]) > a->stats.max_abs_dq[i])
			a->stats.max_abs_dq[i] = fabs(a->dq[i]);
		if (fabs(a->ddq[i]) > a->stats.max_abs_ddq[i])
			a->stats.max_abs_ddq[i] = fabs(a->ddq[i]);
	}
	const mpc_trace_t *t = mpc_trace(a->mpc);
	a->stats.otg_errors = t->otg_fallbacks; /* (one net per run: counted from its start) */
	if (t->sw >= 0 && t->sw != MP_SWITCH_END)
		a->stats.switches++; /* to another MP, or a DOF changing controller */
	a->trace.switched = t->sw >= 0 && t->sw != MPC_SWITCH_CTRL;
	a->move = t->mp;
	switch (s) {
	case MPC_RUNNING:
		break;
	case MPC_SUCCESS:
		set_state(a, APP_DONE);
		hold(a);
		break;
	case MPC_ERROR:
		fault(a, APP_CAUSE_MP, (const co_event_t *)0, 0, now_us);
		break;
	case MPC_FAULT: {
		uint8_t axis = 0;
		const enum mpc_fault f = mpc_fault_cause(a->mpc, &axis);
		fault(a, f == MPC_FAULT_LIMIT ? APP_CAUSE_LIMIT : f == MPC_FAULT_IK ? APP_CAUSE_IK : APP_CAUSE_OTG,
		      (const co_event_t *)0, axis, now_us);
		break;
	}
	}
}

static void run_cycle(app_t *a, uint64_t now_us)
{
	bool all_fresh = true;
	for (int i = 0; i < NJ; i++)
		all_fresh = all_fresh && a->inb.drive[i].fresh;
	if (all_fresh)
		a->have_inputs = true;
	a->trace.switched = false;
	a->trace.ik_flags = 0;

	switch (a->st) {
	case APP_BOOT:
		set_state(a, APP_ENABLE);
		co_master_drive_cmd(&a->m, CO_DRIVE_CMD_ENABLE);
		/* fall through: the enable starts this cycle */
		/* FALLTHROUGH */
	case APP_ENABLE:
		if (!a->have_inputs) {
			hold(a);
			break;
		}
		if (!a->inb.all_enabled) {
			take_actual(a); /* the first set-point is the actual position */
			if (a->state_cycles > a->cfg.enable_timeout_cycles)
				fault(a, APP_CAUSE_ENABLE, (const co_event_t *)0, 0, now_us);
			break;
		}
		if (a->net) {
			if (!a->mp_running)
				mp_begin(a, now_us);
			if (a->st == APP_ENABLE)
				set_state(a, APP_RUN);
			if (a->st == APP_RUN)
				mp_cycle(a, now_us);
			break;
		}
		if (a->prog->n == 0 || (a->move >= 0 && a->move + 1 >= (int16_t)a->prog->n)) {
			set_state(a, APP_DONE);
			break;
		}
		set_state(a, APP_RUN);
		a->move = -1;
		a->arrived = true;
		schedule(a, now_us);
		if (a->st != APP_RUN)
			break;
		/* FALLTHROUGH */
	case APP_RUN: {
		if (a->net) {
			mp_cycle(a, now_us);
			break;
		}
		bool done = false;
		(void)advance(a, false, now_us, &done);
		if (a->st != APP_RUN)
			break;
		a->move_cycles++;
		if (done && !a->arrived) {
			a->arrived = true;
			a->dwell_cycles = 0;
		} else if (a->arrived) {
			a->dwell_cycles++;
		}
		schedule(a, now_us);
		if (a->arrived && a->move + 1 >= (int16_t)a->prog->n &&
		    (double)a->dwell_cycles * a->cfg.cycle_s >= a->prog->move[a->move].dwell_s - 1e-9) {
			set_state(a, APP_DONE);
			hold(a);
		}
		break;
	}
	case APP_DONE:
		hold(a);
		if (a->state_cycles == a->cfg.settle_cycles)
			co_master_drive_cmd(&a->m, CO_DRIVE_CMD_DISABLE);
		break;
	case APP_STOPPING: {
		bool done = true;
		if (a->have_plan || a->space == APP_SPACE_JOINT) {
			bool any_motion = false;
			for (int i = 0; i < NJ; i++)
				any_motion = any_motion || a->dq[i] != 0.0 || a->ddq[i] != 0.0;
			if (any_motion)
				(void)advance(a, true, now_us, &done);
		}
		if (done) {
			hold(a);
			if (!a->quick_stop_sent) {
				co_master_drive_cmd(&a->m, CO_DRIVE_CMD_QUICK_STOP);
				a->quick_stop_sent = true;
			}
			set_state(a, APP_FAULT);
		}
		break;
	}
	case APP_FAULT:
		hold(a);
		break;
	}

	if (a->mp_running && a->st != APP_RUN) {
		mpc_in_t in;
		mp_inputs(a, &in);
		mpc_idle(a->mpc, &in);
	}
	/* the trace of this cycle */
	app_trace_t *t = &a->trace;
	t->cycle = a->cycle;
	t->state = a->st;
	t->move = a->move;
	t->cart = a->space == APP_SPACE_CART;
	for (int i = 0; i < NJ; i++) {
		t->q[i] = a->q[i];
		t->dq[i] = a->dq[i];
		t->ddq[i] = a->ddq[i];
		t->q_act[i] = a->inb.drive[i].q_rad;
	}
	/* the commanded tool pose: position and rotation vector (base frame) */
	kin_frame_t pose;
	if (a->space == APP_SPACE_CART)
		task_pose(a, a->x, &pose);
	else if (kin_fk(a->km, a->q, &pose) != 0)
		kin_frame_identity(&pose);
	for (int i = 0; i < 3; i++)
		t->x[i] = pose.p[i];
	kin_rot_to_rotvec(pose.r, t->x + 3);
}

static void drain_events(app_t *a, uint64_t now_us)
{
	co_event_t ev;
	for (int k = 0; k < CO_EVQ_LEN && co_master_event_pop(&a->m, &ev) == 0; k++) {
		ev_push(a, &ev);
		if (!ev.fatal)
			continue;
		if (co_master_phase(&a->m) == CO_PHASE_FAILED || a->st == APP_BOOT)
			fault(a, APP_CAUSE_BOOT, &ev, 0, now_us);
		else
			fault(a, APP_CAUSE_BUS, &ev, 0, now_us);
	}
	if (co_master_phase(&a->m) == CO_PHASE_FAILED && a->st != APP_FAULT)
		fault(a, APP_CAUSE_BOOT, (const co_event_t *)0, 0, now_us);
}

int app_step(app_t *a, uint64_t now_us, const co_frame_t *rx, size_t n_rx, co_txq_t *tx)
{
	co_txq_clear(tx);
	for (size_t i = 0; i < n_rx; i++)
		co_master_rx(&a->m, &rx[i], now_us);
	int rc = 0;
	if (a->cyclic) {
		a->cyclic = false;
		(void)co_master_cycle_end(&a->m, now_us, &a->inb);
		drain_events(a, now_us);
		run_cycle(a, now_us);
		drain_events(a, now_us);
		a->stats.cycles++;
		a->cycle++;
		a->state_cycles++;
		co_outputs_t out;
		for (int i = 0; i < NJ; i++) {
			out.q_rad[i] = a->q[i];
			out.dq_ff_rad_s[i] = 0.0;
		}
		out.dout = a->dout;
		if (co_master_cycle_outputs(&a->m, &out, tx) == PRIMO_ENOSPC)
			rc = PRIMO_ENOSPC;
	}
	if (co_master_poll(&a->m, now_us, tx) == PRIMO_ENOSPC)
		rc = PRIMO_ENOSPC;
	drain_events(a, now_us);
	if (co_master_phase(&a->m) == CO_PHASE_OPERATIONAL) {
		if (co_master_cycle_begin(&a->m, now_us, tx) == 0)
			a->cyclic = true;
		else
			rc = rc ? rc : PRIMO_ENOSPC;
	}
	return rc;
}

void app_rx(app_t *a, const co_frame_t *f, uint64_t now_us)
{
	co_master_rx(&a->m, f, now_us);
}

bool app_inputs_complete(const app_t *a)
{
	return a->cyclic && co_master_cycle_complete(&a->m);
}

bool app_cyclic(const app_t *a)
{
	return a->cyclic;
}

enum app_state app_state(const app_t *a)
{
	return a->st;
}

bool app_finished(const app_t *a)
{
	return a->st == APP_DONE && a->state_cycles > a->cfg.settle_cycles + 10u;
}

const app_fault_t *app_fault(const app_t *a)
{
	return &a->fault;
}

const app_trace_t *app_trace(const app_t *a)
{
	return &a->trace;
}

const app_stats_t *app_stats(const app_t *a)
{
	return &a->stats;
}

co_master_t *app_master(app_t *a)
{
	return &a->m;
}

const char *app_state_name(enum app_state s)
{
	switch (s) {
	case APP_BOOT: return "boot";
	case APP_ENABLE: return "enable";
	case APP_RUN: return "run";
	case APP_DONE: return "done";
	case APP_STOPPING: return "stopping";
	case APP_FAULT: return "fault";
	}
	return "?";
}

const char *app_cause_name(enum app_fault_cause c)
{
	switch (c) {
	case APP_CAUSE_NONE: return "none";
	case APP_CAUSE_BUS: return "bus event";
	case APP_CAUSE_BOOT: return "boot failed";
	case APP_CAUSE_ENABLE: return "drives not enabled in time";
	case APP_CAUSE_IK: return "Cartesian target unreachable (IK)";
	case APP_CAUSE_LIMIT: return "set-point beyond a joint limit";
	case APP_CAUSE_OTG: return "trajectory input error";
	case APP_CAUSE_COMMAND: return "stop requested";
	case APP_CAUSE_MP: return "the MP net ended in error";
	}
	return "?";
}
