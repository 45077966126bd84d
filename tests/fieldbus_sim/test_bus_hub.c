/*
 * Integration tests of the primo-bus hub over raw SOCK_SEQPACKET clients.
 *
 * usage: test_bus_hub PRIMO_BUS_BINARY TMPDIR
 * Each test starts its own hub (fork + exec) on a socket in TMPDIR with the
 * options under test and stops it with SIGTERM in the teardown.
 */
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "../../fieldbus_sim/bench/raw_client.h"
#include "hal/can_text.h"
#include "simbus/bittime.h"

#define T_MS 2000 /* generous receive timeout: behaviour, not timing */
#define QUIET_MS 150 /* "nothing arrives" window */

static const char *g_bin;
static const char *g_tmp;
static unsigned g_seq;

typedef struct hub_proc {
	pid_t pid;
	char path[108];
	char err[256];
	char log[256];
} hub_proc_t;

static hub_proc_t g_hub;

static void sleep_ms(long ms)
{
	struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
	nanosleep(&ts, NULL);
}

/* Runs primo-bus with the NULL-terminated extra args; returns its pid. */
static pid_t spawn(const char *const *extra, const char *err_path)
{
	const char *argv[32];
	size_t n = 0;
	argv[n++] = g_bin;
	for (size_t i = 0; extra[i] != NULL && n < 31u; i++) {
		argv[n++] = extra[i];
	}
	argv[n] = NULL;
	const pid_t pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		prctl(PR_SET_PDEATHSIG, SIGTERM); /* no hub outlives a crashed test */
		const int fd = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
		if (fd >= 0) {
			dup2(fd, 2);
			dup2(fd, 1);
		}
		execv(g_bin, (char *const *)(uintptr_t)argv);
		_exit(127);
	}
	return pid;
}

static int wait_exit(pid_t pid, int timeout_ms)
{
	for (int t = 0; t < timeout_ms; t += 5) {
		int st = 0;
		if (waitpid(pid, &st, WNOHANG) == pid) {
			return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
		}
		sleep_ms(5);
	}
	kill(pid, SIGKILL);
	waitpid(pid, NULL, 0);
	return -1;
}

/* Starts a hub with options (NULL-terminated, without --socket). */
static void hub_start(const char *opt, ...)
{
	const char *args[28];
	size_t n = 0;
	g_seq++;
	snprintf(g_hub.path, sizeof(g_hub.path), "%s/bus%u.sock", g_tmp, g_seq);
	snprintf(g_hub.err, sizeof(g_hub.err), "%s/bus%u.err", g_tmp, g_seq);
	snprintf(g_hub.log, sizeof(g_hub.log), "%s/bus%u.log", g_tmp, g_seq);
	args[n++] = "--socket";
	args[n++] = g_hub.path;
	va_list ap;
	va_start(ap, opt);
	for (const char *a = opt; a != NULL && n < 27u; a = va_arg(ap, const char *)) {
		args[n++] = a;
	}
	va_end(ap);
	args[n] = NULL;
	g_hub.pid = spawn(args, g_hub.err);
	for (int t = 0; t < 5000; t += 5) {
		raw_client_t c;
		if (raw_connect(&c, g_hub.path) == 0) {
			raw_close(&c);
			return;
		}
		sleep_ms(5);
	}
	fail_msg("primo-bus did not start (see %s)", g_hub.err);
}

/* Stops the hub: SIGTERM must give exit 0 and remove the socket. */
static int hub_stop(void **state)
{
	(void)state;
	if (g_hub.pid > 0) {
		kill(g_hub.pid, SIGTERM);
		const int rc = wait_exit(g_hub.pid, 5000);
		g_hub.pid = 0;
		assert_int_equal(rc, 0);
		struct stat st;
		assert_int_not_equal(lstat(g_hub.path, &st), 0);
	}
	return 0;
}

static void join(raw_client_t *c, const char *name, uint8_t flags)
{
	assert_int_equal(raw_join(c, g_hub.path, name, flags, T_MS), 0);
}

static hal_can_frame_t mk(uint32_t id, uint8_t flags, uint8_t len, uint8_t fill)
{
	hal_can_frame_t f;
	memset(&f, 0, sizeof(f));
	f.id = id;
	f.flags = flags;
	f.len = len;
	for (uint8_t i = 0; i < len; i++) {
		f.data[i] = (uint8_t)(fill + i);
	}
	return f;
}

static void expect_frame(raw_client_t *c, uint32_t id, hal_can_frame_t *out)
{
	hal_can_frame_t f;
	assert_int_equal(raw_recv_frame(c, &f, T_MS), 0);
	assert_int_equal(f.id, id);
	assert_int_equal(f.flags & HAL_CAN_FLAG_ERR, 0);
	if (out != NULL) {
		*out = f;
	}
}

static void expect_nothing(raw_client_t *c)
{
	hal_can_frame_t f;
	assert_int_equal(raw_recv_frame(c, &f, QUIET_MS), PRIMO_ETIMEDOUT);
}

/* STATS_REQ -> the JSON text (NUL-terminated in c->buf). */
static const char *stats(raw_client_t *c)
{
	assert_int_equal(raw_send_msg(c, SIMBUS_MSG_STATS_REQ, 0, 0, NULL, 0), 0);
	for (int k = 0; k < 100000; k++) {
		simbus_msg_t m;
		assert_int_equal(raw_recv(c, &m, T_MS), 0);
		if (m.type == SIMBUS_MSG_STATS) {
			const size_t off = (size_t)(m.payload - c->buf);
			assert_true(off + m.payload_len < sizeof(c->buf));
			c->buf[off + m.payload_len] = '\0';
			assert_true(m.payload[0] == '{');
			return (const char *)m.payload;
		}
	}
	fail();
	return NULL;
}

static long json_num(const char *json, const char *key)
{
	char k[64];
	snprintf(k, sizeof(k), "\"%s\":", key);
	const char *p = strstr(json, k);
	assert_non_null(p);
	return strtol(p + strlen(k), NULL, 10);
}

static bool file_has(const char *path, const char *needle)
{
	static char text[65536];
	FILE *fp = fopen(path, "r");
	if (fp == NULL) {
		return false;
	}
	const size_t n = fread(text, 1, sizeof(text) - 1u, fp);
	fclose(fp);
	text[n] = '\0';
	return strstr(text, needle) != NULL;
}

static uint64_t dur_ns(const hal_can_frame_t *f, uint32_t br, uint32_t dbr)
{
	simbus_bittime_t bt;
	assert_int_equal(simbus_bittime_frame(f, &bt), 0);
	return simbus_bittime_ns(&bt, br, dbr);
}

/* ---- tests ---- */

static void test_bad_cli(void **state)
{
	(void)state;
	char err[256];
	snprintf(err, sizeof(err), "%s/cli.err", g_tmp);
	static const char *const cases[][5] = {
	    {"--socket", "/tmp/x.sock", "--frobnicate", NULL},
	    {"--socket", "/tmp/x.sock", "--drop", "2"},
	    {"--bitrate", "1000000", NULL, NULL},
	    {"--socket", "/tmp/x.sock", "--babble", "XYZ"},
	    {"--socket", "/tmp/x.sock", "--clock", "sundial"},
	    {"--socket", "/tmp/x.sock", "--corrupt", "-0.1"},
	};
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		const pid_t pid = spawn(cases[i], err);
		assert_int_equal(wait_exit(pid, 5000), 2);
		struct stat st;
		assert_int_equal(stat(err, &st), 0);
		assert_true(st.st_size > 10); /* a message was printed */
	}
}

static void test_refuses_non_socket(void **state)
{
	(void)state;
	char path[128], err[160];
	snprintf(path, sizeof(path), "%s/regular.file", g_tmp);
	snprintf(err, sizeof(err), "%s/regular.err", g_tmp);
	FILE *fp = fopen(path, "w");
	assert_non_null(fp);
	fputs("keep me\n", fp);
	fclose(fp);
	const char *const args[] = {"--socket", path, NULL};
	assert_int_equal(wait_exit(spawn(args, err), 5000), 1);
	struct stat st;
	assert_int_equal(lstat(path, &st), 0);
	assert_true(S_ISREG(st.st_mode));
	assert_int_equal(st.st_size, 8);
}

static void test_handshake_and_mode(void **state)
{
	(void)state;
	hub_start("--bitrate", "500000", "--dbitrate", "2000000", NULL);
	struct stat st;
	assert_int_equal(lstat(g_hub.path, &st), 0);
	assert_true(S_ISSOCK(st.st_mode));
	assert_int_equal(st.st_mode & 0777, 0600);
	raw_client_t a, b;
	join(&a, "alpha", 0);
	join(&b, "beta", 0);
	assert_int_equal(a.bitrate, 500000);
	assert_int_equal(a.dbitrate, 2000000);
	assert_int_not_equal(a.index, b.index);
	raw_close(&a);
	raw_close(&b);
}

static void test_delivery(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t a, b, c, d;
	join(&a, "a", 0);
	join(&b, "b", 0);
	join(&c, "c", 0);
	join(&d, "d", SIMBUS_HELLO_RECV_OWN);
	hal_can_frame_t f = mk(0x123, 0, 8, 0x10), g;
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x123, &g);
	assert_memory_equal(g.data, f.data, 8);
	expect_frame(&c, 0x123, NULL);
	expect_frame(&d, 0x123, NULL);
	expect_nothing(&a); /* not to the sender */
	f = mk(0x1ABCDEF0u, HAL_CAN_FLAG_EFF | HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 64, 1);
	assert_int_equal(raw_send_frame(&d, &f), 0);
	expect_frame(&d, 0x1ABCDEF0u, &g); /* RECV_OWN */
	assert_int_equal(g.len, 64);
	assert_int_equal(g.flags, f.flags);
	assert_memory_equal(g.data, f.data, 64);
	expect_frame(&a, 0x1ABCDEF0u, NULL);
	f = mk(0x321, HAL_CAN_FLAG_RTR, 4, 0);
	assert_int_equal(raw_send_frame(&b, &f), 0);
	expect_frame(&a, 0x321, &g);
	assert_int_equal(g.flags, HAL_CAN_FLAG_RTR);
	assert_int_equal(g.len, 4);
	raw_close(&a);
	raw_close(&b);
	raw_close(&c);
	raw_close(&d);
}

/* Virtual clock: every timestamp is the sum of the exact frame durations
 * (plus ADVANCE gaps). The sender waits for each frame, so the order is
 * fixed. */
static void test_virtual_timestamps(void **state)
{
	(void)state;
	hub_start("--bitrate", "250000", "--dbitrate", "2000000", NULL);
	raw_client_t a, b;
	join(&a, "a", SIMBUS_HELLO_RECV_OWN);
	join(&b, "b", 0);
	const hal_can_frame_t frames[] = {
	    mk(0x080, 0, 0, 0),
	    mk(0x181, 0, 8, 0xF0),
	    mk(0x000, 0, 8, 0x00),
	    mk(0x10000001u, HAL_CAN_FLAG_EFF, 5, 0x33),
	    mk(0x201, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 48, 0x80),
	    mk(0x202, HAL_CAN_FLAG_FD, 12, 0x7F),
	    mk(0x203, HAL_CAN_FLAG_RTR, 2, 0),
	};
	uint64_t t = 0;
	for (size_t i = 0; i < sizeof(frames) / sizeof(frames[0]); i++) {
		if (i == 3) {
			t += 1000000u; /* 1 ms idle */
			assert_int_equal(raw_advance(&a, t), 0);
		}
		assert_int_equal(raw_send_frame(&a, &frames[i]), 0);
		t += dur_ns(&frames[i], 250000u, 2000000u);
		hal_can_frame_t g;
		expect_frame(&b, frames[i].id, &g);
		assert_int_equal(g.ts_ns, t);
		expect_frame(&a, frames[i].id, &g);
		assert_int_equal(g.ts_ns, t);
	}
	/* Load accounting: per-id frames and bits. */
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "frames"), 7);
	assert_int_equal(json_num(js, "bus_time_ns"), (long)t);
	assert_non_null(strstr(js, "{\"id\":128,\"eff\":false,\"frames\":1,\"bits\":"));
	assert_non_null(strstr(js, "{\"id\":268435457,\"eff\":true,\"frames\":1,"));
	raw_close(&a);
	raw_close(&b);
}

/* Frames pending together leave in arbitration order. The bus is kept busy
 * by a long frame (realtime clock, 2 kbit/s: ~55 ms) while the others are
 * queued. */
static void test_arbitration(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--bitrate", "2000", NULL);
	raw_client_t blk, c[4], lis;
	join(&lis, "listener", 0);
	join(&blk, "blocker", 0);
	static const char *const names[4] = {"n300", "n100", "next040", "n040"};
	for (int i = 0; i < 4; i++) {
		join(&c[i], names[i], 0);
	}
	const hal_can_frame_t f[4] = {
	    mk(0x300, 0, 1, 0), mk(0x100, 0, 1, 0),
	    mk(0x040u << 18, HAL_CAN_FLAG_EFF, 1, 0), /* base id 0x040, extended */
	    mk(0x040, 0, 1, 0),
	};
	const hal_can_frame_t b = mk(0x7FF, 0, 8, 0xAA);
	assert_int_equal(raw_send_frame(&blk, &b), 0);
	sleep_ms(2);
	for (int i = 0; i < 4; i++) {
		assert_int_equal(raw_send_frame(&c[i], &f[i]), 0);
	}
	static const uint32_t order[5] = {0x7FF, 0x040, 0x040u << 18, 0x100, 0x300};
	uint64_t last = 0;
	for (int i = 0; i < 5; i++) {
		hal_can_frame_t g;
		expect_frame(&lis, order[i], &g);
		assert_true(g.ts_ns > last);
		last = g.ts_ns;
	}
	raw_close(&lis);
	raw_close(&blk);
	for (int i = 0; i < 4; i++) {
		raw_close(&c[i]);
	}
}

/* Virtual clock: frames that are pending in one round (the hub is stopped
 * with SIGSTOP while they are sent) leave in arbitration order, ties by
 * client index, with timestamps the running sum of their durations. */
/* SIGSTOP is asynchronous: true once the process is really stopped (state
 * 'T' in /proc/PID/stat), so that nothing sent after it can be seen early */
static bool wait_stopped(pid_t pid, int timeout_ms)
{
	char path[64];
	(void)snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
	for (int k = 0; k < timeout_ms; k++) {
		FILE *f = fopen(path, "r");
		char buf[256] = "";
		if (f) {
			size_t n = fread(buf, 1, sizeof buf - 1, f);
			buf[n] = 0;
			fclose(f);
		}
		const char *r = strrchr(buf, ')');
		if (r && r[1] == ' ' && (r[2] == 'T' || r[2] == 't'))
			return true;
		usleep(1000);
	}
	return false;
}

static void test_arbitration_virtual(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t lis, c[5];
	join(&lis, "listener", 0);
	static const char *const names[5] = {"c1", "c2", "c3", "c4", "c5"};
	for (int i = 0; i < 5; i++) {
		join(&c[i], names[i], 0);
	}
	const hal_can_frame_t f[5] = {
	    mk(0x300, 0, 2, 0x01),
	    mk(0x100, 0, 2, 0x02),
	    mk(0x040u << 18 | 0x5, HAL_CAN_FLAG_EFF, 2, 0x03),
	    mk(0x101, 0, 2, 0x04),
	    mk(0x040, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 16, 0x05),
	};
	assert_int_equal(kill(g_hub.pid, SIGSTOP), 0);
	assert_true(wait_stopped(g_hub.pid, 2000));
	for (int i = 0; i < 5; i++) {
		assert_int_equal(raw_send_frame(&c[i], &f[i]), 0);
	}
	assert_int_equal(kill(g_hub.pid, SIGCONT), 0);
	static const int order[5] = {4, 2, 1, 3, 0}; /* 0x040 FD, 0x040 ext, 0x100, 0x101, 0x300 */
	uint64_t t = 0;
	for (int k = 0; k < 5; k++) {
		hal_can_frame_t g;
		expect_frame(&lis, f[order[k]].id, &g);
		assert_int_equal(g.data[0], f[order[k]].data[0]);
		t += dur_ns(&f[order[k]], 1000000u, 5000000u);
		assert_int_equal(g.ts_ns, t);
	}
	raw_close(&lis);
	for (int i = 0; i < 5; i++) {
		raw_close(&c[i]);
	}
}

static void test_drop_all(void **state)
{
	(void)state;
	hub_start("--drop", "1.0", NULL);
	raw_client_t a, b;
	join(&a, "a", SIMBUS_HELLO_RECV_OWN);
	join(&b, "b", 0);
	for (int i = 0; i < 20; i++) {
		hal_can_frame_t f = mk((uint32_t)(0x100 + i), 0, 2, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
	}
	expect_nothing(&b);
	expect_nothing(&a);
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "dropped"), 20);
	raw_close(&a);
	raw_close(&b);
}

/* --corrupt 1.0: only error frames, the transmitter retries until its TEC
 * passes 255 (32 errors) and it goes bus-off. */
static void test_corrupt_always(void **state)
{
	(void)state;
	hub_start("--corrupt", "1", "--seed", "7", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	hal_can_frame_t f = mk(0x55, 0, 8, 0);
	assert_int_equal(raw_send_frame(&a, &f), 0);
	int errors = 0;
	bool bus_off = false, passive = false;
	for (int k = 0; k < 200 && !bus_off; k++) {
		simbus_msg_t m;
		assert_int_equal(raw_recv(&a, &m, T_MS), 0);
		if (m.type == SIMBUS_MSG_RX) {
			assert_true(m.flags & HAL_CAN_FLAG_ERR);
			if (m.id == (HAL_CAN_ERR_PROT | HAL_CAN_ERR_BUSERROR)) {
				errors++;
			}
		} else if (m.type == SIMBUS_MSG_STATE) {
			passive = passive || m.id == HAL_CAN_STATE_ERROR_PASSIVE;
			bus_off = m.id == HAL_CAN_STATE_BUS_OFF;
		}
	}
	assert_true(passive);
	assert_true(bus_off);
	assert_int_equal(errors, 32);
	/* b saw the same 32 error frames and never the data frame */
	for (int k = 0; k < 32; k++) {
		hal_can_frame_t g;
		assert_int_equal(raw_recv_frame(&b, &g, T_MS), 0);
		assert_int_equal(g.flags, HAL_CAN_FLAG_ERR);
		assert_int_equal(g.id, HAL_CAN_ERR_PROT | HAL_CAN_ERR_BUSERROR);
		assert_int_equal(g.len, 8);
	}
	expect_nothing(&b);
	raw_close(&a);
	raw_close(&b);
}

/* --corrupt P with --seed S: every frame still arrives, in order, after
 * its retries; the retries per frame are in *pattern. */
static int corrupt_run(const char *seed, int *pattern, int n)
{
	hub_start("--corrupt", "0.3", "--seed", seed, NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	int errors = 0;
	for (int i = 0; i < n; i++) {
		hal_can_frame_t f = mk(0x200, 0, 1, (uint8_t)i), g;
		assert_int_equal(raw_send_frame(&a, &f), 0);
		pattern[i] = 0;
		for (int k = 0; k < 100; k++) {
			assert_int_equal(raw_recv_frame(&b, &g, T_MS), 0);
			if ((g.flags & HAL_CAN_FLAG_ERR) == 0u) {
				break;
			}
			assert_int_equal(g.id, HAL_CAN_ERR_PROT | HAL_CAN_ERR_BUSERROR);
			pattern[i]++;
			errors++;
		}
		assert_int_equal(g.id, 0x200);
		assert_int_equal(g.data[0], (uint8_t)i);
	}
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "corrupted"), errors);
	assert_int_equal(json_num(js, "error_frames"), errors);
	assert_int_equal(json_num(js, "frames"), n);
	raw_close(&a);
	raw_close(&b);
	hub_stop(NULL);
	return errors;
}

/* Retransmission after corruption, reproducible by --seed. */
static void test_corrupt_retransmit(void **state)
{
	(void)state;
	int p1[40], p2[40], p3[40];
	const int e1 = corrupt_run("42", p1, 40);
	const int e2 = corrupt_run("42", p2, 40);
	const int e3 = corrupt_run("43", p3, 40);
	assert_true(e1 > 0);
	assert_true(e3 > 0);
	assert_int_equal(e1, e2);
	assert_memory_equal(p1, p2, sizeof(p1));
	assert_memory_not_equal(p1, p3, sizeof(p1));
}

static void test_bus_off(void **state)
{
	(void)state;
	hub_start("--bus-off", "victim@5", NULL);
	raw_client_t v, a, b;
	join(&v, "victim", 0);
	join(&a, "a", 0);
	join(&b, "b", 0);
	hal_can_frame_t f = mk(0x111, 0, 1, 1);
	assert_int_equal(raw_send_frame(&v, &f), 0); /* before T: transmitted */
	expect_frame(&b, 0x111, NULL);
	assert_int_equal(raw_advance(&a, 6000000u), 0);
	bool off = false;
	for (int k = 0; k < 10 && !off; k++) {
		simbus_msg_t m;
		assert_int_equal(raw_recv(&v, &m, T_MS), 0);
		off = m.type == SIMBUS_MSG_STATE && m.id == HAL_CAN_STATE_BUS_OFF;
	}
	assert_true(off);
	assert_int_equal(raw_send_frame(&v, &f), 0);
	f.id = 0x222;
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x222, NULL); /* the victim's 0x111 never comes */
	expect_nothing(&b);
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "bus_off"), 1);
	assert_int_equal(json_num(js, "tx_discarded"), 1);
	raw_close(&v);
	raw_close(&a);
	raw_close(&b);
}

/* Each kind of garbage drops only its sender. */
/* BATCH (negotiated in HELLO): a client's batch of TX frames is read in one
 * datagram; a batch client gets what one round made visible in one BATCH,
 * a plain client the same frames one datagram each; malformed batches and a
 * batch from a client that did not ask for them drop the client. */
static void test_batch(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t a, b, c;
	join(&a, "a", SIMBUS_HELLO_BATCH);
	assert_int_equal(a.buf[0], SIMBUS_MSG_WELCOME);
	assert_int_equal(a.buf[1], SIMBUS_WELCOME_BATCH);
	join(&b, "b", SIMBUS_HELLO_BATCH);
	join(&c, "c", 0);
	assert_int_equal(c.buf[1], 0);
	hal_can_frame_t fr[6] = {
	    mk(0x101, 0, 8, 1),
	    mk(0x102, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 64, 2),
	    mk(0x103, HAL_CAN_FLAG_RTR, 4, 0),
	    mk(0x1ABCDEF0u, HAL_CAN_FLAG_EFF, 3, 4),
	    mk(0x105, 0, 0, 0),
	    mk(0x106, HAL_CAN_FLAG_FD, 12, 6),
	};
	uint8_t batch[SIMBUS_MAX_BATCH];
	size_t used = simbus_batch_begin(batch);
	for (int i = 0; i < 6; i++) {
		uint8_t m[SIMBUS_MAX_MSG];
		const int n = simbus_wire_encode_frame(m, sizeof(m), SIMBUS_MSG_TX, &fr[i]);
		assert_true(n > 0);
		assert_int_equal(simbus_batch_add(batch, sizeof(batch), &used, m, (size_t)n), 0);
	}
	assert_int_equal(raw_send_bytes(&a, batch, used), 0);
	/* b: one BATCH with the six frames, in a's order (one node's queue is a
	 * FIFO), timestamps increasing */
	simbus_msg_t m;
	assert_int_equal(raw_recv(&b, &m, T_MS), 0);
	assert_int_equal(m.type, SIMBUS_MSG_BATCH);
	assert_int_equal(m.len, 6);
	const uint32_t order[6] = {0x101, 0x102, 0x103, 0x1ABCDEF0u, 0x105, 0x106};
	const int src[6] = {0, 1, 2, 3, 4, 5};
	size_t off = 0;
	uint32_t k = 0;
	const uint8_t *p = NULL;
	size_t plen = 0;
	uint64_t last_ts = 0;
	for (int i = 0; i < 6; i++) {
		assert_int_equal(simbus_batch_next(b.buf, SIMBUS_HDR_SIZE + m.payload_len, &off, &k, &p,
		                                   &plen, NULL),
		                 1);
		simbus_msg_t im;
		assert_int_equal(simbus_wire_decode(p, plen, &im, NULL), 0);
		assert_int_equal(im.type, SIMBUS_MSG_RX);
		hal_can_frame_t g;
		assert_int_equal(simbus_wire_to_frame(&im, &g), 0);
		assert_int_equal(g.id, order[i]);
		assert_int_equal(g.flags, fr[src[i]].flags);
		assert_int_equal(g.len, fr[src[i]].len);
		if ((g.flags & HAL_CAN_FLAG_RTR) == 0u) {
			assert_memory_equal(g.data, fr[src[i]].data, g.len);
		}
		assert_true(g.ts_ns > last_ts);
		last_ts = g.ts_ns;
	}
	assert_int_equal(simbus_batch_next(b.buf, SIMBUS_HDR_SIZE + m.payload_len, &off, &k, &p, &plen,
	                                   NULL),
	                 0);
	/* c: the same frames, one RX datagram each */
	for (int i = 0; i < 6; i++) {
		expect_frame(&c, order[i], NULL);
	}
	expect_nothing(&a); /* not to the sender */
	/* a lone TX from a batch client still works, and arrives alone */
	hal_can_frame_t one = mk(0x110, 0, 2, 9);
	assert_int_equal(raw_send_frame(&a, &one), 0);
	assert_int_equal(raw_recv(&b, &m, T_MS), 0);
	assert_int_equal(m.type, SIMBUS_MSG_RX);
	assert_int_equal(m.id, 0x110);
	expect_frame(&c, 0x110, NULL);
	/* malformed: from a plain client; a non-TX message inside; a count
	 * that does not match; 33 frames; an empty batch */
	uint8_t bad[5][SIMBUS_MAX_BATCH];
	size_t badn[5];
	uint8_t tx[SIMBUS_MAX_MSG];
	const int txn = simbus_wire_encode_frame(tx, sizeof(tx), SIMBUS_MSG_TX, &one);
	uint8_t adv[SIMBUS_MAX_MSG];
	uint8_t t8[8] = {0};
	const int advn = simbus_wire_encode(adv, sizeof(adv), SIMBUS_MSG_ADVANCE, 0, 0, 0, t8, 8);
	for (int i = 0; i < 5; i++) {
		badn[i] = simbus_batch_begin(bad[i]);
	}
	simbus_batch_add(bad[0], sizeof(bad[0]), &badn[0], tx, (size_t)txn);
	simbus_batch_add(bad[1], sizeof(bad[1]), &badn[1], tx, (size_t)txn);
	simbus_batch_add(bad[1], sizeof(bad[1]), &badn[1], adv, (size_t)advn);
	simbus_batch_add(bad[2], sizeof(bad[2]), &badn[2], tx, (size_t)txn);
	bad[2][2] = 2;
	for (int i = 0; i < 33; i++) {
		simbus_batch_add(bad[3], sizeof(bad[3]), &badn[3], tx, (size_t)txn);
	}
	for (int i = 0; i < 5; i++) {
		raw_client_t g;
		join(&g, "garbler", i == 0 ? 0 : SIMBUS_HELLO_BATCH);
		assert_int_equal(raw_send_bytes(&g, bad[i], badn[i]), 0);
		assert_true(raw_wait_closed(&g, T_MS));
		raw_close(&g);
	}
	expect_nothing(&c); /* none of their frames went on the bus */
	const char *js = stats(&c);
	assert_int_equal(json_num(js, "malformed"), 5);
	assert_int_equal(json_num(js, "in"), 1);
	raw_close(&a);
	raw_close(&b);
	raw_close(&c);
}

static void test_garbage(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	uint8_t bad[5][24];
	size_t badn[5];
	memcpy(bad[0], "garbage", 7); /* shorter than a header */
	badn[0] = 7;
	simbus_wire_encode(bad[1], 24, 0x42, 0, 0, 0, NULL, 0); /* unknown type */
	badn[1] = 16;
	simbus_wire_encode(bad[2], 24, SIMBUS_MSG_TX, 0, 0x100, 0, "abcd", 4);
	bad[2][2] = 6; /* len says 6, datagram carries 4 */
	badn[2] = 20;
	simbus_wire_encode(bad[3], 24, SIMBUS_MSG_TX, 0, 0x800, 0, NULL, 0); /* std id > 0x7FF */
	badn[3] = 16;
	simbus_wire_encode(bad[4], 24, SIMBUS_MSG_TX, 0x40, 0x100, 0, NULL, 0); /* bad flags */
	badn[4] = 16;
	for (int i = 0; i < 5; i++) {
		raw_client_t g;
		join(&g, "garbler", 0);
		assert_int_equal(raw_send_bytes(&g, bad[i], badn[i]), 0);
		assert_true(raw_wait_closed(&g, T_MS));
		raw_close(&g);
		hal_can_frame_t f = mk((uint32_t)(0x10 + i), 0, 1, 0);
		assert_int_equal(raw_send_frame(&a, &f), 0);
		expect_frame(&b, (uint32_t)(0x10 + i), NULL);
	}
	/* TX before HELLO, and a client that dies mid-session */
	raw_client_t early;
	assert_int_equal(raw_connect(&early, g_hub.path), 0);
	hal_can_frame_t f = mk(0x30, 0, 0, 0);
	assert_int_equal(raw_send_frame(&early, &f), 0);
	assert_true(raw_wait_closed(&early, T_MS));
	raw_close(&early);
	/* HELLO with another protocol version, and a second HELLO */
	raw_client_t v2;
	assert_int_equal(raw_connect(&v2, g_hub.path), 0);
	assert_int_equal(raw_send_msg(&v2, SIMBUS_MSG_HELLO, 0, 99, "v99", 3), 0);
	assert_true(raw_wait_closed(&v2, T_MS));
	raw_close(&v2);
	join(&v2, "twice", 0);
	assert_int_equal(raw_send_msg(&v2, SIMBUS_MSG_HELLO, 0, SIMBUS_VERSION, "x", 1), 0);
	assert_true(raw_wait_closed(&v2, T_MS));
	raw_close(&v2);
	raw_client_t dying;
	join(&dying, "dying", 0);
	raw_close(&dying);
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x30, NULL);
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "malformed"), 8);
	assert_int_equal(json_num(js, "clients_dropped"), 8);
	assert_int_equal(json_num(js, "clients_lost"), 1);
	raw_close(&a);
	raw_close(&b);
}

/* A client that never reads is dropped when its queue overflows; the
 * others keep going. */
/* Virtual clock: the bus waits for a reader whose queue is full (nothing
 * is lost, bus time does not move); one that reads nothing for
 * --stall-timeout is dropped with BYE STALLED, and the bus goes on. */
static void test_queue_overflow(void **state)
{
	(void)state;
	hub_start("--stall-timeout", "0.3", NULL);
	raw_client_t a, b, s;
	join(&a, "a", 0);
	join(&b, "b", 0);
	join(&s, "sleeper", 0);
	const int total = 20000;
	uint64_t last = 0;
	for (int i = 0; i < total; i += 50) {
		for (int k = 0; k < 50; k++) {
			hal_can_frame_t f = mk(0x100, 0, 8, (uint8_t)k);
			assert_int_equal(raw_send_frame(&a, &f), 0);
		}
		for (int k = 0; k < 50; k++) {
			hal_can_frame_t g;
			expect_frame(&b, 0x100, &g);
			assert_int_equal(g.data[0], (uint8_t)k); /* none lost, in order */
			assert_true(g.ts_ns > last);
			last = g.ts_ns;
		}
	}
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "queue_overflows"), 1);
	assert_int_equal(json_num(js, "clients_dropped"), 1);
	assert_int_equal(json_num(js, "rx_missed"), 0);
	assert_true(json_num(js, "stalls") >= 1);
	assert_int_equal(json_num(js, "frames"), total);
	/* the sleeper still finds its queued frames, then the BYE, then EOF */
	simbus_msg_t m;
	int frames = 0, byes = 0;
	for (int k = 0; k < 100000; k++) {
		const int r = raw_recv(&s, &m, T_MS);
		if (r != 0) {
			assert_int_equal(r, PRIMO_ECLOSED);
			break;
		}
		frames += m.type == SIMBUS_MSG_RX;
		if (m.type == SIMBUS_MSG_BYE) {
			byes++;
			assert_int_equal(m.id, SIMBUS_BYE_STALLED);
		}
	}
	assert_true(frames > 100);
	assert_true(byes <= 1); /* best effort: its socket may be full */
	assert_true(file_has(g_hub.err, "'sleeper': read nothing for 0.3 s"));
	raw_close(&a);
	raw_close(&b);
	raw_close(&s);
}

/* A reader that keeps up, however slowly, loses nothing with the virtual
 * clock: the bus waits for it (here it pauses 50 ms every 1000 frames). */
static void test_backpressure_slow_reader(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t a, slow;
	join(&a, "a", 0);
	join(&slow, "slow", 0);
	const int total = 5000;
	int got = 0;
	for (int i = 0; i < total; i++) {
		hal_can_frame_t f = mk(0x200, 0, 2, 0);
		f.data[0] = (uint8_t)i;
		f.data[1] = (uint8_t)(i >> 8);
		assert_int_equal(raw_send_frame(&a, &f), 0);
		if (i % 200 == 199) { /* the sender may run ahead; the reader drains */
			for (; got <= i; got++) {
				hal_can_frame_t g;
				expect_frame(&slow, 0x200, &g);
				assert_int_equal(g.data[0] | g.data[1] << 8, got & 0xFFFF);
				if (got % 1000 == 999) {
					sleep_ms(50);
				}
			}
		}
	}
	const char *js = stats(&slow);
	assert_int_equal(json_num(js, "frames"), total);
	assert_int_equal(json_num(js, "clients_dropped"), 0);
	assert_int_equal(json_num(js, "rx_missed"), 0);
	raw_close(&a);
	raw_close(&slow);
}

/* Realtime clock: the bus does not wait. A reader that does not keep up
 * misses frames (counted, told with DROPPED), as on SocketCAN, and is not
 * dropped. */
static void test_realtime_slow_reader(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", NULL);
	raw_client_t a, b, s;
	join(&a, "a", 0);
	join(&b, "b", 0);
	join(&s, "sleeper", 0);
	const int total = 3000;
	for (int i = 0; i < total; i += 50) {
		for (int k = 0; k < 50; k++) {
			hal_can_frame_t f = mk(0x100, 0, 8, (uint8_t)k);
			assert_int_equal(raw_send_frame(&a, &f), 0);
		}
		for (int k = 0; k < 50; k++) {
			expect_frame(&b, 0x100, NULL);
		}
	}
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "clients_dropped"), 0);
	const long missed = json_num(js, "rx_missed");
	assert_true(missed > 0);
	simbus_msg_t m;
	long frames = 0, told = 0;
	for (;;) {
		const int r = raw_recv(&s, &m, QUIET_MS);
		if (r != 0) {
			assert_int_equal(r, PRIMO_ETIMEDOUT); /* still connected */
			break;
		}
		frames += m.type == SIMBUS_MSG_RX;
		if (m.type == SIMBUS_MSG_DROPPED) {
			told += (long)m.id;
		}
	}
	assert_int_equal(told, missed);
	assert_int_equal(frames + missed, total);
	raw_close(&a);
	raw_close(&b);
	raw_close(&s);
}

/* --log writes candump -L lines that parse back to the frames sent. */
static void test_log(void **state)
{
	(void)state;
	char logp[256];
	snprintf(logp, sizeof(logp), "%s/bus%u.log", g_tmp, g_seq + 1u);
	hub_start("--log", logp, "--epoch", "1000000000.5", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	const hal_can_frame_t frames[] = {
	    mk(0x080, 0, 0, 0),
	    mk(0x7E5, 0, 8, 0xA0),
	    mk(0x18DAF110u, HAL_CAN_FLAG_EFF, 3, 0x01),
	    mk(0x123, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 64, 0x20),
	    mk(0x124, HAL_CAN_FLAG_FD, 12, 0x30),
	};
	const size_t n = sizeof(frames) / sizeof(frames[0]);
	uint64_t ts[8];
	for (size_t i = 0; i < n; i++) {
		hal_can_frame_t g;
		assert_int_equal(raw_send_frame(&a, &frames[i]), 0);
		expect_frame(&b, frames[i].id, &g);
		ts[i] = g.ts_ns;
	}
	raw_close(&a);
	raw_close(&b);
	hub_stop(NULL);
	FILE *fp = fopen(logp, "r");
	assert_non_null(fp);
	char line[512];
	size_t k = 0;
	while (fgets(line, sizeof(line), fp) != NULL) {
		hal_can_frame_t g;
		char iface[32];
		assert_true(k < n);
		assert_int_equal(hal_can_text_parse_log(line, &g, iface, sizeof(iface)), 0);
		assert_string_equal(iface, "simbus");
		assert_int_equal(g.id, frames[k].id);
		assert_int_equal(g.flags, frames[k].flags);
		assert_int_equal(g.len, frames[k].len);
		assert_memory_equal(g.data, frames[k].data, g.len);
		/* candump has us; epoch + bus time */
		assert_int_equal(g.ts_ns / 1000u, (ts[k] + 1000000000500000000ull) / 1000u);
		k++;
	}
	fclose(fp);
	assert_int_equal(k, n);
}

/* The babbling node floods its id at its period; ADVANCE lets it run. */
static void test_babble(void **state)
{
	(void)state;
	hub_start("--babble", "7FF:1000:500", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	assert_int_equal(raw_advance(&a, 10000000u), 0); /* 10 ms */
	hal_can_frame_t g;
	const hal_can_frame_t proto = mk(0x7FF, 0, 8, 0);
	for (uint32_t k = 0; k < 10; k++) {
		expect_frame(&b, 0x7FF, &g);
		hal_can_frame_t want = proto;
		memset(want.data, 0, 8);
		simbus_put_u32(want.data, k);
		assert_memory_equal(g.data, want.data, 8);
		assert_int_equal(g.ts_ns, 500000u + 1000000u * k + dur_ns(&want, 1000000u, 5000000u));
	}
	expect_nothing(&b);
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "babble"), 10);
	raw_close(&a);
	raw_close(&b);
}

/* Realtime clock: the babbling node keeps its period on its own. */
static void test_babble_realtime(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--babble", "12345678:2000", NULL);
	raw_client_t b;
	join(&b, "b", 0);
	hal_can_frame_t g, want = mk(0x12345678u, HAL_CAN_FLAG_EFF, 8, 0);
	uint32_t last_seq = 0;
	for (int k = 0; k < 5; k++) {
		expect_frame(&b, 0x12345678u, &g);
		assert_int_equal(g.flags, HAL_CAN_FLAG_EFF);
		const uint32_t seq = simbus_get_u32(g.data);
		memset(want.data, 0, 8);
		simbus_put_u32(want.data, seq);
		/* frame seq is due at seq x 2 ms and ends at least its duration later */
		assert_true(g.ts_ns >= 2000000ull * seq + dur_ns(&want, 1000000u, 5000000u));
		if (k > 0) {
			assert_int_equal(seq, last_seq + 1u);
		}
		last_seq = seq;
	}
	raw_close(&b);
}

/* Realtime clock: a transmitter that dies mid-frame destroys the frame
 * (error frame for the others); the bus goes on. */
static void test_dies_mid_frame(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--bitrate", "2000", NULL);
	raw_client_t a, b, c;
	join(&a, "a", 0);
	join(&b, "b", 0);
	join(&c, "c", 0);
	hal_can_frame_t f = mk(0x123, 0, 8, 0), g;
	assert_int_equal(raw_send_frame(&a, &f), 0); /* ~55 ms on the bus */
	sleep_ms(10);
	raw_close(&a); /* the frame it sent was accepted: it still completes */
	assert_int_equal(raw_recv_frame(&b, &g, T_MS), 0);
	assert_int_equal(g.flags, 0);
	assert_int_equal(g.id, 0x123);
	f.id = 0x124;
	f.len = 0;
	assert_int_equal(raw_send_frame(&c, &f), 0);
	expect_frame(&b, 0x124, NULL);
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "clients_lost"), 1);
	assert_int_equal(json_num(js, "error_frames"), 0);
	raw_close(&b);
	raw_close(&c);
}

/* --delay-us: virtual timestamps are the frame end plus the delay. */
static void test_delay(void **state)
{
	(void)state;
	hub_start("--delay-us", "250", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	hal_can_frame_t f = mk(0x321, 0, 4, 9), g;
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x321, &g);
	assert_int_equal(g.ts_ns, dur_ns(&f, 1000000u, 5000000u) + 250000u);
	const char *js = stats(&b);
	assert_int_equal(json_num(js, "delayed"), 1);
	raw_close(&a);
	raw_close(&b);
}


/* --stats at exit, SIGUSR1 on request, --stats-interval lines per window
 * of bus time. */
static void test_stats_report(void **state)
{
	(void)state;
	hub_start("--stats", "--stats-interval", "0.001", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	for (int i = 0; i < 30; i++) { /* 30 x 112-135 us: > 3 ms of bus time */
		hal_can_frame_t f = mk(0x1A0, 0, 8, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
		expect_frame(&b, 0x1A0, NULL);
	}
	kill(g_hub.pid, SIGUSR1);
	for (int t = 0; t < T_MS && !file_has(g_hub.err, "primo-bus stats:"); t += 10) {
		sleep_ms(10);
	}
	assert_true(file_has(g_hub.err, "primo-bus stats:"));
	assert_true(file_has(g_hub.err, "primo-bus: t=0.001 s load="));
	assert_true(file_has(g_hub.err, "primo-bus: t=0.003 s load="));
	raw_close(&a);
	raw_close(&b);
	hub_stop(NULL);
	assert_true(file_has(g_hub.err, "  1A0                  30"));
}

/* Realtime clock: timestamps follow the monotonic clock, frames back to back
 * are at least one frame duration apart. */
static void test_realtime_clock(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--bitrate", "125000", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	hal_can_frame_t f = mk(0x10, 0, 8, 0), g;
	const uint64_t d = dur_ns(&f, 125000u, 5000000u);
	for (int i = 0; i < 5; i++) {
		assert_int_equal(raw_send_frame(&a, &f), 0);
	}
	uint64_t last = 0;
	for (int i = 0; i < 5; i++) {
		expect_frame(&b, 0x10, &g);
		assert_true(g.ts_ns >= d);
		if (i > 0) {
			assert_true(g.ts_ns - last >= d);
		}
		last = g.ts_ns;
	}
	raw_close(&a);
	raw_close(&b);
}

/* Realtime clock: frames queued right before BYE still reach the bus; the
 * hub answers the BYE (0 frames not transmitted) once they are out. */
static void test_realtime_bye_flush(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	for (int i = 0; i < 20; i++) {
		hal_can_frame_t f = mk(0x300, 0, 1, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
	}
	assert_int_equal(raw_send_msg(&a, SIMBUS_MSG_BYE, 0, 0, NULL, 0), 0);
	simbus_msg_t m;
	int r = 0;
	for (int k = 0; k < 100 && (r = raw_recv(&a, &m, T_MS)) == 0 && m.type != SIMBUS_MSG_BYE; k++) {
	}
	assert_int_equal(r, 0);
	assert_int_equal(m.type, SIMBUS_MSG_BYE);
	assert_int_equal(m.id, SIMBUS_BYE_ORDERLY);
	assert_int_equal(m.payload_len, 4);
	assert_int_equal(simbus_get_u32(m.payload), 0);
	raw_close(&a);
	for (int i = 0; i < 20; i++) {
		hal_can_frame_t g;
		expect_frame(&b, 0x300, &g);
		assert_int_equal(g.data[0], i);
	}
	/* a client that closes without BYE: its frames go out too */
	join(&a, "a2", 0);
	for (int i = 0; i < 20; i++) {
		hal_can_frame_t f = mk(0x301, 0, 1, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
	}
	raw_close(&a);
	for (int i = 0; i < 20; i++) {
		expect_frame(&b, 0x301, NULL);
	}
	raw_close(&b);
}

/* FLUSH is answered by FLUSHED once the client's frames are on the bus:
 * 0 lost; a bus-off client learns how many were not transmitted. */
static void test_flush(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--bitrate", "10000", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	for (int i = 0; i < 3; i++) {
		hal_can_frame_t f = mk(0x310, 0, 8, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
	}
	assert_int_equal(raw_send_msg(&a, SIMBUS_MSG_FLUSH, 0, 0, NULL, 0), 0);
	simbus_msg_t m;
	assert_int_equal(raw_recv(&a, &m, T_MS), 0);
	assert_int_equal(m.type, SIMBUS_MSG_FLUSHED);
	assert_int_equal(m.id, 0);
	/* by then all 3 frames were on the bus */
	for (int i = 0; i < 3; i++) {
		hal_can_frame_t g;
		assert_int_equal(raw_recv_frame(&b, &g, 0), 0);
	}
	raw_close(&a);
	raw_close(&b);
}

static void test_bus_off_flush_lost(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--bitrate", "10000", "--bus-off", "victim@30", NULL);
	raw_client_t a, b;
	join(&a, "victim", 0);
	join(&b, "b", 0);
	for (int i = 0; i < 5; i++) { /* 13 ms each at 10 kbit/s: bus-off at 30 ms */
		hal_can_frame_t f = mk(0x320, 0, 8, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
	}
	assert_int_equal(raw_send_msg(&a, SIMBUS_MSG_FLUSH, 0, 0, NULL, 0), 0);
	simbus_msg_t m;
	int r = 0;
	for (int k = 0; k < 100 && (r = raw_recv(&a, &m, T_MS)) == 0 && m.type != SIMBUS_MSG_FLUSHED; k++) {
	}
	assert_int_equal(r, 0);
	/* FLUSHED counts the frames not transmitted: at most 3 of the 5 fit
	 * before the bus-off at 30 ms (13 ms each), so 2 or more are lost;
	 * more (up to all 5) when the client joins late on a loaded host (the
	 * clock is real time: under ASan it failed with 2..3) */
	assert_true(m.id >= 2 && m.id <= 5);
	raw_close(&a);
	raw_close(&b);
}

/* Connections that never say HELLO are dropped after 2 s; while every slot
 * is taken, a new client gets BYE "hub full". */
static void test_hello_timeout_full(void **state)
{
	(void)state;
	hub_start(NULL);
	sleep_ms(100); /* hub_start's probe connection is gone */
	static raw_client_t idle[64];
	for (int i = 0; i < 64; i++) {
		assert_int_equal(raw_connect(&idle[i], g_hub.path), 0);
	}
	sleep_ms(100);
	raw_client_t c;
	assert_int_equal(raw_connect(&c, g_hub.path), 0);
	simbus_msg_t m;
	assert_int_equal(raw_recv(&c, &m, T_MS), 0);
	assert_int_equal(m.type, SIMBUS_MSG_BYE);
	assert_int_equal(m.id, SIMBUS_BYE_FULL);
	raw_close(&c);
	assert_true(raw_wait_closed(&idle[0], 4000));
	assert_int_equal(raw_join(&c, g_hub.path, "late", 0, T_MS), 0);
	const char *js = stats(&c);
	assert_true(json_num(js, "no_hello") >= 63); /* hub_start's probe may hold a slot */
	assert_true(json_num(js, "refused_full") >= 1);
	raw_close(&c);
	for (int i = 0; i < 64; i++) {
		raw_close(&idle[i]);
	}
}

/* Bus time is monotonic: an ADVANCE beyond the clock's range is malformed
 * (it would wrap); an ADVANCE into the past does nothing. */
static void test_advance_range(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	assert_int_equal(raw_advance(&a, 5000000u), 0);
	hal_can_frame_t f = mk(0x123, 0, 1, 0), g;
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x123, &g);
	const uint64_t t1 = g.ts_ns;
	assert_true(t1 > 5000000u);
	assert_int_equal(raw_advance(&a, 1000u), 0); /* the past: nothing */
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x123, &g);
	assert_true(g.ts_ns > t1);
	const uint64_t t2 = g.ts_ns;
	assert_int_equal(raw_advance(&a, UINT64_MAX - 1000u), 0);
	assert_true(raw_wait_closed(&a, T_MS));
	raw_close(&a);
	join(&a, "a2", 0);
	assert_int_equal(raw_send_frame(&a, &f), 0);
	expect_frame(&b, 0x123, &g);
	assert_true(g.ts_ns > t2);
	assert_true(file_has(g_hub.err, "ADVANCE beyond the bus clock's range"));
	raw_close(&a);
	raw_close(&b);
}

/* --delay-us N:J keeps the receivers' timestamps in order, both clocks. */
static void delay_monotonic(const char *clock)
{
	hub_start("--clock", clock, "--delay-us", "1000:500", "--seed", "7", NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	uint64_t last = 0;
	for (int i = 0; i < 200; i += 20) {
		for (int k = 0; k < 20; k++) {
			hal_can_frame_t f = mk(0x222, 0, 1, (uint8_t)(i + k));
			assert_int_equal(raw_send_frame(&a, &f), 0);
		}
		for (int k = 0; k < 20; k++) {
			hal_can_frame_t g;
			expect_frame(&b, 0x222, &g);
			assert_int_equal(g.data[0], (uint8_t)(i + k)); /* in bus order */
			assert_true(g.ts_ns >= last);
			last = g.ts_ns;
		}
	}
	raw_close(&a);
	raw_close(&b);
}

static void test_delay_monotonic_virtual(void **state)
{
	(void)state;
	delay_monotonic("virtual");
}

static void test_delay_monotonic_realtime(void **state)
{
	(void)state;
	delay_monotonic("realtime");
}

/* Two nodes sending the same identifier at once: with different data
 * their bits clash (error frames, both retransmit until bus-off); with the
 * same data they are one frame. A second sender of an identifier is
 * reported. */
static void test_same_id(void **state)
{
	(void)state;
	hub_start("--clock", "realtime", "--bitrate", "10000", NULL);
	raw_client_t lis, blk, a, b;
	join(&lis, "listener", 0);
	join(&blk, "blocker", 0);
	join(&a, "node5", 0);
	join(&b, "node5-twin", 0);
	hal_can_frame_t blocker = mk(0x001, 0, 8, 0);
	hal_can_frame_t fa = mk(0x585, 0, 8, 0x10), fb = mk(0x585, 0, 8, 0x20), g;
	/* same data: one frame */
	assert_int_equal(raw_send_frame(&blk, &blocker), 0); /* 13 ms on the bus */
	sleep_ms(2);
	assert_int_equal(raw_send_frame(&a, &fa), 0);
	assert_int_equal(raw_send_frame(&b, &fa), 0);
	expect_frame(&lis, 0x001, NULL);
	expect_frame(&lis, 0x585, &g);
	assert_int_equal(g.data[0], 0x10);
	expect_nothing(&lis);
	/* different data: error frames */
	assert_int_equal(raw_send_frame(&blk, &blocker), 0);
	sleep_ms(2);
	assert_int_equal(raw_send_frame(&a, &fa), 0);
	assert_int_equal(raw_send_frame(&b, &fb), 0);
	expect_frame(&lis, 0x001, NULL);
	assert_int_equal(raw_recv_frame(&lis, &g, T_MS), 0);
	assert_int_equal(g.flags, HAL_CAN_FLAG_ERR);
	assert_int_equal(g.id, HAL_CAN_ERR_PROT | HAL_CAN_ERR_BUSERROR);
	int errors = 1;
	while (raw_recv_frame(&lis, &g, 500) == 0) { /* until both are bus-off */
		errors += (g.flags & HAL_CAN_FLAG_ERR) != 0u;
	}
	assert_int_equal(errors, 32); /* TEC +8 per clash: bus-off at 256 */
	const char *js = stats(&lis);
	assert_int_equal(json_num(js, "id_collisions"), 32);
	assert_int_equal(json_num(js, "id_merged"), 1);
	raw_close(&a);
	raw_close(&b);
	/* the same identifier from two connected nodes at different times */
	join(&a, "drive1", 0);
	join(&b, "drive1-again", 0);
	hal_can_frame_t t = mk(0x181, 0, 2, 0);
	assert_int_equal(raw_send_frame(&a, &t), 0);
	expect_frame(&lis, 0x181, NULL);
	assert_int_equal(raw_send_frame(&b, &t), 0);
	expect_frame(&lis, 0x181, NULL);
	js = stats(&lis);
	assert_int_equal(json_num(js, "id_conflicts"), 1);
	assert_true(file_has(g_hub.err, "identifier 0x181 is sent by both 'drive1' and 'drive1-again'"));
	raw_close(&a);
	raw_close(&b);
	raw_close(&blk);
	raw_close(&lis);
}

/* SIGTERM: clients get BYE SHUTDOWN. */
static void test_shutdown_bye(void **state)
{
	(void)state;
	hub_start(NULL);
	raw_client_t a;
	join(&a, "a", 0);
	hub_stop(NULL);
	simbus_msg_t m;
	assert_int_equal(raw_recv(&a, &m, T_MS), 0);
	assert_int_equal(m.type, SIMBUS_MSG_BYE);
	assert_int_equal(m.id, SIMBUS_BYE_SHUTDOWN);
	raw_close(&a);
}

/* The log after SIGKILL: every frame delivered before the kill, each line
 * whole (line-buffered). */
static void test_log_sigkill(void **state)
{
	(void)state;
	char logp[256];
	snprintf(logp, sizeof(logp), "%s/bus%u.log", g_tmp, g_seq + 1u);
	hub_start("--log", logp, NULL);
	raw_client_t a, b;
	join(&a, "a", 0);
	join(&b, "b", 0);
	for (int i = 0; i < 300; i++) {
		hal_can_frame_t f = mk(0x123, 0, 8, (uint8_t)i);
		assert_int_equal(raw_send_frame(&a, &f), 0);
		expect_frame(&b, 0x123, NULL);
	}
	kill(g_hub.pid, SIGKILL);
	waitpid(g_hub.pid, NULL, 0);
	g_hub.pid = 0;
	unlink(g_hub.path);
	FILE *fp = fopen(logp, "r");
	assert_non_null(fp);
	char line[512];
	int k = 0;
	const uint64_t now_s = (uint64_t)time(NULL);
	while (fgets(line, sizeof(line), fp) != NULL) {
		hal_can_frame_t g;
		char iface[32];
		assert_non_null(strchr(line, '\n'));
		assert_int_equal(hal_can_text_parse_log(line, &g, iface, sizeof(iface)), 0);
		assert_int_equal(g.data[0], (uint8_t)k);
		/* the default epoch: the hub's start, a real date */
		assert_true(g.ts_ns / 1000000000u + 60u > now_s && g.ts_ns / 1000000000u <= now_s);
		k++;
	}
	fclose(fp);
	assert_int_equal(k, 300);
	raw_close(&a);
	raw_close(&b);
}

int main(int argc, char **argv)
{
	if (argc != 3) {
		fprintf(stderr, "usage: %s PRIMO_BUS_BINARY TMPDIR\n", argv[0]);
		return 2;
	}
	g_bin = argv[1];
	g_tmp = argv[2];
	signal(SIGPIPE, SIG_IGN);
	const struct CMUnitTest tests[] = {
	    cmocka_unit_test(test_bad_cli),
	    cmocka_unit_test(test_refuses_non_socket),
	    cmocka_unit_test_teardown(test_handshake_and_mode, hub_stop),
	    cmocka_unit_test_teardown(test_delivery, hub_stop),
	    cmocka_unit_test_teardown(test_virtual_timestamps, hub_stop),
	    cmocka_unit_test_teardown(test_arbitration, hub_stop),
	    cmocka_unit_test_teardown(test_arbitration_virtual, hub_stop),
	    cmocka_unit_test_teardown(test_drop_all, hub_stop),
	    cmocka_unit_test_teardown(test_corrupt_always, hub_stop),
	    cmocka_unit_test_teardown(test_corrupt_retransmit, hub_stop),
	    cmocka_unit_test_teardown(test_bus_off, hub_stop),
	    cmocka_unit_test_teardown(test_garbage, hub_stop),
	    cmocka_unit_test_teardown(test_batch, hub_stop),
	    cmocka_unit_test_teardown(test_queue_overflow, hub_stop),
	    cmocka_unit_test_teardown(test_log, hub_stop),
	    cmocka_unit_test_teardown(test_babble, hub_stop),
	    cmocka_unit_test_teardown(test_babble_realtime, hub_stop),
	    cmocka_unit_test_teardown(test_dies_mid_frame, hub_stop),
	    cmocka_unit_test_teardown(test_delay, hub_stop),
	    cmocka_unit_test_teardown(test_stats_report, hub_stop),
	    cmocka_unit_test_teardown(test_realtime_clock, hub_stop),
	    cmocka_unit_test_teardown(test_backpressure_slow_reader, hub_stop),
	    cmocka_unit_test_teardown(test_realtime_slow_reader, hub_stop),
	    cmocka_unit_test_teardown(test_realtime_bye_flush, hub_stop),
	    cmocka_unit_test_teardown(test_flush, hub_stop),
	    cmocka_unit_test_teardown(test_bus_off_flush_lost, hub_stop),
	    cmocka_unit_test_teardown(test_hello_timeout_full, hub_stop),
	    cmocka_unit_test_teardown(test_advance_range, hub_stop),
	    cmocka_unit_test_teardown(test_delay_monotonic_virtual, hub_stop),
	    cmocka_unit_test_teardown(test_delay_monotonic_realtime, hub_stop),
	    cmocka_unit_test_teardown(test_same_id, hub_stop),
	    cmocka_unit_test_teardown(test_shutdown_bye, hub_stop),
	    cmocka_unit_test_teardown(test_log_sigkill, hub_stop),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
