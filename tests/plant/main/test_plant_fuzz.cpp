// Random frames into primo::plant::Plant (seeded; PLANT_FUZZ_SEED and
// PLANT_FUZZ_FRAMES override): SYNCs, NMT, SDO requests, RPDOs of every
// length, identifiers around the plant's COB-IDs and anywhere else, FD,
// extended and remote frames. The plant must never crash (the sanitizer
// build checks memory and undefined behaviour), every frame it sends must be
// a valid frame, and the joint state must stay finite.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "main/plant.hpp"

extern "C" {
#include <cmocka.h>
}

using primo::plant::Plant;
using primo::plant::PlantConfig;

namespace {

uint64_t g_rng = 1;

uint64_t next()
{
	uint64_t z = (g_rng += 0x9E3779B97F4A7C15u);
	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
	return z ^ (z >> 31);
}

uint32_t below(uint32_t n) { return static_cast<uint32_t>(next() % n); }

hal_can_frame_t random_frame()
{
	static const uint32_t bases[] = {0x000, 0x080, 0x100, 0x180, 0x200, 0x280, 0x300, 0x380,
					 0x400, 0x480, 0x500, 0x580, 0x600, 0x700};
	hal_can_frame_t f{};
	const uint32_t kind = below(16);
	if (kind < 3) {
		f.id = 0x080;  // SYNC, sometimes with a counter byte
		f.len = static_cast<uint8_t>(below(3));
	} else if (kind < 13) {
		f.id = bases[below(14)] + below(20);
		f.len = static_cast<uint8_t>(below(9));
	} else {
		f.id = below(0x800);
		f.len = static_cast<uint8_t>(below(9));
	}
	const uint32_t fl = below(32);
	if (fl == 0) {
		f.flags = HAL_CAN_FLAG_RTR;
	} else if (fl == 1) {
		f.flags = HAL_CAN_FLAG_EFF;
		f.id = static_cast<uint32_t>(next() & 0x1FFFFFFFu);
	} else if (fl == 2) {
		f.flags = HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS;
		static const uint8_t fd[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
		f.len = fd[below(16)];
	}
	for (unsigned i = 0; i < f.len; i++)
		f.data[i] = static_cast<uint8_t>(next());
	if (f.id >= 0x600 && f.id < 0x680 && f.len == 8 && below(2) == 0) {
		// plausible SDO requests: index/sub of the drives' objects
		static const uint16_t idx[] = {0x1000, 0x1017, 0x1400, 0x1600, 0x1800, 0x1A00, 0x6040, 0x6060,
					       0x607A, 0x6065, 0x60C2, 0x607D, 0x2000, 0x1016, 0x1003};
		const uint16_t x = idx[below(15)];
		f.data[1] = static_cast<uint8_t>(x);
		f.data[2] = static_cast<uint8_t>(x >> 8);
		f.data[3] = static_cast<uint8_t>(below(8));
	}
	return f;
}

void test_random_frames(void **)
{
	const char *seed = std::getenv("PLANT_FUZZ_SEED");
	const char *frames = std::getenv("PLANT_FUZZ_FRAMES");
	g_rng = seed ? std::strtoull(seed, nullptr, 0) : 10;
	const unsigned long n = frames ? std::strtoul(frames, nullptr, 0) : 20000;
	PlantConfig c;
	c.urdf_path = std::string(PRIMO_SOURCE_DIR) + "/plant/robot/rx60.urdf";
	c.scene_path = std::string(PRIMO_SOURCE_DIR) + "/plant/scene/table.scene";
	c.physics_hz = 2000;
	unsigned long sent = 0, bad = 0;
	Plant p(c, [&](const hal_can_frame_t &f) {
		sent++;
		if (!hal_can_frame_valid(&f))
			bad++;
	});
	p.start();
	p.on_frame(hal_can_frame_t{0x000, 0, 2, {0x01, 0}, 0});  // NMT start all: PDOs active
	for (unsigned long k = 0; k < n; k++) {
		const hal_can_frame_t f = random_frame();
		p.on_frame(f);
		if (k % 4000 == 3999)
			p.on_frame(hal_can_frame_t{0x000, 0, 2, {0x01, 0}, 0});
	}
	double q[6], qd[6];
	p.joint_state(q, qd);
	for (int j = 0; j < 6; j++) {
		assert_true(std::isfinite(q[j]) && std::isfinite(qd[j]));
	}
	std::printf("plant fuzz: %lu random frames in, %lu out (%lu SYNCs), seed %llu\n", n, sent,
		    static_cast<unsigned long>(p.stats().syncs), static_cast<unsigned long long>(seed ? std::strtoull(seed, nullptr, 0) : 10));
	assert_int_equal(bad, 0);
	assert_true(sent > 0);
}

}  // namespace

int main()
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_random_frames),
	};
	return cmocka_run_group_tests(tests, nullptr, nullptr);
}
