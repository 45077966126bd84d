/*
 * kin_model.c — the arm of the generated table, the closed form's geometry
 * derived from it, forward kinematics and the geometric Jacobian.
 */
#include <math.h>
#include <stddef.h>

#include "kin/kin.h"
#include "kin_priv.h"
#include "primo/kin_table.h"

/* C99 compile-time check: the generated table is a 6-joint arm */
typedef char kin_table_has_6_joints[(PRIMO_KIN_NJOINTS == KIN_NJ) ? 1 : -1];

static const primo_kin_table_t kin_table = PRIMO_KIN_TABLE_INIT;

/* how far the table may be from the expected kind (rounding of %.17g and
 * of the URDF's rpy) */
#define KIN_KIND_TOL 1e-9

static void frame_from_table(const primo_kin_frame_t *f, kin_frame_t *t)
{
	for (int i = 0; i < 3; i++)
		t->p[i] = f->xyz_m[i];
	for (int i = 0; i < 9; i++)
		t->r[i] = f->rot[i];
}

int kin_model_init(kin_model_t *m)
{
	for (int k = 0; k < KIN_NJ; k++) {
		const primo_kin_joint_t *j = &kin_table.joint[k];
		frame_from_table(&j->frame, &m->joint[k].frame);
		for (int i = 0; i < 3; i++)
			m->joint[k].axis[i] = j->axis[i];
		m->joint[k].lower_rad = j->lower_rad;
		m->joint[k].upper_rad = j->upper_rad;
		m->joint[k].velocity_rad_s = j->velocity_rad_s;
		m->joint[k].effort_nm = j->effort_nm;
	}
	frame_from_table(&kin_table.tool, &m->tool);
	frame_from_table(&kin_table.ft, &m->ft);
	m->has_ft = kin_table.has_ft != 0;
	return kin_model_setup(m);
}

static bool near(double a, double b)
{
	return fabs(a - b) <= KIN_KIND_TOL;
}

static bool frame_finite(const kin_frame_t *t)
{
	for (int i = 0; i < 3; i++)
		if (!isfinite(t->p[i]))
			return false;
	return kin_rot_valid(t->r, KIN_KIND_TOL);
}

static bool is_identity(const double r[9])
{
	for (int i = 0; i < 9; i++)
		if (!near(r[i], (i % 4 == 0) ? 1.0 : 0.0))
			return false;
	return true;
}

/* the axes of the kind: z, y, y, z, y, z */
static const int kin_axis_of_kind[KIN_NJ] = {2, 1, 1, 2, 1, 2};

static bool model_of_kind(const kin_model_t *m)
{
	for (int k = 0; k < KIN_NJ; k++) {
		const kin_joint_t *j = &m->joint[k];
		if (!frame_finite(&j->frame) || !is_identity(j->frame.r))
			return false;
		for (int i = 0; i < 3; i++)
			if (!near(j->axis[i], i == kin_axis_of_kind[k] ? 1.0 : 0.0))
				return false;
		if (isnan(j->lower_rad) || isnan(j->upper_rad) || !(j->lower_rad < j->upper_rad) ||
		    !(j->lower_rad >= -1e300) || !(j->upper_rad <= 1e300))
			return false;
		if (!isfinite(j->velocity_rad_s) || !(j->velocity_rad_s > 0.0))
			return false;
	}
	/* spherical wrist: joints 5 and 6 on the axis of joint 4 */
	for (int k = 4; k < KIN_NJ; k++)
		if (!near(m->joint[k].frame.p[0], 0.0) || !near(m->joint[k].frame.p[1], 0.0))
			return false;
	if (!frame_finite(&m->tool))
		return false;
	if (m->has_ft && !frame_finite(&m->ft))
		return false;
	return true;
}

int kin_model_setup(kin_model_t *m)
{
	kin_arm_geom_t *g = &m->geom;
	const double *p2 = m->joint[1].frame.p, *p3 = m->joint[2].frame.p;
	const double *p4 = m->joint[3].frame.p, *p5 = m->joint[4].frame.p, *p6 = m->joint[5].frame.p;

	for (int i = 0; i < 3; i++) {
		m->wrist_offset_m[i] = 0.0;
		g->base_m[i] = 0.0;
	}
	g->lateral_m = g->upper_len_m = g->fore_len_m = g->elbow_rad = 0.0;
	for (int i = 0; i < 2; i++)
		g->shoulder_m[i] = g->upper_m[i] = g->fore_m[i] = 0.0;
	for (int k = 0; k < KIN_NJ; k++)
		g->weight[k] = 0.0;
	if (!model_of_kind(m))
		return PRIMO_EINVAL;

	const double upper_len = hypot(p3[0], p3[2]), fore_len = hypot(p4[0], p4[2] + p5[2]);
	if (!(upper_len > 1e-6) || !(fore_len > 1e-6))
		return PRIMO_EINVAL;
	for (int i = 0; i < 3; i++) {
		g->base_m[i] = m->joint[0].frame.p[i];
		m->wrist_offset_m[i] = p6[i] + m->tool.p[i];
	}
	/* what the closed form (and the chain of its kind) takes as exact */
	for (int k = 0; k < KIN_NJ; k++) {
		kin_m3_identity(m->joint[k].frame.r);
		for (int i = 0; i < 3; i++)
			m->joint[k].axis[i] = i == kin_axis_of_kind[k] ? 1.0 : 0.0;
	}
	g->lateral_m = p2[1] + p3[1] + p4[1];
	g->shoulder_m[0] = p2[0];
	g->shoulder_m[1] = p2[2];
	g->upper_m[0] = p3[0];
	g->upper_m[1] = p3[2];
	g->fore_m[0] = p4[0];
	g->fore_m[1] = p4[2] + p5[2];
	g->upper_len_m = upper_len;
	g->fore_len_m = fore_len;
	/* in the arm plane a turn about y by q maps z + i x to e^(iq) (z + i x) */
	g->elbow_rad = kin_wrap_pi(atan2(g->fore_m[0], g->fore_m[1]) - atan2(g->upper_m[0], g->upper_m[1]));
	for (int k = 0; k < KIN_NJ; k++)
		g->weight[k] = 1.0 / (m->joint[k].velocity_rad_s * m->joint[k].velocity_rad_s);
	return 0;
}

/* 0, 1, 2 for the unit axis x, y, z; -1 for any other axis */
static int axis_code(const double axis[3])
{
	if (axis[0] == 0.0 && axis[1] == 0.0 && axis[2] == 1.0)
		return 2;
	if (axis[0] == 0.0 && axis[1] == 1.0 && axis[2] == 0.0)
		return 1;
	if (axis[0] == 1.0 && axis[1] == 0.0 && axis[2] == 0.0)
		return 0;
	return -1;
}

/* r = r * Rot(axis, q): about coordinate axis c only columns c + 1 and c + 2
 * (mod 3) change (Rz: x' = c x + s y, y' = c y - s x; Ry: z', x'; Rx: y', z') */
static void turn(double r[9], const double axis[3], int code, double q)
{
	double c, s;
	kin_sincos(q, &s, &c);
	if (code < 0) {
		double rq[9];
		kin_rot_axis_angle(axis, q, rq);
		kin_m3_mul(r, rq, r);
		return;
	}
	static const int col[3][2] = {{1, 2}, {2, 0}, {0, 1}};
	const int i0 = col[code][0], i1 = col[code][1];
	for (int i = 0; i < 3; i++) {
		const double a = r[3 * i + i0], b = r[3 * i + i1];
		r[3 * i + i0] = c * a + s * b;
		r[3 * i + i1] = c * b - s * a;
	}
}

static bool rot_is_identity(const double r[9])
{
	return r[0] == 1.0 && r[4] == 1.0 && r[8] == 1.0 && r[1] == 0.0 && r[2] == 0.0 && r[3] == 0.0 &&
	       r[5] == 0.0 && r[6] == 0.0 && r[7] == 0.0;
}

/* r = r Rz(q), r = r Ry(q) given cos and sine */
static void turn_z(double r[9], double c, double s)
{
	for (int i = 0; i < 3; i++) {
		const double a = r[3 * i], b = r[3 * i + 1];
		r[3 * i] = c * a + s * b;
		r[3 * i + 1] = c * b - s * a;
	}
}

static void turn_y(double r[9], double c, double s)
{
	for (int i = 0; i < 3; i++) {
		const double a = r[3 * i + 2], b = r[3 * i];
		r[3 * i + 2] = c * a + s * b;
		r[3 * i] = c * b - s * a;
	}
}

static void add_rot_apply(const double r[9], const double x[3], double p[3])
{
	for (int i = 0; i < 3; i++)
		p[i] += r[3 * i] * x[0] + r[3 * i + 1] * x[1] + r[3 * i + 2] * x[2];
}

/* kin_chain for the kind kin_model_setup accepted (every joint frame
 * unrotated, axes z, y, y, z, y, z): the same products, the rotations'
 * zeros and the joint axes as columns taken as known */
static void chain_of_kind_sc(const kin_model_t *m, const double c[KIN_NJ], const double sn[KIN_NJ], kin_frame_t *last,
			     double axes[KIN_NJ][3], double origins[KIN_NJ][3])
{
	static const int axis_col[KIN_NJ] = {2, 1, 1, 2, 1, 2};
	double p[3];
	for (int i = 0; i < 3; i++)
		p[i] = m->joint[0].frame.p[i];
	/* Rz(q1) Ry(q2 + q3): joints 2 and 3 turn about the same axis */
	double r[9] = {c[0], -sn[0], 0.0, sn[0], c[0], 0.0, 0.0, 0.0, 1.0};
	if (axes) {
		for (int i = 0; i < 3; i++) {
			axes[0][i] = i == 2 ? 1.0 : 0.0;
			origins[0][i] = p[i];
		}
	}
	for (int k = 1; k < KIN_NJ; k++) {
		add_rot_apply(r, m->joint[k].frame.p, p);
		if (axes) {
			for (int i = 0; i < 3; i++) {
				axes[k][i] = r[3 * i + axis_col[k]];
				origins[k][i] = p[i];
			}
		}
		if (axis_col[k] == 2)
			turn_z(r, c[k], sn[k]);
		else
			turn_y(r, c[k], sn[k]);
	}
	for (int i = 0; i < 3; i++)
		last->p[i] = p[i];
	for (int i = 0; i < 9; i++)
		last->r[i] = r[i];
}

static void chain_of_kind(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *last,
			  double axes[KIN_NJ][3], double origins[KIN_NJ][3])
{
	double c[KIN_NJ], sn[KIN_NJ];
	for (int k = 0; k < KIN_NJ; k++)
		kin_sincos(q[k], &sn[k], &c[k]);
	chain_of_kind_sc(m, c, sn, last, axes, origins);
}

void kin_fk_sc(const kin_model_t *m, const double q[KIN_NJ], const double c[KIN_NJ], const double sn[KIN_NJ],
	       kin_frame_t *tool)
{
	kin_frame_t last;
	if (m->geom.upper_len_m > 0.0)
		chain_of_kind_sc(m, c, sn, &last, NULL, NULL);
	else
		kin_chain(m, q, &last, NULL, NULL);
	kin_frame_mul(&last, &m->tool, tool);
}

void kin_chain(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *last,
	       double axes[KIN_NJ][3], double origins[KIN_NJ][3])
{
	if (m->geom.upper_len_m > 0.0) {
		chain_of_kind(m, q, last, axes, origins);
		return;
	}
	double p[3] = {0.0, 0.0, 0.0}, r[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
	for (int k = 0; k < KIN_NJ; k++) {
		const kin_joint_t *j = &m->joint[k];
		const double *o = j->frame.p;
		const int code = axis_code(j->axis);
		for (int i = 0; i < 3; i++)
			p[i] += r[3 * i] * o[0] + r[3 * i + 1] * o[1] + r[3 * i + 2] * o[2];
		if (!rot_is_identity(j->frame.r))
			kin_m3_mul(r, j->frame.r, r);
		if (axes) {
			for (int i = 0; i < 3; i++) {
				axes[k][i] = code >= 0 ? r[3 * i + code] : r[3 * i] * j->axis[0] +
							 r[3 * i + 1] * j->axis[1] + r[3 * i + 2] * j->axis[2];
				origins[k][i] = p[i];
			}
		}
		turn(r, j->axis, code, q[k]);
	}
	for (int i = 0; i < 3; i++)
		last->p[i] = p[i];
	for (int i = 0; i < 9; i++)
		last->r[i] = r[i];
}

static bool q_finite(const double q[KIN_NJ])
{
	for (int k = 0; k < KIN_NJ; k++)
		if (!isfinite(q[k]))
			return false;
	return true;
}

int kin_fk(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *tool)
{
	kin_frame_t last;
	if (!q_finite(q)) {
		kin_frame_identity(tool);
		return PRIMO_ENONFINITE;
	}
	kin_chain(m, q, &last, NULL, NULL);
	kin_frame_mul(&last, &m->tool, tool);
	return 0;
}

int kin_fk_ft(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *ft)
{
	kin_frame_t last;
	if (!q_finite(q)) {
		kin_frame_identity(ft);
		return PRIMO_ENONFINITE;
	}
	kin_chain(m, q, &last, NULL, NULL);
	kin_frame_mul(&last, &m->ft, ft);
	return 0;
}

void kin_jacobian_tool(const kin_model_t *m, const double q[KIN_NJ], double jac[6 * KIN_NJ], kin_frame_t *tool)
{
	kin_frame_t last;
	double axes[KIN_NJ][3], origins[KIN_NJ][3];
	kin_chain(m, q, &last, axes, origins);
	kin_frame_mul(&last, &m->tool, tool);
	for (int k = 0; k < KIN_NJ; k++) {
		const double *z = axes[k];
		const double d[3] = {tool->p[0] - origins[k][0], tool->p[1] - origins[k][1],
				     tool->p[2] - origins[k][2]};
		jac[0 * KIN_NJ + k] = z[1] * d[2] - z[2] * d[1];
		jac[1 * KIN_NJ + k] = z[2] * d[0] - z[0] * d[2];
		jac[2 * KIN_NJ + k] = z[0] * d[1] - z[1] * d[0];
		jac[3 * KIN_NJ + k] = z[0];
		jac[4 * KIN_NJ + k] = z[1];
		jac[5 * KIN_NJ + k] = z[2];
	}
}

int kin_jacobian(const kin_model_t *m, const double q[KIN_NJ], double jac[6 * KIN_NJ])
{
	kin_frame_t tool;
	if (!q_finite(q)) {
		for (int i = 0; i < 6 * KIN_NJ; i++)
			jac[i] = 0.0;
		return PRIMO_ENONFINITE;
	}
	kin_jacobian_tool(m, q, jac, &tool);
	return 0;
}
