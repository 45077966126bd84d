// primo::arm in ODE: state round trip, gravity holding, energy, limits,
// friction, bad input, contact force against the pushing force, the F/T and
// distance sensors, determinism.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include "test_util.hpp"

#include "arm/arm.hpp"
#include "primo/err.h"

#include <cmath>
#include <functional>
#include <array>
#include <random>
#include <vector>

using namespace primo::arm;

namespace {

const Model &rx60()
{
	static const Model m = parse_urdf_file(src_path("plant/robot/rx60.urdf"));
	return m;
}

const Scene &table()
{
	static const Scene s = parse_scene_file(src_path("plant/scene/table.scene"));
	return s;
}

using Ctrl = std::function<void(const double *q, const double *qd, double *tau)>;

/// steps with torques from ctrl; calls check after each step; fails on a
/// step error or a non-finite state.
void run(Arm &arm, double seconds, const Ctrl &ctrl, const std::function<void()> &check = nullptr)
{
	const int n = static_cast<int>(std::lround(seconds / arm.dt()));
	double q[kMaxJoints], qd[kMaxJoints], tau[kMaxJoints] = {};
	for (int i = 0; i < n; i++) {
		arm.joint_state(q, qd);
		for (int j = 0; j < arm.dof(); j++)
			assert_true(std::isfinite(q[j]) && std::isfinite(qd[j]));
		if (ctrl)
			ctrl(q, qd, tau);
		assert_int_equal(arm.apply_torques(tau, arm.dof()), PRIMO_OK);
		assert_int_equal(arm.step(arm.dt()), PRIMO_OK);
		if (check)
			check();
	}
}

const double kKp[6] = {3000, 3000, 1500, 200, 200, 40};
const double kKd[6] = {60, 60, 30, 3, 3, 0.4};

Ctrl pd_hold(const Arm &arm, const double *q0, bool gravity_comp)
{
	std::vector<double> target(q0, q0 + 6);
	const Eigen::Vector3d g = arm.base_pose().linear().transpose() * Eigen::Vector3d(0, 0, -9.81);
	return [&arm, target, gravity_comp, g](const double *q, const double *qd, double *tau) {
		Eigen::VectorXd gc = Eigen::VectorXd::Zero(6);
		if (gravity_comp)
			gc = arm.kinematics().gravity_torques(q, g);
		for (int i = 0; i < 6; i++)
			tau[i] = kKp[i] * (target[static_cast<size_t>(i)] - q[i]) - kKd[i] * qd[i] + gc[i];
	};
}

/// damped least squares IK of the tool frame to (p, r) in the world
bool ik(const Arm &arm, const Eigen::Vector3d &p, const Eigen::Matrix3d &r, double *q)
{
	const Eigen::Isometry3d base = arm.base_pose();
	for (int it = 0; it < 200; it++) {
		const Eigen::Isometry3d t = base * arm.kinematics().fk(q);
		Eigen::VectorXd e(6);
		e.head<3>() = p - t.translation();
		const Eigen::AngleAxisd aa(r * t.linear().transpose());
		e.tail<3>() = aa.axis() * aa.angle();
		if (e.norm() < 1e-12)
			return true;
		Eigen::MatrixXd jac = arm.kinematics().jacobian(q);
		jac.topRows(3) = base.linear() * jac.topRows(3);
		jac.bottomRows(3) = base.linear() * jac.bottomRows(3);
		const Eigen::MatrixXd a = jac * jac.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
		const Eigen::VectorXd dq = jac.transpose() * a.ldlt().solve(e);
		for (int i = 0; i < 6; i++)
			q[i] += dq[i];
	}
	return false;
}

const Eigen::Matrix3d kToolDown = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();

void test_builds_at_zero(void **)
{
	Arm arm(rx60(), table());
	assert_int_equal(arm.dof(), 6);
	assert_true(arm.dt() == 1.0 / 8000);
	double q[6], qd[6];
	arm.joint_state(q, qd);
	for (int i = 0; i < 6; i++)
		assert_true(q[i] == 0 && std::abs(qd[i]) < 1e-15);
	double w[6];
	arm.ft_read(w);
	for (double v : w)
		assert_true(v == 0);
	const double zero[6] = {0, 0, 0, 0, 0, 0};
	const Eigen::Isometry3d tcp = arm.link_pose(rx60().link_index("tool_tcp"));
	assert_true((tcp.translation() - arm.kinematics().fk(zero).translation()).norm() < 1e-12);
	assert_true(std::isfinite(arm.energy_j()));
}

void test_set_state_round_trip(void **)
{
	Arm arm(rx60(), table());
	std::mt19937_64 rng(5);
	for (int n = 0; n < 20; n++) {
		double q[6], qd[6], r[6], rd[6];
		for (int i = 0; i < 6; i++) {
			const Joint &j = rx60().joints[static_cast<size_t>(arm.kinematics().joint_of(i))];
			q[i] = std::uniform_real_distribution<double>(j.lower, j.upper)(rng);
			qd[i] = std::uniform_real_distribution<double>(-1, 1)(rng);
		}
		if (n == 0) { // beyond +-pi: J4 and J6 turn +-270 deg
			q[3] = 4.0;
			q[5] = -4.5;
		}
		assert_int_equal(arm.set_joint_state(q, qd), PRIMO_OK);
		arm.joint_state(r, rd);
		for (int i = 0; i < 6; i++) {
			assert_true(std::abs(r[i] - q[i]) < 1e-9);
			assert_true(std::abs(rd[i] - qd[i]) < 1e-9);
		}
		const Eigen::Isometry3d sim = arm.link_pose(rx60().link_index("tool_tcp"));
		const Eigen::Isometry3d fk = arm.base_pose() * arm.kinematics().fk(q);
		assert_true((sim.translation() - fk.translation()).norm() < 1e-9);
		assert_true((sim.linear() - fk.linear()).norm() < 1e-9);
	}
}

void test_irregular_chain(void **)
{
	// tilted origins, oblique axes, a body on a fixed joint between moving
	// joints, a massless frame carrying a joint, a continuous joint
	const Model m = parse_urdf_file(src_path("tests/plant/arm/skewed.urdf"));
	ArmConfig c;
	c.tool_frame = "tcp";
	c.ft_joint = "ft";
	Arm arm(m, table(), c);
	assert_int_equal(arm.dof(), 6);
	const double q0[6] = {0.3, -0.4, 0.5, 2.5, -0.6, 3.5};
	assert_int_equal(arm.set_joint_state(q0, nullptr), PRIMO_OK);
	const Eigen::Isometry3d sim = arm.link_pose(m.link_index("tcp"));
	const Eigen::Isometry3d fk = arm.base_pose() * arm.kinematics().fk(q0);
	assert_true((sim.translation() - fk.translation()).norm() < 1e-9);
	assert_true((sim.linear() - fk.linear()).norm() < 1e-9);
	const double kp[6] = {2000, 2000, 800, 100, 100, 20}, kd[6] = {40, 40, 15, 2, 1, 0.1};
	const Eigen::Vector3d g(0, 0, -9.81);
	run(arm, 2.0, [&](const double *q, const double *qd, double *tau) {
		const Eigen::VectorXd gc = arm.kinematics().gravity_torques(q, g);
		for (int i = 0; i < 6; i++)
			tau[i] = kp[i] * (q0[i] - q[i]) - kd[i] * qd[i] + gc[i];
	});
	double q[6];
	arm.joint_state(q, nullptr);
	for (int i = 0; i < 6; i++)
		assert_true(std::abs(q[i] - q0[i]) < 1e-6);
	// the F/T sensor holds the tool's weight (0.4 kg)
	double w[6];
	arm.ft_true(w);
	const Eigen::Isometry3d s = arm.link_pose(m.link_index("tool"));
	assert_true((s.linear() * Eigen::Vector3d(w[0], w[1], w[2]) - Eigen::Vector3d(0, 0, -0.4 * 9.81)).norm() < 1e-3);
}

void test_gravity_hold_10s(void **)
{
	const double q0[6] = {0.3, 0.6, 0.9, -0.5, 0.8, 0.2};
	for (int comp = 0; comp < 3; comp++) { // no compensation (both friction models), compensation
		ArmConfig c;
		if (comp == 1)
			c.friction = ArmConfig::Friction::lcp;
		Arm arm(rx60(), table(), c);
		arm.set_joint_state(q0, nullptr);
		const double e0 = arm.energy_j();
		double emax = e0, emin = e0, qerr = 0;
		int k = 0;
		run(arm, 10.0, pd_hold(arm, q0, comp == 2), [&] {
			const double e = arm.energy_j();
			emax = std::max(emax, e);
			emin = std::min(emin, e);
			if (++k > 8000) { // after 1 s: settled
				double q[6];
				arm.joint_state(q, nullptr);
				for (int i = 0; i < 6; i++)
					qerr = std::max(qerr, std::abs(q[i] - q0[i]));
			}
		});
		double q[6], qd[6];
		arm.joint_state(q, qd);
		double speed = 0;
		for (double v : qd)
			speed = std::max(speed, std::abs(v));
		print_message("PD hold %s gravity compensation (%s friction): max |q - q0| %.3g rad after 1 s, "
			      "energy within [%+.4f, %+.4f] J of the start, final max |qd| %.2g rad/s\n",
			      comp == 2 ? "with" : "without", comp == 1 ? "lcp" : "stick-damper", qerr, emin - e0,
			      emax - e0, speed);
		assert_true(qerr < (comp == 2 ? 1e-6 : 0.03));
		// the stick-damper creeps toward the PD's equilibrium (time constant
		// stick_damping / Kp ~ 3 s); the LCP motor sticks
		assert_true(speed < (comp == 0 ? 1e-4 : 1e-6));
		assert_true(emax - e0 < 0.01);   // never gains energy
		assert_true(emin - e0 > -2.0);   // sags only by the PD's static error
		assert_int_equal(arm.counters().nonfinite_states, 0);
		assert_true(std::abs(arm.time_s() - 10.0) < 1e-9);
	}
}

void test_passive_energy_never_grows(void **)
{
	Arm arm(rx60(), table());
	const double q0[6] = {0.1, 0.3, 0.4, 0.5, 0.6, 0.7};
	arm.set_joint_state(q0, nullptr);
	const double e0 = arm.energy_j();
	double emax = e0, emin = e0, over = 0;
	run(arm, 4.0, nullptr, [&] {
		emax = std::max(emax, arm.energy_j());
		emin = std::min(emin, arm.energy_j());
		double q[6];
		arm.joint_state(q, nullptr);
		for (int i = 0; i < 6; i++) {
			const Joint &j = rx60().joints[static_cast<size_t>(arm.kinematics().joint_of(i))];
			over = std::max(over, std::max(q[i] - j.upper, j.lower - q[i]));
		}
	});
	print_message("falling under gravity for 4 s: energy %+.4f .. %+.4f J of the start, "
		      "worst limit overshoot %.4f rad\n", emin - e0, emax - e0, over);
	assert_true(emax - e0 < 0.05);
	assert_true(emin - e0 < -5); // it did fall
	assert_true(over < 0.03);
}

void test_follows_joint_trajectory(void **)
{
	// every joint along a smooth 3 s path (cosine blend) while J4 and J6 cross
	// +-pi (the hinge stops re-base on the way): PD + gravity compensation +
	// the path's velocity as feed-forward of the damping term
	Arm arm(rx60(), table());
	const double qa[6] = {0, 0.2, 0.3, 0, 0.4, 0}, qb[6] = {1.2, 0.9, 1.1, 4.2, -0.8, -4.0};
	arm.set_joint_state(qa, nullptr);
	const double T = 3.0;
	const Eigen::Vector3d g(0, 0, -9.81);
	double worst = 0, jump = 0, qprev[6];
	arm.joint_state(qprev, nullptr);
	run(arm, T + 0.5,
	    [&](const double *q, const double *qd, double *tau) {
		    const double t = std::min(arm.time_s(), T), sgm = 0.5 - 0.5 * std::cos(M_PI * t / T);
		    const double dsgm = t < T ? 0.5 * M_PI / T * std::sin(M_PI * t / T) : 0;
		    const Eigen::VectorXd gc = arm.kinematics().gravity_torques(q, g);
		    for (int i = 0; i < 6; i++) {
			    const double qr = qa[i] + (qb[i] - qa[i]) * sgm, vr = (qb[i] - qa[i]) * dsgm;
			    tau[i] = kKp[i] * (qr - q[i]) + kKd[i] * (vr - qd[i]) + gc[i];
			    worst = std::max(worst, std::abs(qr - q[i]));
		    }
	    },
	    [&] {
		    double q[6];
		    arm.joint_state(q, nullptr);
		    for (int i = 0; i < 6; i++) {
			    jump = std::max(jump, std::abs(q[i] - qprev[i]));
			    qprev[i] = q[i];
		    }
	    });
	double q[6];
	arm.joint_state(q, nullptr);
	print_message("trajectory: worst tracking error %.4f rad, largest change in one step %.2g rad, "
		      "final error %.2g rad\n", worst, jump, std::abs(q[3] - qb[3]));
	assert_true(worst < 0.05);
	assert_true(jump < 1e-3); // continuous angles: no 2 pi wraps
	for (int i = 0; i < 6; i++) { // a PD stops within friction / Kp of its target
		const Joint &j = rx60().joints[static_cast<size_t>(arm.kinematics().joint_of(i))];
		assert_true(std::abs(q[i] - qb[i]) < j.friction / kKp[i] + 1e-3);
	}
}

void test_joint_limits(void **)
{
	Arm arm(rx60(), table());
	const double zero[6] = {0, 0, 0, 0, 0, 0};
	Ctrl hold = pd_hold(arm, zero, true);
	// J2 driven hard forward, J4 driven round past +pi to its +270 deg stop
	run(arm, 3.0, [&](const double *q, const double *qd, double *tau) {
		hold(q, qd, tau);
		tau[1] = 120 + tau[1] - kKp[1] * (0 - q[1]);
		tau[3] = 5;
	});
	double q[6];
	arm.joint_state(q, nullptr);
	const Joint &j2 = rx60().joints[static_cast<size_t>(rx60().joint_index("joint2"))];
	const Joint &j4 = rx60().joints[static_cast<size_t>(rx60().joint_index("joint4"))];
	print_message("at the stops: q2 %.4f (upper %.4f), q4 %.4f (upper %.4f)\n", q[1], j2.upper, q[3], j4.upper);
	assert_true(q[1] < j2.upper + 0.02 && q[1] > j2.upper - 0.05);
	assert_true(q[3] < j4.upper + 0.02 && q[3] > j4.upper - 0.05);
	assert_true(q[3] > M_PI + 1);
}

void test_joint_friction(void **)
{
	for (int k = 0; k < 4; k++) {
		ArmConfig c;
		if (k >= 2)
			c.friction = ArmConfig::Friction::lcp;
		Arm arm(rx60(), table(), c);
		const double zero[6] = {0, 0, 0, 0, 0, 0};
		Ctrl hold = pd_hold(arm, zero, true);
		const double push = k % 2 == 0 ? 2.0 : 10.0; // J1 friction is 3 N m
		run(arm, 0.5, [&](const double *q, const double *qd, double *tau) {
			hold(q, qd, tau);
			tau[0] = push;
		});
		double q[6];
		arm.joint_state(q, nullptr);
		print_message("J1 pushed by %.0f N m against 3 N m friction for 0.5 s (%s): q1 = %.3g rad\n", push,
			      k >= 2 ? "lcp" : "stick-damper", q[0]);
		if (k == 2)
			assert_true(std::abs(q[0]) < 1e-6);
		else if (k == 0) // creeps at tau / stick_damping = 2e-4 rad/s
			assert_true(std::abs(q[0]) < 1.5e-4 && q[0] > 0);
		else // 7 N m net over J1's ~0.15 kg m^2 (less the damping): about 1.6 rad in 0.5 s
			assert_true(q[0] > 1.0 && q[0] < 2.5);
	}
}

void test_bad_input(void **)
{
	Arm arm(rx60(), table());
	const double q0[6] = {0.3, 0.6, 0.9, -0.5, 0.8, 0.2};
	arm.set_joint_state(q0, nullptr);
	double tau[6] = {1, 2, 3, 4, 5, NAN};
	assert_int_equal(arm.apply_torques(tau, 6), PRIMO_ENONFINITE);
	assert_int_equal(arm.counters().nonfinite_inputs, 1);
	tau[5] = INFINITY;
	assert_int_equal(arm.apply_torques(tau, 6), PRIMO_ENONFINITE);
	assert_int_equal(arm.apply_torques(tau, 5), PRIMO_EINVAL);
	assert_int_equal(arm.apply_torques(nullptr, 6), PRIMO_EINVAL);
	assert_int_equal(arm.step(0), PRIMO_ERANGE);
	assert_int_equal(arm.step(-1e-4), PRIMO_ERANGE);
	assert_int_equal(arm.step(NAN), PRIMO_ERANGE);
	assert_int_equal(arm.step(1.0), PRIMO_ERANGE);
	assert_int_equal(arm.counters().steps, 0);
	double bad[6] = {0, 0, NAN, 0, 0, 0};
	assert_int_equal(arm.set_joint_state(bad, nullptr), PRIMO_EINVAL);
	assert_int_equal(arm.set_joint_state(nullptr, nullptr), PRIMO_EINVAL);
	double q[6];
	arm.joint_state(q, nullptr);
	for (int i = 0; i < 6; i++)
		assert_true(std::abs(q[i] - q0[i]) < 1e-9);
	// the torques of the rejected call are zero: the arm only feels gravity
	// and friction, and the physics stays finite
	assert_int_equal(arm.step(arm.dt()), PRIMO_OK);
	const double huge[6] = {1e9, -1e9, 1e9, -1e9, 1e9, -1e9};
	assert_int_equal(arm.apply_torques(huge, 6), PRIMO_OK);
	assert_int_equal(arm.counters().torque_clamps, 6);
	for (int i = 0; i < 800; i++)
		assert_int_equal(arm.step(arm.dt()), PRIMO_OK);
	arm.joint_state(q, nullptr);
	for (double v : q)
		assert_true(std::isfinite(v));
	// a diverging state (here: joint rates no real arm reaches, 400 m/s at the
	// tool) is rolled back to the last good positions at rest; the arm answers on
	const double fast[6] = {0, 500, 0, 0, 0, 0};
	double before[6];
	arm.joint_state(before, nullptr);
	assert_int_equal(arm.set_joint_state(before, fast), PRIMO_OK);
	assert_int_equal(arm.step(arm.dt()), PRIMO_ENONFINITE);
	assert_int_equal(arm.counters().nonfinite_states, 1);
	double qd[6];
	arm.joint_state(q, qd);
	for (int i = 0; i < 6; i++)
		assert_true(std::abs(q[i] - before[i]) < 1e-9 && std::abs(qd[i]) < 1e-12);
	assert_int_equal(arm.step(arm.dt()), PRIMO_OK);
	// configuration errors
	ArmConfig c;
	c.tool_frame = "nowhere";
	bool thrown = false;
	try {
		Arm a(rx60(), table(), c);
	} catch (const ParseError &e) {
		thrown = std::string(e.what()).find("no link named 'nowhere'") != std::string::npos;
	}
	assert_true(thrown);
	c = ArmConfig();
	c.ft_joint = "joint3";
	thrown = false;
	try {
		Arm a(rx60(), table(), c);
	} catch (const ParseError &e) {
		thrown = std::string(e.what()).find("F/T joint 'joint3' must be a fixed joint") != std::string::npos;
	}
	assert_true(thrown);
	Scene heavy = table();
	heavy.gravity = {0, 0, -1e300};
	thrown = false;
	try {
		Arm a(rx60(), heavy);
	} catch (const ParseError &e) {
		thrown = std::string(e.what()).find("gravity must be finite and at most 100") != std::string::npos;
	}
	assert_true(thrown);
	Scene wide = table();
	wide.max_contacts = 100; // beyond the contact buffer
	thrown = false;
	try {
		Arm a(rx60(), wide);
	} catch (const ParseError &e) {
		thrown = std::string(e.what()).find("max_contacts must be 1..16") != std::string::npos;
	}
	assert_true(thrown);
	Scene flat = table();
	flat.boxes[0].size[2] = 0;
	thrown = false;
	try {
		Arm a(rx60(), flat);
	} catch (const ParseError &e) {
		thrown = std::string(e.what()).find("box 'top' has a non-positive size") != std::string::npos;
	}
	assert_true(thrown);
	// the arm keeps its own model: a temporary is fine
	{
		Arm t(parse_urdf_file(src_path("plant/robot/rx60.urdf")), table());
		assert_int_equal(t.step(t.dt()), PRIMO_OK);
		assert_true(std::isfinite(t.kinematics().fk(q0).translation().norm()));
	}
	bool out = false;
	try {
		(void)arm.link_pose(99);
	} catch (const std::out_of_range &) {
		out = true;
	}
	assert_true(out);
	c = ArmConfig();
	c.physics_hz = 0;
	thrown = false;
	try {
		Arm a(rx60(), table(), c);
	} catch (const ParseError &e) {
		thrown = std::string(e.what()).find("physics_hz") != std::string::npos;
	}
	assert_true(thrown);
}

/// Cartesian force control at the tool tip: gravity compensation plus
/// J^T [F + lateral spring; orientation spring], joint damping.
struct Pusher {
	const Arm &arm;
	Eigen::Vector3d p_des, force;
	Eigen::Matrix3d r_des;
	Eigen::Vector3d *commanded; ///< the force commanded at the tip, last call
	double kr = 50, dr = 1, dq = 0.5; ///< orientation spring, its damping, joint damping
	void operator()(const double *q, const double *qd, double *tau) const
	{
		const Eigen::Isometry3d base = arm.base_pose();
		const Eigen::Isometry3d t = base * arm.kinematics().fk(q);
		Eigen::MatrixXd jac = arm.kinematics().jacobian(q);
		jac.topRows(3) = base.linear() * jac.topRows(3);
		jac.bottomRows(3) = base.linear() * jac.bottomRows(3);
		const Eigen::Map<const Eigen::VectorXd> qdv(qd, 6);
		const Eigen::VectorXd v = jac * qdv;
		Eigen::VectorXd w(6);
		Eigen::Vector3d ep = p_des - t.translation();
		ep.z() = 0; // no spring along the pushing direction: the force alone
		w.head<3>() = force + 2000.0 * ep - 60.0 * v.head<3>();
		*commanded = w.head<3>();
		const Eigen::AngleAxisd aa(r_des * t.linear().transpose());
		w.tail<3>() = kr * aa.axis() * aa.angle() - dr * v.tail<3>();
		const Eigen::Vector3d g = base.linear().transpose() * Eigen::Vector3d(0, 0, -9.81);
		const Eigen::VectorXd t_out = arm.kinematics().gravity_torques(q, g) + jac.transpose() * w;
		for (int i = 0; i < 6; i++)
			tau[i] = t_out[i] - dq * qd[i];
	}
};

void test_contact_force_matches_push(void **)
{
	// No joint friction here: static friction in the joints would carry part
	// of the push (up to ~3 N m / 0.6 m = 5 N). Damping stays (zero at rest).
	ArmConfig cfg;
	cfg.friction_scale = 0;
	const int top = table().box_index("top");
	const double top_z = 0.10;
	for (double push : {5.0, 20.0, 50.0}) {
		Arm arm(rx60(), table(), cfg);
		double q[6] = {-0.2, 0.5, 1.2, 0, 1.44, 0};
		const Eigen::Vector3d p(0.45, -0.10, top_z + 0.003);
		assert_true(ik(arm, p, kToolDown, q));
		arm.set_joint_state(q, nullptr);
		Eigen::Vector3d cmd = Eigen::Vector3d::Zero();
		const Pusher pusher{arm, p, Eigen::Vector3d(0, 0, -push), kToolDown, &cmd};
		Eigen::Vector3d fsum = Eigen::Vector3d::Zero(), ftsum = Eigen::Vector3d::Zero();
		int n = 0;
		run(arm, 1.5, pusher, [&] {
			if (arm.time_s() < 1.4)
				return;
			fsum += arm.contact_force_on(top);
			double w[6];
			arm.ft_read(w);
			const Eigen::Isometry3d s = arm.link_pose(rx60().link_index("tool"));
			ftsum += s.linear() * Eigen::Vector3d(w[0], w[1], w[2]);
			n++;
		});
		const Eigen::Vector3d f = fsum / n;
		// the sensor feels the contact force and the tool's weight (0.5 kg)
		const Eigen::Vector3d ft = ftsum / n - Eigen::Vector3d(0, 0, -0.5 * 9.81);
		// The push is exactly `push` down; sideways the tip sticks by friction
		// where it landed and the lateral spring's pull (a few N) is what the
		// table must hold: the table gets the whole commanded force.
		const double tol = 0.01 * push; // 1 %
		print_message("push %5.1f N: commanded (%+.4f %+.4f %+.4f) N, force on the table (%+.4f %+.4f %+.4f) N, "
			      "F/T minus tool weight (%+.4f %+.4f %+.4f) N\n",
			      push, cmd.x(), cmd.y(), cmd.z(), f.x(), f.y(), f.z(), ft.x(), ft.y(), ft.z());
		assert_true(std::abs(cmd.z() + push) < 1e-3 * push); // at rest: the push alone
		assert_true((f - cmd).norm() < tol);
		assert_true((ft + cmd).norm() < tol); // the tool pushes the flange back up
		assert_true(std::hypot(f.x(), f.y()) < table().boxes[static_cast<size_t>(top)].contact.mu * push);
		assert_true(arm.distance_read() == 0.0); // pressed onto (into) the table
		assert_true(arm.counters().contacts > 0);
	}
	// without contact the table feels nothing
	Arm arm(rx60(), table(), cfg);
	run(arm, 0.01, nullptr);
	assert_true(arm.contact_force_on(top).norm() == 0);
	assert_true(arm.contact_force_on(99).norm() == 0);
}

void test_lower_physics_rates(void **)
{
	// 2 kHz and 1 kHz physics (2 and 1 steps per 1 kHz bus cycle... or fewer):
	// still stable, the push still lands exactly on the table
	for (double hz : {2000.0, 1000.0}) {
		ArmConfig cfg;
		cfg.physics_hz = hz;
		cfg.friction_scale = 0;
		Arm arm(rx60(), table(), cfg);
		double q[6] = {-0.2, 0.5, 1.2, 0, 1.44, 0};
		const Eigen::Vector3d p(0.45, -0.10, 0.103);
		assert_true(ik(arm, p, kToolDown, q));
		arm.set_joint_state(q, nullptr);
		Eigen::Vector3d cmd = Eigen::Vector3d::Zero();
		// the bench's explicit controller must be gentler at the longer step
		// (the wrist's ~2.5e-4 kg m^2 over 1 ms): the physics is implicit
		const Pusher pusher{arm, p, Eigen::Vector3d(0, 0, -20), kToolDown, &cmd, 10, 0.1, 0.05};
		double fmin = 1e9, fmax = -1e9;
		run(arm, 1.5, pusher, [&] {
			if (arm.time_s() > 1.4) {
				const double fz = arm.contact_force_on(table().box_index("top")).z();
				fmin = std::min(fmin, fz);
				fmax = std::max(fmax, fz);
			}
		});
		const Eigen::Vector3d f = arm.contact_force_on(table().box_index("top"));
		print_message("%.0f Hz physics, push 20 N: commanded (%+.4f %+.4f %+.4f) N, force on the table "
			      "(%+.4f %+.4f %+.4f) N, fz in [%.4f, %.4f] over the last 0.1 s\n",
			      hz, cmd.x(), cmd.y(), cmd.z(), f.x(), f.y(), f.z(), fmin, fmax);
		assert_true((f - cmd).norm() < 0.2);
		assert_int_equal(arm.counters().nonfinite_states, 0);
	}
}

void test_tool_pushes_workpiece(void **)
{
	// the tool tip (sphere centre at the block's mid-height) sweeps 6 cm in +y
	// through where the block stands: the sleeping block wakes and is pushed
	Arm arm(rx60(), table());
	const int block = table().box_index("block");
	run(arm, 0.05, nullptr); // let the block fall asleep
	const double y0 = 0.25 - 0.03 - 0.01 - 0.005, y1 = y0 + 0.06, z = 0.11;
	const int nw = 31;
	std::vector<std::array<double, 6>> way(nw);
	double q[6] = {0.4, 0.5, 1.2, 0, 1.44, 0};
	for (int k = 0; k < nw; k++) {
		const double y = y0 + (y1 - y0) * k / (nw - 1);
		assert_true(ik(arm, Eigen::Vector3d(0.45, y, z), kToolDown, q));
		std::copy(q, q + 6, way[static_cast<size_t>(k)].begin());
	}
	arm.set_joint_state(way[0].data(), nullptr);
	const double T = 1.0;
	const Eigen::Vector3d g(0, 0, -9.81);
	run(arm, T + 0.3, [&](const double *qq, const double *qd, double *tau) {
		const double u = std::min(arm.time_s() - 0.05, T) / T * (nw - 1);
		const int k = std::min(static_cast<int>(u), nw - 2);
		const double f = u - k;
		const Eigen::VectorXd gc = arm.kinematics().gravity_torques(qq, g);
		for (int i = 0; i < 6; i++) {
			const double qr = way[static_cast<size_t>(k)][static_cast<size_t>(i)] * (1 - f) +
				way[static_cast<size_t>(k + 1)][static_cast<size_t>(i)] * f;
			tau[i] = kKp[i] * (qr - qq[i]) - kKd[i] * qd[i] + gc[i];
		}
	});
	const Eigen::Isometry3d wp = arm.box_pose(block);
	print_message("block pushed: y %.4f -> %.4f m, z %.4f m\n", 0.25, wp.translation().y(), wp.translation().z());
	assert_true(wp.translation().y() > 0.25 + 0.02);
	assert_true(std::abs(wp.translation().z() - 0.12) < 0.01); // slid, not launched
}

void test_distance_sensor(void **)
{
	Arm arm(rx60(), table());
	const double top_z = 0.10;
	for (double h : {0.01, 0.05, 0.123, 0.3, 0.45}) {
		double q[6] = {-0.2, 0.5, 1.2, 0, 1.44, 0};
		assert_true(ik(arm, Eigen::Vector3d(0.45, -0.10, top_z + h), kToolDown, q));
		arm.set_joint_state(q, nullptr);
		assert_true(std::abs(arm.distance_read() - h) < 1e-9);
	}
	// over the workpiece (top face at 0.14): 40 mm less
	double q[6] = {0.5, 0.5, 1.2, 0, 1.44, 0};
	assert_true(ik(arm, Eigen::Vector3d(0.45, 0.25, top_z + 0.1), kToolDown, q));
	arm.set_joint_state(q, nullptr);
	assert_true(std::abs(arm.distance_read() - 0.06) < 1e-9);
	// beyond the range (0.5 m) and pointing up: the maximum
	double qm[6] = {-0.2, 0.3, 0.6, 0, 2.0, 0};
	assert_true(ik(arm, Eigen::Vector3d(0.30, -0.10, top_z + 0.55), kToolDown, qm));
	arm.set_joint_state(qm, nullptr);
	assert_true(arm.distance_read() == 0.5);
	const double zero[6] = {0, 0, 0, 0, 0, 0};
	arm.set_joint_state(zero, nullptr);
	assert_true(arm.distance_read() == 0.5);
	// a minimum range clamps
	ArmConfig c;
	c.distance.min_m = 0.02;
	Arm near(rx60(), table(), c);
	double qn[6] = {-0.2, 0.5, 1.2, 0, 1.44, 0};
	assert_true(ik(near, Eigen::Vector3d(0.45, -0.10, top_z + 0.01), kToolDown, qn));
	near.set_joint_state(qn, nullptr);
	assert_true(near.distance_read() == 0.02);
}

void test_tilted_ray_and_moved_base(void **)
{
	// the robot stands 5 cm up, shifted and turned; the table stays put
	Scene sc = table();
	sc.robot.xyz = {0.05, -0.02, 0.05};
	sc.robot.rpy = {0, 0, 0.3};
	Arm arm(rx60(), sc);
	const double top_z = 0.10;
	for (double tilt : {0.0, 0.3, 0.6}) {
		const Eigen::Matrix3d r = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix() * kToolDown;
		double q[6] = {-0.2, 0.5, 1.2, 0, 1.44, 0};
		const double h = 0.08;
		assert_true(ik(arm, Eigen::Vector3d(0.45, -0.10, top_z + h), r, q));
		arm.set_joint_state(q, nullptr);
		const Eigen::Isometry3d sim = arm.link_pose(rx60().link_index("tool_tcp"));
		assert_true((sim.translation() - Eigen::Vector3d(0.45, -0.10, top_z + h)).norm() < 1e-9);
		assert_true((sim.linear() - r).norm() < 1e-9);
		// a ray tilted by `tilt` from the vertical meets the plane after h / cos(tilt)
		assert_true(std::abs(arm.distance_read() - h / std::cos(tilt)) < 1e-9);
	}
	// and it holds still there, gravity compensated in the turned base frame
	double q[6];
	arm.joint_state(q, nullptr);
	run(arm, 1.0, pd_hold(arm, q, true));
	double q1[6];
	arm.joint_state(q1, nullptr);
	for (int i = 0; i < 6; i++)
		assert_true(std::abs(q1[i] - q[i]) < 1e-6);
}

void test_ft_bias_noise_seeded(void **)
{
	const double q0[6] = {0.3, 0.6, 0.9, -0.5, 0.8, 0.2};
	ArmConfig c;
	c.ft.bias = {1, -2, 3, 0.1, -0.2, 0.3};
	c.ft.noise_force_n = 0.5;
	c.ft.noise_torque_nm = 0.05;
	c.ft.seed = 42;
	Arm a(rx60(), table(), c), b(rx60(), table(), c);
	c.ft.seed = 43;
	Arm other(rx60(), table(), c);
	for (Arm *x : {&a, &b, &other}) {
		x->set_joint_state(q0, nullptr);
		run(*x, 0.5, pd_hold(*x, q0, true));
	}
	double sum[6] = {}, sq[6] = {};
	const int n = 4000;
	bool differs = false;
	for (int i = 0; i < n; i++) {
		double wa[6], wb[6], wo[6], wt[6];
		a.ft_read(wa);
		b.ft_read(wb);
		other.ft_read(wo);
		a.ft_true(wt);
		for (int k = 0; k < 6; k++) {
			assert_true(wa[k] == wb[k]); // same seed, same sequence
			differs = differs || wa[k] != wo[k];
			const double e = wa[k] - wt[k];
			sum[k] += e;
			sq[k] += e * e;
		}
	}
	assert_true(differs);
	for (int k = 0; k < 6; k++) {
		const double mean = sum[k] / n, sd = std::sqrt(sq[k] / n - mean * mean);
		const double want_sd = k < 3 ? 0.5 : 0.05;
		assert_true(std::abs(mean - c.ft.bias[static_cast<size_t>(k)]) < 4 * want_sd / std::sqrt(n));
		assert_true(std::abs(sd - want_sd) < 0.05 * want_sd);
	}
	// at rest, holding: the true reading is the tool's weight in the sensor frame
	double wt[6];
	a.ft_true(wt);
	const Eigen::Isometry3d s = a.link_pose(rx60().link_index("tool"));
	const Eigen::Vector3d fw = s.linear() * Eigen::Vector3d(wt[0], wt[1], wt[2]);
	assert_true((fw - Eigen::Vector3d(0, 0, -0.5 * 9.81)).norm() < 1e-3);
	// torque of the weight about the sensor origin (com 50 mm along the tool axis)
	const Eigen::Vector3d tw = s.linear() * Eigen::Vector3d(wt[3], wt[4], wt[5]);
	const Eigen::Vector3d expect = (s.linear() * Eigen::Vector3d(0, 0, 0.05)).cross(Eigen::Vector3d(0, 0, -0.5 * 9.81));
	assert_true((tw - expect).norm() < 1e-3);
}

void test_deterministic_and_workpiece_rests(void **)
{
	const double q0[6] = {0.3, 0.6, 0.9, -0.5, 0.8, 0.2};
	Arm a(rx60(), table()), b(rx60(), table());
	for (Arm *x : {&a, &b}) {
		x->set_joint_state(q0, nullptr);
		run(*x, 1.0, pd_hold(*x, q0, false));
	}
	double qa[6], qb[6], da[6], db[6];
	a.joint_state(qa, da);
	b.joint_state(qb, db);
	for (int i = 0; i < 6; i++)
		assert_true(qa[i] == qb[i] && da[i] == db[i]);
	const Eigen::Isometry3d wp = a.box_pose(table().box_index("block"));
	print_message("workpiece after 1 s: z %.6f m (placed at 0.12), drift (%.2g, %.2g)\n",
		      wp.translation().z(), wp.translation().x() - 0.45, wp.translation().y() - 0.25);
	assert_true(std::abs(wp.translation().z() - 0.12) < 1e-4);
	assert_true(std::abs(wp.translation().x() - 0.45) < 1e-6 && std::abs(wp.translation().y() - 0.25) < 1e-6);
}

void test_kinematic_box(void **)
{
	// a kinematic box moved with set_kinematic_motion: ODE carries a free box
	// resting on it along (its velocity enters the contacts), gravity and the
	// load do not move it, it stays where it is put; bad calls are refused
	const Scene s = parse_scene_string("table floor size 2 2 0.1 pos 0 0 -0.05\n"
					   "workpiece belt size 1 0.4 0.05 pos 1.5 0 0.3 kinematic mu 0.8\n"
					   "workpiece load size 0.1 0.1 0.1 pos 1.5 0 0.375 mass 2 mu 0.8 damping 2000\n",
					   "k.scene");
	Arm arm(rx60(), s);
	const int belt = s.box_index("belt"), load = s.box_index("load"), floor = s.box_index("floor");
	const double zero[6] = {0, 0, 0, 0, 0, 0};
	arm.set_joint_state(zero, nullptr);
	Eigen::Vector3d p(1.5, 0, 0.3);
	const Eigen::Vector3d v(0.1, 0, 0);
	for (int i = 0; i < 8000; i++) {
		assert_int_equal(arm.set_kinematic_motion(belt, p, v), PRIMO_OK);
		arm.apply_torques(zero, 6);
		assert_int_equal(arm.step(arm.dt()), PRIMO_OK);
		p += v * arm.dt();
	}
	const Eigen::Vector3d pb = arm.box_pose(belt).translation(), pl = arm.box_pose(load).translation();
	print_message("kinematic belt at 0.1 m/s for 1 s: belt x %.6f (put at %.6f), z %.6f; the load on it x %.4f, z %.4f\n",
		      pb.x(), p.x(), pb.z(), pl.x(), pl.z());
	assert_true(std::fabs(pb.x() - p.x()) < 1e-12 && std::fabs(pb.z() - 0.3) < 1e-12);  // no sag under the load
	assert_true(std::fabs(pl.x() - (1.5 + 0.1 * 1.0)) < 2e-3);  // carried along
	assert_true(std::fabs(pl.z() - 0.375) < 1e-3);
	assert_false(arm.touched(belt));  // the arm never touched it
	assert_int_equal(arm.set_kinematic_motion(floor, p, v), PRIMO_EINVAL);
	assert_int_equal(arm.set_kinematic_motion(load, p, v), PRIMO_EINVAL);
	assert_int_equal(arm.set_kinematic_motion(99, p, v), PRIMO_EINVAL);
	assert_int_equal(arm.set_kinematic_motion(belt, Eigen::Vector3d(NAN, 0, 0), v), PRIMO_ENONFINITE);
	assert_true(arm.box_pose(belt).translation().isApprox(pb));
}

} // namespace

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_builds_at_zero),
		cmocka_unit_test(test_set_state_round_trip),
		cmocka_unit_test(test_irregular_chain),
		cmocka_unit_test(test_gravity_hold_10s),
		cmocka_unit_test(test_passive_energy_never_grows),
		cmocka_unit_test(test_follows_joint_trajectory),
		cmocka_unit_test(test_joint_limits),
		cmocka_unit_test(test_joint_friction),
		cmocka_unit_test(test_bad_input),
		cmocka_unit_test(test_contact_force_matches_push),
		cmocka_unit_test(test_lower_physics_rates),
		cmocka_unit_test(test_tool_pushes_workpiece),
		cmocka_unit_test(test_distance_sensor),
		cmocka_unit_test(test_tilted_ray_and_moved_base),
		cmocka_unit_test(test_ft_bias_noise_seeded),
		cmocka_unit_test(test_deterministic_and_workpiece_rests),
		cmocka_unit_test(test_kinematic_box),
	};
	return cmocka_run_group_tests(tests, nullptr, nullptr);
}
