// Real-time factor of the plant alone in lockstep: six drives in CSP
// following a sine on every joint, the F/T and distance sensors, SYNC at the
// cycle rate, physics at physics_hz; every frame through Plant::on_frame (the
// CANopen path included); the I/O node runs the conveyor (its kinematic
// workpiece moves every step, the encoder node sends every 10th SYNC).
// Prints figures only.
//
//   plant_bench [SIM_SECONDS] [CYCLE_US] [PHYSICS_HZ]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "main/plant.hpp"

using primo::plant::Plant;
using primo::plant::PlantConfig;

namespace {

hal_can_frame_t rpdo1(int node, uint16_t cw, int32_t target)
{
	hal_can_frame_t f{};
	f.id = 0x200u + static_cast<uint32_t>(node);
	f.len = 6;
	std::memcpy(f.data, &cw, 2);
	std::memcpy(f.data + 2, &target, 4);
	return f;
}

struct Run {
	double wall_s = 0;
	uint64_t frames_out = 0;
	primo::plant::PlantStats st;
};

Run run(double sim_s, uint32_t cycle_us, uint32_t physics_hz, bool profile)
{
	PlantConfig c;
	c.urdf_path = std::string(PRIMO_SOURCE_DIR) + "/plant/robot/rx60.urdf";
	c.scene_path = std::string(PRIMO_SOURCE_DIR) + "/plant/scene/table.scene";
	c.cycle_us = cycle_us;
	c.physics_hz = physics_hz;
	c.q0 = {0.2, 0.4, 1.2, 0.3, 0.8, -0.4};
	uint64_t out = 0;
	Plant p(c, [&out](const hal_can_frame_t &) { out++; });
	p.set_profiling(profile);
	p.start();
	hal_can_frame_t nmt{};
	nmt.id = 0;
	nmt.len = 2;
	nmt.data[0] = 1;
	p.on_frame(nmt);
	// the conveyor runs (do2 of the I/O node): its workpiece moves every step
	hal_can_frame_t io{};
	io.id = 0x212;
	io.len = 1;
	io.data[0] = 0x02;
	p.on_frame(io);
	hal_can_frame_t sync{};
	sync.id = 0x80;
	const double upr = 1.0 / p.drive(0).joint_rad_per_unit();
	const long cycles = std::lround(sim_s * 1e6 / cycle_us);
	const auto t0 = std::chrono::steady_clock::now();
	for (long k = 0; k < cycles; k++) {
		const double t = static_cast<double>(k) * cycle_us * 1e-6;
		const uint16_t cw = k < 2 ? 0x06 : (k < 4 ? 0x07 : 0x0F);
		for (int j = 0; j < 6; j++) {
			const double q = c.q0[static_cast<size_t>(j)] + 0.1 * (1 - std::cos(2 * M_PI * 0.5 * t));
			p.on_frame(rpdo1(1 + j, cw, static_cast<int32_t>(std::lround(q * upr))));
		}
		p.on_frame(sync);
	}
	Run r;
	r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
	r.frames_out = out;
	r.st = p.stats();
	for (int j = 0; j < 6; j++)
		if (p.drive(j).state() != primo::drive::State::operation_enabled)
			std::fprintf(stderr, "plant_bench: drive %d not in OPERATION ENABLED at the end\n", j + 1);
	return r;
}

}  // namespace

int main(int argc, char **argv)
{
	const double sim_s = argc > 1 ? std::atof(argv[1]) : 10.0;
	const uint32_t cycle_us = argc > 2 ? static_cast<uint32_t>(std::atoi(argv[2])) : 1000;
	const uint32_t hz = argc > 3 ? static_cast<uint32_t>(std::atoi(argv[3])) : 8000;
	// best of three (the machine is shared)
	Run a = run(sim_s, cycle_us, hz, false);
	for (int i = 0; i < 2; i++) {
		const Run x = run(sim_s, cycle_us, hz, false);
		if (x.wall_s < a.wall_s)
			a = x;
	}
	const double cycles = sim_s * 1e6 / cycle_us;
	std::printf("plant lockstep, 6 drives (CSP) + F/T + distance + I/O (conveyor running) + encoder, SYNC %u us, physics %u Hz, %.1f s simulated:\n",
		    cycle_us, hz, sim_s);
	std::printf("  best of 3: wall %.3f s, real-time factor %.1fx (simulated s per wall s), %.1f us per cycle, "
		    "%.2f frames out per cycle\n",
		    a.wall_s, sim_s / a.wall_s, a.wall_s / cycles * 1e6, static_cast<double>(a.frames_out) / cycles);
	const Run b = run(sim_s, cycle_us, hz, true);
	std::printf("  per cycle (profiled run, clock reads included: wall %.1f us per cycle): physics (ODE, arm) %.1f us, "
		    "drives + gears %.1f us, CANopen (10 nodes) %.1f us\n",
		    b.wall_s / cycles * 1e6, b.st.physics_s / cycles * 1e6, b.st.drives_s / cycles * 1e6,
		    b.st.canopen_s / cycles * 1e6);
	return 0;
}
