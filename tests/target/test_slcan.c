/*
 * tests/target/test_slcan.c — the SLCAN codec (hal/slcan.c) and the
 * Cortex-M board's CAN driver on it (hal/cortex-m/can_slcan.c, over the fake
 * UART of fake_uart.c): every frame kind, a seeded round trip, each
 * malformed line, the adapter commands and their answers, frames before the
 * channel is open, overlong lines, a UART that does not drain.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "cm_board.h"
#include "fake_uart.h"
#include "hal/slcan.h"
#include "primo/err.h"
#include "test_rng.h"

static hal_can_frame_t frame(uint32_t id, uint8_t flags, uint8_t len, const char *data)
{
	hal_can_frame_t f;
	memset(&f, 0, sizeof f);
	f.id = id;
	f.flags = flags;
	f.len = len;
	if (data != NULL) {
		memcpy(f.data, data, len);
	}
	return f;
}

static void expect_line(const hal_can_frame_t *f, const char *want)
{
	char buf[SLCAN_LINE_MAX];
	const int n = slcan_encode(f, buf, sizeof buf);
	assert_int_equal(n, (int)strlen(want));
	assert_memory_equal(buf, want, strlen(want));
}

static void test_encode_kinds(void **state)
{
	(void)state;
	hal_can_frame_t f = frame(0x123, 0, 2, "\x11\x22");
	expect_line(&f, "t12321122\r");
	f = frame(0x1F334455, HAL_CAN_FLAG_EFF, 1, "\xAA");
	expect_line(&f, "T1F3344551AA\r");
	f = frame(0x7FF, HAL_CAN_FLAG_RTR, 3, NULL);
	expect_line(&f, "r7FF3\r");
	f = frame(0x0, HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_EFF, 0, NULL);
	expect_line(&f, "R000000000\r");
	f = frame(0x080, 0, 0, NULL);
	expect_line(&f, "t0800\r");
	f = frame(0x701, 0, 8, "\x01\x23\x45\x67\x89\xAB\xCD\xEF");
	expect_line(&f, "t70180123456789ABCDEF\r");
}

static void test_encode_errors(void **state)
{
	(void)state;
	char buf[SLCAN_LINE_MAX];
	hal_can_frame_t f = frame(0x123, HAL_CAN_FLAG_FD, 12, NULL);
	assert_int_equal(slcan_encode(&f, buf, sizeof buf), PRIMO_EINVAL);
	f = frame(0x040, HAL_CAN_FLAG_ERR, 8, NULL);
	assert_int_equal(slcan_encode(&f, buf, sizeof buf), PRIMO_EINVAL);
	f = frame(0x123, 0, 9, NULL);
	assert_int_equal(slcan_encode(&f, buf, sizeof buf), PRIMO_EINVAL);
	f = frame(0x800, 0, 0, NULL);
	assert_int_equal(slcan_encode(&f, buf, sizeof buf), PRIMO_EINVAL);
	f = frame(0x20000000, HAL_CAN_FLAG_EFF, 0, NULL);
	assert_int_equal(slcan_encode(&f, buf, sizeof buf), PRIMO_EINVAL);
	f = frame(0x123, 0, 2, "\x11\x22");
	assert_int_equal(slcan_encode(&f, buf, 9), PRIMO_ENOSPC); /* needs 10 */
	assert_int_equal(slcan_encode(&f, buf, 10), 10);
}

static void test_decode(void **state)
{
	(void)state;
	hal_can_frame_t f;
	assert_int_equal(slcan_decode("t1232aabb", 9, &f), 0);
	assert_int_equal(f.id, 0x123);
	assert_int_equal(f.flags, 0);
	assert_int_equal(f.len, 2);
	assert_int_equal(f.data[0], 0xAA);
	assert_int_equal(f.data[1], 0xBB);
	assert_int_equal(slcan_decode("T1F3344551AA\r", 13, &f), 0);
	assert_int_equal(f.id, 0x1F334455);
	assert_int_equal(f.flags, HAL_CAN_FLAG_EFF);
	assert_int_equal(slcan_decode("r7FF8", 5, &f), 0);
	assert_int_equal(f.flags, HAL_CAN_FLAG_RTR);
	assert_int_equal(f.len, 8);
	assert_int_equal(slcan_decode("R1FFFFFFF0", 10, &f), 0);
	assert_int_equal(f.flags, HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_EFF);
	assert_int_equal(f.id, 0x1FFFFFFF);
}

static void test_decode_errors(void **state)
{
	(void)state;
	static const char *const bad[] = {
		"t",         "t12",        "t1230A",    "t123",      "t8000",      "t1239",
		"t1231",     "t12311",     "t1231123",  "t12G0",     "t1231GG",    "T200000000",
		"T12345670", "T1234567",   "r1231AA",   "R123456780AA", "t123:",   "t12 0",
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		hal_can_frame_t f = frame(0x5A5, 0, 1, "\x77");
		const int rc = slcan_decode(bad[i], strlen(bad[i]), &f);
		if (rc != PRIMO_EINVAL) {
			fail_msg("\"%s\": %d, expected PRIMO_EINVAL", bad[i], rc);
		}
		assert_int_equal(f.id, 0x5A5); /* untouched */
	}
	static const char *const cmds[] = { "O", "C", "S8", "V", "N", "F", "Z0", "", "\r", "z", "V0101" };
	for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
		hal_can_frame_t f;
		assert_int_equal(slcan_decode(cmds[i], strlen(cmds[i]), &f), PRIMO_ENOTSUP);
	}
}

static void test_round_trip_random(void **state)
{
	(void)state;
	uint64_t s = 20261216u;
	for (int k = 0; k < 20000; k++) {
		const uint64_t r = rng_next(&s);
		const bool eff = (r & 1u) != 0, rtr = (r & 6u) == 6u;
		hal_can_frame_t f = frame(eff ? (uint32_t)(r >> 8) & 0x1FFFFFFFu : (uint32_t)(r >> 8) & 0x7FFu,
					  (uint8_t)((eff ? HAL_CAN_FLAG_EFF : 0u) | (rtr ? HAL_CAN_FLAG_RTR : 0u)),
					  (uint8_t)((r >> 40) % 9u), NULL);
		const uint64_t d = rng_next(&s);
		for (int i = 0; !rtr && i < f.len; i++) {
			f.data[i] = (uint8_t)(d >> (8 * i));
		}
		char buf[SLCAN_LINE_MAX];
		const int n = slcan_encode(&f, buf, sizeof buf);
		assert_true(n > 0);
		assert_int_equal(buf[n - 1], '\r');
		hal_can_frame_t g;
		assert_int_equal(slcan_decode(buf, (size_t)n, &g), 0);
		assert_int_equal(g.id, f.id);
		assert_int_equal(g.flags, f.flags);
		assert_int_equal(g.len, f.len);
		assert_memory_equal(g.data, f.data, sizeof f.data);
	}
}

static cm_uart_t uart;
static cm_can_t can;

static int setup_driver(void **state)
{
	(void)state;
	fake_uart_reset();
	cm_uart_init(&uart, CM_UART0_BASE, 217u);
	cm_can_init(&can, &uart, false);
	return 0;
}

static void test_driver_open_and_frames(void **state)
{
	(void)state;
	hal_can_frame_t f;
	fake_uart_feed("C\rS8\rO\rt1232AABB\rT000001000\r");
	assert_int_equal(cm_can_recv(&can, &f, 64), 0);
	assert_int_equal(fake_uart.tx_len, 3u);
	assert_memory_equal(fake_uart.tx, "\r\r\r", 3);
	assert_true(can.open);
	assert_int_equal(f.id, 0x123);
	assert_int_equal(f.len, 2);
	assert_int_equal(cm_can_recv(&can, &f, 64), 0);
	assert_int_equal(f.id, 0x100);
	assert_int_equal(f.flags, HAL_CAN_FLAG_EFF);
	assert_int_equal(cm_can_recv(&can, &f, 64), PRIMO_EAGAIN);
	assert_int_equal(can.rx_frames, 2u);
	assert_int_equal(can.rx_errors, 0u);

	fake_uart.tx_len = 0;
	const hal_can_frame_t out = frame(0x181, 0, 3, "\x01\x02\x03");
	assert_int_equal(cm_can_send(&can, &out), 0);
	assert_int_equal(fake_uart.tx_len, 12u);
	assert_memory_equal(fake_uart.tx, "t1813010203\r", 12);
	assert_int_equal(can.tx_frames, 1u);
}

static void test_driver_partial_lines(void **state)
{
	(void)state;
	hal_can_frame_t f;
	fake_uart_feed("O\rt12");
	assert_int_equal(cm_can_recv(&can, &f, 64), PRIMO_EAGAIN);
	fake_uart_feed("31");
	assert_int_equal(cm_can_recv(&can, &f, 64), PRIMO_EAGAIN);
	fake_uart_feed("7F\r");
	assert_int_equal(cm_can_recv(&can, &f, 64), 0);
	assert_int_equal(f.id, 0x123);
	assert_int_equal(f.data[0], 0x7F);
	/* the byte budget bounds one call */
	fake_uart_feed("t1230\r");
	assert_int_equal(cm_can_recv(&can, &f, 3), PRIMO_EAGAIN);
	assert_int_equal(cm_can_recv(&can, &f, 3), 0);
}

static void test_driver_errors(void **state)
{
	(void)state;
	hal_can_frame_t f;
	/* before 'O': the frame is refused with BEL, sending is refused */
	fake_uart_feed("t1230\r");
	assert_int_equal(cm_can_recv(&can, &f, 64), PRIMO_EAGAIN);
	assert_int_equal(fake_uart.tx_len, 1u);
	assert_int_equal(fake_uart.tx[0], '\a');
	assert_int_equal(can.rx_errors, 1u);
	const hal_can_frame_t out = frame(0x181, 0, 0, NULL);
	assert_int_equal(cm_can_send(&can, &out), PRIMO_ESTATE);
	assert_int_equal(can.tx_errors, 1u);

	/* malformed, overlong, unknown command: BEL each, the next frame still comes */
	fake_uart.tx_len = 0;
	fake_uart_feed("O\rt12G0\rt123456789012345678901234567890123456\rQ\rV\rN\rF\rt7FF0\r");
	assert_int_equal(cm_can_recv(&can, &f, 200), 0);
	assert_int_equal(f.id, 0x7FF);
	assert_int_equal(can.rx_errors, 4u);
	const char want[] = "\r\a\a\aV0101\rNPRM7\rF00\r";
	assert_int_equal(fake_uart.tx_len, sizeof want - 1u);
	assert_memory_equal(fake_uart.tx, want, sizeof want - 1u);

	/* FD cannot be carried; a UART that does not drain times out */
	const hal_can_frame_t fd = frame(0x181, HAL_CAN_FLAG_FD, 12, NULL);
	assert_int_equal(cm_can_send(&can, &fd), PRIMO_EINVAL);
	fake_uart.tx_stuck = true;
	assert_int_equal(cm_can_send(&can, &out), PRIMO_ETIMEDOUT);
	assert_int_equal(can.tx_errors, 3u);
	assert_int_equal(uart.tx_overruns, 1u);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_encode_kinds),
		cmocka_unit_test(test_encode_errors),
		cmocka_unit_test(test_decode),
		cmocka_unit_test(test_decode_errors),
		cmocka_unit_test(test_round_trip_random),
		cmocka_unit_test_setup(test_driver_open_and_frames, setup_driver),
		cmocka_unit_test_setup(test_driver_partial_lines, setup_driver),
		cmocka_unit_test_setup(test_driver_errors, setup_driver),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
