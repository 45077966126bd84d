/*
 * kin/kin.h — frames and the kinematics of the 6-DOF arm (C99, no heap, no
 * state). The robot comes from the build-time table generated from
 * plant/robot/rx60.urdf (build/gen/primo/kin_table.h, tools/gen_kin): the
 * firmware never parses the URDF.
 *
 * Conventions: lengths in m, angles in rad, rotations as row-major 3x3
 * matrices (r[3*i+j] = row i, column j). A frame (pose) T = {p, r} maps a
 * point x given in the frame to r x + p in the parent frame. The tool frame
 * and every Cartesian quantity are in the robot base frame unless said
 * otherwise. Every function returns 0 or a negative primo_err code
 * (primo/err.h) where it can fail.
 */
#ifndef KIN_KIN_H
#define KIN_KIN_H

#include <stdbool.h>
#include <stdint.h>

#include "primo/err.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIN_NJ 6 /* joints of the arm */

typedef struct kin_frame {
	double p[3]; /* origin, m */
	double r[9]; /* rotation, row-major */
} kin_frame_t;

/* ---- frames ---- */
void kin_frame_identity(kin_frame_t *t);
/* out = a * b (out may alias a or b) */
void kin_frame_mul(const kin_frame_t *a, const kin_frame_t *b, kin_frame_t *out);
/* out = t^-1 (out may alias t) */
void kin_frame_inv(const kin_frame_t *t, kin_frame_t *out);
/* y = t applied to the point x; kin_rot_apply applies r only (a direction) */
void kin_frame_apply(const kin_frame_t *t, const double x[3], double y[3]);
void kin_rot_apply(const double r[9], const double x[3], double y[3]);
/* r = rotation about the unit axis by angle (Rodrigues) */
void kin_rot_axis_angle(const double axis[3], double angle, double r[9]);
/* rotation vector (axis * angle, |v| <= pi) <-> rotation matrix. Near angle
 * pi the axis is taken from the symmetric part (exact at pi); the result
 * is the unique one with |v| < pi, or one of the two at exactly pi. */
void kin_rotvec_to_rot(const double v[3], double r[9]);
void kin_rot_to_rotvec(const double r[9], double v[3]);
/* R = Rz(yaw) Ry(pitch) Rx(roll) (URDF rpy) and back (pitch in [-pi/2, pi/2];
 * at gimbal lock roll = 0) — for files and printing, not for the OTG */
void kin_rpy_to_rot(double roll, double pitch, double yaw, double r[9]);
void kin_rot_to_rpy(const double r[9], double *roll, double *pitch, double *yaw);
/* true when r is orthonormal with det +1 within tol and every entry finite */
bool kin_rot_valid(const double r[9], double tol);

/* ---- the robot ---- */
typedef struct kin_joint {
	kin_frame_t frame;   /* joint frame in the previous joint's frame at q = 0 */
	double axis[3];      /* unit axis in the joint frame */
	double lower_rad, upper_rad;
	double velocity_rad_s, effort_nm;
} kin_joint_t;

/*
 * The closed form's geometry, derived from the joint frames (kin_model_setup).
 * The arm plane is frame 1 turned by q1; in it joints 2 and 3 (both about y)
 * move the wrist centre in the x-z plane, at the constant lateral offset y.
 */
typedef struct kin_arm_geom {
	double base_m[3];      /* joint 1's origin in the base frame */
	double lateral_m;      /* y of the wrist centre in the arm plane (shoulder offset) */
	double shoulder_m[2];  /* joint 2's origin in the arm plane: x, z */
	double upper_m[2];     /* joint 2 -> joint 3 at q2 = 0: x, z */
	double fore_m[2];      /* joint 3 -> wrist centre at q3 = 0: x, z */
	double upper_len_m, fore_len_m;
	double elbow_rad;      /* angle from the upper arm to the forearm at q3 = 0 */
	double weight[KIN_NJ]; /* IK distance weights: 1 / velocity limit^2 */
} kin_arm_geom_t;

typedef struct kin_model {
	kin_joint_t joint[KIN_NJ];
	kin_frame_t tool; /* tool frame (TCP) in the last joint's frame */
	kin_frame_t ft;   /* F/T sensor frame in the last joint's frame */
	bool has_ft;
	/* derived by kin_model_init() for the closed-form IK (spherical wrist) */
	double wrist_offset_m[3]; /* wrist centre -> TCP, in the last joint's frame */
	kin_arm_geom_t geom;
} kin_model_t;

/* The arm of the generated table (rx60.urdf). @retval 0, PRIMO_EINVAL when the
 * table is not a 6R arm with a spherical wrist of the expected kind */
int kin_model_init(kin_model_t *m);
/*
 * Derives wrist_offset_m and geom from joint[], tool and ft (called by
 * kin_model_init; call it again after changing them, e.g. another tool).
 * The kind the closed form solves: every joint frame unrotated; axes z, y, y,
 * z, y, z; joints 5 and 6 on the axis of joint 4 (x = y = 0: axes 4, 5, 6
 * meet in joint 5's origin, the wrist centre); non-zero upper arm and
 * forearm; limits finite (or +-1e300) with lower < upper, velocity limits
 * > 0; tool and ft rotations orthonormal. Any shoulder, elbow and lateral
 * offsets. On success the joint frames' rotations and the axes are set to
 * their exact values (identity; z, y, y, z, y, z), which they were within
 * 1e-9 (rounding of the table): the closed form and, for such a model,
 * kin_fk, kin_fk_ft and kin_jacobian take that structure as given.
 * @retval 0, PRIMO_EINVAL (the model is left as it was but for
 * wrist_offset_m and geom, which are zeroed; FK and Jacobian then follow the
 * joint frames as they are)
 */
int kin_model_setup(kin_model_t *m);

/* Tool frame at joint angles q. @retval 0, PRIMO_ENONFINITE */
int kin_fk(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *tool);
/* F/T sensor frame (flange) at q. */
int kin_fk_ft(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *ft);
/* Geometric Jacobian of the tool frame's origin in base coordinates,
 * row-major 6 x KIN_NJ: rows 0..2 linear velocity, 3..5 angular velocity. */
int kin_jacobian(const kin_model_t *m, const double q[KIN_NJ], double jac[6 * KIN_NJ]);

/* ---- inverse kinematics ---- */
/* a configuration counts as near a singularity (KIN_IK_*_SINGULAR) when
 * |sin q5|, |sin(elbow angle)| or the wrist centre's distance from the
 * shoulder singularity over the reach is below this */
#define KIN_SINGULAR_TOL 1e-3

enum kin_ik_flags {
	KIN_IK_WRIST_SINGULAR = 1u << 0,    /* q5 near 0 (at 0: q4 - q6 kept from q_near) */
	KIN_IK_ELBOW_SINGULAR = 1u << 1,    /* arm stretched or folded */
	KIN_IK_SHOULDER_SINGULAR = 1u << 2, /* wrist centre near the axis of joint 1 */
	KIN_IK_UNREACHABLE = 1u << 3,       /* pose out of reach: nearest reachable taken */
	KIN_IK_LIMITED = 1u << 4,           /* a joint limit cut the solution */
	KIN_IK_DLS = 1u << 5,               /* damped least squares used near a singularity */
	KIN_IK_RECONFIGURE = 1u << 6        /* kin_ik_step: the target is reached in another
					       configuration only (q_prev's is cut by a limit
					       or was left behind): not taken, a joint move is
					       needed */
};

typedef struct kin_ik_info {
	uint32_t flags;     /* KIN_IK_* */
	double pos_err_m;   /* |p(q) - p_target| of the returned q */
	double rot_err_rad; /* angle of R(q)^T R_target */
	double sigma_min;   /* smallest singular value of the Jacobian: kin_ik at q_out,
			       kin_ik_step at q_prev (the one that chose the step).
			       Exact (an SVD) where it is below 0.02 (kin_ik_step:
			       below max(0.02, sigma_dls)); at or above, that bound
			       itself may be reported instead, proven by an
			       LDL^T factorization of J^T J - bound^2 I (no SVD) */
} kin_ik_info_t;

/*
 * Closed-form IK for the spherical wrist: of the (up to 8) configurations
 * (shoulder, elbow, wrist) within the joint limits, the one nearest to
 * q_near (weighted joint distance, geom.weight; every joint taken modulo
 * 2 pi nearest q_near within its limits). info may be NULL: then only the
 * closed form runs (no flags, sigma_min or pose error to fill: about half
 * the cost; q_out and the return code are the same).
 * @retval 0 a solution within limits reaching the pose (info->flags may
 *         report singularities), PRIMO_ERANGE out of reach or no
 *         configuration within the limits (q_out = the nearest admissible
 *         attempt, finite, within limits), PRIMO_ENONFINITE (NaN or infinity
 *         in target or q_near), PRIMO_EINVAL (target rotation not orthonormal
 *         within 1e-6); on these two q_out = q_near clamped into the limits
 *         (its non-finite entries 0 clamped)
 */
int kin_ik(const kin_model_t *m, const kin_frame_t *target, const double q_near[KIN_NJ],
	   double q_out[KIN_NJ], kin_ik_info_t *info);

/*
 * The IK of the control cycle: the joint step from q_prev toward the target
 * pose that is safe to command this cycle. Away from singularities this is
 * kin_ik() nearest q_prev, on q_prev's branch (shoulder, elbow and wrist
 * sides; within 0.05 of a singularity either side). Near one (sigma_min
 * below sigma_dls) a damped least-squares step on the pose error (damping
 * rising smoothly as sigma_min falls), blended smoothly into the closed
 * form's step where that is small (at most dq_max / 2) — so the joint
 * velocity stays bounded:
 * each |q_out[i] - q_prev[i]| <= dq_max[i] (the step is scaled uniformly to
 * respect it), and q_out stays within the joint limits (when q_prev is
 * outside them, it moves toward them by at most dq_max). It never sweeps
 * to another configuration: where only another one reaches the target
 * (KIN_IK_RECONFIGURE), it takes the DLS step on q_prev's branch. A
 * suggested sigma_dls for the rx60 at 1 ms: 0.005 to 0.02 (sigma_min is
 * about 0.24 |q5| near the wrist singularity, 0.11 |q3| at the stretched
 * elbow). info may be NULL (then the report's singularity flags and pose
 * error are not computed; q_out and the return code are the same).
 * @retval 0, PRIMO_ERANGE (q_out is a safe step, but toward a target that is
 *         unreachable, cut by the limits or in another configuration:
 *         info->flags say which), PRIMO_ENONFINITE,
 *         PRIMO_EINVAL (a dq_max not > 0, sigma_dls < 0, target rotation not
 *         orthonormal); on these two q_out = q_prev clamped into the limits
 *         (its non-finite entries 0 clamped)
 */
int kin_ik_step(const kin_model_t *m, const kin_frame_t *target, const double q_prev[KIN_NJ],
		const double dq_max[KIN_NJ], double sigma_dls, double q_out[KIN_NJ],
		kin_ik_info_t *info);

#ifdef __cplusplus
}
#endif

#endif /* KIN_KIN_H */
