/*
 * Unit tests of the CAN HAL that need no bus: channel strings, frame
 * validation and DLC helpers, the loopback backend's own behaviour, and the
 * failure paths of socketcan and simbus (a fake hub in a child process).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "hal/can.h"
#include "../../hal/can_priv.h" /* hal_can_err_frame_update(): the SocketCAN mapping */
#include "simbus/proto.h"

static hal_can_frame_t mk(uint32_t id, uint8_t flags, uint8_t len)
{
	hal_can_frame_t f;
	memset(&f, 0, sizeof(f));
	f.id = id;
	f.flags = flags;
	f.len = len;
	for (uint8_t i = 0; i < len; i++) {
		f.data[i] = (uint8_t)(i + 1u);
	}
	return f;
}

static void expect_spec_error(const char *spec, const char *want)
{
	char msg[200];
	assert_int_equal(hal_can_spec_check(spec, msg, sizeof(msg)), PRIMO_EINVAL);
	if (strstr(msg, want) == NULL) {
		print_error("spec \"%s\": message \"%s\" lacks \"%s\"\n", spec ? spec : "(null)", msg, want);
	}
	assert_non_null(strstr(msg, want));
	hal_can_chan_t ch;
	const hal_can_config_t cfg = {.spec = spec, .client_name = NULL, .recv_own = false};
	assert_int_equal(hal_can_open(&ch, &cfg), PRIMO_EINVAL);
	assert_null(ch.ops);
}

static void test_spec_errors(void **state)
{
	(void)state;
	expect_spec_error("foo",
	                  "unknown CAN backend \"foo\" (expected socketcan:IFNAME, simbus:PATH or "
	                  "loopback:N)");
	expect_spec_error("foo:bar", "unknown CAN backend \"foo\"");
	expect_spec_error("vcan0", "unknown CAN backend \"vcan0\"");
	expect_spec_error("", "empty CAN channel");
	expect_spec_error(NULL, "empty CAN channel");
	expect_spec_error("loopback:9", "loopback bus index \"9\" out of range 0..3");
	expect_spec_error("loopback:4", "out of range 0..3");
	expect_spec_error("loopback:99999999999", "out of range");
	expect_spec_error("loopback:", "loopback bus index missing");
	expect_spec_error("loopback:-1", "is not a number");
	expect_spec_error("loopback:1x", "is not a number");
	expect_spec_error("socketcan:", "interface name missing");
	expect_spec_error("socketcan:abcdefghijklmnop", "interface name too long");
	expect_spec_error("socketcan:a b", "invalid character in interface name");
	expect_spec_error("socketcan:a/b", "invalid character");
	expect_spec_error("simbus:", "socket path missing");
	char longpath[200];
	memset(longpath, 'x', sizeof(longpath));
	memcpy(longpath, "simbus:/", 8);
	longpath[7 + HAL_CAN_SPEC_MAX] = '\0'; /* path of 108 bytes */
	expect_spec_error(longpath, "socket path too long");
	expect_spec_error("SocketCAN:vcan0", "unknown CAN backend \"SocketCAN\"");
}

static void test_spec_ok(void **state)
{
	(void)state;
	const char *ok[] = {"socketcan:vcan0", "socketcan:can0", "socketcan:abcdefghijklmno",
	                    "simbus:/tmp/bus.sock", "simbus:rel/path", "loopback:0", "loopback:3",
	                    "loopback:00"};
	for (size_t i = 0; i < sizeof(ok) / sizeof(ok[0]); i++) {
		char msg[200] = "untouched";
		assert_int_equal(hal_can_spec_check(ok[i], msg, sizeof(msg)), 0);
		assert_int_equal(hal_can_spec_check(ok[i], NULL, 0), 0);
	}
	assert_int_equal(hal_can_spec_check("bogus", NULL, 0), PRIMO_EINVAL); /* no msg buffer */
}

static void test_frame_valid(void **state)
{
	(void)state;
	hal_can_frame_t f = mk(0x7FFu, 0, 8);
	assert_true(hal_can_frame_valid(&f));
	f.id = 0x800u;
	assert_false(hal_can_frame_valid(&f));
	f = mk(0x1FFFFFFFu, HAL_CAN_FLAG_EFF, 0);
	assert_true(hal_can_frame_valid(&f));
	f.id = 0x20000000u;
	assert_false(hal_can_frame_valid(&f));
	f = mk(0x1u, 0, 9);
	assert_false(hal_can_frame_valid(&f));
	f = mk(0x1u, HAL_CAN_FLAG_RTR, 8);
	assert_true(hal_can_frame_valid(&f));
	f = mk(0x1u, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS | HAL_CAN_FLAG_ESI, 64);
	assert_true(hal_can_frame_valid(&f));
	const uint8_t bad_fd[] = {9, 10, 11, 13, 17, 25, 33, 47, 49, 63, 65, 255};
	for (size_t i = 0; i < sizeof(bad_fd); i++) {
		f.len = bad_fd[i];
		assert_false(hal_can_frame_valid(&f));
	}
	f = mk(0x1u, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_RTR, 0);
	assert_false(hal_can_frame_valid(&f));
	f = mk(0x1u, HAL_CAN_FLAG_ESI, 0);
	assert_false(hal_can_frame_valid(&f));
	f = mk(0x1u, HAL_CAN_FLAG_ERR, 8);
	assert_false(hal_can_frame_valid(&f));
	f = mk(0x1u, 0x40u, 0);
	assert_false(hal_can_frame_valid(&f));
	assert_false(hal_can_frame_valid(NULL));
}

static void test_dlc_helpers(void **state)
{
	(void)state;
	const uint8_t lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
	for (uint8_t dlc = 0; dlc < 16u; dlc++) {
		assert_int_equal(hal_can_dlc_to_len(dlc, true), lens[dlc]);
		assert_int_equal(hal_can_dlc_to_len(dlc, false), dlc > 8u ? 8u : dlc);
		assert_int_equal(hal_can_len_to_dlc(lens[dlc]), dlc);
		assert_int_equal(hal_can_fd_len_round(lens[dlc]), lens[dlc]);
	}
	assert_int_equal(hal_can_len_to_dlc(9), 9);
	assert_int_equal(hal_can_len_to_dlc(13), 10);
	assert_int_equal(hal_can_len_to_dlc(33), 14);
	assert_int_equal(hal_can_len_to_dlc(49), 15);
	assert_int_equal(hal_can_fd_len_round(9), 12);
	assert_int_equal(hal_can_fd_len_round(21), 24);
	assert_int_equal(hal_can_fd_len_round(63), 64);
	assert_int_equal(hal_can_dlc_to_len(200, true), 64);
}

static void open_lb(hal_can_chan_t *ch, const char *spec, bool own)
{
	const hal_can_config_t cfg = {.spec = spec, .client_name = NULL, .recv_own = own};
	assert_int_equal(hal_can_open(ch, &cfg), 0);
}

static void test_loopback_node_limit(void **state)
{
	(void)state;
	hal_can_chan_t ch[HAL_CAN_LOOPBACK_NODES + 1u];
	for (size_t i = 0; i < HAL_CAN_LOOPBACK_NODES; i++) {
		open_lb(&ch[i], "loopback:1", false);
	}
	char msg[200];
	const hal_can_config_t cfg = {.spec = "loopback:1", .client_name = NULL, .recv_own = false};
	assert_int_equal(hal_can_open_msg(&ch[HAL_CAN_LOOPBACK_NODES], &cfg, msg, sizeof(msg)),
	                 PRIMO_ENOSPC);
	assert_non_null(strstr(msg, "all 8 channels of the bus are open"));
	hal_can_close(&ch[3]);
	open_lb(&ch[HAL_CAN_LOOPBACK_NODES], "loopback:1", false); /* slot free again */
	for (size_t i = 0; i <= HAL_CAN_LOOPBACK_NODES; i++) {
		hal_can_close(&ch[i]);
	}
}

static void test_loopback_overflow_counts_drops(void **state)
{
	(void)state;
	hal_can_chan_t a, b;
	open_lb(&a, "loopback:2", false);
	open_lb(&b, "loopback:2", false);
	for (uint32_t i = 0; i < HAL_CAN_LOOPBACK_QLEN + 5u; i++) {
		hal_can_frame_t f = mk(0x10u, 0, 2);
		f.data[0] = (uint8_t)i;
		f.data[1] = (uint8_t)(i >> 8);
		assert_int_equal(hal_can_send(&a, &f, 0), 0);
	}
	hal_can_status_t st;
	assert_int_equal(hal_can_get_status(&b, &st), 0);
	assert_int_equal(st.rx_dropped, 5);
	for (uint32_t i = 0; i < HAL_CAN_LOOPBACK_QLEN; i++) {
		hal_can_frame_t g;
		assert_int_equal(hal_can_recv(&b, &g, 0), 0);
		assert_int_equal(g.data[0] | (g.data[1] << 8), i); /* the oldest are kept */
	}
	hal_can_frame_t g;
	assert_int_equal(hal_can_recv(&b, &g, 0), PRIMO_EAGAIN);
	assert_int_equal(hal_can_get_status(&a, &st), 0);
	assert_int_equal(st.rx_dropped, 0);
	hal_can_close(&a);
	hal_can_close(&b);
}

static void test_loopback_timestamps_deterministic(void **state)
{
	(void)state;
	hal_can_chan_t a, b;
	open_lb(&a, "loopback:3", false);
	open_lb(&b, "loopback:3", false);
	const hal_can_frame_t f1 = mk(0x100u, 0, 8);              /* 44 + 64 + 3 = 111 bits */
	const hal_can_frame_t f2 = mk(0x100u, HAL_CAN_FLAG_EFF, 0); /* 64 + 3 = 67 bits */
	const hal_can_frame_t f3 = mk(0x100u, HAL_CAN_FLAG_FD, 64); /* 31+512+21+4+12 = 580 bits */
	hal_can_frame_t g1, g2, g3;
	assert_int_equal(hal_can_send(&a, &f1, 0), 0);
	assert_int_equal(hal_can_send(&a, &f2, 0), 0);
	assert_int_equal(hal_can_send(&a, &f3, 0), 0);
	assert_int_equal(hal_can_recv(&b, &g1, 0), 0);
	assert_int_equal(hal_can_recv(&b, &g2, 0), 0);
	assert_int_equal(hal_can_recv(&b, &g3, 0), 0);
	assert_true(g1.ts_ns >= 111000u);
	assert_int_equal(g2.ts_ns - g1.ts_ns, 67000u);
	assert_int_equal(g3.ts_ns - g2.ts_ns, 580000u);
	hal_can_close(&a);
	hal_can_close(&b);
}

static void test_loopback_no_sleep_and_no_fd(void **state)
{
	(void)state;
	hal_can_chan_t a;
	open_lb(&a, "loopback:0", false);
	hal_can_frame_t g;
	assert_int_equal(hal_can_recv(&a, &g, 0), PRIMO_EAGAIN);
	assert_int_equal(hal_can_recv(&a, &g, 1000000), PRIMO_ETIMEDOUT);
	assert_int_equal(hal_can_recv(&a, &g, -1), PRIMO_ETIMEDOUT); /* nothing can ever come */
	assert_int_equal(hal_can_get_fd(&a), PRIMO_ENOTSUP);
	assert_int_equal(hal_can_recv(&a, NULL, 0), PRIMO_EINVAL);
	hal_can_close(&a);
}

static void test_loopback_buses_are_separate(void **state)
{
	(void)state;
	hal_can_chan_t a, b, c;
	open_lb(&a, "loopback:0", true);
	open_lb(&b, "loopback:0", false);
	open_lb(&c, "loopback:1", false);
	const hal_can_frame_t f = mk(0x55u, HAL_CAN_FLAG_RTR, 4);
	assert_int_equal(hal_can_send(&a, &f, 0), 0);
	hal_can_frame_t g;
	assert_int_equal(hal_can_recv(&c, &g, 0), PRIMO_EAGAIN);
	assert_int_equal(hal_can_recv(&b, &g, 0), 0);
	assert_int_equal(g.flags, HAL_CAN_FLAG_RTR);
	assert_int_equal(g.len, 4);
	assert_int_equal(g.data[0], 0); /* RTR frames carry no data */
	assert_int_equal(hal_can_recv(&a, &g, 0), 0); /* recv_own */
	/* a filtered own frame is not echoed */
	const hal_can_filter_t flt = {.id = 0x66u, .mask = 0x7FFu, .eff = false};
	assert_int_equal(hal_can_set_filters(&a, &flt, 1), 0);
	assert_int_equal(hal_can_send(&a, &f, 0), 0);
	assert_int_equal(hal_can_recv(&a, &g, 0), PRIMO_EAGAIN);
	/* closing drops what was queued */
	hal_can_close(&b);
	hal_can_close(&a);
	hal_can_close(&c);
	open_lb(&b, "loopback:0", false);
	assert_int_equal(hal_can_recv(&b, &g, 0), PRIMO_EAGAIN);
	hal_can_close(&b);
}

static void test_socketcan_missing_interface(void **state)
{
	(void)state;
	hal_can_chan_t ch;
	char msg[200];
	const hal_can_config_t cfg = {.spec = "socketcan:primo-nx0", .client_name = NULL,
	                              .recv_own = false};
	assert_int_equal(hal_can_open_msg(&ch, &cfg, msg, sizeof(msg)), PRIMO_EIO);
	assert_null(ch.ops);
	assert_non_null(strstr(msg, "socketcan:primo-nx0: "));
	hal_can_frame_t f = mk(1, 0, 0);
	assert_int_equal(hal_can_send(&ch, &f, 0), PRIMO_ECLOSED);
	hal_can_close(&ch);
}

static void test_simbus_no_hub(void **state)
{
	(void)state;
	hal_can_chan_t ch;
	char msg[200];
	const hal_can_config_t cfg = {.spec = "simbus:/nonexistent/primo-bus.sock",
	                              .client_name = NULL, .recv_own = false};
	assert_int_equal(hal_can_open_msg(&ch, &cfg, msg, sizeof(msg)), PRIMO_EIO);
	assert_non_null(strstr(msg, "no bus hub (primo-bus) at this path"));
	assert_null(ch.ops);
}

/* A fake hub in a child process: accepts one client, checks HELLO, then
 * plays the script selected by mode. */
enum fake_mode { FAKE_SILENT, FAKE_BAD_WELCOME, FAKE_SESSION, FAKE_BUS_OFF };

static void put32(uint8_t *p, uint32_t v)
{
	for (unsigned i = 0; i < 4u; i++) {
		p[i] = (uint8_t)(v >> (8u * i));
	}
}

static void hub_msg(int fd, uint8_t type, uint8_t flags, uint32_t id, uint64_t ts,
                    const uint8_t *pl, uint8_t len)
{
	uint8_t b[SIMBUS_MAX_MSG];
	memset(b, 0, sizeof(b));
	b[0] = type;
	b[1] = flags;
	b[2] = len;
	put32(b + 4, id);
	put32(b + 8, (uint32_t)ts);
	put32(b + 12, (uint32_t)(ts >> 32));
	if (len > 0u) {
		memcpy(b + 16, pl, len);
	}
	(void)send(fd, b, 16u + len, MSG_NOSIGNAL);
}

static int fake_hub_child(int lfd, enum fake_mode mode)
{
	const int c = accept(lfd, NULL, NULL);
	if (c < 0) {
		return 10;
	}
	uint8_t b[SIMBUS_MAX_MSG + 64];
	const ssize_t n = recv(c, b, sizeof(b), 0);
	if (n < 16 || b[0] != SIMBUS_MSG_HELLO || b[4] != SIMBUS_VERSION || b[2] != 4u ||
	    (size_t)n != 16u + b[2] || memcmp(b + 16, "unit", 4) != 0 ||
	    (b[1] & (uint8_t)~SIMBUS_HELLO_BATCH) != SIMBUS_HELLO_RECV_OWN) {
		return 11; /* (a client may ask for batches: this hub never grants them) */
	}
	if (mode == FAKE_SILENT) {
		(void)recv(c, b, sizeof(b), 0); /* until the client gives up */
		return 0;
	}
	uint8_t w[16] = {0};
	put32(w, 1000000u);
	put32(w + 4, 5000000u);
	if (mode == FAKE_BAD_WELCOME) {
		hub_msg(c, SIMBUS_MSG_WELCOME, 0, 0, 0, w, 8);
		(void)recv(c, b, sizeof(b), 0);
		return 0;
	}
	if (mode == FAKE_BUS_OFF) {
		const uint8_t off[4] = {0x00, 0x01, 0, 0};
		const uint8_t d[1] = {0x42};
		hub_msg(c, SIMBUS_MSG_WELCOME, 0, 0, 0, w, 16);
		hub_msg(c, SIMBUS_MSG_STATE, 0, HAL_CAN_STATE_BUS_OFF, 0, off, 4);
		hub_msg(c, SIMBUS_MSG_RX, 0, 0x77, 500, d, 1);
		(void)recv(c, b, sizeof(b), 0);
		return 0;
	}
	const uint8_t cnt[4] = {0x80, 0, 0x05, 0}; /* tec 128, rec 5 */
	hub_msg(c, SIMBUS_MSG_STATE, 0, HAL_CAN_STATE_ERROR_WARNING, 0, cnt, 4); /* before WELCOME */
	hub_msg(c, SIMBUS_MSG_WELCOME, 0, 7, 0, w, 16);
	const uint8_t data[3] = {1, 2, 3};
	hub_msg(c, SIMBUS_MSG_RX, 0, 0x123, 1000, data, 3);
	hub_msg(c, SIMBUS_MSG_STATS, 0, 0, 0, NULL, 0);
	uint8_t err[8] = {0};
	err[1] = 0x20;
	hub_msg(c, SIMBUS_MSG_RX, HAL_CAN_FLAG_ERR, HAL_CAN_ERR_CRTL, 2000, err, 8);
	hub_msg(c, SIMBUS_MSG_STATE, 0, HAL_CAN_STATE_ERROR_PASSIVE, 0, cnt, 4);
	hub_msg(c, SIMBUS_MSG_RX, 0, 0x124, 3000, data, 3); /* filtered out by the client */
	const uint8_t off[4] = {0x00, 0x01, 0, 0}; /* tec 256 */
	hub_msg(c, SIMBUS_MSG_STATE, 0, HAL_CAN_STATE_BUS_OFF, 0, off, 4);
	hub_msg(c, SIMBUS_MSG_RX, 0, 0x125, 4000, data, 2); /* filtered out too */
	hub_msg(c, SIMBUS_MSG_BYE, 0, 0, 0, NULL, 0);
	(void)recv(c, b, sizeof(b), 0);
	return 0;
}

static pid_t start_fake_hub(char *path, size_t size, enum fake_mode mode)
{
	(void)snprintf(path, size, "/tmp/primo-hal-unit-%d.sock", (int)getpid());
	(void)unlink(path);
	const int lfd = socket(AF_UNIX, SOCK_SEQPACKET, 0);
	assert_true(lfd >= 0);
	struct sockaddr_un a;
	memset(&a, 0, sizeof(a));
	a.sun_family = AF_UNIX;
	(void)snprintf(a.sun_path, sizeof(a.sun_path), "%s", path);
	assert_int_equal(bind(lfd, (const struct sockaddr *)&a, sizeof(a)), 0);
	assert_int_equal(listen(lfd, 4), 0);
	const pid_t pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		_exit(fake_hub_child(lfd, mode));
	}
	(void)close(lfd);
	return pid;
}

static int stop_fake_hub(pid_t pid, const char *path)
{
	int status = 0;
	(void)waitpid(pid, &status, 0);
	(void)unlink(path);
	return WIFEXITED(status) ? WEXITSTATUS(status) : 99;
}

static void test_simbus_handshake_failures(void **state)
{
	(void)state;
	char path[100], spec[120], msg[200];
	hal_can_chan_t ch;
	const enum fake_mode modes[] = {FAKE_SILENT, FAKE_BAD_WELCOME};
	const char *want[] = {"no WELCOME from the hub (timeout)", "malformed WELCOME"};
	for (size_t i = 0; i < 2u; i++) {
		const pid_t pid = start_fake_hub(path, sizeof(path), modes[i]);
		(void)snprintf(spec, sizeof(spec), "simbus:%s", path);
		const hal_can_config_t cfg = {.spec = spec, .client_name = "unit", .recv_own = true};
		assert_int_equal(hal_can_open_msg(&ch, &cfg, msg, sizeof(msg)), PRIMO_EIO);
		assert_non_null(strstr(msg, want[i]));
		assert_null(ch.ops);
		assert_int_equal(stop_fake_hub(pid, path), 0);
	}
}

static void test_simbus_session(void **state)
{
	(void)state;
	char path[100], spec[120];
	const pid_t pid = start_fake_hub(path, sizeof(path), FAKE_SESSION);
	(void)snprintf(spec, sizeof(spec), "simbus:%s", path);
	hal_can_chan_t ch;
	const hal_can_config_t cfg = {.spec = spec, .client_name = "unit", .recv_own = true};
	assert_int_equal(hal_can_open(&ch, &cfg), 0);
	assert_true(hal_can_get_fd(&ch) >= 0);
	hal_can_status_t st;
	assert_int_equal(hal_can_get_status(&ch, &st), 0);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_WARNING); /* STATE before WELCOME kept */
	assert_int_equal(st.tx_err, 128);
	assert_int_equal(st.rx_err, 5);
	const hal_can_filter_t flt = {.id = 0x123u, .mask = 0x7FFu, .eff = false};
	assert_int_equal(hal_can_set_filters(&ch, &flt, 1), 0);
	hal_can_frame_t f;
	assert_int_equal(hal_can_recv(&ch, &f, 5000000), 0);
	assert_int_equal(f.id, 0x123u);
	assert_int_equal(f.len, 3);
	assert_int_equal(f.ts_ns, 1000u);
	assert_int_equal(hal_can_recv(&ch, &f, 5000000), 0); /* error frame passes filters */
	assert_int_equal(f.flags, HAL_CAN_FLAG_ERR);
	assert_int_equal(f.id, HAL_CAN_ERR_CRTL);
	assert_int_equal(f.data[1], 0x20);
	/* then: STATE passive, 0x124 (filtered), STATE bus-off, 0x125 (filtered), BYE */
	assert_int_equal(hal_can_recv(&ch, &f, 5000000), PRIMO_ECLOSED);
	assert_int_equal(hal_can_get_status(&ch, &st), 0);
	assert_int_equal(st.state, HAL_CAN_STATE_BUS_OFF);
	assert_int_equal(st.tx_err, 256);
	assert_int_equal(st.error_frames, 1);
	const hal_can_frame_t out = mk(0x1u, 0, 1);
	assert_int_equal(hal_can_send(&ch, &out, 0), PRIMO_ECLOSED);
	hal_can_close(&ch);
	hal_can_close(&ch);
	assert_int_equal(stop_fake_hub(pid, path), 0);
}

static hal_can_frame_t err_frame(uint32_t cls, uint8_t d1, uint8_t tec, uint8_t rec)
{
	hal_can_frame_t f = mk(cls, HAL_CAN_FLAG_ERR, 8);
	memset(f.data, 0, sizeof(f.data));
	f.data[1] = d1;
	f.data[6] = tec;
	f.data[7] = rec;
	return f;
}

static void test_error_frames_to_state(void **state)
{
	(void)state;
	hal_can_status_t st;
	memset(&st, 0, sizeof(st));
	hal_can_frame_t e = err_frame(HAL_CAN_ERR_CRTL, HAL_CAN_ERR_CRTL_TX_WARNING, 97, 3);
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_WARNING);
	assert_int_equal(st.tx_err, 97);
	assert_int_equal(st.rx_err, 3);
	e = err_frame(HAL_CAN_ERR_CRTL, HAL_CAN_ERR_CRTL_RX_PASSIVE, 100, 128);
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_PASSIVE);
	assert_int_equal(st.rx_err, 128);
	e = err_frame(HAL_CAN_ERR_PROT, 0, 200, 0); /* no CNT flag: counters kept */
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_PASSIVE);
	assert_int_equal(st.tx_err, 100);
	e = err_frame(HAL_CAN_ERR_PROT | HAL_CAN_ERR_CNT, 0, 120, 9);
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.tx_err, 120);
	assert_int_equal(st.rx_err, 9);
	e = err_frame(HAL_CAN_ERR_BUSOFF | HAL_CAN_ERR_CRTL, HAL_CAN_ERR_CRTL_TX_PASSIVE, 255, 0);
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.state, HAL_CAN_STATE_BUS_OFF);
	e = err_frame(HAL_CAN_ERR_RESTARTED, 0, 0, 0);
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_ACTIVE);
	e = err_frame(HAL_CAN_ERR_CRTL, HAL_CAN_ERR_CRTL_TX_PASSIVE, 130, 0);
	hal_can_err_frame_update(&st, &e);
	e = err_frame(HAL_CAN_ERR_CRTL, HAL_CAN_ERR_CRTL_ACTIVE, 10, 0);
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_ACTIVE);
	assert_int_equal(st.error_frames, 8);
	st.error_frames = UINT32_MAX; /* saturates */
	hal_can_err_frame_update(&st, &e);
	assert_int_equal(st.error_frames, UINT32_MAX);
}

static void test_simbus_send_sees_bus_off(void **state)
{
	(void)state;
	char path[100], spec[120];
	const pid_t pid = start_fake_hub(path, sizeof(path), FAKE_BUS_OFF);
	(void)snprintf(spec, sizeof(spec), "simbus:%s", path);
	hal_can_chan_t ch;
	const hal_can_config_t cfg = {.spec = spec, .client_name = "unit", .recv_own = true};
	assert_int_equal(hal_can_open(&ch, &cfg), 0);
	struct pollfd p = {.fd = hal_can_get_fd(&ch), .events = POLLIN, .revents = 0};
	assert_int_equal(poll(&p, 1, 5000), 1); /* STATE has arrived */
	const hal_can_frame_t out = mk(0x1u, 0, 1);
	assert_int_equal(hal_can_send(&ch, &out, 0), PRIMO_EBUSOFF);
	hal_can_frame_t f;
	assert_int_equal(hal_can_recv(&ch, &f, 5000000), 0); /* the frame behind it is kept */
	assert_int_equal(f.id, 0x77u);
	assert_int_equal(f.data[0], 0x42);
	hal_can_close(&ch);
	assert_int_equal(stop_fake_hub(pid, path), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_spec_errors),
		cmocka_unit_test(test_spec_ok),
		cmocka_unit_test(test_frame_valid),
		cmocka_unit_test(test_dlc_helpers),
		cmocka_unit_test(test_error_frames_to_state),
		cmocka_unit_test(test_loopback_node_limit),
		cmocka_unit_test(test_loopback_overflow_counts_drops),
		cmocka_unit_test(test_loopback_timestamps_deterministic),
		cmocka_unit_test(test_loopback_no_sleep_and_no_fd),
		cmocka_unit_test(test_loopback_buses_are_separate),
		cmocka_unit_test(test_socketcan_missing_interface),
		cmocka_unit_test(test_simbus_no_hub),
		cmocka_unit_test(test_simbus_handshake_failures),
		cmocka_unit_test(test_simbus_session),
		cmocka_unit_test(test_simbus_send_sees_bus_off),
	};
	return cmocka_run_group_tests_name("hal_can", tests, NULL, NULL);
}
