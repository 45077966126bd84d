// The CANopen master (firmware/fieldbus) against the emulated cell in-process:
// primo::plant::Plant takes the master's frames and returns its own, no bus.
// Boot (NMT reset communication, boot-ups, identity, SDO configuration with
// the segmented upload of 0x1008, PDO verification, NMT start), enable
// (shutdown -> switch on -> enable operation, target = actual), a small CSP
// motion of every joint in both profiles, the actual positions following;
// a drive fault (following error from a set-point jump injected past the
// master) reported and reset; heartbeat loss when the plant stops answering.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fieldbus/co_master.h"
#include "main/plant.hpp"

extern "C" {
#include <cmocka.h>
}

using primo::plant::Plant;
using primo::plant::PlantConfig;

namespace {

std::string src(const std::string &rel) { return std::string(PRIMO_SOURCE_DIR) + "/" + rel; }

co_frame_t to_co(const hal_can_frame_t &h)
{
	co_frame_t f{};
	f.id = h.id;
	f.flags = h.flags;
	f.len = h.len;
	std::memcpy(f.data, h.data, h.len);
	return f;
}

hal_can_frame_t to_hal(const co_frame_t &f)
{
	hal_can_frame_t h{};
	h.id = f.id;
	h.flags = f.flags;
	h.len = f.len;
	std::memcpy(h.data, f.data, f.len);
	return h;
}

PlantConfig plant_config(bool fd, uint32_t cycle_us)
{
	PlantConfig c;
	c.urdf_path = src("plant/robot/rx60.urdf");
	c.scene_path = src("plant/scene/table.scene");
	c.fd = fd;
	c.cycle_us = cycle_us;
	c.physics_hz = 8000;
	return c;
}

struct Rig {
	co_master_cfg_t cfg{};
	co_master_t m{};
	co_txq_t tx{};
	std::vector<hal_can_frame_t> from_plant;
	Plant plant;
	uint64_t now = 0;
	bool plant_silent = false;   // the plant receives nothing (cable cut)
	std::vector<co_event_t> events;
	std::vector<co_frame_t> rpdos;  // RPDOs of the last cycle_outputs

	Rig(bool fd, uint32_t cycle_us)
	    : plant(plant_config(fd, cycle_us), [this](const hal_can_frame_t &f) { from_plant.push_back(f); })
	{
		co_master_cfg_default(&cfg, fd ? CO_PROFILE_FD : CO_PROFILE_CLASSIC, cycle_us);
		for (int a = 0; a < PRIMO_MAX_AXES; a++) {
			cfg.q_min_rad[a] = -1.8;
			cfg.q_max_rad[a] = 1.8;
		}
		assert_int_equal(co_master_init(&m, &cfg), 0);
		plant.start();
		from_plant.clear(); // the power-on boot-ups, before the master listens
	}
	void send()
	{
		for (uint16_t i = 0; i < tx.n; i++)
			if (!plant_silent)
				plant.on_frame(to_hal(tx.f[i]));
		co_txq_clear(&tx);
	}
	void deliver()
	{
		std::vector<hal_can_frame_t> in;
		in.swap(from_plant);
		for (const auto &h : in) {
			const co_frame_t f = to_co(h);
			co_master_rx(&m, &f, now);
		}
	}
	void pop_events()
	{
		co_event_t e;
		while (co_master_event_pop(&m, &e) == 0)
			events.push_back(e);
	}
	bool any_fatal() const
	{
		for (const auto &e : events)
			if (e.fatal)
				return true;
		return false;
	}
	void print_events() const
	{
		for (const auto &e : events)
			std::printf("  event %s node %u code 0x%04X sub %u detail 0x%08X at %llu us%s\n",
				    co_event_kind_name(e.kind), e.node, e.code, e.sub, e.detail,
				    static_cast<unsigned long long>(e.time_us), e.fatal ? " (fatal)" : "");
	}
	void boot()
	{
		for (int i = 0; i < 10000 && co_master_phase(&m) != CO_PHASE_OPERATIONAL; i++) {
			co_master_poll(&m, now, &tx);
			send();
			deliver();
			pop_events();
			if (co_master_phase(&m) == CO_PHASE_FAILED)
				break;
			now += 1000;
		}
		if (co_master_phase(&m) != CO_PHASE_OPERATIONAL)
			print_events();
		assert_int_equal(co_master_phase(&m), CO_PHASE_OPERATIONAL);
	}
	/// one cycle: SYNC, TPDOs, decode, the set-points (NULL: hold), RPDOs
	int cycle(co_inputs_t *in, const co_outputs_t *out)
	{
		assert_int_equal(co_master_cycle_begin(&m, now, &tx), 0);
		send();
		deliver();
		assert_int_equal(co_master_cycle_end(&m, now, in), 0);
		const int rc = co_master_cycle_outputs(&m, out, &tx);
		rpdos.assign(tx.f, tx.f + tx.n);
		send();
		deliver();
		pop_events();
		now += cfg.cycle_us;
		return rc;
	}
	int32_t rpdo_target(int axis) const
	{
		for (const auto &f : rpdos)
			if (f.id == 0x200u + cfg.node[axis].id) {
				int32_t v;
				std::memcpy(&v, f.data + 2, 4);
				return v;
			}
		fail_msg("no RPDO for axis %d", axis);
		return 0;
	}
	uint16_t rpdo_cw(int axis) const
	{
		for (const auto &f : rpdos)
			if (f.id == 0x200u + cfg.node[axis].id)
				return static_cast<uint16_t>(f.data[0] | (f.data[1] << 8));
		return 0xFFFF;
	}
	/// cycles with ENABLE until every drive is OPERATION ENABLED; checks the
	/// sequencing and that each target equals the actual position meanwhile
	void enable(co_inputs_t *in)
	{
		co_master_drive_cmd(&m, CO_DRIVE_CMD_ENABLE);
		co_outputs_t hold{};
		for (int k = 0; k < 20; k++) {
			for (int a = 0; a < PRIMO_MAX_AXES; a++)
				hold.q_rad[a] = in->drive[a].q_rad;
			const int rc = cycle(in, k == 0 ? nullptr : &hold);
			if (in->all_enabled)
				return;
			for (int a = 0; a < PRIMO_MAX_AXES; a++) {
				const double u = cfg.units_per_rad[a];
				if (in->drive[a].state != CO_402_OPERATION_ENABLED)
					assert_int_equal(rpdo_target(a), static_cast<int32_t>(std::lround(in->drive[a].q_rad * u)));
			}
			(void)rc;
		}
		print_events();
		fail_msg("drives not enabled in 20 cycles");
	}
};

void run_motion(bool fd, uint32_t cycle_us, int cycles)
{
	Rig r(fd, cycle_us);
	r.boot();
	assert_false(r.any_fatal());
	// the device names came over the segmented upload (longer than 4 bytes)
	assert_string_equal(r.m.node[0].name, "primo servo drive");
	assert_string_equal(r.m.node[PRIMO_MAX_AXES].name, "primo F/T sensor");
	assert_string_equal(r.m.node[PRIMO_MAX_AXES + 1].name, "primo distance sensor");
	const co_master_stats_t *st = co_master_stats(&r.m);
	std::printf("  %s %u us: boot in %u SDO requests, %llu ms of master time\n", fd ? "fd" : "classic", cycle_us,
		    st->sdo_requests, static_cast<unsigned long long>(r.now / 1000));
	assert_int_equal(st->sdo_aborts, 0);
	assert_int_equal(st->sdo_timeouts, 0);

	co_inputs_t in{};
	r.cycle(&in, nullptr);
	assert_int_equal(in.wc, in.wc_expected);
	assert_int_equal(in.wc_expected, fd ? 8 : 16);
	r.enable(&in);
	// the first enabled cycle: the targets are still the actual positions
	double q0[PRIMO_MAX_AXES];
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		q0[a] = in.drive[a].q_rad;

	const double amp = 0.1, period_s = cycles * cycle_us * 1e-6;
	std::vector<std::vector<double>> sent;
	double worst = 0.0, worst_step = 0.0;
	co_outputs_t out{};
	for (int k = 1; k <= cycles + 50; k++) {
		const double t = std::min(k, cycles) * cycle_us * 1e-6;
		std::vector<double> sp(PRIMO_MAX_AXES);
		for (int a = 0; a < PRIMO_MAX_AXES; a++) {
			const double s = (a % 2 == 0 ? 1.0 : -1.0) * amp * 0.5 * (1.0 - std::cos(2.0 * M_PI * t / period_s));
			sp[a] = q0[a] + s;
			out.q_rad[a] = sp[a];
			out.dq_ff_rad_s[a] = 0.0;
		}
		assert_int_equal(r.cycle(&in, &out), 0);
		assert_int_equal(in.wc, in.wc_expected);
		assert_true(in.all_enabled);
		sent.push_back(sp);
		for (int a = 0; a < PRIMO_MAX_AXES; a++) {
			const double u = r.cfg.units_per_rad[a];
			assert_int_equal(r.rpdo_target(a), static_cast<int32_t>(std::lround(sp[a] * u)));
			assert_int_equal(r.rpdo_cw(a), 0x000F);
			if (sent.size() >= 2)
				worst_step = std::max(worst_step, std::fabs(sp[a] - sent[sent.size() - 2][a]));
			// the TPDO of SYNC n shows the set-point sent before SYNC n-1
			if (sent.size() >= 3) {
				const double e = std::fabs(in.drive[a].q_rad - sent[sent.size() - 3][a]);
				worst = std::max(worst, e);
			}
		}
	}
	std::printf("  %s %u us: %d cycles, max |actual - set-point two cycles before| %.3f mrad, max step %.3f mrad\n",
		    fd ? "fd" : "classic", cycle_us, cycles, worst * 1e3, worst_step * 1e3);
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		assert_true(std::fabs(in.drive[a].q_rad - q0[a]) < 1e-3); // back where it started, at rest
	assert_true(worst < 5e-3);
	assert_false(r.any_fatal());
	if (r.any_fatal())
		r.print_events();
	assert_int_equal(st->tpdo_missing, 0);
	assert_true(in.ft_fresh);
	assert_true(in.dist_fresh);
	assert_true(std::isfinite(in.wrench[2]));
}

void test_classic_2ms(void **) { run_motion(false, 2000, 300); }
void test_fd_1ms(void **) { run_motion(true, 1000, 500); }

/// A drive faults (a set-point jump sent past the master's checks); the master
/// reports DRIVE_FAULT with the EMCY's code, and a fault reset re-enables it.
void test_fault_and_reset(void **)
{
	Rig r(false, 2000);
	r.boot();
	co_inputs_t in{};
	r.cycle(&in, nullptr);
	r.enable(&in);
	// inject: a target 0.2 rad away straight to drive 3 (the master would refuse it)
	const double u = r.cfg.units_per_rad[2];
	co_frame_t f{};
	f.id = 0x200u + 3u;
	f.len = 6;
	const int32_t tgt = static_cast<int32_t>(std::lround((in.drive[2].q_rad + 0.2) * u));
	f.data[0] = 0x0F;
	std::memcpy(f.data + 2, &tgt, 4);
	co_outputs_t hold{};
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		hold.q_rad[a] = in.drive[a].q_rad;
	bool faulted = false;
	for (int k = 0; k < 200 && !faulted; k++) {
		r.plant.on_frame(to_hal(f));
		r.cycle(&in, &hold);
		faulted = in.drive[2].state == CO_402_FAULT;
	}
	assert_true(faulted);
	bool ev_fault = false, ev_emcy = false;
	for (const auto &e : r.events) {
		if (e.kind == CO_EV_DRIVE_FAULT && e.node == 3) {
			ev_fault = true;
			assert_int_equal(e.code, 0x8611);
			assert_true(e.fatal);
		}
		if (e.kind == CO_EV_EMCY && e.node == 3 && e.code == 0x8611)
			ev_emcy = true;
	}
	assert_true(ev_emcy);
	assert_true(ev_fault);
	assert_string_equal(co_emcy_text(0x8611), "following error");
	// fault reset, then enable again without a jump
	co_master_drive_cmd(&r.m, CO_DRIVE_CMD_FAULT_RESET);
	bool enabled = false;
	for (int k = 0; k < 30 && !enabled; k++) {
		for (int a = 0; a < PRIMO_MAX_AXES; a++)
			hold.q_rad[a] = in.drive[a].q_rad;
		const int rc = r.cycle(&in, &hold);
		(void)rc;
		if (in.drive[2].state != CO_402_OPERATION_ENABLED)
			assert_int_equal(r.rpdo_target(2), static_cast<int32_t>(std::lround(in.drive[2].q_rad * u)));
		enabled = in.all_enabled;
	}
	assert_true(enabled);
}

/// The plant stops hearing the master (and so stops answering): TPDOs go
/// missing (counted, a fault after max_missed_tpdo), then the heartbeats.
void test_plant_gone(void **)
{
	Rig r(false, 2000);
	r.boot();
	co_inputs_t in{};
	r.cycle(&in, nullptr);
	r.enable(&in);
	r.events.clear();
	r.plant_silent = true;
	co_outputs_t hold{};
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		hold.q_rad[a] = in.drive[a].q_rad;
	for (int k = 0; k < 200; k++)
		r.cycle(&in, &hold);
	assert_int_equal(in.wc, 0);
	int missing = 0, hb = 0;
	for (const auto &e : r.events) {
		missing += e.kind == CO_EV_TPDO_MISSING;
		hb += e.kind == CO_EV_HEARTBEAT_LOST;
	}
	assert_int_equal(missing, 16); // every expected TPDO, once
	assert_int_equal(hb, 8);       // every node, once
	assert_int_equal(co_master_stats(&r.m)->tpdo_missing, 16u * 200u);
}

}  // namespace

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_classic_2ms),
		cmocka_unit_test(test_fd_1ms),
		cmocka_unit_test(test_fault_and_reset),
		cmocka_unit_test(test_plant_gone),
	};
	return cmocka_run_group_tests_name("co_plant", tests, nullptr, nullptr);
}
