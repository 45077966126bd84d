/*
 * Contract suite of the CAN HAL: the same tests for every backend.
 *
 *   test_can_contract SPEC [SPEC2]
 *
 * Opens channels A (sender), B (receiver under test) and W (witness, no
 * filters) on SPEC (B on SPEC2 when given; it must be the same bus). The
 * witness tells the bus order: a simbus hub arbitrates queued frames by id
 * like a real controller, so frames of different ids sent back to back may
 * arrive in id order. What B must see is then checked against W, closed by
 * a sentinel frame that B accepts and that goes out only after W has seen
 * every earlier frame.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hal/can.h"
#include "primo/err.h"

#define RX_US 10000000 /* generous: only a failing run waits this long */
#define TX_US 5000000
#define MAXF 160

static const char *spec_a;
static const char *spec_b;

static hal_can_chan_t ch_a, ch_b, ch_w;

static const uint8_t fd_lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

static void open_chan(hal_can_chan_t *ch, const char *spec, const char *name, bool recv_own)
{
	char msg[256];
	const hal_can_config_t cfg = {.spec = spec, .client_name = name, .recv_own = recv_own};
	const int rc = hal_can_open_msg(ch, &cfg, msg, sizeof(msg));
	if (rc != 0) {
		print_error("cannot open %s: %s (%d)\n", spec, msg, rc);
	}
	assert_int_equal(rc, 0);
}

static int setup(void **state)
{
	(void)state;
	open_chan(&ch_a, spec_a, "contract-a", false);
	open_chan(&ch_b, spec_b, "contract-b", false);
	open_chan(&ch_w, spec_a, "contract-w", false);
	return 0;
}

static int teardown(void **state)
{
	(void)state;
	hal_can_close(&ch_a);
	hal_can_close(&ch_b);
	hal_can_close(&ch_w);
	return 0;
}

static hal_can_frame_t mk(uint32_t id, uint8_t flags, uint8_t len, uint8_t seed)
{
	hal_can_frame_t f;
	memset(&f, 0, sizeof(f));
	f.id = id;
	f.flags = flags;
	f.len = len;
	if ((flags & HAL_CAN_FLAG_RTR) == 0u) {
		for (uint8_t i = 0; i < len; i++) {
			f.data[i] = (uint8_t)(seed + 7u * i + 1u);
		}
	}
	return f;
}

static void assert_frame_eq(const hal_can_frame_t *want, const hal_can_frame_t *got)
{
	assert_int_equal(got->id, want->id);
	assert_int_equal(got->flags, want->flags);
	assert_int_equal(got->len, want->len);
	if ((want->flags & HAL_CAN_FLAG_RTR) == 0u) {
		assert_memory_equal(got->data, want->data, want->len);
	}
}

static bool same_frame(const hal_can_frame_t *x, const hal_can_frame_t *y)
{
	return x->id == y->id && x->flags == y->flags && x->len == y->len &&
	       ((x->flags & HAL_CAN_FLAG_RTR) != 0u || memcmp(x->data, y->data, x->len) == 0);
}

static void send_ok(hal_can_chan_t *ch, const hal_can_frame_t *f)
{
	assert_int_equal(hal_can_send(ch, f, TX_US), 0);
}

static void recv_ok(hal_can_chan_t *ch, hal_can_frame_t *f)
{
	const int rc = hal_can_recv(ch, f, RX_US);
	assert_int_equal(rc, 0);
	assert_int_equal(f->flags & HAL_CAN_FLAG_ERR, 0);
}

/* A sends frames; W reports them in bus order into bus[]. */
static void transmit(const hal_can_frame_t *fr, size_t n, hal_can_frame_t *bus)
{
	for (size_t i = 0; i < n; i++) {
		send_ok(&ch_a, &fr[i]);
	}
	for (size_t i = 0; i < n; i++) {
		recv_ok(&ch_w, &bus[i]);
	}
}

/* A sends the sentinel; B's frames up to it go to got[], count in *n. */
static void collect_until(const hal_can_frame_t *sentinel, hal_can_frame_t *got, size_t *n)
{
	send_ok(&ch_a, sentinel);
	*n = 0;
	for (size_t k = 0; k < MAXF; k++) {
		hal_can_frame_t f;
		recv_ok(&ch_b, &f);
		if (same_frame(&f, sentinel)) {
			hal_can_frame_t w;
			recv_ok(&ch_w, &w);
			return;
		}
		got[(*n)++] = f;
	}
	fail_msg("sentinel never arrived");
}

typedef bool (*accept_fn)(const hal_can_frame_t *f);

/* Sends fr[] and checks that B received exactly those accepted, in bus order. */
static void check_filtered(const hal_can_frame_t *fr, size_t n, const hal_can_frame_t *sentinel,
                           accept_fn accept)
{
	hal_can_frame_t bus[MAXF], got[MAXF], want[MAXF];
	size_t nwant = 0, ngot = 0;
	assert_true(n < MAXF);
	transmit(fr, n, bus);
	for (size_t i = 0; i < n; i++) {
		if (accept(&bus[i])) {
			want[nwant++] = bus[i];
		}
	}
	collect_until(sentinel, got, &ngot);
	assert_int_equal(ngot, nwant);
	for (size_t i = 0; i < ngot; i++) {
		assert_frame_eq(&want[i], &got[i]);
	}
}

/* Sends f from A, B receives it, compares. */
static void roundtrip(const hal_can_frame_t *f)
{
	hal_can_frame_t g;
	send_ok(&ch_a, f);
	recv_ok(&ch_b, &g);
	assert_frame_eq(f, &g);
	recv_ok(&ch_w, &g);
	assert_frame_eq(f, &g);
}

static void test_classic_all_lengths(void **state)
{
	(void)state;
	for (uint8_t len = 0; len <= 8u; len++) {
		const hal_can_frame_t s = mk(0x100u + len, 0, len, len);
		roundtrip(&s);
		const hal_can_frame_t e = mk(0x1234500u + len, HAL_CAN_FLAG_EFF, len, (uint8_t)(len + 50u));
		roundtrip(&e);
	}
}

static void test_std_and_ext_ids(void **state)
{
	(void)state;
	const uint32_t std_ids[] = {0x000u, 0x001u, 0x123u, 0x555u, 0x7FFu};
	const uint32_t ext_ids[] = {0x00000000u, 0x00000123u, 0x0ABCDEF0u, 0x15555555u, 0x1FFFFFFFu};
	for (size_t i = 0; i < 5u; i++) {
		const hal_can_frame_t s = mk(std_ids[i], 0, 2, (uint8_t)i);
		roundtrip(&s);
		const hal_can_frame_t e = mk(ext_ids[i], HAL_CAN_FLAG_EFF, 3, (uint8_t)i);
		roundtrip(&e);
	}
}

static void test_rtr(void **state)
{
	(void)state;
	const hal_can_frame_t r0 = mk(0x321u, HAL_CAN_FLAG_RTR, 0, 0);
	const hal_can_frame_t r3 = mk(0x456u, HAL_CAN_FLAG_RTR, 3, 0);
	const hal_can_frame_t r8 = mk(0x1ABCDEu, HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_EFF, 8, 0);
	roundtrip(&r0);
	roundtrip(&r3);
	roundtrip(&r8);
}

static void test_fd_all_lengths(void **state)
{
	(void)state;
	for (size_t i = 0; i < sizeof(fd_lens); i++) {
		const hal_can_frame_t f = mk(0x200u + (uint32_t)i, HAL_CAN_FLAG_FD, fd_lens[i], (uint8_t)i);
		roundtrip(&f);
		const hal_can_frame_t b =
			mk(0x300u + (uint32_t)i, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, fd_lens[i], (uint8_t)(i + 9u));
		roundtrip(&b);
		const hal_can_frame_t e = mk(0x1F000000u + (uint32_t)i,
		                             HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS | HAL_CAN_FLAG_EFF,
		                             fd_lens[i], (uint8_t)(i + 99u));
		roundtrip(&e);
	}
}

static void test_nonblocking_empty(void **state)
{
	(void)state;
	hal_can_frame_t f;
	assert_int_equal(hal_can_recv(&ch_b, &f, 0), PRIMO_EAGAIN);
	assert_int_equal(hal_can_recv(&ch_a, &f, 0), PRIMO_EAGAIN);
}

static void test_timeout_empty(void **state)
{
	(void)state;
	hal_can_frame_t f;
	assert_int_equal(hal_can_recv(&ch_b, &f, 20000), PRIMO_ETIMEDOUT);
}

static void test_ordering(void **state)
{
	(void)state;
	enum { N = 64 };
	for (uint32_t i = 0; i < N; i++) {
		hal_can_frame_t f = mk(0x42u, 0, 2, 0);
		f.data[0] = (uint8_t)i;
		f.data[1] = (uint8_t)~i;
		send_ok(&ch_a, &f);
	}
	for (uint32_t i = 0; i < N; i++) {
		hal_can_frame_t g;
		recv_ok(&ch_b, &g);
		assert_int_equal(g.id, 0x42u);
		assert_int_equal(g.data[0], (uint8_t)i);
		assert_int_equal(g.data[1], (uint8_t)~i);
	}
}

/* hal_can_send_batch: the frames in order as single sends would put them,
 * stopping at an invalid one (*sent = those before it, all delivered); on
 * simbus more than one datagram (32 frames each). */
static void test_send_batch(void **state)
{
	(void)state;
	enum { N = 70, BAD = 45 };
	static hal_can_frame_t fr[N];
	for (uint32_t i = 0; i < N; i++) {
		switch (i % 4u) {
		case 0: fr[i] = mk(0x200u + i, 0, (uint8_t)(i % 9u), (uint8_t)i); break;
		case 1: fr[i] = mk(0x300u + i, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 64, (uint8_t)i); break;
		case 2: fr[i] = mk(0x400u + i, HAL_CAN_FLAG_RTR, 3, 0); break;
		default: fr[i] = mk(0x1000000u + i, HAL_CAN_FLAG_EFF, 8, (uint8_t)i); break;
		}
	}
	fr[BAD] = mk(0x123u, 0, 9, 0); /* classic len 9: invalid */
	size_t sent = 99;
	assert_int_equal(hal_can_send_batch(&ch_a, fr, 0, TX_US, &sent), 0);
	assert_int_equal(sent, 0);
	assert_int_equal(hal_can_send_batch(&ch_a, fr, 1, TX_US, NULL), PRIMO_EINVAL);
	assert_int_equal(hal_can_send_batch(&ch_a, fr, N, TX_US, &sent), PRIMO_EINVAL);
	assert_int_equal(sent, BAD);
	assert_int_equal(hal_can_send_batch(&ch_a, fr + BAD + 1, N - BAD - 1, TX_US, &sent), 0);
	assert_int_equal(sent, N - BAD - 1);
	for (uint32_t i = 0; i < N; i++) {
		if (i == BAD) {
			continue;
		}
		hal_can_frame_t g;
		recv_ok(&ch_b, &g);
		assert_frame_eq(&fr[i], &g);
		recv_ok(&ch_w, &g);
		assert_frame_eq(&fr[i], &g);
	}
	hal_can_frame_t g;
	assert_int_equal(hal_can_recv(&ch_b, &g, 0), PRIMO_EAGAIN);
	/* a closed channel */
	hal_can_chan_t closed;
	memset(&closed, 0, sizeof(closed));
	assert_int_equal(hal_can_send_batch(&closed, fr, 1, 0, &sent), PRIMO_ECLOSED);
	assert_int_equal(sent, 0);
}

static bool acc_12x_std(const hal_can_frame_t *f)
{
	return (f->flags & HAL_CAN_FLAG_EFF) == 0u && (f->id & 0x7F0u) == 0x120u;
}

static const hal_can_frame_t *mixed_frames(size_t *n)
{
	static hal_can_frame_t fr[8];
	fr[0] = mk(0x130u, 0, 1, 1);
	fr[1] = mk(0x125u, 0, 1, 2);
	fr[2] = mk(0x125u, HAL_CAN_FLAG_EFF, 1, 3);
	fr[3] = mk(0x12Fu, 0, 1, 4);
	fr[4] = mk(0x020u, 0, 1, 5);
	fr[5] = mk(0x1120u, HAL_CAN_FLAG_EFF, 1, 6);
	fr[6] = mk(0x120u, HAL_CAN_FLAG_FD, 12, 7);
	fr[7] = mk(0x7FFu, 0, 0, 8);
	*n = 8;
	return fr;
}

static void test_filter_accepts_matching(void **state)
{
	(void)state;
	const hal_can_filter_t flt = {.id = 0x120u, .mask = 0x7F0u, .eff = false};
	assert_int_equal(hal_can_set_filters(&ch_b, &flt, 1), 0);
	size_t n;
	const hal_can_frame_t *fr = mixed_frames(&n);
	const hal_can_frame_t sentinel = mk(0x12Au, 0, 1, 0xEE);
	check_filtered(fr, n, &sentinel, acc_12x_std);
}

static bool acc_eff_123(const hal_can_frame_t *f)
{
	return (f->flags & HAL_CAN_FLAG_EFF) != 0u && f->id == 0x123u;
}

static bool acc_std_123(const hal_can_frame_t *f)
{
	return (f->flags & HAL_CAN_FLAG_EFF) == 0u && f->id == 0x123u;
}

static void test_filter_eff_vs_std(void **state)
{
	(void)state;
	hal_can_frame_t fr[4];
	fr[0] = mk(0x123u, 0, 1, 1);
	fr[1] = mk(0x123u, HAL_CAN_FLAG_EFF, 1, 2);
	fr[2] = mk(0x10000123u, HAL_CAN_FLAG_EFF, 1, 3);
	fr[3] = mk(0x124u, 0, 1, 4);
	const hal_can_filter_t std = {.id = 0x123u, .mask = 0x7FFu, .eff = false};
	assert_int_equal(hal_can_set_filters(&ch_b, &std, 1), 0);
	const hal_can_frame_t s1 = mk(0x123u, 0, 1, 0xEE);
	check_filtered(fr, 4, &s1, acc_std_123);
	const hal_can_filter_t eff = {.id = 0x123u, .mask = 0x1FFFFFFFu, .eff = true};
	assert_int_equal(hal_can_set_filters(&ch_b, &eff, 1), 0);
	const hal_can_frame_t s2 = mk(0x123u, HAL_CAN_FLAG_EFF, 1, 0xEE);
	check_filtered(fr, 4, &s2, acc_eff_123);
}

static bool acc_200_or_300(const hal_can_frame_t *f)
{
	return (f->flags & HAL_CAN_FLAG_EFF) == 0u && (f->id == 0x200u || f->id == 0x300u);
}

static bool acc_all(const hal_can_frame_t *f)
{
	(void)f;
	return true;
}

static void test_filter_replace_and_clear(void **state)
{
	(void)state;
	hal_can_frame_t fr[4];
	fr[0] = mk(0x100u, 0, 1, 1);
	fr[1] = mk(0x200u, 0, 1, 2);
	fr[2] = mk(0x300u, 0, 1, 3);
	fr[3] = mk(0x200u, HAL_CAN_FLAG_EFF, 1, 4);
	const hal_can_filter_t first = {.id = 0x100u, .mask = 0x7FFu, .eff = false};
	assert_int_equal(hal_can_set_filters(&ch_b, &first, 1), 0);
	const hal_can_filter_t two[2] = {{.id = 0x200u, .mask = 0x7FFu, .eff = false},
	                                 {.id = 0x300u, .mask = 0x7FFu, .eff = false}};
	assert_int_equal(hal_can_set_filters(&ch_b, two, 2), 0); /* replaces, 0x100 is out */
	const hal_can_frame_t s1 = mk(0x300u, 0, 2, 0xEE);
	check_filtered(fr, 4, &s1, acc_200_or_300);
	assert_int_equal(hal_can_set_filters(&ch_b, NULL, 0), 0); /* accept all again */
	const hal_can_frame_t s2 = mk(0x555u, 0, 2, 0xEE);
	check_filtered(fr, 4, &s2, acc_all);
}

static void test_filter_too_many(void **state)
{
	(void)state;
	hal_can_filter_t flt[HAL_CAN_MAX_FILTERS + 1u];
	memset(flt, 0, sizeof(flt));
	assert_int_equal(hal_can_set_filters(&ch_b, flt, HAL_CAN_MAX_FILTERS + 1u), PRIMO_EINVAL);
	assert_int_equal(hal_can_set_filters(&ch_b, NULL, 1), PRIMO_EINVAL);
	assert_int_equal(hal_can_set_filters(&ch_b, flt, HAL_CAN_MAX_FILTERS), 0);
}

static void test_recv_own_off(void **state)
{
	(void)state;
	const hal_can_frame_t x = mk(0x111u, 0, 2, 1);
	const hal_can_frame_t y = mk(0x222u, 0, 2, 2);
	hal_can_frame_t g;
	send_ok(&ch_a, &x);
	recv_ok(&ch_b, &g);
	assert_frame_eq(&x, &g);
	send_ok(&ch_b, &y);
	recv_ok(&ch_a, &g); /* an echo of x would come before y */
	assert_frame_eq(&y, &g);
}

static void test_recv_own_on(void **state)
{
	(void)state;
	hal_can_chan_t c;
	open_chan(&c, spec_a, "contract-own", true);
	const hal_can_frame_t x = mk(0x333u, 0, 3, 3);
	hal_can_frame_t g;
	send_ok(&c, &x);
	recv_ok(&c, &g);
	assert_frame_eq(&x, &g);
	assert_true(g.ts_ns > 0u);
	recv_ok(&ch_b, &g);
	assert_frame_eq(&x, &g);
	/* others' frames still arrive */
	const hal_can_frame_t y = mk(0x334u, HAL_CAN_FLAG_EFF, 1, 4);
	send_ok(&ch_a, &y);
	recv_ok(&c, &g);
	assert_frame_eq(&y, &g);
	hal_can_close(&c);
}

static void test_timestamps(void **state)
{
	(void)state;
	uint64_t last = 0;
	for (uint8_t i = 0; i < 16u; i++) {
		const hal_can_frame_t f = mk(0x500u + i, (i & 1u) ? HAL_CAN_FLAG_FD : 0u, 8, i);
		hal_can_frame_t g;
		send_ok(&ch_a, &f);
		recv_ok(&ch_b, &g);
		assert_true(g.ts_ns > 0u);
		assert_true(g.ts_ns >= last);
		last = g.ts_ns;
	}
}

static void test_invalid_frames(void **state)
{
	(void)state;
	hal_can_frame_t f = mk(0x123u, 0, 8, 0);
	f.len = 9;
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x123u, HAL_CAN_FLAG_FD, 12, 0);
	f.len = 13;
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x123u, HAL_CAN_FLAG_FD, 64, 0);
	f.len = 65;
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x800u, 0, 1, 0);
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x20000000u, HAL_CAN_FLAG_EFF, 1, 0);
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x123u, HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_FD, 0, 0);
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x123u, HAL_CAN_FLAG_ERR, 8, 0);
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	f = mk(0x123u, HAL_CAN_FLAG_BRS, 1, 0); /* BRS without FD */
	assert_int_equal(hal_can_send(&ch_a, &f, 0), PRIMO_EINVAL);
	assert_int_equal(hal_can_send(&ch_a, NULL, 0), PRIMO_EINVAL);
	/* nothing went out */
	hal_can_frame_t g;
	assert_int_equal(hal_can_recv(&ch_b, &g, 0), PRIMO_EAGAIN);
}

static void test_status_healthy(void **state)
{
	(void)state;
	const hal_can_frame_t f = mk(0x600u, 0, 8, 1);
	roundtrip(&f);
	hal_can_status_t st;
	assert_int_equal(hal_can_get_status(&ch_a, &st), 0);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_ACTIVE);
	assert_int_equal(st.rx_dropped, 0);
	assert_int_equal(hal_can_get_status(&ch_b, &st), 0);
	assert_int_equal(st.state, HAL_CAN_STATE_ERROR_ACTIVE);
	assert_int_equal(st.error_frames, 0);
	assert_int_equal(hal_can_get_status(&ch_b, NULL), PRIMO_EINVAL);
}

static void test_close_twice_and_use_after_close(void **state)
{
	(void)state;
	hal_can_chan_t c;
	open_chan(&c, spec_a, "contract-close", false);
	hal_can_close(&c);
	hal_can_close(&c);
	const hal_can_frame_t f = mk(0x700u, 0, 1, 1);
	hal_can_frame_t g;
	hal_can_status_t st;
	assert_int_equal(hal_can_send(&c, &f, 0), PRIMO_ECLOSED);
	assert_int_equal(hal_can_recv(&c, &g, 0), PRIMO_ECLOSED);
	assert_int_equal(hal_can_get_status(&c, &st), PRIMO_ECLOSED);
	assert_int_equal(hal_can_set_filters(&c, NULL, 0), PRIMO_ECLOSED);
	assert_true(hal_can_get_fd(&c) < 0);
	/* the bus still works for the others */
	roundtrip(&f);
}

#define T(fn) cmocka_unit_test_setup_teardown(fn, setup, teardown)

int main(int argc, char **argv)
{
	if (argc < 2 || argc > 3) {
		fprintf(stderr, "usage: %s SPEC [SPEC2]   (e.g. loopback:0, simbus:/tmp/bus.sock, "
		                "socketcan:vcan0)\n",
		        argv[0]);
		return 2;
	}
	spec_a = argv[1];
	spec_b = argc == 3 ? argv[2] : argv[1];
	char msg[256];
	if (hal_can_spec_check(spec_a, msg, sizeof(msg)) != 0 ||
	    hal_can_spec_check(spec_b, msg, sizeof(msg)) != 0) {
		fprintf(stderr, "%s: %s\n", argv[0], msg);
		return 2;
	}
	char name[HAL_CAN_SPEC_MAX + 32];
	(void)snprintf(name, sizeof(name), "can_contract[%s]", spec_a);
	const struct CMUnitTest tests[] = {
		T(test_classic_all_lengths),
		T(test_std_and_ext_ids),
		T(test_rtr),
		T(test_fd_all_lengths),
		T(test_nonblocking_empty),
		T(test_timeout_empty),
		T(test_ordering),
		T(test_send_batch),
		T(test_filter_accepts_matching),
		T(test_filter_eff_vs_std),
		T(test_filter_replace_and_clear),
		T(test_filter_too_many),
		T(test_recv_own_off),
		T(test_recv_own_on),
		T(test_timestamps),
		T(test_invalid_frames),
		T(test_status_healthy),
		T(test_close_twice_and_use_after_close),
	};
	return _cmocka_run_group_tests(name, tests, sizeof(tests) / sizeof(tests[0]), NULL, NULL);
}
