/* Unit tests of simbus/wire.h and the frame rules of proto.h. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "simbus/bittime.h"
#include "simbus/wire.h"

static void test_le_helpers(void **state)
{
	(void)state;
	uint8_t b[8];
	simbus_put_u32(b, 0x11223344u);
	assert_int_equal(b[0], 0x44);
	assert_int_equal(b[3], 0x11);
	assert_int_equal(simbus_get_u32(b), 0x11223344u);
	simbus_put_u64(b, 0x0102030405060708ull);
	assert_int_equal(b[0], 0x08);
	assert_int_equal(b[7], 0x01);
	assert_true(simbus_get_u64(b) == 0x0102030405060708ull);
	simbus_put_u16(b, 0xBEEF);
	assert_int_equal(b[0], 0xEF);
	assert_int_equal(simbus_get_u16(b), 0xBEEF);
}

static void test_roundtrip_frame(void **state)
{
	(void)state;
	hal_can_frame_t f, g;
	memset(&f, 0, sizeof(f));
	f.id = 0x1ABCDEF0u;
	f.flags = HAL_CAN_FLAG_EFF | HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS;
	f.len = 64;
	for (int i = 0; i < 64; i++) {
		f.data[i] = (uint8_t)(3 * i);
	}
	f.ts_ns = 123456789012ull;
	uint8_t buf[SIMBUS_MAX_MSG];
	const int n = simbus_wire_encode_frame(buf, sizeof(buf), SIMBUS_MSG_RX, &f);
	assert_int_equal(n, 80);
	assert_int_equal(buf[0], SIMBUS_MSG_RX);
	assert_int_equal(buf[1], f.flags);
	assert_int_equal(buf[2], 64);
	assert_int_equal(buf[3], 0);
	simbus_msg_t m;
	assert_int_equal(simbus_wire_decode(buf, (size_t)n, &m, NULL), 0);
	assert_int_equal(simbus_wire_to_frame(&m, &g), 0);
	assert_int_equal(g.id, f.id);
	assert_int_equal(g.flags, f.flags);
	assert_int_equal(g.len, 64);
	assert_true(g.ts_ns == f.ts_ns);
	assert_memory_equal(g.data, f.data, 64);
	assert_int_equal(simbus_wire_encode_frame(buf, 40, SIMBUS_MSG_RX, &f), PRIMO_ENOSPC);
}

static void test_decode_size_rules(void **state)
{
	(void)state;
	uint8_t buf[SIMBUS_MAX_MSG + 8] = {0};
	simbus_msg_t m;
	const char *why = NULL;
	assert_int_equal(simbus_wire_decode(buf, 15, &m, &why), PRIMO_EINVAL);
	assert_non_null(why);
	const int n = simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_TX, 0, 0x100, 0, "abc", 3);
	assert_int_equal(n, 19);
	assert_int_equal(simbus_wire_decode(buf, 19, &m, &why), 0);
	assert_null(why);
	assert_int_equal(simbus_wire_decode(buf, 18, &m, &why), PRIMO_EINVAL); /* size != 16+len */
	assert_int_equal(simbus_wire_decode(buf, 20, &m, &why), PRIMO_EINVAL);
	buf[2] = 65;
	assert_int_equal(simbus_wire_decode(buf, 16 + 65, &m, &why), PRIMO_EINVAL);
	/* STATS: the payload is the rest of the datagram, whatever len says */
	assert_int_equal(simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_STATS, 0, 0, 0, "{}", 2), 18);
	buf[2] = 0;
	assert_int_equal(simbus_wire_decode(buf, 18, &m, &why), 0);
	assert_int_equal(m.payload_len, 2);
	assert_int_equal(simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_TX, 0, 0, 0, buf, 65),
	                 PRIMO_EINVAL);
}

static void test_frame_valid(void **state)
{
	(void)state;
	hal_can_frame_t f;
	memset(&f, 0, sizeof(f));
	f.id = 0x7FF;
	assert_true(simbus_frame_valid(&f));
	f.id = 0x800;
	assert_false(simbus_frame_valid(&f));
	f.flags = HAL_CAN_FLAG_EFF;
	assert_true(simbus_frame_valid(&f));
	f.id = 0x20000000u;
	assert_false(simbus_frame_valid(&f));
	f.id = 1;
	f.flags = 0;
	f.len = 9;
	assert_false(simbus_frame_valid(&f));
	f.flags = HAL_CAN_FLAG_FD;
	assert_false(simbus_frame_valid(&f));
	f.len = 12;
	assert_true(simbus_frame_valid(&f));
	f.flags = HAL_CAN_FLAG_FD | HAL_CAN_FLAG_RTR;
	assert_false(simbus_frame_valid(&f));
	f.flags = HAL_CAN_FLAG_ERR;
	f.len = 8;
	assert_false(simbus_frame_valid(&f)); /* clients do not send error frames */
	f.flags = HAL_CAN_FLAG_ESI;
	assert_false(simbus_frame_valid(&f));
	f.flags = HAL_CAN_FLAG_RTR;
	f.len = 8;
	assert_true(simbus_frame_valid(&f));
	assert_false(simbus_frame_valid(NULL));
}

static void test_dlc(void **state)
{
	(void)state;
	static const uint8_t len[] = {0, 1, 8, 12, 16, 20, 24, 32, 48, 64};
	static const uint8_t dlc[] = {0, 1, 8, 9, 10, 11, 12, 13, 14, 15};
	for (size_t i = 0; i < sizeof(len); i++) {
		assert_int_equal(simbus_len_to_dlc(len[i]), dlc[i]);
	}
}

/* BATCH: built with begin/add, walked with next; every way a batch can be
 * malformed is refused; a seeded hunt over random cuts and counts never
 * yields a message outside the datagram. */
static void test_batch(void **state)
{
	(void)state;
	uint8_t b[SIMBUS_MAX_BATCH];
	size_t used = simbus_batch_begin(b);
	assert_int_equal(used, SIMBUS_HDR_SIZE);
	assert_int_equal(b[0], SIMBUS_MSG_BATCH);
	size_t off = 0;
	uint32_t k = 0;
	const uint8_t *m = NULL;
	size_t ml = 0;
	const char *why = NULL;
	assert_int_equal(simbus_batch_next(b, used, &off, &k, &m, &ml, &why), PRIMO_EINVAL); /* 0 msgs */
	uint8_t one[SIMBUS_MAX_MSG];
	for (uint32_t i = 0; i < 100u; i++) {
		hal_can_frame_t f;
		memset(&f, 0, sizeof(f));
		f.id = i;
		f.len = (uint8_t)(i % 9u);
		f.data[0] = (uint8_t)i;
		const int n = simbus_wire_encode_frame(one, sizeof(one), SIMBUS_MSG_RX, &f);
		assert_int_equal(simbus_batch_add(b, sizeof(b), &used, one, (size_t)n), 0);
	}
	assert_int_equal(b[2], 100);
	simbus_msg_t dm;
	assert_int_equal(simbus_wire_decode(b, used, &dm, NULL), 0); /* the rest of the datagram */
	assert_int_equal(dm.payload_len, used - SIMBUS_HDR_SIZE);
	off = 0;
	k = 0;
	for (uint32_t i = 0; i < 100u; i++) {
		assert_int_equal(simbus_batch_next(b, used, &off, &k, &m, &ml, NULL), 1);
		assert_int_equal(ml, SIMBUS_HDR_SIZE + i % 9u);
		assert_int_equal(simbus_get_u32(m + 4), i);
	}
	assert_int_equal(simbus_batch_next(b, used, &off, &k, &m, &ml, &why), 0);
	assert_null(why);
	/* bytes left over, one missing, a count too high, a BATCH inside */
	off = 0;
	k = 0;
	b[2] = 99;
	int r;
	while ((r = simbus_batch_next(b, used, &off, &k, &m, &ml, &why)) == 1) {
	}
	assert_int_equal(r, PRIMO_EINVAL);
	b[2] = 100;
	off = 0;
	k = 0;
	while ((r = simbus_batch_next(b, used - 1u, &off, &k, &m, &ml, &why)) == 1) {
	}
	assert_int_equal(r, PRIMO_EINVAL);
	b[2] = 101;
	off = 0;
	k = 0;
	while ((r = simbus_batch_next(b, used, &off, &k, &m, &ml, &why)) == 1) {
	}
	assert_int_equal(r, PRIMO_EINVAL);
	uint8_t nest[64];
	size_t nu = simbus_batch_begin(nest);
	uint8_t inner[SIMBUS_HDR_SIZE];
	(void)simbus_batch_begin(inner);
	assert_int_equal(simbus_batch_add(nest, sizeof(nest), &nu, inner, sizeof(inner)), 0);
	off = 0;
	k = 0;
	assert_int_equal(simbus_batch_next(nest, nu, &off, &k, &m, &ml, &why), PRIMO_EINVAL);
	/* no room: size, and 255 messages */
	uint8_t small[40];
	size_t su = simbus_batch_begin(small);
	assert_int_equal(simbus_batch_add(small, sizeof(small), &su, one, SIMBUS_HDR_SIZE + 8u), 0);
	assert_int_equal(simbus_batch_add(small, sizeof(small), &su, one, SIMBUS_HDR_SIZE + 8u),
	                 PRIMO_ENOSPC);
	used = simbus_batch_begin(b);
	uint8_t e[SIMBUS_HDR_SIZE];
	memset(e, 0, sizeof(e));
	e[0] = SIMBUS_MSG_RX;
	for (int i = 0; i < 255; i++) {
		assert_int_equal(simbus_batch_add(b, sizeof(b), &used, e, sizeof(e)), 0);
	}
	assert_int_equal(simbus_batch_add(b, sizeof(b), &used, e, sizeof(e)), PRIMO_ENOSPC);
	/* seeded hunt: random bytes after a BATCH header */
	uint64_t x = 0x9E3779B97F4A7C15ull;
	for (int t = 0; t < 20000; t++) {
		uint8_t r8[300];
		const size_t n = SIMBUS_HDR_SIZE + (size_t)(t % 280);
		for (size_t i = 0; i < n; i++) {
			x ^= x << 13;
			x ^= x >> 7;
			x ^= x << 17;
			r8[i] = (uint8_t)x;
			if (i % 16u == 2u) {
				r8[i] &= 0x3Fu; /* plausible lengths too */
			}
		}
		r8[0] = SIMBUS_MSG_BATCH;
		off = 0;
		k = 0;
		for (int g = 0; g < 400; g++) {
			r = simbus_batch_next(r8, n, &off, &k, &m, &ml, NULL);
			if (r != 1) {
				break;
			}
			assert_true(m >= r8 + SIMBUS_HDR_SIZE && m + ml <= r8 + n);
			assert_true(m[0] != SIMBUS_MSG_BATCH);
		}
		assert_true(r == 0 || r == PRIMO_EINVAL);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	    cmocka_unit_test(test_le_helpers),    cmocka_unit_test(test_roundtrip_frame),
	    cmocka_unit_test(test_decode_size_rules), cmocka_unit_test(test_frame_valid),
	    cmocka_unit_test(test_dlc),           cmocka_unit_test(test_batch),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
