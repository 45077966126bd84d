/*
 * The MP controller: signals, lambda, the selection matrix, the controllers
 * through the OTG, and the state conversion at a switch (see ctrl/mpc.h).
 */
#include "ctrl/mpc.h"

#include <math.h>

#include "primo/finite.h"
#include <string.h>

#define NJ MPC_NJ
/* the step of the central differences of the commanded motion at a
 * switch, as a fraction of the cycle */
#define SWITCH_H_FRACTION 0.25

static double clampd(double v, double lo, double hi)
{
	return v < lo ? lo : (v > hi ? hi : v);
}

void mpc_cfg_default(mpc_cfg_t *cfg, double cycle_s)
{
	memset(cfg, 0, sizeof *cfg);
	cfg->cycle_s = cycle_s;
	for (int i = 0; i < NJ; i++) {
		cfg->q_min_rad[i] = -3.0;
		cfg->q_max_rad[i] = 3.0;
		cfg->vmax[i] = 1.0;
		cfg->amax[i] = 3.0;
		cfg->jmax[i] = 30.0;
	}
	cfg->cart_vmax[0] = 0.2;
	cfg->cart_amax[0] = 0.5;
	cfg->cart_jmax[0] = 4.0;
	cfg->cart_vmax[1] = 0.6;
	cfg->cart_amax[1] = 1.5;
	cfg->cart_jmax[1] = 10.0;
	cfg->ik_sigma_dls = 0.02;
	cfg->contact_on_n = 2.0;
	cfg->contact_off_n = 0.5;
	cfg->dist_min_m = 0.0;
	cfg->dist_max_m = 0.45;
	/* the tool of plant/robot/rx60.urdf */
	cfg->tool_mass_kg = 0.5;
	cfg->tool_com_m[2] = 0.05;
	cfg->g_base[2] = -9.81;
	kin_frame_identity(&cfg->world_in_base);
	/* the conveyor of plant/scene/table.scene: the workpiece's top face
	 * centre at the start, travelling along -x */
	cfg->ef_origin_m[0] = 0.50;
	cfg->ef_origin_m[1] = -0.30;
	cfg->ef_origin_m[2] = 0.16;
	cfg->ef_axis[0] = -1.0;
	/* gentle: the feed-forward's jerk reaches the joints (2 m/s^3 is about
	 * 5 rad/s^3 at the wrist over the conveyor) */
	cfg->ef_vmax = 0.5;
	cfg->ef_amax = 0.5;
	cfg->ef_jmax = 2.0;
	cfg->naive = false;
	cfg->trace_base_motion = true;
}

static int check_cfg(const mpc_cfg_t *c)
{
	if (!(c->cycle_s > 0) || !isfinite(c->cycle_s))
		return PRIMO_EINVAL;
	for (int i = 0; i < NJ; i++)
		if (!(c->vmax[i] > 0) || !(c->amax[i] > 0) || !(c->jmax[i] > 0) || !isfinite(c->vmax[i]) ||
		    !isfinite(c->amax[i]) || !isfinite(c->jmax[i]) || !(c->q_min_rad[i] < c->q_max_rad[i]))
			return PRIMO_ELIMITS;
	for (int g = 0; g < 2; g++)
		if (!(c->cart_vmax[g] > 0) || !(c->cart_amax[g] > 0) || !(c->cart_jmax[g] > 0) ||
		    !isfinite(c->cart_vmax[g] + c->cart_amax[g] + c->cart_jmax[g]))
			return PRIMO_ELIMITS;
	if (!(c->ef_vmax > 0) || !(c->ef_amax > 0) || !(c->ef_jmax > 0))
		return PRIMO_ELIMITS;
	if (!(c->contact_off_n >= 0) || !(c->contact_on_n >= c->contact_off_n) || !(c->dist_max_m > c->dist_min_m))
		return PRIMO_EINVAL;
	double ax = c->ef_axis[0] * c->ef_axis[0] + c->ef_axis[1] * c->ef_axis[1] + c->ef_axis[2] * c->ef_axis[2];
	if (!(fabs(ax - 1.0) < 1e-6) || !primo_finite_n(c->ef_origin_m, 3) || !kin_rot_valid(c->world_in_base.r, 1e-6))
		return PRIMO_EINVAL;
	return 0;
}

/* ---------- small frame helpers ---------- */

static void mat_mul(const double *a, const double *b, double *out)
{
	double m[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			m[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
	memcpy(out, m, sizeof m);
}

/* out = a^T b */
static void mat_tmul(const double *a, const double *b, double *out)
{
	double m[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			m[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
	memcpy(out, m, sizeof m);
}

/* out = a b^T */
static void mat_mult(const double *a, const double *b, double *out)
{
	double m[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			m[3 * i + j] = a[3 * i] * b[3 * j] + a[3 * i + 1] * b[3 * j + 1] + a[3 * i + 2] * b[3 * j + 2];
	memcpy(out, m, sizeof m);
}

/* y = r^T x */
static void rot_tapply(const double *r, const double *x, double *y)
{
	double t[3];
	for (int i = 0; i < 3; i++)
		t[i] = r[i] * x[0] + r[3 + i] * x[1] + r[6 + i] * x[2];
	memcpy(y, t, sizeof t);
}

static void cross(const double *a, const double *b, double *out)
{
	double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
	memcpy(out, t, sizeof t);
}

/* ---------- the external frame ---------- */

static void ef_point(const mpc_t *c, double s, double p[3])
{
	for (int i = 0; i < 3; i++)
		p[i] = c->cfg.ef_origin_m[i] + s * c->cfg.ef_axis[i];
}

/* The EF estimate follows the encoder's sample, extrapolated to now, with a
 * jerk-limited OTG (a sample every few cycles must not put steps into the
 * feed-forward). A silent encoder: the estimate brakes to rest. */
static void ef_update(mpc_t *c, const mpc_in_t *in)
{
	const double dt = c->cfg.cycle_s;
	bool ok = in->enc_ok && isfinite(in->enc_pos_m) && isfinite(in->enc_vel_m_s) &&
		  fabs(in->enc_vel_m_s) <= c->cfg.ef_vmax;
	if (ok && !c->ef_init) {
		c->ef_s = in->enc_pos_m + in->enc_vel_m_s * (double)in->enc_age_cycles * dt;
		c->ef_v = in->enc_vel_m_s;
		c->ef_a = 0.0;
		c->ef_init = true;
		return;
	}
	if (!c->ef_init)
		return;
	if (ok) {
		/* on the sample's line already (within a picometre): ride on it
		 * (the OTG would compute that motion at a cost, 43 k instructions) */
		const double pt = in->enc_pos_m + in->enc_vel_m_s * (double)(in->enc_age_cycles + 1u) * dt;
		if (fabs(c->ef_s + c->ef_v * dt - pt) <= 1e-12 && fabs(c->ef_v - in->enc_vel_m_s) <= 1e-12 &&
		    fabs(c->ef_a) <= 1e-12) {
			c->ef_s = pt;
			c->ef_v = in->enc_vel_m_s;
			c->ef_a = 0.0;
			return;
		}
	}
	otg_input_t *e = &c->oin;
	otg_input_init(e, 1);
	e->p0[0] = c->ef_s;
	e->v0[0] = c->ef_v;
	e->a0[0] = c->ef_a;
	e->vmax[0] = c->cfg.ef_vmax;
	e->amax[0] = c->cfg.ef_amax;
	e->jmax[0] = c->cfg.ef_jmax;
	if (ok) {
		e->pt[0] = in->enc_pos_m + in->enc_vel_m_s * (double)(in->enc_age_cycles + 1u) * dt;
		e->vt[0] = in->enc_vel_m_s;
	} else {
		e->iface = OTG_IFACE_VELOCITY;
		e->vt[0] = 0.0;
	}
	otg_state_t nx;
	if (otg_cycle(e, dt, &c->tr, &nx) == 0 || isfinite(nx.p[0])) {
		if (isfinite(nx.p[0]) && isfinite(nx.v[0]) && isfinite(nx.a[0])) {
			c->ef_s = nx.p[0];
			c->ef_v = nx.v[0];
			c->ef_a = nx.a[0];
		}
	}
}

/* ---------- task coordinates ---------- */

/* the TF at an offset h from now (the EF's motion when it moves the TF and
 * is fed forward; a TF that moves without feed-forward counts as fixed over
 * the step: its motion is not part of the commanded motion) */
static void tf_at(const mpc_t *c, double h, kin_frame_t *tf)
{
	*tf = c->tf;
	if (c->tf_moves && c->tf_ff) {
		const double ds = c->ef_v * h + 0.5 * c->ef_a * h * h;
		for (int i = 0; i < 3; i++)
			tf->p[i] += ds * c->cfg.ef_axis[i];
	}
}

/* this cycle's step of a TF that rides on EF: fed forward, the commanded
 * motion rides along; without feed-forward it stays where it is in the base
 * and its coordinates in the moved frame shift */
static void tf_follow_ef(mpc_t *c)
{
	if (c->joint || !c->tf_moves)
		return;
	double d[3], dl[3];
	for (int i = 0; i < 3; i++) {
		d[i] = (c->ef_s - c->ef_s_prev) * c->cfg.ef_axis[i];
		c->tf.p[i] += d[i];
	}
	if (!c->tf_ff) {
		rot_tapply(c->tf.r, d, dl);
		for (int i = 0; i < 3; i++)
			c->x[i] -= dl[i];
		c->pose_valid = false; /* the state left the plan */
	}
}

/* the tool pose (base) of task coordinates x in the frame tf */
static void task_pose(const mpc_t *c, const kin_frame_t *tf, const double *x, kin_frame_t *pose)
{
	double r[9];
	kin_rot_apply(tf->r, x, pose->p);
	for (int i = 0; i < 3; i++)
		pose->p[i] += tf->p[i];
	kin_rotvec_to_rot(x + 3, r);
	mat_mul(r, c->r0, r);
	mat_mul(tf->r, r, pose->r);
}

/* task coordinates of a tool pose in tf, rotation relative to r0 */
static void pose_task(const double *r0, const kin_frame_t *tf, const kin_frame_t *pose, double *x)
{
	double d[3], r[9];
	for (int i = 0; i < 3; i++)
		d[i] = pose->p[i] - tf->p[i];
	rot_tapply(tf->r, d, x);
	mat_tmul(tf->r, pose->r, r);
	mat_mult(r, r0, r);
	kin_rot_to_rotvec(r, x + 3);
}

/* the commanded tool pose at an offset h from now (Taylor of the commanded
 * state: exact for the OTG's constant-jerk pieces within a cycle) */
static int cmd_pose_at(const mpc_t *c, double h, kin_frame_t *pose)
{
	double y[6];
	for (int i = 0; i < 6; i++)
		y[i] = c->x[i] + h * (c->v[i] + h * (0.5 * c->a[i] + h * c->j[i] / 6.0));
	if (c->joint)
		return kin_fk(c->km, y, pose);
	kin_frame_t tf;
	tf_at(c, h, &tf);
	task_pose(c, &tf, y, pose);
	return 0;
}

/* ---------- placing an MP ---------- */

static void theta_frame(const double th[6], kin_frame_t *f)
{
	for (int i = 0; i < 3; i++)
		f->p[i] = th[i];
	kin_rpy_to_rot(th[3], th[4], th[5], f->r);
}

/* the TF of a task MP from the commanded state (the hand as commanded) */
static int place_tf(mpc_t *c, const mp_prim_t *p)
{
	kin_frame_t rf, th;
	switch (p->tf.rf) {
	case MP_FRAME_HF: {
		int rc = kin_fk_ft(c->km, c->q, &rf);
		if (rc)
			return rc;
		break;
	}
	case MP_FRAME_WF:
		rf = c->cfg.world_in_base;
		break;
	case MP_FRAME_EF:
		/* at the estimate of the commanded state's instant (the last
		 * cycle's): this cycle's EF step is applied after the conversion */
		kin_frame_identity(&rf);
		ef_point(c, c->ef_s_prev, rf.p);
		break;
	case MP_FRAME_BF:
	case MP_FRAME_NONE:
	default:
		kin_frame_identity(&rf);
		break;
	}
	theta_frame(p->tf.theta, &th);
	kin_frame_mul(&rf, &th, &c->tf);
	c->tf_moves = p->tf.anc == MP_FRAME_EF || p->tf.ffc == MP_FRAME_EF;
	c->tf_ff = p->tf.ffc == MP_FRAME_EF;
	return 0;
}

/* ---------- the measured state ---------- */

/* tool on environment, sensor frame, the tool's weight removed */
static void ft_tool_on_env(const mpc_t *c, const mpc_in_t *in, const kin_frame_t *ftf, double w[6])
{
	double g[3], mg[3], tg[3];
	rot_tapply(ftf->r, c->cfg.g_base, g);
	for (int i = 0; i < 3; i++)
		mg[i] = c->cfg.tool_mass_kg * g[i];
	cross(c->cfg.tool_com_m, mg, tg);
	for (int i = 0; i < 3; i++) {
		w[i] = mg[i] - in->wrench[i];
		w[3 + i] = tg[i] - in->wrench[3 + i];
	}
}

/* the measured signals of this cycle (and the trace's measured columns) */
static void measure(mpc_t *c, const mpc_in_t *in)
{
	mp_signals_t *s = &c->sig;
	const double nan = (double)NAN;
	kin_frame_t tool, ftf;
	bool q_ok = primo_finite_n(in->q_act, NJ) && kin_fk(c->km, in->q_act, &tool) == 0 &&
		    kin_fk_ft(c->km, in->q_act, &ftf) == 0;
	for (int i = 0; i < NJ; i++)
		s->q_rad[i] = q_ok ? in->q_act[i] : nan;
	/* the frame the signals are given in: TF (the base in joint space, where
	 * c->tf is the identity) */
	const kin_frame_t tf = c->tf;
	if (q_ok) {
		double x[6];
		pose_task(c->r0, &tf, &tool, x);
		for (int i = 0; i < 6; i++)
			s->pose[i] = x[i];
		for (int i = 0; i < 3; i++)
			c->trace.tcp_act[i] = tool.p[i];
		double jac[6 * NJ], vb[3] = {0, 0, 0};
		if (primo_finite_n(in->dq_act, NJ) && kin_jacobian(c->km, in->q_act, jac) == 0) {
			for (int i = 0; i < 3; i++)
				for (int k = 0; k < NJ; k++)
					vb[i] += jac[NJ * i + k] * in->dq_act[k];
			if (!c->joint && c->tf_moves && c->tf_ff)
				for (int i = 0; i < 3; i++)
					vb[i] -= c->ef_v * c->cfg.ef_axis[i];
			rot_tapply(tf.r, vb, s->vel);
		} else {
			s->vel[0] = s->vel[1] = s->vel[2] = nan;
		}
	} else {
		for (int i = 0; i < 6; i++)
			s->pose[i] = nan;
		s->vel[0] = s->vel[1] = s->vel[2] = nan;
		for (int i = 0; i < 3; i++)
			c->trace.tcp_act[i] = nan;
	}
	/* force and torque the tool exerts, in the signal frame, torque about the TCP */
	bool ft_ok = in->ft_ok && q_ok && primo_finite_n(in->wrench, 6);
	if (ft_ok) {
		double w[6], fb[3], tb[3], r[3], d[3];
		ft_tool_on_env(c, in, &ftf, w);
		for (int i = 0; i < 6; i++)
			w[i] -= c->ft_bias[i];
		kin_rot_apply(ftf.r, w, fb);
		kin_rot_apply(ftf.r, w + 3, tb);
		for (int i = 0; i < 3; i++)
			r[i] = tool.p[i] - ftf.p[i];
		cross(r, fb, d);
		for (int i = 0; i < 3; i++)
			tb[i] -= d[i];
		rot_tapply(tf.r, fb, s->ft);
		rot_tapply(tf.r, tb, s->ft + 3);
		const double f = sqrt(fb[0] * fb[0] + fb[1] * fb[1] + fb[2] * fb[2]);
		if (f >= c->cfg.contact_on_n)
			c->contact = true;
		else if (f < c->cfg.contact_off_n)
			c->contact = false;
	} else {
		for (int i = 0; i < 6; i++)
			s->ft[i] = nan;
		c->contact = false;
	}
	const bool d_ok = in->dist_ok && isfinite(in->dist_m);
	s->dist_m = d_ok ? in->dist_m : nan;
	c->dist_avail = d_ok && in->dist_in_range && in->dist_m >= c->cfg.dist_min_m && in->dist_m < c->cfg.dist_max_m;
	s->din = in->din;
	s->din_valid = in->din_ok ? 0xFFu : 0u;
	s->reached = c->reached;
}

/* ---------- one MP's start ---------- */

static void set_targets(mpc_t *c)
{
	const mp_prim_t *p = &c->net->prim[c->prim];
	for (int k = 0; k < 6; k++) {
		c->target[k] = c->x[k];
		const mp_dof_t *d = &p->dof[k];
		if (d->n == 0)
			continue;
		const mp_setpoint_t *sp = &c->net->sp[d->first + d->n - 1]; /* the pose level */
		if (sp->ctrl == MP_CTRL_POSE && !sp->hold)
			c->target[k] = sp->target;
	}
	/* tool commands tau */
	c->dout = (uint8_t)((c->dout & (uint8_t)~p->do_mask) | (p->do_value & p->do_mask));
}

/* the measured position and velocity in the MP's coordinates (the naive
 * switcher's start: it takes them with zero acceleration) */
static int measured_state(const mpc_t *c, const mpc_in_t *in, double x[6], double v[6])
{
	if (!primo_finite_n(in->q_act, NJ) || !primo_finite_n(in->dq_act, NJ))
		return PRIMO_ENONFINITE;
	if (c->joint) {
		memcpy(x, in->q_act, 6 * sizeof x[0]);
		memcpy(v, in->dq_act, 6 * sizeof v[0]);
		return 0;
	}
	kin_frame_t tool;
	double jac[6 * NJ], tw[6] = {0, 0, 0, 0, 0, 0};
	int rc = kin_fk(c->km, in->q_act, &tool);
	rc = rc ? rc : kin_jacobian(c->km, in->q_act, jac);
	if (rc)
		return rc;
	for (int i = 0; i < 6; i++)
		for (int k = 0; k < NJ; k++)
			tw[i] += jac[NJ * i + k] * in->dq_act[k];
	/* the orientation reference stays: the rotation relative to it */
	pose_task(c->r0, &c->tf, &tool, x);
	rot_tapply(c->tf.r, tw, v);
	rot_tapply(c->tf.r, tw + 3, v + 3);
	return 0;
}

/* the naive switcher: DOFs [first, last) restart from their measured state
 * with zero acceleration */
static int naive_restart(mpc_t *c, const mpc_in_t *in, int first, int last)
{
	double x[6], v[6];
	const int rc = measured_state(c, in, x, v);
	if (rc)
		return rc;
	for (int i = first; i < last; i++) {
		c->x[i] = x[i];
		c->v[i] = v[i];
		c->a[i] = c->j[i] = 0.0;
	}
	c->pose_valid = false;
	return 0;
}

/* the joint state of the commanded tool motion pose[0..2] at -h, 0, +h:
 * central differences of the three IKs, or, where they fail or disagree with
 * the commanded sequence (a configuration change is no motion), the
 * backward differences of what was sent */
static void joint_state(mpc_t *c, const kin_frame_t pose[3], double h)
{
	double qs[3][NJ];
	bool ok = true;
	for (int m = 0; m < 3 && ok; m++)
		ok = kin_ik(c->km, &pose[m], c->q, qs[m], (kin_ik_info_t *)0) == 0;
	for (int i = 0; i < NJ; i++) {
		c->x[i] = c->q[i];
		c->v[i] = ok ? (qs[2][i] - qs[0][i]) / (2 * h) : c->dq[i];
		c->a[i] = ok ? (qs[2][i] - 2 * qs[1][i] + qs[0][i]) / (h * h) : c->ddq[i];
		if (!isfinite(c->v[i]) || !isfinite(c->a[i]) || fabs(c->v[i] - c->dq[i]) > 0.5 * c->cfg.vmax[i] ||
		    fabs(c->a[i] - c->ddq[i]) > 2 * c->cfg.amax[i]) {
			c->v[i] = c->dq[i];
			c->a[i] = c->ddq[i];
		}
		c->j[i] = 0.0;
	}
}

/*
 * Enters MP `next` from the commanded state of motion: the commanded tool
 * motion at -h, 0, +h (Taylor of the old coordinates) re-expressed in the new
 * coordinates, central differences giving velocity and acceleration; joint
 * to joint and task to task in the same (fixed) frame keep the state as it
 * is. The vector filters are rotated into the new frame.
 */
static int enter(mpc_t *c, int16_t next, const mpc_in_t *in, int *kind_out)
{
	const mp_prim_t *np = &c->net->prim[next];
	const mp_switch_t kind = c->prim >= 0 ? mp_switch_kind(c->net, c->prim, next) : MP_SWITCH_END;
	const double h = SWITCH_H_FRACTION * c->cfg.cycle_s;
	kin_frame_t pose[3];
	double r_old[9], r_new[9];
	int rc = 0;
	bool first = c->prim < 0;
	memcpy(r_old, c->tf.r, sizeof r_old); /* the signals' frame: TF, or the base in joint space */
	for (int m = 0; m < 3 && rc == 0; m++)
		rc = cmd_pose_at(c, (double)(m - 1) * h, &pose[m]);
	if (rc)
		return rc;
	const bool keep = !first && (kind == MP_SWITCH_JOINT ||
				     (kind == MP_SWITCH_SAME_FRAME && np->tf.rf != MP_FRAME_HF && !c->tf_moves));
	/* the same frame on the hand is placed on the hand anew: another frame */
	*kind_out = first ? -1 : (kind == MP_SWITCH_SAME_FRAME && np->tf.rf == MP_FRAME_HF) ? (int)MP_SWITCH_NEW_FRAME : (int)kind;
	c->prim = next;
	if (np->space == MP_SPACE_JOINT) {
		c->joint = true;
		kin_frame_identity(&c->tf);
		if (!keep)
			joint_state(c, pose, h);
		if (!keep)
			memcpy(c->r0, pose[1].r, sizeof c->r0); /* the joint MP's signals' reference */
		memcpy(r_new, c->tf.r, sizeof r_new);
	} else {
		c->joint = false;
		if (!keep) {
			rc = place_tf(c, np);
			if (rc)
				return rc;
			kin_frame_t tf[3];
			for (int m = 0; m < 3; m++)
				tf_at(c, (double)(m - 1) * h, &tf[m]);
			/* the orientation reference: the tool's orientation in TF now */
			mat_tmul(c->tf.r, pose[1].r, c->r0);
			double xs[3][6];
			for (int m = 0; m < 3; m++)
				pose_task(c->r0, &tf[m], &pose[m], xs[m]);
			for (int i = 0; i < 6; i++) {
				c->x[i] = xs[1][i];
				c->v[i] = (xs[2][i] - xs[0][i]) / (2 * h);
				c->a[i] = (xs[2][i] - 2 * xs[1][i] + xs[0][i]) / (h * h);
				c->j[i] = 0.0;
			}
			if (!primo_finite_n(c->v, 6) || !primo_finite_n(c->a, 6))
				return PRIMO_ENONFINITE;
			tf_follow_ef(c); /* to this cycle's instant, as every cycle */
		}
		memcpy(r_new, c->tf.r, sizeof r_new);
	}
	if (c->cfg.naive && !first) {
		rc = naive_restart(c, in, 0, 6);
		if (rc)
			return rc;
	}
	/* filters: v_new = new_R_old v_old = R_new^T R_old v */
	if (!first) {
		double r[9];
		mat_tmul(r_new, r_old, r);
		mp_filters_transform(c->net, &c->st, r);
	}
	set_targets(c);
	for (int k = 0; k < 6; k++)
		c->sel[k] = 0;
	c->reached = false;
	c->pose_valid = false;
	return 0;
}

/* ---------- the controllers ---------- */

static double dof_lim(const mpc_t *c, int k, int which)
{
	if (c->joint)
		return which == 0 ? c->cfg.vmax[k] : which == 1 ? c->cfg.amax[k] : c->cfg.jmax[k];
	const int g = k < 3 ? 0 : 1;
	return which == 0 ? c->cfg.cart_vmax[g] : which == 1 ? c->cfg.cart_amax[g] : c->cfg.cart_jmax[g];
}

static char ctrl_letter(mp_ctrl_t ctrl)
{
	switch (ctrl) {
	case MP_CTRL_VELOCITY:
		return 'V';
	case MP_CTRL_FORCE:
		return 'F';
	case MP_CTRL_DISTANCE:
		return 'D';
	case MP_CTRL_POSE:
	default:
		return 'P';
	}
}

/* One cycle of the MP's controllers: the selection, the OTG of the pose
 * DOFs and of the others, the new commanded coordinates. */
static int control(mpc_t *c, const mpc_in_t *in, bool *ctrl_changed)
{
	const double dt = c->cfg.cycle_s;
	const mp_signals_t *s = &c->sig;
	uint8_t avail = (uint8_t)((1u << MP_CTRL_POSE) | (1u << MP_CTRL_VELOCITY));
	if (!c->joint && c->contact && !isnan(s->ft[0]))
		avail |= (uint8_t)(1u << MP_CTRL_FORCE);
	if (!c->joint && c->dist_avail)
		avail |= (uint8_t)(1u << MP_CTRL_DISTANCE);
	/* the distance sensor's ray (the tool's z axis) in the signal frame */
	double ray[3] = {0, 0, 0};
	if (!c->joint) {
		double rt[9], rb[9];
		kin_rotvec_to_rot(c->x + 3, rt);
		mat_mul(rt, c->r0, rb); /* the commanded tool orientation in TF */
		ray[0] = rb[2];
		ray[1] = rb[5];
		ray[2] = rb[8];
	}
	bool pos_sel[6], vel_sel[6];
	double vt[6], vm[6], am[6], jm[6];
	int n_pos = 0, n_vel = 0;
	*ctrl_changed = false;
	for (int k = 0; k < 6; k++) {
		const int spi = mp_select(c->net, c->prim, k, avail);
		const mp_setpoint_t *sp = spi >= 0 ? &c->net->sp[spi] : (const mp_setpoint_t *)0;
		const mp_ctrl_t ctrl = sp ? sp->ctrl : MP_CTRL_POSE;
		const char l = ctrl_letter(ctrl);
		if (c->sel[k] != 0 && c->sel[k] != l)
			*ctrl_changed = true;
		if (c->sel[k] != l && c->cfg.naive && c->sel[k] != 0)
			(void)naive_restart(c, in, k, k + 1); /* (a NaN measurement: it keeps its state) */
		c->sel[k] = l;
		const double vmax = (sp && ctrl == MP_CTRL_POSE && sp->v_max > 0) ? sp->v_max : dof_lim(c, k, 0);
		const double amax = (sp && ctrl == MP_CTRL_POSE && sp->a_max > 0) ? sp->a_max : dof_lim(c, k, 1);
		const double jmax = (sp && ctrl == MP_CTRL_POSE && sp->j_max > 0) ? sp->j_max : dof_lim(c, k, 2);
		vm[k] = vmax;
		am[k] = amax;
		jm[k] = jmax;
		c->trace.vmax[k] = vmax;
		c->trace.amax[k] = amax;
		c->trace.jmax[k] = jmax;
		pos_sel[k] = ctrl == MP_CTRL_POSE;
		vel_sel[k] = !pos_sel[k];
		double v = 0.0;
		switch (ctrl) {
		case MP_CTRL_VELOCITY:
			v = sp->target;
			c->trace.sp[k] = sp->target;
			break;
		case MP_CTRL_FORCE:
			v = sp->gain * (sp->target - s->ft[k]);
			c->trace.sp[k] = sp->target;
			break;
		case MP_CTRL_DISTANCE:
			/* moving along +k by d changes the reading by -d ray[k] */
			v = sp->gain * (s->dist_m - sp->target) * ray[k];
			c->trace.sp[k] = sp->target;
			break;
		case MP_CTRL_POSE:
		default:
			c->trace.sp[k] = c->target[k];
			break;
		}
		if (!isfinite(v))
			v = 0.0;
		vt[k] = clampd(v, -vmax, vmax);
		n_pos += pos_sel[k];
		n_vel += vel_sel[k];
	}
	double nx[6], nv[6], na[6], nj[6];
	int rc = 0;
	c->reached = false;
	for (int pass = 0; pass < 2; pass++) {
		const bool pos = pass == 0;
		if ((pos && n_pos == 0) || (!pos && n_vel == 0))
			continue;
		/* the pose DOFs follow one plan while their set stays (the OTG's
		 * trajectory from any later state on it is the same one: sampled,
		 * not computed again); a new MP, another selection, a state not
		 * from this plan (a frame on EF without feed-forward, the naive
		 * switcher) plans anew. The other DOFs' targets change every cycle. */
		bool same = pos && c->pose_valid;
		for (int k = 0; k < 6 && same; k++)
			same = c->pose_sel[k] == pos_sel[k] &&
			       (!pos_sel[k] || (c->pose_lim[k][0] == vm[k] && c->pose_lim[k][1] == am[k] &&
						c->pose_lim[k][2] == jm[k] && c->pose_pt[k] == c->target[k]));
		otg_state_t st;
		int r = 0;
		if (same) {
			c->pose_k++;
			otg_traj_at(&c->tr_pose, (double)c->pose_k * dt, &st);
		} else {
			otg_input_t *o = &c->oin;
			otg_input_init(o, 6);
			o->iface = pos ? OTG_IFACE_POSITION : OTG_IFACE_VELOCITY;
			o->sync = pos ? OTG_SYNC_TIME : OTG_SYNC_NONE;
			for (int k = 0; k < 6; k++) {
				o->selected[k] = pos ? pos_sel[k] : vel_sel[k];
				o->p0[k] = c->x[k];
				o->v0[k] = c->v[k];
				o->a0[k] = c->a[k];
				o->pt[k] = pos ? c->target[k] : 0.0;
				o->vt[k] = pos ? 0.0 : vt[k];
				o->at[k] = 0.0;
				o->vmax[k] = vm[k];
				o->amax[k] = am[k];
				o->jmax[k] = jm[k];
			}
			if (pos) {
				r = otg_calculate(o, &c->tr_pose);
				otg_traj_at(&c->tr_pose, dt, &st);
				c->pose_k = 1;
				/* a failed plan's fallback (every DOF braking to rest,
				 * not toward its target) moves this cycle only: the
				 * next plans anew from its state, and it never counts
				 * as reached */
				c->pose_valid = r == 0;
				for (int k = 0; k < 6; k++) {
					c->pose_sel[k] = pos_sel[k];
					c->pose_lim[k][0] = vm[k];
					c->pose_lim[k][1] = am[k];
					c->pose_lim[k][2] = jm[k];
					c->pose_pt[k] = c->target[k];
				}
			} else {
				r = otg_cycle(o, dt, &c->tr, &st);
			}
		}
		if (r == PRIMO_EINTERNAL)
			c->trace.otg_fallbacks++;
		else if (r)
			rc = rc ? rc : r;
		if (pos && r == 0 && c->tr_pose.duration_s <= (double)c->pose_k * dt + 1e-12)
			c->reached = true;
		for (int k = 0; k < 6; k++) {
			if (!(pos ? pos_sel[k] : vel_sel[k]))
				continue;
			nx[k] = st.p[k];
			nv[k] = st.v[k];
			na[k] = st.a[k];
			nj[k] = st.j[k];
		}
	}
	if (!primo_finite_n(nx, 6) || !primo_finite_n(nv, 6) || !primo_finite_n(na, 6))
		return PRIMO_ENONFINITE;
	for (int k = 0; k < 6; k++) {
		c->x[k] = nx[k];
		c->v[k] = nv[k];
		c->a[k] = na[k];
		c->j[k] = nj[k];
	}
	return rc;
}

/* the joint set-points of the new commanded coordinates */
static enum mpc_fault to_joints(mpc_t *c, double qn[NJ], uint8_t *axis)
{
	if (c->joint) {
		for (int i = 0; i < NJ; i++)
			qn[i] = c->x[i];
	} else {
		kin_frame_t pose;
		task_pose(c, &c->tf, c->x, &pose);
		double dq_max[NJ];
		for (int i = 0; i < NJ; i++)
			dq_max[i] = c->cfg.vmax[i] * c->cfg.cycle_s;
		kin_ik_info_t info;
		int rc = kin_ik_step(c->km, &pose, c->q, dq_max, c->cfg.ik_sigma_dls, qn, &info);
		const bool lost = rc == PRIMO_ERANGE && (info.flags & (KIN_IK_UNREACHABLE | KIN_IK_RECONFIGURE));
		if ((rc && rc != PRIMO_ERANGE) || lost || !primo_finite_n(qn, NJ))
			return MPC_FAULT_IK;
	}
	for (int i = 0; i < NJ; i++)
		if (!isfinite(qn[i]) || qn[i] < c->cfg.q_min_rad[i] || qn[i] > c->cfg.q_max_rad[i]) {
			*axis = (uint8_t)i;
			return MPC_FAULT_LIMIT;
		}
	return MPC_FAULT_NONE;
}

/* ---------- the API ---------- */

int mpc_start(mpc_t *c, const mpc_cfg_t *cfg, const kin_model_t *km, const mp_net_t *net,
	      const double q[MPC_NJ], const mpc_in_t *in)
{
	int rc = check_cfg(cfg);
	if (rc)
		return rc;
	if (!net || net->n_prims == 0 || net->start < 0 || net->start >= (int16_t)net->n_prims)
		return PRIMO_EINVAL;
	if (!primo_finite_n(q, NJ))
		return PRIMO_ENONFINITE;
	memset(c, 0, sizeof *c);
	c->cfg = *cfg;
	c->km = km;
	c->net = net;
	mp_state_init(net, &c->st);
	c->prim = -1;
	c->status = MPC_RUNNING;
	for (int i = 0; i < NJ; i++) {
		c->q[i] = q[i];
		c->x[i] = q[i];
	}
	c->joint = true; /* the state at rest, in joint coordinates */
	kin_frame_identity(&c->tf);
	kin_frame_t pose;
	if (kin_fk(km, q, &pose) != 0)
		return PRIMO_EINVAL;
	memcpy(c->r0, pose.r, sizeof c->r0);
	/* tare the F/T sensor: the tool touches nothing now */
	if (in->ft_ok && primo_finite_n(in->wrench, 6) && primo_finite_n(in->q_act, NJ)) {
		kin_frame_t ftf;
		if (kin_fk_ft(km, in->q_act, &ftf) == 0)
			ft_tool_on_env(c, in, &ftf, c->ft_bias);
	}
	ef_update(c, in);
	c->ef_s_prev = c->ef_s;
	int kind;
	rc = enter(c, net->start, in, &kind);
	if (rc)
		return rc;
	c->trace.sw = -1;
	c->trace.mp = c->prim;
	return 0;
}

/* the commanded TCP motion in the base frame (central differences of the
 * commanded state's Taylor expansion: one frame across every switch) */
static void base_motion(const mpc_t *c, mpc_trace_t *t)
{
	const double h = SWITCH_H_FRACTION * c->cfg.cycle_s;
	kin_frame_t p[3];
	for (int m = 0; m < 3; m++)
		if (cmd_pose_at(c, (double)(m - 1) * h, &p[m]) != 0) {
			for (int i = 0; i < 6; i++)
				t->bv[i] = t->ba[i] = (double)NAN;
			return;
		}
	double rm[9], rp[9], wm[3], wp[3];
	mat_mult(p[0].r, p[1].r, rm);
	mat_mult(p[2].r, p[1].r, rp);
	kin_rot_to_rotvec(rm, wm);
	kin_rot_to_rotvec(rp, wp);
	for (int i = 0; i < 3; i++) {
		t->bv[i] = (p[2].p[i] - p[0].p[i]) / (2 * h);
		t->ba[i] = (p[2].p[i] - 2 * p[1].p[i] + p[0].p[i]) / (h * h);
		t->bv[3 + i] = (wp[i] - wm[i]) / (2 * h);
		t->ba[3 + i] = (wp[i] + wm[i]) / (h * h);
	}
}

static void fill_trace(mpc_t *c)
{
	mpc_trace_t *t = &c->trace;
	if (c->cfg.trace_base_motion) {
		base_motion(c, t);
	} else {
		for (int i = 0; i < 6; i++)
			t->bv[i] = t->ba[i] = (double)NAN;
	}
	t->mp = c->end ? c->end : c->st.active;
	t->joint = c->joint;
	for (int k = 0; k < 6; k++) {
		t->sel[k] = c->sel[k] ? c->sel[k] : 'P';
		t->c[k] = c->x[k];
		t->cv[k] = c->v[k];
		t->ca[k] = c->a[k];
		t->cj[k] = c->j[k];
		t->m[k] = c->joint ? c->sig.q_rad[k] : c->sig.pose[k];
		t->ft[k] = c->sig.ft[k];
	}
	t->dist_m = c->sig.dist_m;
	t->din = c->sig.din;
	t->dout = c->dout;
	double p[3];
	ef_point(c, c->ef_s, p);
	for (int i = 0; i < 3; i++)
		t->ef_p[i] = p[i];
	t->ef_v = c->ef_v;
}

/* the end: the arm to rest in joint space through the OTG, then the status */
static void end_step(mpc_t *c)
{
	if (!c->joint) {
		/* the joint state of the commanded motion, as at a switch */
		const double h = SWITCH_H_FRACTION * c->cfg.cycle_s;
		kin_frame_t pose[3];
		bool ok = true;
		for (int m = 0; m < 3 && ok; m++)
			ok = cmd_pose_at(c, (double)(m - 1) * h, &pose[m]) == 0;
		if (ok) {
			joint_state(c, pose, h);
		} else {
			for (int i = 0; i < NJ; i++) {
				c->x[i] = c->q[i];
				c->v[i] = c->dq[i];
				c->a[i] = c->ddq[i];
			}
		}
		c->joint = true;
		kin_frame_identity(&c->tf);
	}
	for (int i = 0; i < NJ; i++) {
		c->sel[i] = 'P';
		c->trace.vmax[i] = c->cfg.vmax[i];
		c->trace.amax[i] = c->cfg.amax[i];
		c->trace.jmax[i] = c->cfg.jmax[i];
		c->trace.sp[i] = c->x[i];
	}
	bool moving = false;
	for (int i = 0; i < NJ; i++)
		moving = moving || c->v[i] != 0.0 || c->a[i] != 0.0;
	if (moving) {
		otg_input_t *o = &c->oin;
		otg_input_init(o, 6);
		o->iface = OTG_IFACE_VELOCITY;
		for (int i = 0; i < NJ; i++) {
			o->p0[i] = c->x[i];
			o->v0[i] = c->v[i];
			o->a0[i] = c->a[i];
			o->vmax[i] = fabs(c->v[i]) > c->cfg.vmax[i] ? fabs(c->v[i]) : c->cfg.vmax[i];
			o->amax[i] = fabs(c->a[i]) > c->cfg.amax[i] ? fabs(c->a[i]) : c->cfg.amax[i];
			o->jmax[i] = c->cfg.jmax[i];
		}
		otg_state_t st;
		(void)otg_cycle(o, c->cfg.cycle_s, &c->tr, &st);
		bool rest = c->tr.duration_s <= c->cfg.cycle_s;
		for (int i = 0; i < NJ; i++) {
			if (!isfinite(st.p[i]) || !isfinite(st.v[i]) || !isfinite(st.a[i]))
				rest = true;
			else {
				c->x[i] = st.p[i];
				c->v[i] = rest ? 0.0 : st.v[i];
				c->a[i] = rest ? 0.0 : st.a[i];
				c->j[i] = st.j[i];
			}
		}
		if (!rest)
			return;
	}
	for (int i = 0; i < NJ; i++)
		c->v[i] = c->a[i] = c->j[i] = 0.0;
	c->status = c->end == MP_NEXT_SUCCESS ? MPC_SUCCESS : MPC_ERROR;
}

enum mpc_status mpc_step(mpc_t *c, const mpc_in_t *in, double q[MPC_NJ], double dq[MPC_NJ],
			 double ddq[MPC_NJ], uint8_t *dout)
{
	const double dt = c->cfg.cycle_s;
	c->trace.sw = -1;
	c->trace.fired_unavail = 0;
	if (c->status == MPC_RUNNING) {
		const bool had_ef = c->ef_init;
		c->ef_s_prev = c->ef_s;
		ef_update(c, in);
		if (!had_ef)
			c->ef_s_prev = c->ef_s; /* the first sample: no step */
		bool entered = false;
		measure(c, in);
		if (c->end == 0) {
			mp_fired_t fired;
			int rc = mp_eval_step(c->net, &c->st, &c->sig, dt, &fired);
			c->trace.fired_unavail = fired.unavailable;
			if (rc == 0 && fired.next != -1) {
				if (fired.next < 0) {
					c->end = fired.next;
					c->trace.sw = MP_SWITCH_END;
				} else {
					int kind = -1;
					rc = enter(c, fired.next, in, &kind);
					entered = true;
					if (rc) {
						c->fault = MPC_FAULT_IK;
						c->status = MPC_FAULT;
					}
					c->trace.sw = (int8_t)kind;
					measure(c, in); /* the signals in the new frame (for the controllers) */
				}
			}
		}
		/* a TF on EF moves with the estimate to this cycle's instant (a
		 * new MP's did in enter(), after converting the commanded state of
		 * the last cycle's instant) */
		if (!entered)
			tf_follow_ef(c);
		double qn[NJ];
		enum mpc_fault f = MPC_FAULT_NONE;
		if (c->status == MPC_RUNNING && c->end == 0) {
			bool changed = false;
			int rc = control(c, in, &changed);
			if (changed && c->trace.sw < 0)
				c->trace.sw = MPC_SWITCH_CTRL;
			f = rc ? MPC_FAULT_OTG : to_joints(c, qn, &c->fault_axis);
		} else if (c->status == MPC_RUNNING) {
			end_step(c);
			for (int i = 0; i < NJ; i++)
				qn[i] = c->x[i];
			for (int i = 0; i < NJ && f == MPC_FAULT_NONE; i++)
				if (!isfinite(qn[i]) || qn[i] < c->cfg.q_min_rad[i] || qn[i] > c->cfg.q_max_rad[i]) {
					f = MPC_FAULT_LIMIT;
					c->fault_axis = (uint8_t)i;
				}
		} else {
			for (int i = 0; i < NJ; i++)
				qn[i] = c->q[i];
		}
		if (f != MPC_FAULT_NONE) {
			c->fault = f;
			c->status = MPC_FAULT;
		}
		if (c->status == MPC_FAULT) {
			/* the last safe set-point and its state of motion: the stop
			 * plans from there */
		} else if (c->joint) {
			for (int i = 0; i < NJ; i++) {
				c->q[i] = qn[i];
				c->dq[i] = c->v[i];
				c->ddq[i] = c->a[i];
			}
		} else {
			for (int i = 0; i < NJ; i++) {
				const double dqn = (qn[i] - c->q[i]) / dt;
				c->ddq[i] = (dqn - c->dq[i]) / dt;
				c->dq[i] = dqn;
				c->q[i] = qn[i];
			}
		}
		if (c->status == MPC_SUCCESS || c->status == MPC_ERROR)
			for (int i = 0; i < NJ; i++)
				c->dq[i] = c->ddq[i] = 0.0;
		c->cycles++;
		fill_trace(c);
	}
	for (int i = 0; i < NJ; i++) {
		q[i] = c->q[i];
		dq[i] = c->dq[i];
		ddq[i] = c->ddq[i];
	}
	*dout = c->dout;
	return c->status;
}

void mpc_idle(mpc_t *c, const mpc_in_t *in)
{
	c->trace.sw = -1;
	c->trace.fired_unavail = 0;
	measure(c, in);
	fill_trace(c);
}

const mpc_trace_t *mpc_trace(const mpc_t *c)
{
	return &c->trace;
}

enum mpc_fault mpc_fault_cause(const mpc_t *c, uint8_t *axis)
{
	if (axis)
		*axis = c->fault_axis;
	return c->fault;
}

const char *mpc_fault_name(enum mpc_fault f)
{
	switch (f) {
	case MPC_FAULT_NONE:
		return "none";
	case MPC_FAULT_IK:
		return "the pose cannot be followed (IK)";
	case MPC_FAULT_LIMIT:
		return "a joint set-point would leave its limits";
	case MPC_FAULT_OTG:
		return "the OTG refused its input";
	case MPC_FAULT_INPUT:
		return "non-finite measured joint state";
	}
	return "?";
}

const char *mpc_switch_name(int sw)
{
	switch (sw) {
	case MP_SWITCH_SAME_FRAME:
		return "same_frame";
	case MP_SWITCH_NEW_FRAME:
		return "new_frame";
	case MP_SWITCH_TO_JOINT:
		return "to_joint";
	case MP_SWITCH_TO_TASK:
		return "to_task";
	case MP_SWITCH_JOINT:
		return "joint";
	case MP_SWITCH_END:
		return "end";
	case MPC_SWITCH_CTRL:
		return "ctrl";
	default:
		return "";
	}
}
