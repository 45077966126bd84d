/*
 * tests/target/kin_vec.c — kinematics vectors (fw_vec.h): per case random
 * joint angles within the limits (every 4th with the wrist near its
 * singularity, every 8th with the elbow stretched), and of them: the tool
 * and flange frames, the Jacobian, rotation vector and rpy of the tool, the
 * closed-form IK of the pose from a perturbed start, one kin_ik_step toward
 * a nearby pose, and the IK of a random pose (often out of reach).
 */
#include "fw_vec.h"

#include "kin/kin.h"

#define KIN_VEC_CASES 400u
#define KIN_VEC_SEED 0x6B696E5F76656331ull

static void emit_frame(fw_vec_out_t *o, const kin_frame_t *t)
{
	fw_vec_f64s(o, t->p, 3);
	fw_vec_f64s(o, t->r, 9);
}

static void emit_info(fw_vec_out_t *o, int rc, const double q[KIN_NJ], const kin_ik_info_t *info)
{
	fw_vec_i32(o, rc);
	fw_vec_f64s(o, q, KIN_NJ);
	fw_vec_i32(o, (int32_t)info->flags);
	fw_vec_f64(o, info->pos_err_m);
	fw_vec_f64(o, info->rot_err_rad);
	fw_vec_f64_abs(o, info->sigma_min); /* zero up to rounding at a singularity */
}

static double span_lo(const kin_joint_t *j)
{
	return j->lower_rad > -3.0 ? j->lower_rad : -3.0;
}

static double span_hi(const kin_joint_t *j)
{
	return j->upper_rad < 3.0 ? j->upper_rad : 3.0;
}

void kin_vec_run(fw_vec_out_t *o, uint32_t scale)
{
	static kin_model_t m;
	fw_vec_rng_t rng = { KIN_VEC_SEED };
	fw_vec_case(o, FW_VEC_KIN, 0);
	const int rc0 = kin_model_init(&m);
	fw_vec_i32(o, rc0);
	if (rc0 != 0) {
		return;
	}
	fw_vec_f64s(o, m.wrist_offset_m, 3);
	fw_vec_f64s(o, m.geom.weight, KIN_NJ);
	const uint32_t n = KIN_VEC_CASES * scale;
	for (uint32_t k = 1; k <= n; k++) {
		double q[KIN_NJ], qn[KIN_NJ], qo[KIN_NJ], dq_max[KIN_NJ];
		for (int i = 0; i < KIN_NJ; i++) {
			q[i] = fw_vec_uniform(&rng, span_lo(&m.joint[i]), span_hi(&m.joint[i]));
		}
		if (k % 4u == 0u) {
			q[4] = fw_vec_uniform(&rng, -2e-3, 2e-3);
		}
		if (k % 8u == 0u) {
			q[2] = fw_vec_uniform(&rng, -1e-3, 1e-3);
		}
		fw_vec_case(o, FW_VEC_KIN, k);
		fw_vec_f64s(o, q, KIN_NJ);
		kin_frame_t tool, ft, goal;
		fw_vec_i32(o, kin_fk(&m, q, &tool));
		emit_frame(o, &tool);
		fw_vec_i32(o, kin_fk_ft(&m, q, &ft));
		emit_frame(o, &ft);
		double jac[6 * KIN_NJ];
		fw_vec_i32(o, kin_jacobian(&m, q, jac));
		fw_vec_f64s(o, jac, 6 * KIN_NJ);
		double rv[3], rpy[3];
		kin_rot_to_rotvec(tool.r, rv);
		fw_vec_f64s(o, rv, 3);
		kin_rot_to_rpy(tool.r, &rpy[0], &rpy[1], &rpy[2]);
		fw_vec_f64s(o, rpy, 3);

		kin_ik_info_t info;
		for (int i = 0; i < KIN_NJ; i++) {
			qn[i] = q[i] + fw_vec_uniform(&rng, -0.2, 0.2);
		}
		int rc = kin_ik(&m, &tool, qn, qo, &info);
		emit_info(o, rc, qo, &info);

		/* one control-cycle step toward a pose a little away */
		for (int i = 0; i < KIN_NJ; i++) {
			qn[i] = q[i] + fw_vec_uniform(&rng, -0.02, 0.02);
			dq_max[i] = fw_vec_uniform(&rng, 1e-3, 1e-2);
		}
		(void)kin_fk(&m, qn, &goal);
		rc = kin_ik_step(&m, &goal, q, dq_max, 0.01, qo, &info);
		emit_info(o, rc, qo, &info);

		/* a random pose: position in a 2 m cube, rotation from a rotation vector */
		double v[3];
		for (int i = 0; i < 3; i++) {
			goal.p[i] = fw_vec_uniform(&rng, -1.0, 1.0);
			v[i] = fw_vec_uniform(&rng, -1.8, 1.8);
		}
		kin_rotvec_to_rot(v, goal.r);
		fw_vec_f64s(o, goal.r, 9);
		rc = kin_ik(&m, &goal, q, qo, &info);
		emit_info(o, rc, qo, &info);
	}
}
