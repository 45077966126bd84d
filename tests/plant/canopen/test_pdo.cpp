/* tests/plant/canopen/test_pdo.cpp — SYNC, RPDO/TPDO processing and PDO remapping. */
#include "harness.hpp"

#include <cstdlib>
#include <new>

/* operator new/delete below are malloc/free on purpose (allocation counter) */
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

using namespace t;

/* Allocation counter for the hot-path test. */
static bool g_count_allocs = false;
static unsigned g_allocs = 0;
void *operator new(size_t n)
{
	if (g_count_allocs)
		g_allocs++;
	void *p = std::malloc(n ? n : 1);
	if (!p)
		throw std::bad_alloc();
	return p;
}
void operator delete(void *p) noexcept { std::free(p); }
void operator delete(void *p, size_t) noexcept { std::free(p); }

static Rig *operational(Rig *r)
{
	r->nmt(nmt_cs::START);
	r->out.clear();
	return r;
}

static void tpdo_on_every_sync(void **)
{
	Rig r;
	operational(&r);
	r.app.statusword = 0x1237;
	r.app.actual = -2;
	r.sync();
	assert_int_equal(r.out.size(), 1);
	hal_can_frame_t f = r.out[0];
	assert_int_equal(f.id, 0x185);
	assert_int_equal(f.len, 6);
	assert_int_equal(f.flags, 0);
	assert_int_equal(f.data[0], 0x37);
	assert_int_equal(f.data[1], 0x12);
	assert_int_equal(le32(f.data + 2), 0xFFFFFFFEu);
	r.sync();
	assert_int_equal(r.out.size(), 2);
}

static void tpdo_every_third_sync(void **)
{
	Rig r;
	assert_int_equal(r.dl(0x1800, 2, 3, 1), 0);
	operational(&r);
	for (int i = 0; i < 2; i++)
		r.sync(static_cast<uint8_t>(i + 1)); /* with counter byte */
	assert_int_equal(r.out.size(), 0);
	r.sync(3);
	assert_int_equal(r.out.size(), 1);
	for (int i = 0; i < 6; i++)
		r.sync();
	assert_int_equal(r.out.size(), 3);
}

static void tpdo_every_tenth_sync_from_start(void **)
{
	/* type 10 (the conveyor encoder's): SYNCs before the NMT start do not
	 * count; the 10th, 20th, ... SYNC after it sends; a stop and a new start
	 * count afresh; the largest cyclic type, 240, likewise */
	Rig r;
	assert_int_equal(r.dl(0x1800, 2, 10, 1), 0);
	for (int i = 0; i < 7; i++)
		r.sync();
	operational(&r);
	for (int k = 1; k <= 35; k++) {
		r.sync();
		assert_int_equal(r.count_id(0x185), k / 10);
	}
	r.nmt(nmt_cs::STOP);
	r.sync();
	r.nmt(nmt_cs::START);
	r.out.clear();
	for (int k = 1; k <= 10; k++) {
		r.sync();
		assert_int_equal(r.count_id(0x185), k == 10 ? 1 : 0);
	}
	r.nmt(nmt_cs::PRE_OPERATIONAL);
	assert_int_equal(r.dl(0x1800, 2, 240, 1), 0);
	assert_int_equal(r.dl(0x1800, 2, 241, 1), abort_code::RANGE);
	operational(&r);
	for (int k = 1; k <= 480; k++)
		r.sync();
	assert_int_equal(r.count_id(0x185), 2);
}

static void tpdo_acyclic_synchronous(void **)
{
	Rig r;
	assert_int_equal(r.dl(0x1800, 2, 0, 1), 0);
	operational(&r);
	r.sync();
	assert_int_equal(r.out.size(), 0);
	r.node->trigger_tpdo(0, r.now);
	assert_int_equal(r.out.size(), 0); /* waits for SYNC */
	r.sync();
	assert_int_equal(r.out.size(), 1);
	r.sync();
	assert_int_equal(r.out.size(), 1);
}

static void tpdo_event_timer_and_inhibit(void **)
{
	Rig r;
	/* event driven, event timer 10 ms, inhibit 5 ms: set while invalid */
	assert_int_equal(r.dl(0x1800, 1, 0x80000185u, 4), 0);
	assert_int_equal(r.dl(0x1800, 2, 255, 1), 0);
	assert_int_equal(r.dl(0x1800, 3, 50, 2), 0);
	assert_int_equal(r.dl(0x1800, 5, 10, 2), 0);
	assert_int_equal(r.dl(0x1800, 1, 0x185, 4), 0);
	r.nmt(nmt_cs::START);
	r.out.clear();
	r.advance(0); /* entering OPERATIONAL sends the event-driven TPDO once */
	assert_int_equal(r.count_id(0x185), 1);
	r.out.clear();
	r.sync(); /* not synchronous */
	assert_int_equal(r.out.size(), 0);
	r.advance(9 * MS);
	assert_int_equal(r.out.size(), 0);
	r.advance(1 * MS);
	assert_int_equal(r.count_id(0x185), 1);
	r.out.clear();
	/* application event 1 ms later: inhibited until 5 ms after the last one */
	r.advance(1 * MS);
	r.node->trigger_tpdo(0, r.now);
	assert_int_equal(r.out.size(), 0);
	r.advance(3 * MS);
	assert_int_equal(r.out.size(), 0);
	r.advance(1 * MS);
	assert_int_equal(r.count_id(0x185), 1);
	r.out.clear();
	/* inhibit time of a valid PDO cannot change */
	assert_int_equal(r.dl(0x1800, 3, 0, 2), abort_code::STATE);
	/* a synchronous trigger is ignored for cyclic types */
	assert_int_equal(r.dl(0x1800, 2, 1, 1), 0);
	r.node->trigger_tpdo(0, r.now);
	assert_int_equal(r.out.size(), 0);
}

static void rpdo_latched_at_sync(void **)
{
	Rig r;
	operational(&r);
	std::vector<int32_t> seen;
	r.node->on_sync([&](uint8_t, uint64_t) {
		seen.push_back(r.app.target);
		r.app.actual = r.app.target + 1; /* the drive answers in this cycle's TPDO */
	});
	r.rx(0x205, {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00});
	assert_false(r.node->rpdo_latched(0));
	assert_int_equal(r.app.controlword, 0); /* not before SYNC */
	assert_int_equal(r.app.target, 0);
	r.sync();
	assert_int_equal(r.app.controlword, 0x000F);
	assert_int_equal(r.app.target, 10000);
	assert_int_equal(seen.size(), 1);
	assert_int_equal(seen[0], 10000);
	assert_int_equal(r.out.size(), 1);
	assert_int_equal(le32(r.out[0].data + 2), 10001);
	assert_true(r.node->rpdo_latched(0));
	/* two RPDOs in one cycle: the last one counts */
	r.rx(0x205, {0x0F, 0x00, 1, 0, 0, 0});
	r.rx(0x205, {0x0F, 0x00, 2, 0, 0, 0});
	r.sync();
	assert_int_equal(r.app.target, 2);
	/* no RPDO in a cycle: the set-point stays */
	r.app.target = 77;
	r.sync();
	assert_int_equal(r.app.target, 77);
	assert_false(r.node->rpdo_latched(0));
	assert_false(r.node->rpdo_latched(1)); /* invalid PDO */
	assert_false(r.node->rpdo_latched(9)); /* no such PDO */
}

static void rpdo_event_driven(void **)
{
	Rig r;
	assert_int_equal(r.dl(0x1400, 2, 254, 1), 0);
	operational(&r);
	unsigned calls = 0;
	r.node->on_rpdo([&](unsigned n, uint64_t) {
		assert_int_equal(n, 0);
		calls++;
	});
	r.rx(0x205, {0x06, 0x00, 5, 0, 0, 0});
	assert_int_equal(r.app.controlword, 6);
	assert_int_equal(r.app.target, 5);
	assert_int_equal(calls, 1);
}

static void rpdo_wrong_length(void **)
{
	Rig r;
	operational(&r);
	r.rx(0x205, {0x0F, 0x00, 0x10, 0x27, 0x00}); /* 5 of 6 bytes */
	assert_int_equal(r.out.size(), 1);
	hal_can_frame_t e = r.out[0];
	assert_int_equal(e.id, 0x85);
	assert_int_equal(e.len, 8);
	assert_int_equal(e.data[0], 0x10);
	assert_int_equal(e.data[1], 0x82);
	assert_int_equal(e.data[2], err_reg::GENERIC | err_reg::COMMUNICATION);
	assert_int_equal(r.events.back().kind, NodeEvent::RPDO_LENGTH);
	r.out.clear();
	r.rx(0x205, {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00, 0x00}); /* 7 bytes */
	assert_int_equal(r.count_id(0x85), 1);
	assert_int_equal(r.out[0].data[0] | r.out[0].data[1] << 8, 0x8210);
	r.rx(0x205, {});
	r.sync();
	assert_int_equal(r.app.controlword, 0); /* ignored */
	assert_int_equal(r.app.target, 0);
	assert_int_equal(r.node->stats().rpdo_length, 3);
	/* 0x1003 holds the code */
	uint32_t v;
	assert_int_equal(r.ul32(0x1003, 0, &v), 0);
	assert_int_equal(v, 3);
	assert_int_equal(r.ul32(0x1003, 1, &v), 0);
	assert_int_equal(v & 0xFFFF, 0x8210);
}

static void pdos_only_in_operational(void **)
{
	Rig r; /* pre-operational */
	unsigned syncs = 0;
	r.node->on_sync([&](uint8_t, uint64_t) { syncs++; });
	r.rx(0x205, {0x0F, 0x00, 1, 0, 0, 0});
	r.sync();
	assert_int_equal(syncs, 1); /* the application still sees SYNC */
	assert_int_equal(r.app.target, 0);
	assert_int_equal(r.out.size(), 0);
	r.nmt(nmt_cs::START);
	r.sync();
	assert_int_equal(r.app.target, 0); /* data received before OPERATIONAL is dropped */
	assert_int_equal(r.count_id(0x185), 1);
	r.nmt(nmt_cs::STOP);
	r.out.clear();
	r.sync();
	assert_int_equal(syncs, 2); /* no SYNC in STOPPED */
	assert_int_equal(r.out.size(), 0);
}

static void rpdo_timeout(void **)
{
	Rig r;
	assert_int_equal(r.dl(0x1400, 5, 20, 2), 0);
	operational(&r);
	r.advance(100 * MS); /* monitoring starts with the first RPDO */
	assert_int_equal(r.out.size(), 0);
	r.rx(0x205, {0x0F, 0x00, 1, 0, 0, 0});
	r.advance(19 * MS);
	assert_int_equal(r.out.size(), 0);
	r.rx(0x205, {0x0F, 0x00, 1, 0, 0, 0});
	r.advance(19 * MS);
	assert_int_equal(r.out.size(), 0);
	r.advance(1 * MS);
	assert_int_equal(r.out.size(), 1);
	assert_int_equal(r.out[0].id, 0x85);
	assert_int_equal(r.out[0].data[0] | r.out[0].data[1] << 8, 0x8250);
	assert_int_equal(r.events.back().kind, NodeEvent::RPDO_LOST);
	assert_int_equal(r.events.back().pdo, 0);
	r.advance(100 * MS);
	assert_int_equal(r.out.size(), 1); /* reported once */
	r.rx(0x205, {0x0F, 0x00, 1, 0, 0, 0});
	r.advance(20 * MS);
	assert_int_equal(r.out.size(), 2); /* re-armed by the next RPDO */
}

static void remap_procedure(void **)
{
	Rig r;
	/* TPDO 2 (0x1801/0x1A01): statusword + torque + mode, event driven; RPDO 2: torque + mode */
	assert_int_equal(r.dl(0x1801, 1, 0x80000285u, 4), 0);
	assert_int_equal(r.dl(0x1A01, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1A01, 1, 0x60410010, 4), 0);
	assert_int_equal(r.dl(0x1A01, 2, 0x60710010, 4), 0);
	assert_int_equal(r.dl(0x1A01, 3, 0x60600008, 4), 0);
	assert_int_equal(r.dl(0x1A01, 0, 3, 1), 0);
	assert_int_equal(r.dl(0x1801, 2, 1, 1), 0);
	assert_int_equal(r.dl(0x1801, 1, 0x00000285u, 4), 0);
	assert_int_equal(r.dl(0x1401, 1, 0x80000305u, 4), 0);
	assert_int_equal(r.dl(0x1601, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1601, 1, 0x60710010, 4), 0);
	assert_int_equal(r.dl(0x1601, 2, 0x00050008, 4), 0); /* dummy UNSIGNED8 */
	assert_int_equal(r.dl(0x1601, 3, 0x60600008, 4), 0);
	assert_int_equal(r.dl(0x1601, 0, 3, 1), 0);
	assert_int_equal(r.dl(0x1401, 1, 0x00000305u, 4), 0);
	uint32_t v;
	assert_int_equal(r.ul32(0x1A01, 2, &v), 0);
	assert_int_equal(v, 0x60710010);
	operational(&r);
	r.rx(0x305, {0x2C, 0x01, 0xAA, 9});
	r.sync();
	assert_int_equal(r.app.torque, 300);
	assert_int_equal(r.app.mode, 9);
	assert_int_equal(r.count_id(0x285), 1);
	for (auto &f : r.out) {
		if (f.id != 0x285)
			continue;
		assert_int_equal(f.len, 5);
		assert_int_equal(f.data[2] | f.data[3] << 8, 300);
		assert_int_equal(f.data[4], 9);
	}
	/* a refused value in an RPDO leaves that object alone */
	r.rx(0x305, {0x2C, 0x01, 0xAA, 3});
	r.sync();
	assert_int_equal(r.app.mode, 9);
	assert_true(r.node->stats().rpdo_refused >= 1);
}

static void remap_refusals(void **)
{
	Rig r;
	/* PDO valid: mapping locked */
	assert_int_equal(r.dl(0x1A00, 0, 0, 1), abort_code::STATE);
	assert_int_equal(r.dl(0x1A00, 1, 0x60410010, 4), abort_code::STATE);
	/* CAN-ID of a valid PDO cannot change; restricted and 29-bit IDs refused */
	assert_int_equal(r.dl(0x1800, 1, 0x186, 4), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 1, 0x80000186u, 4), 0);
	assert_int_equal(r.dl(0x1800, 1, 0x000005FFu, 4), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 1, 0x0000007Fu, 4), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 1, 0x00000705u, 4), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 1, 0x20000186u, 4), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 1, 0x00001186u, 4), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 2, 241, 1), abort_code::RANGE);
	assert_int_equal(r.dl(0x1800, 2, 253, 1), abort_code::RANGE);
	/* invalid now: count first */
	assert_int_equal(r.dl(0x1A00, 1, 0x60410010, 4), abort_code::STATE); /* count != 0 */
	assert_int_equal(r.dl(0x1A00, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1A00, 1, 0x12340010, 4), abort_code::NO_OBJECT);
	assert_int_equal(r.dl(0x1A00, 1, 0x60400110, 4), abort_code::NO_SUBINDEX);
	assert_int_equal(r.dl(0x1A00, 1, 0x20060008, 4), abort_code::NOT_MAPPABLE); /* not mappable */
	assert_int_equal(r.dl(0x1A00, 1, 0x60410020, 4), abort_code::NOT_MAPPABLE); /* wrong length */
	assert_int_equal(r.dl(0x1A00, 1, 0x60410004, 4), abort_code::NOT_MAPPABLE); /* bit-wise */
	assert_int_equal(r.dl(0x1A00, 1, 0x00050008, 4), abort_code::NOT_MAPPABLE); /* dummy in TPDO */
	assert_int_equal(r.dl(0x1A00, 1, 0x10080008, 4), abort_code::NOT_MAPPABLE); /* string */
	/* RPDO: read-only objects cannot be mapped */
	assert_int_equal(r.dl(0x1400, 1, 0x80000205u, 4), 0);
	assert_int_equal(r.dl(0x1600, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1600, 1, 0x60410010, 4), abort_code::NOT_MAPPABLE);
	assert_int_equal(r.dl(0x1600, 1, 0x00070010, 4), abort_code::NOT_MAPPABLE); /* dummy size */
	/* over 64 bits */
	assert_int_equal(r.dl(0x1A00, 1, 0x20020040, 4), 0);
	assert_int_equal(r.dl(0x1A00, 2, 0x60410010, 4), 0);
	assert_int_equal(r.dl(0x1A00, 0, 2, 1), abort_code::PDO_LENGTH);
	assert_int_equal(r.dl(0x1A00, 0, 9, 1), abort_code::RANGE);
	assert_int_equal(r.dl(0x1A00, 2, 0, 4), 0);
	assert_int_equal(r.dl(0x1A00, 0, 2, 1), abort_code::NOT_MAPPABLE); /* entry 2 empty */
	assert_int_equal(r.dl(0x1A00, 0, 1, 1), 0);
	assert_int_equal(r.dl(0x1A00, 9, 0, 4), abort_code::NO_SUBINDEX);
	uint32_t v;
	assert_int_equal(r.ul32(0x1A00, 0, &v), 0);
	assert_int_equal(v, 1);
	/* the failed count write kept the previous mapping in force */
	assert_int_equal(r.dl(0x1800, 1, 0x186, 4), 0);
	operational(&r);
	r.sync();
	assert_int_equal(r.out.size(), 1);
	assert_int_equal(r.out[0].id, 0x186);
	assert_int_equal(r.out[0].len, 8);
}

static void reset_comm_restores_mapping(void **)
{
	Rig r;
	assert_int_equal(r.dl(0x1800, 1, 0x80000185u, 4), 0);
	assert_int_equal(r.dl(0x1A00, 0, 0, 1), 0);
	r.nmt(nmt_cs::RESET_COMM);
	uint32_t v;
	assert_int_equal(r.ul32(0x1800, 1, &v), 0);
	assert_int_equal(v, 0x185);
	assert_int_equal(r.ul32(0x1A00, 0, &v), 0);
	assert_int_equal(v, 2);
	assert_int_equal(r.ul32(0x1A00, 2, &v), 0);
	assert_int_equal(v, 0x60640020);
	/* unused PDOs are invalid by default */
	assert_int_equal(r.ul32(0x1803, 1, &v), 0);
	assert_int_equal(v, 0x80000485u);
	assert_int_equal(r.ul32(0x1403, 1, &v), 0);
	assert_int_equal(v, 0x80000505u);
}

static void fd_profile(void **)
{
	Rig r(7, true);
	/* TPDO 1: 2 + 4 + 8 = 14 bytes; RPDO 1: 2 + 4 + 2 + 2 = 10 bytes */
	assert_int_equal(r.dl(0x1800, 1, 0x80000187u, 4), 0);
	assert_int_equal(r.dl(0x1A00, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1A00, 3, 0x20020040, 4), 0);
	assert_int_equal(r.dl(0x1A00, 0, 3, 1), 0);
	assert_int_equal(r.dl(0x1800, 1, 0x187, 4), 0);
	assert_int_equal(r.dl(0x1400, 1, 0x80000207u, 4), 0);
	assert_int_equal(r.dl(0x1600, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1600, 3, 0x60710010, 4), 0);
	assert_int_equal(r.dl(0x1600, 4, 0x60710010, 4), 0); /* same object twice: allowed */
	assert_int_equal(r.dl(0x1600, 0, 4, 1), 0);
	assert_int_equal(r.dl(0x1400, 1, 0x207, 4), 0);
	operational(&r);
	r.app.big = 0x0807060504030201ull;
	r.sync();
	assert_int_equal(r.out.size(), 1);
	hal_can_frame_t f = r.out[0];
	assert_int_equal(f.len, 16); /* 14 bytes padded to the FD length 16 */
	assert_int_equal(f.flags, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS);
	assert_int_equal(f.data[6], 1);
	assert_int_equal(f.data[13], 8);
	assert_int_equal(f.data[14], 0);
	hal_can_frame_t in = t::frame(0x207, {1, 0, 2, 0, 0, 0, 3, 0, 4, 0, 0, 0}, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS);
	r.rx(in); /* 10 bytes in a 12-byte FD frame */
	r.sync();
	assert_int_equal(r.app.controlword, 1);
	assert_int_equal(r.app.target, 2);
	assert_int_equal(r.app.torque, 4);
	r.out.clear();
	in.len = 16; /* too long */
	r.rx(in);
	assert_int_equal(r.count_id(0x87), 1);
	/* a classic node cannot map beyond 8 bytes or 8 entries */
	Rig c;
	assert_int_equal(c.dl(0x1800, 1, 0x80000185u, 4), 0);
	assert_int_equal(c.dl(0x1A00, 0, 0, 1), 0);
	assert_int_equal(c.dl(0x1A00, 3, 0x20020040, 4), 0);
	assert_int_equal(c.dl(0x1A00, 0, 3, 1), abort_code::PDO_LENGTH);
	/* and ignores FD frames */
	c.nmt(nmt_cs::START);
	c.out.clear();
	c.rx(t::frame(0x205, {0x0F, 0, 1, 0, 0, 0}, HAL_CAN_FLAG_FD));
	c.sync();
	assert_int_equal(c.app.target, 0);
	assert_int_equal(c.count_id(0x85), 0);
}

static void hot_path_does_not_allocate(void **)
{
	Rig r;
	assert_int_equal(r.dl(0x1801, 1, 0x80000285u, 4), 0);
	assert_int_equal(r.dl(0x1A01, 0, 0, 1), 0);
	assert_int_equal(r.dl(0x1A01, 1, 0x60410010, 4), 0);
	assert_int_equal(r.dl(0x1A01, 0, 1, 1), 0);
	assert_int_equal(r.dl(0x1801, 2, 1, 1), 0);
	assert_int_equal(r.dl(0x1801, 1, 0x285, 4), 0);
	operational(&r);
	unsigned syncs = 0;
	r.node->on_sync([&](uint8_t, uint64_t) { syncs++; });
	size_t sent = 0;
	Node &n = *r.node;
	ObjectDictionary od2;
	Node quiet(od2, NodeConfig{}, [&](const hal_can_frame_t &) { sent++; });
	(void)quiet;
	r.out.reserve(10000);
	hal_can_frame_t rp = t::frame(0x205, {0x0F, 0, 1, 0, 0, 0});
	hal_can_frame_t sy = t::frame(0x80, {});
	g_allocs = 0;
	g_count_allocs = true;
	for (int i = 0; i < 1000; i++) {
		rp.data[2] = static_cast<uint8_t>(i);
		n.on_frame(rp, r.now);
		n.on_frame(sy, r.now);
		r.now += MS;
		n.tick(r.now);
	}
	g_count_allocs = false;
	assert_int_equal(g_allocs, 0);
	assert_int_equal(syncs, 1000);
	assert_int_equal(r.count_id(0x185), 1000);
	assert_int_equal(r.count_id(0x285), 1000);
	assert_int_equal(r.app.target, 999 & 0xFF);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(tpdo_on_every_sync),
		cmocka_unit_test(tpdo_every_third_sync),
		cmocka_unit_test(tpdo_every_tenth_sync_from_start),
		cmocka_unit_test(tpdo_acyclic_synchronous),
		cmocka_unit_test(tpdo_event_timer_and_inhibit),
		cmocka_unit_test(rpdo_latched_at_sync),
		cmocka_unit_test(rpdo_event_driven),
		cmocka_unit_test(rpdo_wrong_length),
		cmocka_unit_test(pdos_only_in_operational),
		cmocka_unit_test(rpdo_timeout),
		cmocka_unit_test(remap_procedure),
		cmocka_unit_test(remap_refusals),
		cmocka_unit_test(reset_comm_restores_mapping),
		cmocka_unit_test(fd_profile),
		cmocka_unit_test(hot_path_does_not_allocate),
	};
	return cmocka_run_group_tests_name("plant_canopen_pdo", tests, NULL, NULL);
}
