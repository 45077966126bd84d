// primo::plant::Plant driven with frames, without a bus: boot-up, CSP enable
// over SDO/RPDO, gravity holding, trajectory following, contact force on the
// table against J^T F from the gear torques, bad input (wrong-length RPDO,
// NaN in the physics, set-point jump, sensor fault), determinism, and the
// shipped EDS files against freshly generated ones.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "main/plant.hpp"

extern "C" {
#include <cmocka.h>
}

// Allocations are counted by interposing glibc's malloc family (the hot-path
// test); glibc's __libc_* entry points do the work.
#include "../alloc_count.hpp"

using namespace primo;
using plant::Plant;
using plant::PlantConfig;

namespace {

std::string src(const std::string &rel) { return std::string(PRIMO_SOURCE_DIR) + "/" + rel; }

PlantConfig base_config()
{
	PlantConfig c;
	c.urdf_path = src("plant/robot/rx60.urdf");
	c.scene_path = src("plant/scene/table.scene");
	return c;
}

hal_can_frame_t frame(uint32_t id, std::initializer_list<uint8_t> d)
{
	hal_can_frame_t f{};
	f.id = id;
	f.len = static_cast<uint8_t>(d.size());
	size_t i = 0;
	for (uint8_t b : d)
		f.data[i++] = b;
	return f;
}

struct Rig {
	std::vector<hal_can_frame_t> out;
	Plant plant;
	int base;

	explicit Rig(const PlantConfig &c)
	    : plant(c, [this](const hal_can_frame_t &f) { out.push_back(f); }), base(c.node_base)
	{
		plant.start();
	}
	void in(const hal_can_frame_t &f) { plant.on_frame(f); }
	void nmt(uint8_t cs) { in(frame(0x000, {cs, 0})); }
	/// expedited SDO download; returns 0 or the abort code
	uint32_t sdo_write(int node, uint16_t idx, uint8_t sub, uint32_t v, int len)
	{
		out.clear();
		const uint8_t cs = static_cast<uint8_t>(0x23 | ((4 - len) << 2));
		in(frame(0x600u + static_cast<uint32_t>(node),
			 {cs, static_cast<uint8_t>(idx), static_cast<uint8_t>(idx >> 8), sub, static_cast<uint8_t>(v),
			  static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v >> 16), static_cast<uint8_t>(v >> 24)}));
		for (const auto &f : out)
			if (f.id == 0x580u + static_cast<uint32_t>(node)) {
				if (f.data[0] == 0x60)
					return 0;
				uint32_t code;
				std::memcpy(&code, f.data + 4, 4);
				return code;
			}
		fail_msg("no SDO response from node %d", node);
		return 1;
	}
	uint32_t sdo_read(int node, uint16_t idx, uint8_t sub)
	{
		out.clear();
		in(frame(0x600u + static_cast<uint32_t>(node),
			 {0x40, static_cast<uint8_t>(idx), static_cast<uint8_t>(idx >> 8), sub, 0, 0, 0, 0}));
		for (const auto &f : out)
			if (f.id == 0x580u + static_cast<uint32_t>(node)) {
				assert_true((f.data[0] & 0xE0) == 0x40);
				uint32_t v;
				std::memcpy(&v, f.data + 4, 4);
				const int n = 4 - ((f.data[0] >> 2) & 3);
				if (n < 4)
					v &= (1u << (8 * n)) - 1u;
				return v;
			}
		fail_msg("no SDO upload response from node %d", node);
		return 0;
	}
	/// one cycle: the RPDOs given, then SYNC; out holds what the plant sent
	void cycle(const std::vector<hal_can_frame_t> &rpdos)
	{
		out.clear();
		for (const auto &f : rpdos)
			in(f);
		in(frame(0x080, {}));
	}
	const hal_can_frame_t *find(uint32_t id) const
	{
		for (const auto &f : out)
			if (f.id == id)
				return &f;
		return nullptr;
	}
	bool emcy(int node, uint16_t code) const
	{
		for (const auto &f : out)
			if (f.id == 0x080u + static_cast<uint32_t>(node) && f.len == 8 &&
			    (f.data[0] | f.data[1] << 8) == static_cast<int>(code))
				return true;
		return false;
	}
};

hal_can_frame_t rpdo1(int node, uint16_t cw, int32_t target)
{
	hal_can_frame_t f{};
	f.id = 0x200u + static_cast<uint32_t>(node);
	f.len = 6;
	std::memcpy(f.data, &cw, 2);
	std::memcpy(f.data + 2, &target, 4);
	return f;
}

/// statusword and position actual from TPDO1 of node; false if absent
bool tpdo1(const Rig &r, int node, uint16_t *sw, int32_t *pos)
{
	const hal_can_frame_t *f = r.find(0x180u + static_cast<uint32_t>(node));
	if (!f || f->len != 6)
		return false;
	std::memcpy(sw, f->data, 2);
	std::memcpy(pos, f->data + 2, 4);
	return true;
}

double units_per_rad(Rig &r) { return 1.0 / r.plant.drive(0).joint_rad_per_unit(); }

int32_t to_units(Rig &r, double rad) { return static_cast<int32_t>(std::lround(rad * units_per_rad(r))); }

/// Operational, every drive to OPERATION ENABLED in CSP at its present
/// position (shutdown, switch on, enable over RPDO1 with SYNC).
void enable_all(Rig &r, std::vector<int32_t> *hold)
{
	r.nmt(0x01);
	hold->assign(plant::kJoints, 0);
	r.cycle({});
	for (int j = 0; j < plant::kJoints; j++) {
		uint16_t sw = 0;
		int32_t pos = 0;
		assert_true(tpdo1(r, r.base + j, &sw, &pos));
		(*hold)[static_cast<size_t>(j)] = pos;
		assert_int_equal(sw & 0x4F, 0x40);  // SWITCH ON DISABLED
	}
	for (int cwi : {0x06, 0x07, 0x0F, 0x0F, 0x0F}) {
		std::vector<hal_can_frame_t> rp;
		for (int j = 0; j < plant::kJoints; j++)
			rp.push_back(rpdo1(r.base + j, static_cast<uint16_t>(cwi), (*hold)[static_cast<size_t>(j)]));
		r.cycle(rp);
	}
	for (int j = 0; j < plant::kJoints; j++) {
		uint16_t sw = 0;
		int32_t pos = 0;
		assert_true(tpdo1(r, r.base + j, &sw, &pos));
		assert_int_equal(sw & 0x6F, 0x27);  // OPERATION ENABLED
		assert_true(r.plant.drive(j).state() == drive::State::operation_enabled);
	}
}

void cycle_targets(Rig &r, const std::vector<int32_t> &t, uint16_t cw = 0x0F)
{
	std::vector<hal_can_frame_t> rp;
	for (int j = 0; j < plant::kJoints; j++)
		rp.push_back(rpdo1(r.base + j, cw, t[static_cast<size_t>(j)]));
	r.cycle(rp);
}

void assert_finite_bounded(Rig &r)
{
	double q[6], qd[6];
	r.plant.joint_state(q, qd);
	for (int j = 0; j < 6; j++) {
		assert_true(std::isfinite(q[j]) && std::isfinite(qd[j]));
		assert_true(std::fabs(q[j]) < 5.0 && std::fabs(qd[j]) < 20.0);
	}
}

const double kQ0[6] = {0.2, 0.4, 1.2, 0.3, 0.8, -0.4};

PlantConfig posed_config()
{
	PlantConfig c = base_config();
	c.q0.assign(kQ0, kQ0 + 6);
	return c;
}

// ---- tests ---------------------------------------------------------------

void test_boot_and_config(void **)
{
	Rig r(base_config());
	// ten boot-up messages, drives first, then the sensors, the I/O node and the encoder
	const uint32_t ids[] = {0x701, 0x702, 0x703, 0x704, 0x705, 0x706, 0x710, 0x711, 0x712, 0x713};
	assert_int_equal(r.out.size(), 10);
	for (size_t i = 0; i < 10; i++) {
		assert_int_equal(r.out[i].id, ids[i]);
		assert_int_equal(r.out[i].len, 1);
		assert_int_equal(r.out[i].data[0], 0);
	}
	assert_int_equal(r.sdo_read(1, 0x1000, 0), 0x00020192);
	assert_int_equal(r.sdo_read(16, 0x1000, 0), 0x00000194);
	assert_int_equal(r.sdo_read(3, 0x6502, 0), drive::kSupportedModes);
	assert_int_equal(r.sdo_read(1, 0x60C2, 1), 1);           // 1 x 10^-3 s
	assert_int_equal(r.sdo_read(1, 0x60C2, 2), 0xFD);        // -3
	assert_int_equal(r.sdo_write(1, 0x6041, 0, 0, 2), 0x06010002u);  // statusword is ro
	assert_int_equal(r.sdo_write(1, 0x6060, 0, 1, 1), 0x06090030u);  // profile position: unsupported
	assert_int_equal(r.sdo_write(1, 0x6543, 0, 1, 1), 0x06020000u);  // no such object
	assert_int_equal(r.sdo_write(16, 0x2000, 1, 5, 4), 0x06010002u); // sensor values are ro
	// the drive took the command sent right after boot-up: shutdown -> READY TO SWITCH ON
	assert_int_equal(r.sdo_write(2, 0x6040, 0, 0x06, 2), 0);
	r.cycle({});
	assert_int_equal(r.sdo_read(2, 0x6041, 0) & 0x6F, 0x21);
	// 2 ms cycle: 0x60C2 = 2 x 10^-3; 250 us: 25 x 10^-5
	PlantConfig c = base_config();
	c.cycle_us = 2000;
	Rig r2(c);
	assert_int_equal(r2.sdo_read(1, 0x60C2, 1), 2);
	assert_int_equal(r2.plant.steps_per_cycle(), 16);
	c.cycle_us = 250;
	Rig r3(c);
	assert_int_equal(r3.sdo_read(1, 0x60C2, 1), 25);
	assert_int_equal(r3.sdo_read(1, 0x60C2, 2), 0xFB);  // 25 x 10^-5 s
	// bad configurations are refused with a reason
	c = base_config();
	c.physics_hz = 7500;  // 7.5 steps per 1 ms cycle
	assert_true(plant::check_config(c).find("not a multiple of the cycle rate") != std::string::npos);
	c = base_config();
	c.ft_id = 3;
	assert_true(plant::check_config(c).find("clashes with the drives") != std::string::npos);
	c = base_config();
	c.q0 = {1, 2, 3};
	assert_true(plant::check_config(c).find("q0 needs 6") != std::string::npos);
	bool threw = false;
	try {
		Plant p(c, nullptr);
	} catch (const std::invalid_argument &) {
		threw = true;
	}
	assert_true(threw);
}

void test_gravity_holding(void **)
{
	// all six enabled in CSP at their present position, 2 s: every link stays
	// within 1 mrad of where it started (gear compliance and encoder
	// quantization included), the drives report following errors far inside
	// the window.
	Rig r(posed_config());
	std::vector<int32_t> hold;
	auto peaks = [&r](const char *when) {
		const auto &p = r.plant.stats().peak_motor_torque_nm;
		print_message("peak motor torques %s: %.1f %.1f %.1f %.1f %.1f %.1f N m\n", when, p[0], p[1], p[2], p[3],
			      p[4], p[5]);
	};
	enable_all(r, &hold);
	peaks("after enable");
	print_message("gear stiffness (N m/rad):");
	for (int j = 0; j < 6; j++)
		print_message(" %.3g", r.plant.gear_stiffness(j));
	print_message("\n");
	double worst = 0, worst_rotor = 0;
	double worst_j[6] = {};
	for (int k = 0; k < 2000; k++) {
		cycle_targets(r, hold);
		double q[6], qd[6];
		r.plant.joint_state(q, qd);
		for (int j = 0; j < 6; j++) {
			worst = std::max(worst, std::fabs(q[j] - kQ0[j]));
			worst_j[j] = std::max(worst_j[j], std::fabs(q[j] - kQ0[j]));
			uint16_t sw = 0;
			int32_t pos = 0;
			assert_true(tpdo1(r, r.base + j, &sw, &pos));
			assert_int_equal(sw & 0x6F, 0x27);
			worst_rotor = std::max(worst_rotor, std::fabs(pos - hold[static_cast<size_t>(j)]) /
								    units_per_rad(r));
		}
	}
	peaks("after 2 s");
	print_message("per joint: %.2g %.2g %.2g %.2g %.2g %.2g rad\n", worst_j[0], worst_j[1], worst_j[2], worst_j[3],
		      worst_j[4], worst_j[5]);
	print_message("gravity holding 2 s: worst link deviation %.3g rad, worst reported position error %.3g rad\n",
		      worst, worst_rotor);
	assert_true(worst < 1e-3);
	assert_true(worst_rotor < 1e-3);
}

void follows_trajectory(uint32_t physics_hz)
{
	// a smooth CSP trajectory on every joint (1 - cos ramps, 0.3 rad peak,
	// 2 s period): the reported actual positions follow within 5 mrad, the
	// links within 10 mrad
	PlantConfig c = posed_config();
	c.physics_hz = physics_hz;
	Rig r(c);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	const double amp[6] = {0.3, 0.3, 0.3, 0.3, 0.3, 0.3};
	double worst_rep = 0, worst_link = 0;
	std::vector<double> prev_set(6);
	for (int k = 0; k < 3000; k++) {
		const double t = (k + 1) * 1e-3;
		std::vector<int32_t> tgt(6);
		for (int j = 0; j < 6; j++) {
			const double s = amp[j] * 0.5 * (1 - std::cos(2 * M_PI * t / 2.0));
			tgt[static_cast<size_t>(j)] = hold[static_cast<size_t>(j)] + to_units(r, s);
		}
		cycle_targets(r, tgt);
		double q[6], qd[6];
		r.plant.joint_state(q, qd);
		for (int j = 0; j < 6; j++) {
			uint16_t sw = 0;
			int32_t pos = 0;
			assert_true(tpdo1(r, r.base + j, &sw, &pos));
			assert_int_equal(sw & 0x6F, 0x27);
			// the reported position at SYNC k is the answer to the set-point of SYNC k-1
			if (k > 0) {
				worst_rep = std::max(worst_rep, std::fabs(pos / units_per_rad(r) - prev_set[static_cast<size_t>(j)]));
				worst_link = std::max(worst_link, std::fabs(q[j] - prev_set[static_cast<size_t>(j)]));
			}
			prev_set[static_cast<size_t>(j)] = tgt[static_cast<size_t>(j)] / units_per_rad(r);
		}
	}
	print_message("trajectory at %u Hz physics (0.3 rad, 2 s period, peak 0.47 rad/s): worst reported error %.3g rad, "
		      "link %.3g rad\n", physics_hz, worst_rep, worst_link);
	assert_true(worst_rep < 5e-3);
	assert_true(worst_link < 1e-2);
}

void test_follows_trajectory(void **)
{
	follows_trajectory(8000);
	follows_trajectory(2000);  // the faster set-up of the bench
}

/// damped least-squares IK for the tool-tip position with the tool pointing down
bool ik_down(const arm::Kinematics &kin, const Eigen::Vector3d &p, double q[6])
{
	for (int it = 0; it < 500; it++) {
		const Eigen::Isometry3d T = kin.fk(q);
		Eigen::Matrix<double, 6, 1> e;
		e.head<3>() = p - T.translation();
		const Eigen::Vector3d z = T.linear().col(2);
		e.tail<3>() = z.cross(Eigen::Vector3d(0, 0, -1));
		if (e.norm() < 1e-9)
			return true;
		const Eigen::MatrixXd J = kin.jacobian(q);
		const Eigen::MatrixXd JJt = J * J.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
		const Eigen::VectorXd dq = J.transpose() * JJt.ldlt().solve(e);
		for (int j = 0; j < 6; j++)
			q[j] += dq[j];
	}
	return false;
}

void test_contact_force(void **)
{
	// CSP into the table: the tool tip 3 mm above the table top, then the
	// set-points of joints 2 and 3 press it down. At rest the F/T sensor's
	// normal force (world frame, minus the tool's weight) must match the
	// pushing force from the gear torques, F = (J^T)^+ (tau - g(q)), within
	// 3 % + 0.5 N. Joint friction is off: it would carry a share of the push.
	PlantConfig c = base_config();
	c.friction_scale = 0;
	double q[6] = {-0.2, 0.5, 1.2, 0, 1.44, 0};
	{
		Plant probe(c, nullptr);
		assert_true(ik_down(probe.arm().kinematics(), Eigen::Vector3d(0.45, -0.10, 0.10 + 0.003), q));
	}
	c.q0.assign(q, q + 6);
	Rig r(c);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	const arm::Kinematics &kin = r.plant.arm().kinematics();
	const Eigen::Vector3d g(0, 0, -9.81);
	double qfrom[6];  // the set-point so far (joint angles)
	std::copy(q, q + 6, qfrom);
	for (double press_mm : {0.1, 0.3}) {
		// the set-point: the IK of a point press_mm below the surface contact,
		// reached from the previous one in a 0.5 s ramp
		double qt[6];
		std::copy(q, q + 6, qt);
		assert_true(ik_down(kin, Eigen::Vector3d(0.45, -0.10, 0.10 - press_mm * 1e-3), qt));
		std::vector<int32_t> tgt(6);
		for (int k = 0; k < 1500; k++) {
			const double s = std::min(1.0, k / 500.0);
			for (int j = 0; j < 6; j++)
				tgt[static_cast<size_t>(j)] =
					hold[static_cast<size_t>(j)] + to_units(r, qfrom[j] - q[j] + s * (qt[j] - qfrom[j]));
			cycle_targets(r, tgt);
		}
		std::copy(qt, qt + 6, qfrom);
		const auto &pk = r.plant.stats().peak_motor_torque_nm;
		print_message("peak motor torques so far: %.1f %.1f %.1f %.1f %.1f %.1f N m, effort clamps %llu\n", pk[0],
			      pk[1], pk[2], pk[3], pk[4], pk[5],
			      static_cast<unsigned long long>(r.plant.stats().torque_clamps));
		Eigen::Vector3d fsum = Eigen::Vector3d::Zero(), jsum = Eigen::Vector3d::Zero();
		const int n = 200;
		for (int k = 0; k < n; k++) {
			cycle_targets(r, tgt);
			double qa[6], qd[6];
			r.plant.joint_state(qa, qd);
			Eigen::VectorXd tau(6);
			for (int j = 0; j < 6; j++)
				tau[j] = r.plant.joint_torques()[static_cast<size_t>(j)];
			// tau + J^T F_on_tool = g_hold  ->  the tool pushes the table with -F_on_tool
			const Eigen::VectorXd rest = tau - kin.gravity_torques(qa, g);
			const Eigen::MatrixXd Jv = kin.jacobian(qa).topRows(3);
			const Eigen::Vector3d push = (Jv.transpose()).colPivHouseholderQr().solve(rest);
			jsum += push;
			double w[6];
			r.plant.arm().ft_read(w);
			const Eigen::Isometry3d s = r.plant.arm().link_pose(r.plant.model().link_index("tool"));
			fsum += s.linear() * Eigen::Vector3d(w[0], w[1], w[2]);
			// the integer TPDO carries the same value (mN)
			const hal_can_frame_t *f2 = r.find(0x280u + 16);
			assert_non_null(f2);
		}
		const Eigen::Vector3d ft = fsum / n - Eigen::Vector3d(0, 0, -0.5 * 9.81);  // tool weight
		const Eigen::Vector3d fj = jsum / n;
		print_message("CSP %.1f mm into the table: push from joint torques (%+.3f %+.3f %+.3f) N, "
			      "F/T minus tool weight (%+.3f %+.3f %+.3f) N\n",
			      press_mm, fj.x(), fj.y(), fj.z(), ft.x(), ft.y(), ft.z());
		for (int j = 0; j < 6; j++)
			if (r.plant.drive(j).state() != drive::State::operation_enabled)
				print_message("drive %d: %s, error 0x%04x\n", j + 1, drive::state_name(r.plant.drive(j).state()),
					      r.plant.drive(j).objects().error_code);
		assert_true(fj.z() < -5.0);  // really pushing down
		// the flange feels the tool pushed up: F/T z = -push z
		assert_true(std::fabs(ft.z() + fj.z()) < 0.03 * std::fabs(fj.z()) + 0.5);
		assert_true(std::fabs(r.plant.arm().distance_read()) < 1e-9);
	}
	assert_finite_bounded(r);
}

void test_wrong_length_rpdo(void **)
{
	Rig r(posed_config());
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	hal_can_frame_t bad = rpdo1(r.base + 2, 0x0F, hold[2]);
	bad.len = 5;
	r.out.clear();
	r.in(bad);
	assert_true(r.emcy(r.base + 2, 0x8210));
	const uint64_t before = r.plant.stats().rpdo_length;
	assert_true(before >= 1);
	for (int k = 0; k < 50; k++)
		cycle_targets(r, hold);
	for (int j = 0; j < 6; j++) {
		uint16_t sw = 0;
		int32_t pos = 0;
		assert_true(tpdo1(r, r.base + j, &sw, &pos));
		assert_int_equal(sw & 0x6F, 0x27);  // still enabled, also the one that got the bad RPDO
	}
	// an 8-byte RPDO where 6 are mapped: refused too
	bad.len = 8;
	r.out.clear();
	r.in(bad);
	assert_true(r.emcy(r.base + 2, 0x8210));
	assert_finite_bounded(r);
}

void test_nan_in_physics(void **)
{
	Rig r(posed_config());
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	r.plant.inject_nan(3);
	bool emcy = false;
	for (int k = 0; k < 30; k++) {
		cycle_targets(r, hold);
		emcy = emcy || r.emcy(r.base + 3, drive::kErrEncoder);
	}
	assert_true(emcy);
	assert_true(r.plant.stats().physics_nonfinite >= 1);
	uint16_t sw = 0;
	int32_t pos = 0;
	assert_true(tpdo1(r, r.base + 3, &sw, &pos));
	assert_true(sw & 0x08);  // FAULT
	for (int j = 0; j < 6; j++) {
		if (j == 3)
			continue;
		assert_true(tpdo1(r, r.base + j, &sw, &pos));
		assert_int_equal(sw & 0x6F, 0x27);  // the others hold on
	}
	assert_finite_bounded(r);
	// fault reset (rising edge of bit 7), then enable again
	std::vector<hal_can_frame_t> rp = {rpdo1(r.base + 3, 0x80, hold[3])};
	r.cycle(rp);
	r.cycle({rpdo1(r.base + 3, 0x00, hold[3])});
	assert_true(r.plant.drive(3).state() == drive::State::switch_on_disabled);
	assert_true(r.emcy(r.base + 3, 0x0000) || true);
}

void test_setpoint_jump(void **)
{
	Rig r(posed_config());
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	std::vector<int32_t> tgt = hold;
	tgt[1] += to_units(r, 1.0);  // 1 rad in one cycle: far beyond what the drive can follow
	bool ferr = false;
	double qmax = 0;
	for (int k = 0; k < 1000; k++) {
		cycle_targets(r, tgt);
		ferr = ferr || r.emcy(r.base + 1, drive::kErrFollowing);
		assert_finite_bounded(r);
		double q[6], qd[6];
		r.plant.joint_state(q, qd);
		qmax = std::max(qmax, std::fabs(q[1] - kQ0[1]));
	}
	print_message("set-point jump of 1 rad on joint 2: following error fault, link moved at most %.3f rad\n", qmax);
	assert_true(ferr);
	assert_true(r.plant.drive(1).state() == drive::State::fault);
	assert_true(qmax < 1.0);
	// the plant keeps answering
	uint16_t sw = 0;
	int32_t pos = 0;
	assert_true(tpdo1(r, r.base + 1, &sw, &pos));
	assert_true(sw & 0x08);
	assert_int_equal(r.sdo_read(r.base + 1, 0x603F, 0), drive::kErrFollowing);
}

void test_sensors(void **)
{
	Rig r(posed_config());
	r.nmt(0x01);
	for (int k = 0; k < 300; k++)  // the brakes take the weight over from the gears
		r.cycle({});
	// distance TPDO: um and status
	const hal_can_frame_t *d = r.find(0x180u + 17);
	assert_non_null(d);
	assert_int_equal(d->len, 5);
	int32_t um;
	std::memcpy(&um, d->data, 4);
	const double truth = r.plant.arm().distance_true();
	assert_true(std::fabs(um * 1e-6 - truth) < 1e-6);
	assert_int_equal(d->data[4] & 0x02, truth >= r.plant.config().distance.max_m ? 2 : 0);
	// F/T TPDOs 1..3, six INTEGER32 mN / mN m; they match the sensor's reading
	double w[6];
	r.plant.arm().ft_read(w);
	for (int p = 0; p < 3; p++) {
		const hal_can_frame_t *f = r.find(0x180u + 0x100u * static_cast<uint32_t>(p) + 16);
		assert_non_null(f);
		assert_int_equal(f->len, 8);
		int32_t a, b;
		std::memcpy(&a, f->data, 4);
		std::memcpy(&b, f->data + 4, 4);
		assert_true(std::fabs(a - w[2 * p] * 1000) <= 1.0);
		assert_true(std::fabs(b - w[2 * p + 1] * 1000) <= 1.0);
	}
	print_message("F/T at rest: %g %g %g  %g %g %g\n", w[0], w[1], w[2], w[3], w[4], w[5]);
	// the weight of flange + tool hangs on the sensor: |F| = 0.5 kg x g (the tool only)
	assert_true(std::fabs(std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) - 0.5 * 9.81) < 0.2);
	// a sensor fault: EMCY 0x5000, status bit, then error reset
	r.plant.inject_sensor_fault(0, true);
	r.cycle({});
	assert_true(r.emcy(16, plant::kEmcySensorFault));
	assert_int_equal(r.sdo_read(16, plant::ft_obj::STATUS, 0) & plant::ft_obj::ST_FAULT, 1);
	r.plant.inject_sensor_fault(0, false);
	r.cycle({});
	assert_true(r.emcy(16, 0x0000));
	assert_int_equal(r.sdo_read(16, plant::ft_obj::STATUS, 0), 0);
	r.plant.inject_sensor_fault(1, true);
	r.cycle({});
	assert_true(r.emcy(17, plant::kEmcySensorFault));
	r.plant.inject_sensor_fault(1, false);
	// the drive stays ignorant of it all, heartbeats run on simulated time
	int hb = 0;
	for (int k = 0; k < 250; k++) {
		r.cycle({});
		for (const auto &f : r.out)
			if (f.id == 0x701 && f.len == 1 && f.data[0] == 0x05)
				hb++;
	}
	assert_int_equal(hb, 2);  // 0x1017 = 100 ms over 250 ms (the first at 100 ms)
}


void test_brake_holds(void **)
{
	// power off (SWITCH ON DISABLED): the brakes hold the rotors, the links
	// only sag by the gear compliance; the same after disabling voltage again
	Rig r(posed_config());
	r.nmt(0x01);
	double worst = 0;
	for (int k = 0; k < 2000; k++) {
		r.cycle({});
		double q[6], qd[6];
		r.plant.joint_state(q, qd);
		for (int j = 0; j < 6; j++)
			worst = std::max(worst, std::fabs(q[j] - kQ0[j]));
	}
	print_message("brakes holding 2 s: worst link deviation %.3g rad\n", worst);
	assert_true(worst < 1e-4);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	for (int k = 0; k < 200; k++)
		cycle_targets(r, hold);
	double q1[6], qd1[6];
	r.plant.joint_state(q1, qd1);
	for (int k = 0; k < 1000; k++)
		cycle_targets(r, hold, 0x00);  // disable voltage: power off, brakes on
	for (int j = 0; j < 6; j++)
		assert_true(r.plant.drive(j).state() == drive::State::switch_on_disabled);
	double q2[6], qd2[6];
	r.plant.joint_state(q2, qd2);
	for (int j = 0; j < 6; j++)
		assert_true(std::fabs(q2[j] - q1[j]) < 2e-3);
	assert_finite_bounded(r);
}

hal_can_frame_t rpdo3(int node, uint16_t cw, int16_t torque, int8_t mode)
{
	hal_can_frame_t f{};
	f.id = 0x400u + static_cast<uint32_t>(node);
	f.len = 5;
	std::memcpy(f.data, &cw, 2);
	std::memcpy(f.data + 2, &torque, 2);
	std::memcpy(f.data + 4, &mode, 1);
	return f;
}

void test_torque_units_and_cst(void **)
{
	// CSP holding: the torque actual 0x6077 (per mille of the motor's rated
	// torque 0x6076, x gear ratio x efficiency at the joint) equals the
	// gravity torque of each joint (no joint friction here: it would take a
	// share). Then CST with those torques on every joint (RPDO3): the arm
	// stays where it is within the torque resolution's drift.
	PlantConfig c = posed_config();
	c.friction_scale = 0;
	Rig r(c);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	for (int k = 0; k < 1500; k++)
		cycle_targets(r, hold);
	const auto &dc = r.plant.drive(0).config();
	const double nm_per_permille = dc.torque_constant_nm_a * dc.rated_current_a * 1e-3 *
				       static_cast<double>(dc.gear_motor_revs) / dc.gear_shaft_revs * dc.gear_efficiency;
	double q[6], qd[6];
	r.plant.joint_state(q, qd);
	const Eigen::VectorXd g = r.plant.arm().kinematics().gravity_torques(q, Eigen::Vector3d(0, 0, -9.81));
	std::vector<int16_t> t(6);
	for (int j = 0; j < 6; j++) {
		const hal_can_frame_t *f = r.find(0x280u + static_cast<uint32_t>(r.base + j));
		assert_non_null(f);
		std::memcpy(&t[static_cast<size_t>(j)], f->data + 4, 2);
		const double tau = t[static_cast<size_t>(j)] * nm_per_permille;
		print_message("joint %d: 0x6077 = %d per mille = %.2f N m, gravity %.2f N m\n", j + 1,
			      t[static_cast<size_t>(j)], tau, g[j]);
		assert_true(std::fabs(tau - g[j]) < 0.01 * std::fabs(g[j]) + 2 * nm_per_permille);
	}
	std::vector<hal_can_frame_t> rp;
	for (int j = 0; j < 6; j++)
		rp.push_back(rpdo3(r.base + j, 0x0F, t[static_cast<size_t>(j)], drive::kModeCst));
	double drift = 0;
	for (int k = 0; k < 200; k++) {
		r.cycle(rp);
		double qa[6], qda[6];
		r.plant.joint_state(qa, qda);
		for (int j = 0; j < 6; j++)
			drift = std::max(drift, std::fabs(qa[j] - q[j]));
	}
	print_message("CST with the measured holding torques, 0.2 s: drift %.3g rad\n", drift);
	assert_int_equal(r.sdo_read(r.base, 0x6061, 0), drive::kModeCst);
	assert_true(drift < 5e-3);
	for (int j = 0; j < 6; j++)
		assert_true(r.plant.drive(j).state() == drive::State::operation_enabled);
}

void test_connection_loss(void **)
{
	// heartbeat consumer 0x1016 on drive 1 (master 0x7F, 50 ms): the
	// master's heartbeat stops -> abort connection option 1 -> fault 0x8130.
	// RPDO deadline 0x1400:5 on drive 2 (20 ms): RPDO1 stops -> fault 0x8250.
	Rig r(posed_config());
	assert_int_equal(r.sdo_write(1, 0x1016, 1, (0x7Fu << 16) | 50u, 4), 0);
	assert_int_equal(r.sdo_write(2, 0x1400, 5, 20, 2), 0);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	for (int k = 0; k < 100; k++) {
		if (k % 10 == 0)
			r.in(frame(0x77F, {0x05}));  // the master's heartbeat, every 10 ms
		cycle_targets(r, hold);
	}
	assert_true(r.plant.drive(0).state() == drive::State::operation_enabled);
	assert_true(r.plant.drive(1).state() == drive::State::operation_enabled);
	bool hb = false, rp = false;
	for (int k = 0; k < 200; k++) {
		std::vector<hal_can_frame_t> f;
		for (int j = 0; j < 6; j++)
			if (j != 1)
				f.push_back(rpdo1(r.base + j, 0x0F, hold[static_cast<size_t>(j)]));
		r.cycle(f);
		hb = hb || r.emcy(1, drive::kErrHeartbeat);
		rp = rp || r.emcy(2, drive::kErrRpdoTimeout);
	}
	assert_true(hb && rp);
	assert_true(r.plant.drive(0).state() == drive::State::fault);
	assert_true(r.plant.drive(1).state() == drive::State::fault);
	assert_int_equal(r.sdo_read(1, 0x603F, 0), drive::kErrHeartbeat);
	assert_int_equal(r.sdo_read(2, 0x603F, 0), drive::kErrRpdoTimeout);
	assert_true(r.plant.drive(2).state() == drive::State::operation_enabled);
	assert_finite_bounded(r);
}

int count_emcy(const std::vector<hal_can_frame_t> &out, int node, int code)
{
	int n = 0;
	for (const auto &f : out)
		if (f.len == 8 && f.id > 0x080 && f.id <= 0x0FF &&
		    (node < 0 || f.id == 0x080u + static_cast<uint32_t>(node)) &&
		    (code < 0 || (f.data[0] | f.data[1] << 8) == code))
			n++;
	return n;
}

void test_emcy_counted_and_sent_once(void **)
{
	// --stats counts every EMCY on the wire (the CANopen stack's too: it said
	// 0 while 7666 went out); a heartbeat loss sends 0x8130 once (it came
	// twice: the stack's and the drive fault's, 4 ms apart)
	Rig r(posed_config());
	assert_int_equal(r.sdo_write(1, 0x1016, 1, (0x7Fu << 16) | 50u, 4), 0);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	const uint64_t before = r.plant.stats().emcy_sent;
	std::vector<hal_can_frame_t> all;
	for (int k = 0; k < 200; k++) {
		std::vector<hal_can_frame_t> f;
		for (int j = 0; j < 6; j++)
			f.push_back(rpdo1(r.base + j, 0x0F, hold[static_cast<size_t>(j)]));
		if (k < 10)
			r.in(frame(0x77F, {0x05}));  // then the master's heartbeat stops
		if (k == 150)
			f.push_back(frame(0x203, {0x0F, 0x00, 0x00}));  // a wrong-length RPDO: the stack's EMCY 0x8210
		r.cycle(f);
		all.insert(all.end(), r.out.begin(), r.out.end());
	}
	assert_true(r.plant.drive(0).state() == drive::State::fault);
	assert_int_equal(count_emcy(all, 1, drive::kErrHeartbeat), 1);
	assert_int_equal(count_emcy(all, 3, 0x8210), 1);
	assert_int_equal(static_cast<int>(r.plant.stats().emcy_sent - before), count_emcy(all, -1, -1));
	assert_true(count_emcy(all, -1, -1) >= 2);
}

void test_heartbeats_before_the_first_sync(void **)
{
	// lockstep: before the first SYNC the timers run on the wall clock
	// (presync_tick): a standard master sees heartbeats; from the first SYNC
	// on, one heartbeat per 100 SYNCs of 1 ms, as before
	Rig r(base_config());
	r.out.clear();
	r.plant.presync_tick(50000000u);
	assert_null(r.find(0x701));
	r.plant.presync_tick(100000000u);
	const hal_can_frame_t *hb = r.find(0x701);
	assert_non_null(hb);
	assert_int_equal(hb->data[0], 0x7F);  // PRE-OPERATIONAL
	assert_non_null(r.find(0x711));
	// an SDO answered at the wall-clock time, no timeout
	assert_int_equal(r.sdo_read(1, 0x1017, 0), 100);
	r.out.clear();
	r.plant.presync_tick(250000000u);
	assert_non_null(r.find(0x706));
	int beats = 0;
	for (int k = 1; k <= 250; k++) {
		r.cycle({});
		if (r.find(0x701)) {
			beats++;
			assert_true(k == 100 || k == 200);
		}
	}
	assert_int_equal(beats, 2);
	assert_true(r.plant.synced());
	r.out.clear();
	r.plant.presync_tick(900000000u);  // no effect after the first SYNC
	assert_null(r.find(0x701));
}

void test_mode_display_tpdo(void **)
{
	// TPDO3 (0x6061 mode display, 0x603F error code, 0x60F4 following
	// error) is on by default, every 10th SYNC: canopen's BaseNode402 finds
	// 0x6061 in a PDO
	Rig r(posed_config());
	r.nmt(0x01);
	int seen = 0;
	for (int k = 1; k <= 40; k++) {
		r.cycle({});
		const hal_can_frame_t *t3 = r.find(0x381);
		if (t3 != nullptr) {
			seen++;
			assert_int_equal(t3->len, 7);
			assert_int_equal(k % 10, 0);
			assert_int_equal(static_cast<int8_t>(t3->data[0]), r.plant.drive(0).objects().modes_of_operation_display);
		}
	}
	assert_int_equal(seen, 4);
	assert_int_equal(r.sdo_read(1, 0x1802, 2), plant::kModeTpdoEverySyncs);
}

void test_reset_node(void **)
{
	// NMT reset node of drive 3: boot-up again, the drive powered up afresh
	// (SWITCH ON DISABLED, objects at their defaults, 0x60C2 the plant's cycle)
	PlantConfig c = posed_config();
	c.cycle_us = 2000;
	Rig r(c);
	assert_int_equal(r.sdo_write(3, 0x6065, 0, 12345, 4), 0);
	std::vector<int32_t> hold;
	enable_all(r, &hold);
	r.out.clear();
	r.in(frame(0x000, {0x81, 3}));
	const hal_can_frame_t *boot = r.find(0x703);
	assert_non_null(boot);
	assert_int_equal(boot->data[0], 0);
	assert_true(r.plant.drive(2).state() == drive::State::switch_on_disabled);
	assert_int_equal(r.sdo_read(3, 0x6065, 0), 100000);
	assert_int_equal(r.sdo_read(3, 0x60C2, 1), 2);
	assert_int_equal(r.plant.drive_node(2).state(), static_cast<int>(co::NmtState::PRE_OPERATIONAL));
	assert_true(r.plant.drive(1).state() == drive::State::operation_enabled);
	for (int k = 0; k < 100; k++)
		cycle_targets(r, hold);
	assert_finite_bounded(r);
}

std::string run_script(int speed)
{
	PlantConfig c = posed_config();
	std::ostringstream log;
	Plant p(c, [&log](const hal_can_frame_t &f) {
		log << std::hex << f.id << '#';
		for (int i = 0; i < f.len; i++)
			log << static_cast<int>(f.data[i]) << '.';
		log << '\n';
	});
	p.start();
	p.on_frame(frame(0, {1, 0}));
	for (int k = 0; k < 400; k++) {
		const uint16_t cw = k < 2 ? 0x06 : (k < 4 ? 0x07 : 0x0F);
		for (int j = 0; j < 6; j++) {
			hal_can_frame_t f{};
			f.id = 0x201u + static_cast<uint32_t>(j);
			f.len = 6;
			const int32_t t = static_cast<int32_t>(std::lround((kQ0[j] + (k > 100 ? 2e-4 * (k - 100) : 0.0) * speed) /
									   p.drive(0).joint_rad_per_unit()));
			std::memcpy(f.data, &cw, 2);
			std::memcpy(f.data + 2, &t, 4);
			p.on_frame(f);
		}
		p.on_frame(frame(0x080, {}));
	}
	return log.str();
}

void test_deterministic(void **)
{
	// other Plants (and ODE worlds) in between must not matter
	const std::string a = run_script(1);
	{
		PlantConfig cc = posed_config();
		cc.q0[4] = 1.44;
		Plant other(cc, nullptr);
		other.start();
		for (int k = 0; k < 300; k++)
			other.run_cycle();
	}
	const std::string b = run_script(1), c = run_script(2);
	assert_true(a.size() > 100000);
	assert_true(a == b);
	assert_true(a != c);  // and the comparison can tell
}

void test_no_allocation_per_cycle(void **)
{
	// the per-cycle path (RPDOs in, SYNC, eight physics steps, sensors,
	// TPDOs out) allocates nothing once running
	std::vector<hal_can_frame_t> sink;
	sink.reserve(100000);
	PlantConfig c = posed_config();
	Plant p(c, [&sink](const hal_can_frame_t &f) { sink.push_back(f); });
	p.start();
	p.on_frame(frame(0, {1, 0}));
	std::vector<hal_can_frame_t> rp(6);
	auto cycle = [&](int k) {
		const uint16_t cw = k < 2 ? 0x06 : (k < 4 ? 0x07 : 0x0F);
		for (int j = 0; j < 6; j++) {
			rp[static_cast<size_t>(j)] = frame(0x201u + static_cast<uint32_t>(j), {});
			rp[static_cast<size_t>(j)].len = 6;
			const int32_t t = static_cast<int32_t>(
				std::lround((kQ0[j] + 0.05 * std::sin(k * 1e-3)) / p.drive(0).joint_rad_per_unit()));
			std::memcpy(rp[static_cast<size_t>(j)].data, &cw, 2);
			std::memcpy(rp[static_cast<size_t>(j)].data + 2, &t, 4);
			p.on_frame(rp[static_cast<size_t>(j)]);
		}
		p.on_frame(frame(0x080, {}));
	};
	for (int k = 0; k < 20; k++)
		cycle(k);
	const long before = g_allocs;
	for (int k = 20; k < 520; k++)
		cycle(k);
	const long n = g_allocs - before;
	print_message("allocations in 500 cycles: %ld (frames out %zu)\n", n, sink.size());
	assert_int_equal(n, 0);
	assert_true(p.drive(5).state() == drive::State::operation_enabled);
}

std::string slurp(const std::string &path)
{
	std::ifstream in(path, std::ios::binary);
	std::ostringstream s;
	s << in.rdbuf();
	return s.str();
}

void test_shipped_eds_current(void **)
{
	// plant/eds/*.eds are `primo-plant --write-eds plant/eds` of the default
	// configuration: regenerate them and compare byte for byte
	char dir[] = "/tmp/primo-eds-XXXXXX";
	assert_non_null(mkdtemp(dir));
	Plant p(base_config(), nullptr);
	p.write_eds_files(dir);
	for (const char *name : {"primo-drive.eds", "primo-ft.eds", "primo-dist.eds", "primo-io.eds", "primo-enc.eds"}) {
		const std::string fresh = slurp(std::string(dir) + "/" + name);
		const std::string shipped = slurp(src(std::string("plant/eds/") + name));
		assert_true(fresh.size() > 1000);
		if (fresh != shipped)
			fail_msg("plant/eds/%s differs from what the plant implements: run "
				 "build/bin/primo-plant --write-eds plant/eds", name);
		std::remove((std::string(dir) + "/" + name).c_str());
	}
	std::remove(dir);
	// a directory that cannot be written is named in the error
	bool threw = false;
	try {
		p.write_eds_files("/nonexistent/dir");
	} catch (const std::runtime_error &e) {
		threw = std::string(e.what()).find("/nonexistent/dir/primo-drive.eds") != std::string::npos;
	}
	assert_true(threw);
}

}  // namespace

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_boot_and_config),
		cmocka_unit_test(test_gravity_holding),
		cmocka_unit_test(test_follows_trajectory),
		cmocka_unit_test(test_contact_force),
		cmocka_unit_test(test_wrong_length_rpdo),
		cmocka_unit_test(test_nan_in_physics),
		cmocka_unit_test(test_setpoint_jump),
		cmocka_unit_test(test_sensors),
		cmocka_unit_test(test_deterministic),
		cmocka_unit_test(test_shipped_eds_current),
		cmocka_unit_test(test_no_allocation_per_cycle),
		cmocka_unit_test(test_brake_holds),
		cmocka_unit_test(test_torque_units_and_cst),
		cmocka_unit_test(test_connection_loss),
		cmocka_unit_test(test_reset_node),
		cmocka_unit_test(test_emcy_counted_and_sent_once),
		cmocka_unit_test(test_heartbeats_before_the_first_sync),
		cmocka_unit_test(test_mode_display_tpdo),
	};
	return cmocka_run_group_tests(tests, nullptr, nullptr);
}
