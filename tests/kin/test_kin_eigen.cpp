// tests/kin/test_kin_eigen.cpp — firmware/kin against the plant's independent
// Eigen kinematics (primo::arm::Kinematics over the URDF parsed at run time):
// FK of the tool and F/T frames, the geometric Jacobian, IK round trips on
// poses made by Eigen (random, and a hair from each singularity), and the
// same on a variant of the arm with other offsets and a tilted tool, built
// into both the URDF model and a kin_model_t, so that the closed form's
// constants are seen to come from the model, not from the rx60's numbers.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include "arm/kinematics.hpp"
#include "arm/model.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

extern "C" {
#include <cmocka.h>

#include "kin/kin.h"
}

using namespace primo::arm;

namespace {

#ifndef PRIMO_SOURCE_DIR
#define PRIMO_SOURCE_DIR "."
#endif

const Model &rx60()
{
	static const Model m = parse_urdf_file(std::string(PRIMO_SOURCE_DIR) + "/plant/robot/rx60.urdf");
	return m;
}

kin_model_t model()
{
	kin_model_t m;
	assert_int_equal(kin_model_init(&m), 0);
	return m;
}

void random_q(std::mt19937_64 &rng, const kin_model_t &m, double *q)
{
	for (int k = 0; k < KIN_NJ; k++)
		q[k] = std::uniform_real_distribution<double>(m.joint[k].lower_rad, m.joint[k].upper_rad)(rng);
}

double frame_diff(const kin_frame_t &f, const Eigen::Isometry3d &t)
{
	double w = 0;
	for (int i = 0; i < 3; i++) {
		w = std::max(w, std::abs(f.p[i] - t.translation()[i]));
		for (int j = 0; j < 3; j++)
			w = std::max(w, std::abs(f.r[3 * i + j] - t.linear()(i, j)));
	}
	return w;
}

kin_frame_t to_frame(const Eigen::Isometry3d &t)
{
	kin_frame_t f;
	for (int i = 0; i < 3; i++) {
		f.p[i] = t.translation()[i];
		for (int j = 0; j < 3; j++)
			f.r[3 * i + j] = t.linear()(i, j);
	}
	return f;
}

/// position and rotation error of Eigen's FK at q against the target
void eigen_errors(const Kinematics &k, const double *q, const Eigen::Isometry3d &t, double *ep, double *er)
{
	const Eigen::Isometry3d f = k.fk(q);
	*ep = (f.translation() - t.translation()).norm();
	*er = Eigen::AngleAxisd(f.linear().transpose() * t.linear()).angle();
}

void test_fk_matches_eigen(void **)
{
	const kin_model_t m = model();
	const Kinematics tcp(rx60(), "tool_tcp"), ft(rx60(), "tool");
	std::mt19937_64 rng(21);
	double worst = 0, worst_ft = 0;
	for (int n = 0; n < 5000; n++) {
		double q[KIN_NJ];
		random_q(rng, m, q);
		kin_frame_t f;
		assert_int_equal(kin_fk(&m, q, &f), 0);
		worst = std::max(worst, frame_diff(f, tcp.fk(q)));
		assert_int_equal(kin_fk_ft(&m, q, &f), 0);
		worst_ft = std::max(worst_ft, frame_diff(f, ft.fk(q)));
	}
	print_message("    5000 poses: tool frame within %.2g, F/T frame within %.2g of Eigen\n", worst, worst_ft);
	assert_true(worst < 1e-14 && worst_ft < 1e-14);
}

void test_jacobian_matches_eigen(void **)
{
	const kin_model_t m = model();
	const Kinematics tcp(rx60(), "tool_tcp");
	std::mt19937_64 rng(22);
	double worst = 0;
	for (int n = 0; n < 2000; n++) {
		double q[KIN_NJ], jac[6 * KIN_NJ];
		random_q(rng, m, q);
		assert_int_equal(kin_jacobian(&m, q, jac), 0);
		const Eigen::MatrixXd je = tcp.jacobian(q);
		for (int r = 0; r < 6; r++)
			for (int c = 0; c < KIN_NJ; c++)
				worst = std::max(worst, std::abs(jac[r * KIN_NJ + c] - je(r, c)));
	}
	print_message("    2000 poses: Jacobian within %.2g of Eigen\n", worst);
	assert_true(worst < 1e-14);
}

/// random q, a sixth of them a hair from the wrist, elbow or shoulder
/// singularity of the arm m (or at several)
void random_q_near_singular(std::mt19937_64 &rng, const kin_model_t &m, int n, double *q)
{
	random_q(rng, m, q);
	const int kind = n % 8;
	std::uniform_real_distribution<double> ex(3.0, 15.0);
	const double eps = std::pow(10.0, -ex(rng)) * ((rng() & 1) ? 1 : -1);
	const kin_arm_geom_t &g = m.geom;
	if (kind == 1 || kind == 4)
		q[4] = eps;
	if (kind == 2 || kind == 4 || kind == 5)
		q[2] = eps - g.elbow_rad;
	if (kind == 3 || kind == 5) {
		// the wrist centre's x in the arm plane is 0: x = sx + Im(e^(iq2) v)
		const double s3 = std::sin(q[2]), c3 = std::cos(q[2]);
		const double vz = g.upper_m[1] + c3 * g.fore_m[1] - s3 * g.fore_m[0];
		const double vx = g.upper_m[0] + s3 * g.fore_m[1] + c3 * g.fore_m[0];
		const double lv = std::hypot(vz, vx);
		if (std::abs(g.shoulder_m[0]) < lv)
			q[1] = std::asin(-g.shoulder_m[0] / lv) - std::atan2(vx, vz) + eps;
	}
}

/// q away from the singularities: |sin q5|, |sin(elbow angle)| and the
/// wrist centre's x in the arm plane over the reach all above 1e-3
bool regular(const kin_model_t &m, const double *q)
{
	const kin_arm_geom_t &g = m.geom;
	const double s3 = std::sin(q[2]), c3 = std::cos(q[2]);
	const double vz = g.upper_m[1] + c3 * g.fore_m[1] - s3 * g.fore_m[0];
	const double vx = g.upper_m[0] + s3 * g.fore_m[1] + c3 * g.fore_m[0];
	const double xp = g.shoulder_m[0] + std::sin(q[1]) * vz + std::cos(q[1]) * vx;
	return std::abs(std::sin(q[4])) > 1e-3 && std::abs(std::sin(q[2] + g.elbow_rad)) > 1e-3 &&
	       std::abs(xp) > 1e-3 * (g.upper_len_m + g.fore_len_m);
}

/// IK round trips of poses made by Eigen: reached to 1e-9 (checked by Eigen),
/// and q itself back where q is away from the singularities
void round_trips(const kin_model_t &m, const Kinematics &tcp, uint64_t seed, int count, const char *what)
{
	std::mt19937_64 rng(seed);
	double worst_p = 0, worst_r = 0, worst_q = 0, worst_reg = 0;
	int exact = 0, near = 0;
	for (int n = 0; n < count; n++) {
		double q[KIN_NJ], qo[KIN_NJ];
		random_q_near_singular(rng, m, n, q);
		bool in_limits = true;
		for (int k = 0; k < KIN_NJ; k++)
			in_limits = in_limits && q[k] >= m.joint[k].lower_rad && q[k] <= m.joint[k].upper_rad;
		if (!in_limits)
			continue;
		const Eigen::Isometry3d t = tcp.fk(q);
		const kin_frame_t target = to_frame(t);
		kin_ik_info_t info;
		const int rc = kin_ik(&m, &target, q, qo, &info);
		double ep, er;
		eigen_errors(tcp, qo, t, &ep, &er);
		/* 1e-9 away from singularities; at them, and at two at once, the
		 * closed form's square roots turn rounding (1e-18) into 1e-9 */
		const double tol = regular(m, q) ? 1e-9 : 1e-8;
		if (rc != 0 || ep > tol || er > tol) {
			print_error("%s, case %d: rc %d, pose missed by %.3g m %.3g rad; q %.17g %.17g %.17g %.17g %.17g "
				    "%.17g\n",
				    what, n, rc, ep, er, q[0], q[1], q[2], q[3], q[4], q[5]);
			fail();
		}
		worst_p = std::max(worst_p, ep);
		worst_r = std::max(worst_r, er);
		if (regular(m, q)) {
			assert_true(info.flags == 0);
			double d = 0;
			for (int k = 0; k < KIN_NJ; k++)
				d = std::max(d, std::abs(qo[k] - q[k]));
			if (d > 1e-9) {
				print_error("%s, case %d: another configuration than q's (|dq| %.3g); q %.17g %.17g %.17g "
					    "%.17g %.17g %.17g\n",
					    what, n, d, q[0], q[1], q[2], q[3], q[4], q[5]);
				fail();
			}
			worst_q = std::max(worst_q, d);
			worst_reg = std::max(worst_reg, std::max(ep, er));
			exact++;
		} else {
			near++;
		}
	}
	print_message("    %s: %d regular (q back within %.2g rad, pose within %.2g), %d near-singular (pose within "
		      "%.2g m %.2g rad)\n",
		      what, exact, worst_q, worst_reg, near, worst_p, worst_r);
	assert_true(exact > count / 3 && near > count / 10);
}

void test_ik_round_trips_against_eigen(void **)
{
	const kin_model_t m = model();
	const Kinematics tcp(rx60(), "tool_tcp");
	round_trips(m, tcp, 23, 20000, "rx60");
}

Joint &joint_named(Model &md, const std::string &name)
{
	for (Joint &j : md.joints)
		if (j.name == name)
			return j;
	fail_msg("no joint %s", name.c_str());
	return md.joints[0];
}

/// The rx60 with other offsets (a shoulder offset forward, an elbow offset,
/// another lateral offset, a tool shifted and tilted): in the URDF model
/// and, the same numbers, in a kin_model_t.
void test_variant_arm(void **)
{
	Model md = rx60();
	const double j2[3] = {0.05, 0.0, 0.02}, j3[3] = {0.02, -0.08, 0.27}, j4[3] = {0.035, 0.01, 0.16};
	const double tcp[3] = {0.01, 0.02, 0.11}, rpy[3] = {0.1, 0.2, -0.3};
	for (int i = 0; i < 3; i++) {
		joint_named(md, "joint2").origin.xyz[static_cast<size_t>(i)] = j2[i];
		joint_named(md, "joint3").origin.xyz[static_cast<size_t>(i)] = j3[i];
		joint_named(md, "joint4").origin.xyz[static_cast<size_t>(i)] = j4[i];
		joint_named(md, "tcp_joint").origin.xyz[static_cast<size_t>(i)] = tcp[i];
		joint_named(md, "tcp_joint").origin.rpy[static_cast<size_t>(i)] = rpy[i];
	}
	const Kinematics kt(md, "tool_tcp");

	kin_model_t m = model();
	for (int i = 0; i < 3; i++) {
		m.joint[1].frame.p[i] = j2[i];
		m.joint[2].frame.p[i] = j3[i];
		m.joint[3].frame.p[i] = j4[i];
		m.tool.p[i] = tcp[i];
	}
	kin_rpy_to_rot(rpy[0], rpy[1], rpy[2], m.tool.r);
	assert_int_equal(kin_model_setup(&m), 0);
	assert_true(std::abs(m.geom.lateral_m - (-0.07)) < 1e-15);
	assert_true(std::abs(m.geom.elbow_rad - (std::atan2(0.035, 0.32) - std::atan2(0.02, 0.27))) < 1e-15);

	std::mt19937_64 rng(24);
	double worst = 0;
	for (int n = 0; n < 2000; n++) {
		double q[KIN_NJ];
		random_q(rng, m, q);
		kin_frame_t f;
		kin_fk(&m, q, &f);
		worst = std::max(worst, frame_diff(f, kt.fk(q)));
	}
	assert_true(worst < 1e-14);
	round_trips(m, kt, 25, 20000, "variant arm");
}

} // namespace

int main()
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_fk_matches_eigen),
		cmocka_unit_test(test_jacobian_matches_eigen),
		cmocka_unit_test(test_ik_round_trips_against_eigen),
		cmocka_unit_test(test_variant_arm),
	};
	return cmocka_run_group_tests(tests, nullptr, nullptr);
}
