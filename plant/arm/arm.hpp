// primo::arm — the arm, its world and its sensors in ODE.
//
//   Model m = parse_urdf_file("plant/robot/rx60.urdf");
//   Scene s = parse_scene_file("plant/scene/table.scene");
//   Arm arm(m, s);                       // bodies at q = 0
//   arm.set_joint_state(q0, nullptr);    // optional: start elsewhere
//   for (;;) {                           // at the physics rate (8 kHz default)
//       arm.apply_torques(tau, 6);       // joint torques, N m, held until changed
//       arm.step(arm.dt());              // one physics step
//       arm.joint_state(q, qd);          // rad, rad/s (continuous, unwrapped)
//   }
//   arm.ft_read(w);                      // F/T at the flange, sensor frame
//   double d = arm.distance_read();      // ray along the tool axis
//
// One ODE body per link with mass (its frame at the centre of mass), hinge
// joints with the URDF limits as ODE stops (re-based so ranges wider than
// +-pi, such as J4/J6's +-270 deg, work), Coulomb friction and viscous damping
// (see ArmConfig::Friction; implicit where it matters, so they never inject
// energy), the root link fixed to the world, fixed joints
// between bodies. Arm self-collision is not modelled: only links with
// <collision> elements (the tool tip) touch the scene's boxes.
//
// No allocation in apply_torques/step/joint_state/ft_read/distance_read after
// construction (fixed contact and feedback buffers). Not thread-safe: build
// and step an Arm in one thread. The Arm keeps its own copy of the model and
// scene.
#pragma once

#include "arm/kinematics.hpp"
#include "arm/model.hpp"
#include "arm/scene.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string>

namespace primo::arm {

constexpr int kMaxJoints = 8;

/// F/T sensor: reading = true wrench (the wrench the tool applies to the
/// flange, at the sensor origin, in the sensor frame: Fx Fy Fz N, Tx Ty Tz N m)
/// + bias + Gaussian noise (per-axis standard deviations), seeded.
struct FtConfig {
	std::array<double, 6> bias{0, 0, 0, 0, 0, 0};
	double noise_force_n = 0;
	double noise_torque_nm = 0;
	uint64_t seed = 1;
};

/// Distance sensor: a ray from the tool frame's origin along its +z axis.
/// Reading = distance to the nearest scene box, clamped to [min_m, max_m];
/// max_m when nothing is within range. Optional Gaussian noise, seeded.
struct DistanceConfig {
	double min_m = 0.0;
	double max_m = 0.5;
	double noise_m = 0;
	uint64_t seed = 2;
};

struct ArmConfig {
	std::string tool_frame = "tool_tcp";  ///< tip link of the chain (tool frame)
	std::string ft_joint = "tool_joint";  ///< fixed joint measured by the F/T sensor
	double physics_hz = 8000;             ///< dt() = 1 / physics_hz
	bool quickstep = false;               ///< dWorldQuickStep (iterative) instead of dWorldStep
	int quickstep_iterations = 30;
	double friction_scale = 1;            ///< scales every joint's URDF friction
	double damping_scale = 1;             ///< scales every joint's URDF damping
	/// Joint friction model. stick_damper (default): a joint that sticks is
	/// held by a stiff implicit damper (stick_damping_nms, an unbounded ODE
	/// row: a torque below the friction creeps at tau / stick_damping_nms);
	/// it slides once that damper would need more than the friction, then
	/// feels -friction sign(qd) until its velocity reverses or falls below
	/// friction / stick_damping_nms; viscous damping is an implicit damper
	/// row. lcp: an ODE velocity motor with fmax = friction + damping |qd|
	/// (exact stiction, a bounded LCP row per joint: about twice the step cost).
	enum class Friction { stick_damper, lcp } friction = Friction::stick_damper;
	double stick_damping_nms = 1e4;
	double stop_erp = 0.2, stop_cfm = 1e-8; ///< joint-limit softness
	/// Links joined by fixed joints share one ODE body (composite mass and
	/// inertia): 6 constraint rows fewer per fixed joint in every step. The
	/// F/T joint too when no moving joint lies beyond it (the tool's wrench
	/// then comes from its Newton-Euler equations over the step); false: an
	/// ODE fixed joint per fixed joint (the F/T from its joint feedback).
	bool merge_fixed_joints = true;
	FtConfig ft;
	DistanceConfig distance;
};

struct ArmCounters {
	uint64_t steps = 0;
	uint64_t nonfinite_inputs = 0;  ///< apply_torques calls rejected (NaN, inf)
	uint64_t nonfinite_states = 0;  ///< steps whose result was not finite or diverged (rolled back)
	uint64_t torque_clamps = 0;     ///< torques beyond the URDF effort, clamped
	uint64_t contacts = 0;          ///< contact points created, all steps
};

class Arm {
public:
	/// Throws ParseError if the scene's gravity exceeds 100 m/s^2, the model is not a serial chain of revolute /
	/// continuous / fixed joints from the root to cfg.tool_frame with at most
	/// kMaxJoints actuated joints, if cfg.ft_joint is not a fixed joint between
	/// two links with mass on that chain, or cfg is out of range.
	Arm(const Model &m, const Scene &s, const ArmConfig &cfg = ArmConfig());
	~Arm();
	Arm(const Arm &) = delete;
	Arm &operator=(const Arm &) = delete;

	int dof() const;
	double dt() const;
	double time_s() const;               ///< simulated time: sum of step dt
	const Kinematics &kinematics() const; ///< root -> tool frame, base frame = root link
	const ArmConfig &config() const;
	const ArmCounters &counters() const;

	/// Joint torques tau[n] (N m), n == dof(), applied at every step until the
	/// next call; each clamped to +-effort. Non-finite values: all torques
	/// become 0 and PRIMO_ENONFINITE is returned; n != dof(): PRIMO_EINVAL.
	int apply_torques(const double *tau, int n);
	/// Advance by dt s (0 < dt <= 0.01, else PRIMO_ERANGE): contacts, torques,
	/// friction, one ODE step. If the new state is not finite or diverges
	/// (a body faster than 100 m/s or 1000 rad/s, or 1 km away) the step is
	/// rolled back (positions before the step, velocities and torques zeroed)
	/// and PRIMO_ENONFINITE is returned: the arm keeps answering.
	int step(double dt);
	/// q, qd (rad, rad/s) of the dof() actuated joints; either may be null.
	void joint_state(double *q, double *qd) const;
	/// Place the arm at q with joint rates qd (null: 0). PRIMO_EINVAL on
	/// non-finite input; q outside the limits is allowed (the stops push back).
	int set_joint_state(const double *q, const double *qd);

	/// F/T reading (see FtConfig) from the last step; zeros before the first.
	void ft_read(double w[6]);
	/// The same without bias and noise.
	void ft_true(double w[6]) const;
	/// Distance sensor reading (see DistanceConfig) at the current state.
	double distance_read();
	/// Exact distance (no noise; max_m if nothing within range).
	double distance_true() const;

	/// Total contact force (N, world frame) the arm's geometry exerted on
	/// scene box k during the last step (0 if untouched).
	Eigen::Vector3d contact_force_on(int box) const;
	/// True when the arm's geometry touched scene box k in the last step.
	bool touched(int box) const;
	/// A kinematic workpiece k (scene `workpiece .. kinematic`) is at pos
	/// (world, m) at the start of the next step and moves at vel (m/s) during
	/// it (ODE moves it, contacts do not). PRIMO_EINVAL for another box,
	/// PRIMO_ENONFINITE for non-finite input (nothing changes).
	int set_kinematic_motion(int box, const Eigen::Vector3d &pos, const Eigen::Vector3d &vel);
	/// Pose of scene box k in the world.
	Eigen::Isometry3d box_pose(int box) const;
	/// World pose of a link by model index (from the simulation, not FK);
	/// std::out_of_range for a bad index (box_pose likewise).
	Eigen::Isometry3d link_pose(int link) const;
	/// Pose of the robot's root link in the world.
	Eigen::Isometry3d base_pose() const;
	/// Kinetic + potential energy of the arm's bodies (J), potential = 0 at z = 0.
	double energy_j() const;

	struct Impl;

private:
	std::unique_ptr<Impl> p_;
};

} // namespace primo::arm
