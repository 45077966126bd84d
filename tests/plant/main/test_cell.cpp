// The cell of issue 9 in primo::plant::Plant, driven with frames: the CiA 401
// I/O node 18 (objects, event TPDO with inhibit time and event timer, RPDO,
// error outputs on heartbeat loss and NMT stop/reset), the gripper on do1
// (50 ms each way, din1, din2), the conveyor on do2 (sin^2 ramp, speed,
// travel, end, din3/din4), the CiA 406 encoder node 19 (objects, TPDO every
// 10th SYNC against the workpiece's simulated position), the arm's reach
// over the belt and the contact force on the moving (kinematic) workpiece.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

// GCC 12 sees Eigen's eigen-solver temporaries as maybe-uninitialized (a false positive)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>

#include "main/plant.hpp"

extern "C" {
#include <cmocka.h>
}

using namespace primo;
using plant::Plant;
using plant::PlantConfig;
namespace io = plant::io_obj;

namespace {

constexpr uint32_t kIo = 18, kEnc = 19;
constexpr uint32_t kTpdoIo = 0x180 + kIo, kRpdoIo = 0x200 + kIo, kTpdoEnc = 0x180 + kEnc;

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
	std::vector<std::string> trace;
	Plant plant;
	uint64_t syncs = 0;

	explicit Rig(const PlantConfig &c) : plant(c, [this](const hal_can_frame_t &f) { out.push_back(f); })
	{
		plant.on_cell_trace([this](uint64_t t, const char *l) {
			char b[200];
			std::snprintf(b, sizeof b, "%.3f %s", static_cast<double>(t) * 1e-9, l);
			trace.emplace_back(b);
		});
		plant.start();
	}
	void in(const hal_can_frame_t &f) { plant.on_frame(f); }
	void nmt(uint8_t cs, uint8_t node = 0) { in(frame(0x000, {cs, node})); }
	uint32_t sdo_write(uint32_t node, uint16_t idx, uint8_t sub, uint32_t v, int len)
	{
		out.clear();
		const uint8_t cs = static_cast<uint8_t>(0x23 | ((4 - len) << 2));
		in(frame(0x600u + node, {cs, static_cast<uint8_t>(idx), static_cast<uint8_t>(idx >> 8), sub,
					 static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v >> 16),
					 static_cast<uint8_t>(v >> 24)}));
		for (const auto &f : out)
			if (f.id == 0x580u + node) {
				if (f.data[0] == 0x60)
					return 0;
				uint32_t code;
				std::memcpy(&code, f.data + 4, 4);
				return code;
			}
		fail_msg("no SDO response from node %u", node);
		return 1;
	}
	uint32_t sdo_read(uint32_t node, uint16_t idx, uint8_t sub)
	{
		out.clear();
		in(frame(0x600u + node, {0x40, static_cast<uint8_t>(idx), static_cast<uint8_t>(idx >> 8), sub, 0, 0, 0, 0}));
		for (const auto &f : out)
			if (f.id == 0x580u + node) {
				if (f.data[0] == 0x80) {
					uint32_t code;
					std::memcpy(&code, f.data + 4, 4);
					return 0xDEAD0000u | (code & 0xFFFFu);
				}
				uint32_t v;
				std::memcpy(&v, f.data + 4, 4);
				const int n = 4 - ((f.data[0] >> 2) & 3);
				if (n < 4)
					v &= (1u << (8 * n)) - 1u;
				return v;
			}
		fail_msg("no SDO upload response from node %u", node);
		return 0;
	}
	/// one cycle: the frames given, then SYNC; out holds what the plant sent
	void cycle(const std::vector<hal_can_frame_t> &pre = {})
	{
		out.clear();
		for (const auto &f : pre)
			in(f);
		in(frame(0x080, {}));
		syncs++;
	}
	void outputs(uint8_t v) { in(frame(kRpdoIo, {v})); }
	int count(uint32_t id) const
	{
		int n = 0;
		for (const auto &f : out)
			n += f.id == id;
		return n;
	}
	const hal_can_frame_t *find(uint32_t id) const
	{
		for (const auto &f : out)
			if (f.id == id)
				return &f;
		return nullptr;
	}
	bool emcy(uint32_t node, uint16_t code) const
	{
		for (const auto &f : out)
			if (f.id == 0x080u + node && f.len == 8 && (f.data[0] | f.data[1] << 8) == static_cast<int>(code))
				return true;
		return false;
	}
	bool traced(const char *what) const
	{
		for (const auto &l : trace)
			if (l.find(what) != std::string::npos)
				return true;
		return false;
	}
};

/// Cycles until din bit `mask` of the I/O TPDO equals `want` (at most n);
/// returns the cycles taken, -1 if it never did.
int cycles_until_din(Rig &r, uint8_t mask, bool want, int n)
{
	for (int k = 1; k <= n; k++) {
		r.cycle();
		const hal_can_frame_t *f = r.find(kTpdoIo);
		if (f && ((f->data[0] & mask) != 0) == want)
			return k;
	}
	return -1;
}

struct EncSample {
	int32_t pos_um;
	int16_t speed;
};

bool enc_tpdo(const Rig &r, EncSample *s)
{
	const hal_can_frame_t *f = r.find(kTpdoEnc);
	if (!f)
		return false;
	assert_int_equal(f->len, 6);
	std::memcpy(&s->pos_um, f->data, 4);
	std::memcpy(&s->speed, f->data + 4, 2);
	return true;
}

// ---- tests ---------------------------------------------------------------

void test_objects_over_sdo(void **)
{
	Rig r(base_config());
	// I/O node 18
	assert_int_equal(r.sdo_read(kIo, 0x1000, 0), 0x00030191);
	assert_int_equal(r.sdo_read(kIo, 0x1018, 1), 0x000000A5);
	assert_int_equal(r.sdo_read(kIo, 0x1018, 2), 0x0401);
	assert_int_equal(r.sdo_read(kIo, 0x6000, 0), 1);
	assert_int_equal(r.sdo_read(kIo, 0x6000, 1), 0);
	assert_int_equal(r.sdo_write(kIo, 0x6000, 1, 1, 1), 0x06010002u);  // inputs are ro
	assert_int_equal(r.sdo_read(kIo, 0x6200, 0), 1);
	assert_int_equal(r.sdo_read(kIo, 0x6200, 1), 0);
	assert_int_equal(r.sdo_read(kIo, 0x6206, 1), 0xFF);
	assert_int_equal(r.sdo_read(kIo, 0x6207, 1), 0x00);
	assert_int_equal(r.sdo_write(kIo, 0x6200, 1, 0x84, 1), 0);  // do3, do8: stored, no effect
	assert_int_equal(r.sdo_read(kIo, 0x6200, 1), 0x84);
	assert_int_equal(r.plant.io_outputs(), 0x84);
	assert_int_equal(r.sdo_write(kIo, 0x6200, 1, 0x1234, 2), 0x06070012u);  // too long
	// its PDOs: TPDO1 event-driven, 1 ms inhibit, 100 ms event timer; RPDO1 on reception
	assert_int_equal(r.sdo_read(kIo, 0x1800, 1), 0x192);
	assert_int_equal(r.sdo_read(kIo, 0x1800, 2), 255);
	assert_int_equal(r.sdo_read(kIo, 0x1800, 3), 10);
	assert_int_equal(r.sdo_read(kIo, 0x1800, 5), 100);
	assert_int_equal(r.sdo_read(kIo, 0x1A00, 0), 1);
	assert_int_equal(r.sdo_read(kIo, 0x1A00, 1), 0x60000108);
	assert_int_equal(r.sdo_read(kIo, 0x1400, 1), 0x212);
	assert_int_equal(r.sdo_read(kIo, 0x1400, 2), 255);
	assert_int_equal(r.sdo_read(kIo, 0x1600, 1), 0x62000108);
	assert_int_equal(r.sdo_read(kIo, 0x1801, 1) & 0xFFFF0000u, 0xDEAD0000u);  // one TPDO only
	// encoder node 19
	assert_int_equal(r.sdo_read(kEnc, 0x1000, 0), 0x00050196);
	assert_int_equal(r.sdo_read(kEnc, 0x1018, 2), 0x0406);
	assert_int_equal(r.sdo_read(kEnc, 0x6004, 0), 0);
	assert_int_equal(r.sdo_read(kEnc, 0x6005, 0), 1000);
	assert_int_equal(r.sdo_read(kEnc, 0x6030, 0), 1);
	assert_int_equal(r.sdo_read(kEnc, 0x6030, 1), 0);
	assert_int_equal(r.sdo_write(kEnc, 0x6004, 0, 5, 4), 0x06010002u);
	assert_int_equal(r.sdo_read(kEnc, 0x1800, 1), 0x193);
	assert_int_equal(r.sdo_read(kEnc, 0x1800, 2), 10);
	assert_int_equal(r.sdo_read(kEnc, 0x1A00, 0), 2);
	assert_int_equal(r.sdo_read(kEnc, 0x1A00, 1), 0x60040020);
	assert_int_equal(r.sdo_read(kEnc, 0x1A00, 2), 0x60300110);
	assert_int_equal(r.sdo_read(kEnc, 0x1400, 1) & 0xFFFF0000u, 0xDEAD0000u);  // no RPDO
	// a node-ID clash is refused
	PlantConfig c = base_config();
	c.io_id = 17;
	assert_true(plant::check_config(c).find("share node-ID 17") != std::string::npos);
	c = base_config();
	c.enc_id = 4;
	assert_true(plant::check_config(c).find("clashes with the drives") != std::string::npos);
}

void test_io_tpdo_timing(void **)
{
	Rig r(base_config());
	r.cycle();  // time is simulated from here on
	r.out.clear();
	r.nmt(0x01);  // start all: the event TPDO once on entering OPERATIONAL
	assert_int_equal(r.count(kTpdoIo), 1);
	assert_int_equal(r.find(kTpdoIo)->len, 1);
	assert_int_equal(r.find(kTpdoIo)->data[0], 0);
	// then the event timer: every 100 ms exactly, nothing in between
	int last = 0, n = 0;
	for (int k = 1; k <= 350; k++) {
		r.cycle();
		if (r.count(kTpdoIo)) {
			assert_int_equal(r.count(kTpdoIo), 1);
			assert_int_equal(k - last, 100);
			last = k;
			n++;
		}
	}
	assert_int_equal(n, 3);
	// an input change (din1 after do1's 50 ms) goes out at once and restarts the event timer
	for (int k = 0; k < 20; k++)
		r.cycle();  // 70 cycles after the last timer TPDO
	r.outputs(io::DO_GRIPPER);
	const int k1 = cycles_until_din(r, io::DIN_GRIPPER_CLOSED, true, 100);
	assert_int_equal(k1, 50);
	assert_int_equal(r.plant.stats().io_tpdos, 1);
	for (int k = 1; k <= 100; k++) {
		r.cycle();
		assert_int_equal(r.count(kTpdoIo), k == 100 ? 1 : 0);
	}
	// inhibit time 80 ms (set while the PDO is invalid): the TPDO on
	// entering OPERATIONAL at T, do1 off at once, din1 falls at T + 50 ms,
	// inside the inhibit time: that change goes out at T + 80 ms
	r.nmt(0x80, kIo);  // PRE-OPERATIONAL
	assert_int_equal(r.sdo_write(kIo, 0x1800, 3, 800, 2), 0x08000022u);  // valid PDO: refused
	assert_int_equal(r.sdo_write(kIo, 0x1800, 1, 0x80000192u, 4), 0);
	assert_int_equal(r.sdo_write(kIo, 0x1800, 3, 800, 2), 0);
	assert_int_equal(r.sdo_write(kIo, 0x1800, 1, 0x192, 4), 0);
	r.outputs(0);  // RPDOs are not taken in PRE-OPERATIONAL
	assert_int_equal(r.plant.io_outputs(), io::DO_GRIPPER);
	r.out.clear();
	r.nmt(0x01, kIo);
	assert_int_equal(r.count(kTpdoIo), 1);  // entering OPERATIONAL
	assert_true(r.find(kTpdoIo)->data[0] & io::DIN_GRIPPER_CLOSED);
	r.outputs(0);
	int sent_at = -1;
	for (int k = 1; k <= 200 && sent_at < 0; k++) {
		r.cycle();
		if (k == 50)
			assert_false(r.plant.gripper().closed());  // fell here
		if (r.count(kTpdoIo)) {
			assert_int_equal(r.find(kTpdoIo)->data[0] & io::DIN_GRIPPER_CLOSED, 0);
			sent_at = k;
		}
	}
	assert_int_equal(sent_at, 80);  // held back by the 80 ms inhibit time
	// and the event timer runs from there: the next one 100 ms later
	for (int k = 1; k <= 100; k++) {
		r.cycle();
		assert_int_equal(r.count(kTpdoIo), k == 100 ? 1 : 0);
	}
}

void test_error_outputs(void **)
{
	// the master's heartbeat (0x7F, consumer 300 ms) stops: every output
	// takes its error value (0xFF mode, 0x00 value): the gripper opens, the
	// conveyor ramps down; EMCY 0x8130
	Rig r(base_config());
	r.cycle();
	assert_int_equal(r.sdo_write(kIo, 0x1016, 1, (0x7Fu << 16) | 300u, 4), 0);
	r.nmt(0x01);
	r.outputs(io::DO_GRIPPER | io::DO_CONVEYOR | 0x40);
	for (int k = 0; k < 1000; k++)
		r.cycle(k % 100 == 0 ? std::vector<hal_can_frame_t>{frame(0x77F, {0x05})} : std::vector<hal_can_frame_t>{});
	assert_int_equal(r.plant.io_outputs(), 0x43);
	assert_true(r.plant.gripper().closed());
	assert_true(r.plant.io_inputs() & io::DIN_CONVEYOR_RUNNING);
	int lost_at = -1;
	for (int k = 1; k <= 400 && lost_at < 0; k++) {
		r.cycle();
		if (r.emcy(kIo, 0x8130))
			lost_at = k;
	}
	// the last heartbeat came before the SYNC of loop cycle 900 (at t0 + 900 ms
	// from the loop's start): lost at t0 + 1200 ms, 200 cycles after it
	assert_int_equal(lost_at, 200);
	assert_int_equal(r.plant.io_outputs(), 0x00);
	assert_int_equal(r.sdo_read(kIo, 0x6200, 1), 0x00);
	assert_true(r.traced("error values: heartbeat of the master lost"));
	assert_int_equal(cycles_until_din(r, io::DIN_GRIPPER_CLOSED, false, 100), 50);
	for (int k = 0; k < 460; k++)
		r.cycle();
	assert_true(r.plant.conveyor().speed_m_s() == 0.0);  // 0.5 s ramp down
	// error mode: only do1 takes its error value (1); NMT stop applies it
	Rig r2(base_config());
	r2.cycle();
	assert_int_equal(r2.sdo_write(kIo, 0x6206, 1, 0x01, 1), 0);
	assert_int_equal(r2.sdo_write(kIo, 0x6207, 1, 0x01, 1), 0);
	r2.nmt(0x01);
	r2.outputs(io::DO_CONVEYOR);
	r2.cycle();
	r2.nmt(0x02, kIo);  // stop
	assert_int_equal(r2.plant.io_outputs(), io::DO_GRIPPER | io::DO_CONVEYOR);
	assert_true(r2.traced("error values: NMT stop"));
	r2.outputs(0);  // no PDOs in STOPPED
	assert_int_equal(r2.plant.io_outputs(), io::DO_GRIPPER | io::DO_CONVEYOR);
	// reset node: every object back to its default (outputs 0, mode 0xFF)
	r2.nmt(0x81, kIo);
	assert_int_equal(r2.plant.io_outputs(), 0);
	assert_int_equal(r2.sdo_read(kIo, 0x6206, 1), 0xFF);
	// reset communication with outputs set: the error values (0) again
	r2.nmt(0x01, kIo);
	r2.outputs(io::DO_CONVEYOR);
	assert_int_equal(r2.plant.io_outputs(), io::DO_CONVEYOR);
	r2.nmt(0x82, kIo);
	assert_int_equal(r2.plant.io_outputs(), 0);
}

void test_gripper(void **)
{
	Rig r(base_config());
	r.cycle();
	r.nmt(0x01);
	r.outputs(io::DO_GRIPPER);
	// closed after exactly 50 ms (50 cycles of 1 ms), din1 in the TPDO of that SYNC
	assert_int_equal(cycles_until_din(r, io::DIN_GRIPPER_CLOSED, true, 100), 50);
	assert_true(r.plant.gripper().closed() && r.plant.gripper().position() == 1.0);
	assert_true(r.traced("gripper closed (din1 = 1)"));
	// nothing touched: no part present
	assert_int_equal(r.plant.io_inputs() & io::DIN_PART_PRESENT, 0);
	r.outputs(0);
	assert_int_equal(cycles_until_din(r, io::DIN_GRIPPER_CLOSED, false, 100), 50);
	assert_true(r.traced("gripper open (din1 = 0)"));
	// a reversal after 20 ms goes back in 20 ms: never closed
	r.outputs(io::DO_GRIPPER);
	for (int k = 0; k < 20; k++)
		r.cycle();
	assert_true(std::fabs(r.plant.gripper().position() - 0.4) < 1e-12);
	r.outputs(0);
	for (int k = 0; k < 20; k++) {
		r.cycle();
		assert_int_equal(r.count(kTpdoIo), 0);
	}
	assert_true(r.plant.gripper().position() == 0.0);
	assert_false(r.plant.gripper().closed());
	// the same at 2 kHz physics and a 2 ms cycle: still 50 ms
	PlantConfig c = base_config();
	c.physics_hz = 2000;
	c.cycle_us = 2000;
	Rig r2(c);
	r2.cycle();
	r2.nmt(0x01);
	r2.outputs(io::DO_GRIPPER);
	assert_int_equal(cycles_until_din(r2, io::DIN_GRIPPER_CLOSED, true, 100), 25);
}

void test_conveyor_and_encoder(void **)
{
	Rig r(base_config());
	const plant::Conveyor &cv = r.plant.conveyor();
	const double V = 0.02, T = 0.5, L = 0.25;
	r.cycle();
	r.cycle();  // SYNCs before the NMT start do not count for the encoder
	r.nmt(0x01);
	// every 10th SYNC from the NMT start, nothing else from node 19 but heartbeats
	int since = 0;
	auto step = [&](EncSample *s) {
		r.cycle();
		since++;
		const bool got = enc_tpdo(r, s);
		assert_int_equal(got, since % 10 == 0);
		if (got) {
			// sampled at that SYNC: the conveyor's travel, and where the
			// workpiece is in ODE, within one measuring step (1 um)
			assert_int_equal(s->pos_um, std::lround(cv.travel_m() * 1e6));
			assert_true(std::fabs(s->pos_um * 1e-6 - r.plant.piece_travel_m()) <= 1e-6);
			assert_int_equal(s->speed, std::lround(cv.speed_m_s() * 1e4));
		}
		return got;
	};
	EncSample s{};
	for (int k = 0; k < 50; k++)
		step(&s);
	assert_int_equal(s.pos_um, 0);
	assert_int_equal(s.speed, 0);
	// do2: the sin^2 ramp to 20 mm/s in 0.5 s; din4 exactly when it ends
	r.outputs(io::DO_CONVEYOR);
	const double t0 = static_cast<double>(r.plant.now_ns()) * 1e-9;
	int din4_at = -1;
	double prev_v = 0, max_jump = 0;
	for (int k = 1; k <= 600; k++) {
		step(&s);
		const double t = static_cast<double>(r.plant.now_ns()) * 1e-9 - t0;
		const double sn = std::sin(M_PI * std::min(t, T) / (2 * T));
		assert_true(std::fabs(cv.speed_m_s() - V * sn * sn) < 1e-12);
		max_jump = std::max(max_jump, std::fabs(cv.speed_m_s() - prev_v));
		prev_v = cv.speed_m_s();
		if (din4_at < 0 && (r.plant.io_inputs() & io::DIN_CONVEYOR_RUNNING))
			din4_at = k;
		if (k == 250)
			assert_true(std::fabs(cv.speed_m_s() - 0.5 * V) < 1e-12);
	}
	assert_int_equal(din4_at, 500);
	assert_true(r.traced("conveyor starting"));
	assert_true(r.traced("conveyor running at its set speed (din4 = 1)"));
	assert_true(max_jump <= V * M_PI / (2 * T) * 1e-3 * 1.0001);  // a_max = pi V / 2T
	// the travel during the ramp is V T / 2; then V t
	assert_true(std::fabs(cv.travel_m() - (V * T / 2 + V * 0.1)) < 1e-9);
	assert_int_equal(s.speed, 200);  // 20 mm/s in 0.1 mm/s
	// do2 off: the same ramp down, V T / 2 more, din4 falls at once
	const double s_off = cv.travel_m();
	r.outputs(0);
	r.cycle();
	since++;
	assert_int_equal(r.plant.io_inputs() & io::DIN_CONVEYOR_RUNNING, 0);
	for (int k = 0; k < 520; k++)
		step(&s);
	assert_true(cv.speed_m_s() == 0.0);
	assert_true(std::fabs(cv.travel_m() - s_off - V * T / 2) < 1e-9);
	assert_int_equal(s.speed, 0);
	// on again, to the end of the travel: din3, speed 0, the piece stays there
	r.outputs(io::DO_CONVEYOR);
	int din3_at = -1;
	for (int k = 1; k <= 14000 && din3_at < 0; k++) {
		step(&s);
		if (r.plant.io_inputs() & io::DIN_CONVEYOR_END)
			din3_at = k;
	}
	const double expect_s = (L - cv.travel_m() >= 0) ? (L - s_off - V * T / 2 - V * T / 2) / V + T : 0;
	assert_true(din3_at > 0);
	assert_true(std::fabs(din3_at * 1e-3 - expect_s) <= 1e-3);
	assert_true(cv.at_end() && cv.travel_m() == L && cv.speed_m_s() == 0.0);
	assert_int_equal(r.plant.io_inputs() & io::DIN_CONVEYOR_RUNNING, 0);
	assert_true(r.traced("workpiece at the end"));
	for (int k = 0; k < 30; k++)
		step(&s);
	assert_int_equal(s.pos_um, 250000);
	assert_int_equal(s.speed, 0);
	assert_true(std::fabs(r.plant.piece_travel_m() - L) < 1e-9);
	const Eigen::Vector3d p = r.plant.arm().box_pose(r.plant.conveyor_piece()).translation();
	assert_true(std::fabs(p.x() - 0.25) < 1e-9 && std::fabs(p.y() + 0.30) < 1e-12 && std::fabs(p.z() - 0.145) < 1e-12);
	// NMT stop/start of the encoder restarts its SYNC count
	r.nmt(0x02, kEnc);
	r.cycle();
	r.cycle();
	r.cycle();
	assert_int_equal(r.count(kTpdoEnc), 0);
	r.nmt(0x01, kEnc);
	since = 0;
	for (int k = 0; k < 20; k++)
		step(&s);
}

void test_conveyor_random_commands(void **)
{
	// seeded property test of plant::Conveyor under random do2 sequences
	// (PLANT_CELL_SEED, PLANT_CELL_CASES): the speed stays in [0, V] and
	// changes by at most pi V / 2T per second (jerk-limited ramps, no jumps
	// even when a command comes mid-ramp), the travel never decreases nor
	// passes L, and it is the integral of the speed (within the trapezoid
	// rule's own error: T h^2 / 12 max|v''| is 1.3e-8 m per ramp at the
	// shortest ramp and highest speed drawn here)
	const char *es = std::getenv("PLANT_CELL_SEED");
	const char *ec = std::getenv("PLANT_CELL_CASES");
	uint64_t x = es ? std::strtoull(es, nullptr, 10) : 1;
	const int cases = ec ? std::atoi(ec) : 200;
	auto rnd = [&x]() {
		x ^= x >> 12, x ^= x << 25, x ^= x >> 27;
		return static_cast<double>((x * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
	};
	if (!x)
		x = 1;
	const double h = 1.0 / 8000;
	double worst_dv = 0, worst_int = 0;
	for (int c = 0; c < cases; c++) {
		const double V = 0.005 + 0.1 * rnd(), T = 0.05 + rnd(), L = 0.01 + 0.2 * rnd();
		plant::Conveyor cv(L, V, T);
		bool on = false;
		double s_prev = 0, v_prev = 0, integral = 0;
		const int steps = 8000 * 4;
		for (int k = 1; k <= steps; k++) {
			const double t = k * h;
			if (rnd() < 1.0 / 800)  // about every 0.1 s
				on = !on;
			cv.run(on, t);
			cv.advance(t);
			const double v = cv.speed_m_s(), sv = cv.travel_m();
			assert_true(v >= -1e-15 && v <= V * (1 + 1e-12));
			assert_true(sv >= s_prev - 1e-15 && sv <= L);
			if (!cv.at_end()) {
				const double dv = std::fabs(v - v_prev) / (M_PI * V / (2 * T) * h);
				worst_dv = std::max(worst_dv, dv);
				assert_true(dv <= 1.0 + 1e-6);
				integral += 0.5 * (v + v_prev) * h;
				worst_int = std::max(worst_int, std::fabs(integral - sv));
			} else {
				assert_true(v == 0.0 && sv == L && !cv.running());
			}
			assert_true(cv.running() == (on && !cv.at_end() && v == V));
			s_prev = sv;
			v_prev = v;
		}
	}
	print_message("conveyor, %d random command sequences (seed %s): largest speed step %.4f of pi V h / 2T, "
		      "travel vs the integral of the speed %.2g m\n",
		      cases, es ? es : "1", worst_dv, worst_int);
	assert_true(worst_int < 2e-7);
}

void test_fd_profile_frames(void **)
{
	// the fd profile: the same classic 1-byte and 6-byte frames (no BRS)
	PlantConfig c = base_config();
	c.fd = true;
	Rig r(c);
	r.cycle();
	r.out.clear();
	r.nmt(0x01);
	const hal_can_frame_t *f = r.find(kTpdoIo);
	assert_non_null(f);
	assert_int_equal(f->len, 1);
	assert_int_equal(f->flags, 0);
	for (int k = 0; k < 10; k++)
		r.cycle();
	f = r.find(kTpdoEnc);
	assert_non_null(f);
	assert_int_equal(f->len, 6);
	assert_int_equal(f->flags, 0);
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
		if (e.norm() < 1e-10)
			return true;
		const Eigen::MatrixXd J = kin.jacobian(q);
		const Eigen::MatrixXd JJt = J * J.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
		const Eigen::VectorXd dq = J.transpose() * JJt.ldlt().solve(e);
		for (int j = 0; j < 6; j++)
			q[j] += dq[j];
	}
	return false;
}

const double kQover[6] = {-0.5, 0.3, 1.6, 0, 1.2, 0};

/// EF(s): the centre of the workpiece's top face after travel s.
Eigen::Vector3d ef(double s) { return Eigen::Vector3d(0.50 - s, -0.30, 0.13 + 0.03); }

void test_reach_over_the_belt(void **)
{
	// the tool pointing down on the workpiece's top face, over its whole
	// travel, within the joint limits, away from the stretched-arm singularity
	Plant p(base_config(), nullptr);
	const arm::Kinematics &kin = p.arm().kinematics();
	const arm::Model &m = p.model();
	double q[6];
	std::copy(kQover, kQover + 6, q);
	double worst_sv = 1e9, worst_margin = 1e9;
	for (int i = 0; i <= 25; i++) {
		const double s = 0.01 * i;
		for (double lift : {0.0, 0.05}) {
			const Eigen::Vector3d target = ef(s) + Eigen::Vector3d(0, 0, lift);
			assert_true(ik_down(kin, target, q));
			for (int j = 0; j < 6; j++) {
				const arm::Joint &jt = m.joints[static_cast<size_t>(kin.joint_of(j))];
				if (jt.has_limit)
					worst_margin = std::min({worst_margin, q[j] - jt.lower, jt.upper - q[j]});
			}
			const Eigen::MatrixXd J = kin.jacobian(q);
			const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
			Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(JJt);
			worst_sv = std::min(worst_sv, std::sqrt(std::max(0.0, es.eigenvalues()(0))));
		}
	}
	// the horizontal reach at that height, for the record
	double qr[6];
	std::copy(kQover, kQover + 6, qr);
	double reach = 0.40;
	for (double x = 0.40; x < 0.80; x += 0.005) {
		if (!ik_down(kin, Eigen::Vector3d(x, 0, 0.16), qr))
			break;
		reach = x;
	}
	print_message("tool down over the belt (travel 0..0.25 m, 0 and 50 mm above the top face): worst joint-limit "
		      "margin %.3f rad, smallest singular value of J %.4f; reach at z = 0.16 m about %.3f m, the "
		      "workpiece's start at %.3f m\n",
		      worst_margin, worst_sv, reach, std::hypot(0.50, 0.30));
	assert_true(worst_margin > 0.05);
	assert_true(worst_sv > 1e-3);
}

void test_push_on_moving_piece(void **)
{
	// the arm (CSP, set-points from the IK of the workpiece's top face as the
	// conveyor moves it) presses 0.3 mm into the moving kinematic workpiece:
	// the contact force on it is what the F/T sensor measures (minus the
	// tool's weight), the workpiece keeps its conveyor position (1 um), and
	// the closed gripper touching it reports din2
	PlantConfig c = base_config();
	c.friction_scale = 0;
	double q[6];
	std::copy(kQover, kQover + 6, q);
	{
		Plant probe(c, nullptr);
		assert_true(ik_down(probe.arm().kinematics(), ef(0) + Eigen::Vector3d(0, 0, 0.005), q));
	}
	c.q0.assign(q, q + 6);
	Rig r(c);
	const arm::Kinematics &kin = r.plant.arm().kinematics();
	const double upr = 1.0 / r.plant.drive(0).joint_rad_per_unit();
	// enable the six drives in CSP at their position
	r.cycle();
	r.nmt(0x01);
	r.cycle();
	std::vector<int32_t> hold(6);
	for (int j = 0; j < 6; j++) {
		const hal_can_frame_t *f = r.find(0x181u + static_cast<uint32_t>(j));
		assert_non_null(f);
		std::memcpy(&hold[static_cast<size_t>(j)], f->data + 2, 4);
	}
	auto setpoints = [&](const double *qt, uint16_t cw) {
		std::vector<hal_can_frame_t> v;
		for (int j = 0; j < 6; j++) {
			hal_can_frame_t f{};
			f.id = 0x201u + static_cast<uint32_t>(j);
			f.len = 6;
			const int32_t t = hold[static_cast<size_t>(j)] + static_cast<int32_t>(std::lround((qt[j] - q[j]) * upr));
			std::memcpy(f.data, &cw, 2);
			std::memcpy(f.data + 2, &t, 4);
			v.push_back(f);
		}
		return v;
	};
	for (uint16_t cw : {uint16_t{0x06}, uint16_t{0x07}, uint16_t{0x0F}, uint16_t{0x0F}})
		r.cycle(setpoints(q, cw));
	for (int j = 0; j < 6; j++)
		assert_true(r.plant.drive(j).state() == drive::State::operation_enabled);
	// the gripper closes; the conveyor starts
	r.outputs(io::DO_GRIPPER | io::DO_CONVEYOR);
	const double press = 0.3e-3;
	double qt[6];
	std::copy(q, q + 6, qt);
	const int piece = r.plant.conveyor_piece();
	Eigen::Vector3d fsum = Eigen::Vector3d::Zero(), csum = Eigen::Vector3d::Zero(), vsum = Eigen::Vector3d::Zero();
	int n = 0, din2 = 0;
	double worst_pos = 0;
	for (int k = 1; k <= 2500; k++) {
		// 0.5 s down from 5 mm above to 0.3 mm into the top face, then on it
		const double lower = std::min(1.0, k / 500.0);
		const double s_next = r.plant.conveyor().travel_m() + r.plant.conveyor().speed_m_s() * 2e-3;
		const Eigen::Vector3d target = ef(s_next) + Eigen::Vector3d(0, 0, 0.005 - lower * (0.005 + press));
		assert_true(ik_down(kin, target, qt));
		r.cycle(setpoints(qt, 0x0F));
		worst_pos = std::max(worst_pos, std::fabs(r.plant.piece_travel_m() - r.plant.conveyor().travel_m()));
		if (k > 1500) {
			double w[6];
			r.plant.arm().ft_read(w);
			const Eigen::Isometry3d s = r.plant.arm().link_pose(r.plant.model().link_index("tool"));
			fsum += s.linear() * Eigen::Vector3d(w[0], w[1], w[2]);
			csum += r.plant.arm().contact_force_on(piece);
			n++;
			din2 += (r.plant.io_inputs() & io::DIN_PART_PRESENT) != 0;
			double qa[6], qd[6];
			r.plant.joint_state(qa, qd);
			Eigen::Map<Eigen::Matrix<double, 6, 1>> qdv(qd);
			vsum += (kin.jacobian(qa) * qdv).head<3>();
		}
	}
	const Eigen::Vector3d ft = fsum / n - Eigen::Vector3d(0, 0, -0.5 * 9.81);  // tool weight
	const Eigen::Vector3d cf = csum / n;
	print_message("tool tip velocity (%+.5f %+.5f %+.5f) m/s\n", vsum.x() / n, vsum.y() / n, vsum.z() / n);
	print_message("pressing 0.3 mm into the workpiece moving at %.1f mm/s: contact force on it (%+.3f %+.3f %+.3f) N, "
		      "F/T minus tool weight (%+.3f %+.3f %+.3f) N; piece vs conveyor %.2g m; din2 in %d of %d cycles\n",
		      r.plant.conveyor().speed_m_s() * 1e3, cf.x(), cf.y(), cf.z(), ft.x(), ft.y(), ft.z(), worst_pos,
		      din2, n);
	assert_true(r.plant.conveyor().running());
	assert_true(cf.z() < -5.0);                                   // pushed down on it
	assert_true((ft + cf).norm() < 0.03 * cf.norm() + 0.5);  // the flange feels it
	// within the friction cone (mu 0.5: the drives' position loops hold the
	// tool a few um behind the set-point, so the contact sticks and carries that)
	// (ODE's friction pyramid: each tangential axis up to mu N)
	assert_true(std::fabs(cf.x()) <= 0.5 * std::fabs(cf.z()) * 1.01 + 0.1);
	assert_true(std::fabs(cf.y()) <= 0.5 * std::fabs(cf.z()) * 1.01 + 0.1);
	assert_true(worst_pos <= 1e-9);                                // contact does not move a kinematic body
	assert_int_equal(din2, n);
	assert_true(r.traced("part present (din2 = 1)"));
	for (int j = 0; j < 6; j++)
		assert_true(r.plant.drive(j).state() == drive::State::operation_enabled);
}

}  // namespace

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_objects_over_sdo),
		cmocka_unit_test(test_io_tpdo_timing),
		cmocka_unit_test(test_error_outputs),
		cmocka_unit_test(test_gripper),
		cmocka_unit_test(test_conveyor_and_encoder),
		cmocka_unit_test(test_conveyor_random_commands),
		cmocka_unit_test(test_fd_profile_frames),
		cmocka_unit_test(test_reach_over_the_belt),
		cmocka_unit_test(test_push_on_moving_piece),
	};
	return cmocka_run_group_tests(tests, nullptr, nullptr);
}
