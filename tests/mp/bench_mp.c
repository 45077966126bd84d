/*
 * tests/mp/bench_mp.c — the cost of mp_parse and of mp_eval_step (run by
 * tests/mp/bench-mp.sh; prints figures, asserts nothing).
 *
 *   mp_bench [--repeat R]     "fn=F calls=N median_ns=.. min_ns=.." per function
 *   mp_bench --only F --count N
 *                             calls F (mp_parse or mp_eval_step) N times, for
 *                             callgrind's instruction count
 *
 * Input: tests/mp/examples/three_switches.mp; mp_eval_step runs its first MP
 * (two transitions, a lowpass and a debounce of the net updated every cycle)
 * on a force ramp that never fires.
 */
#include "mp/mp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static char text[65536];
static size_t len;
static mp_net_t net;
static mp_state_t st;
static mp_parse_err_t err;
static mp_signals_t sig;

static double now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void run(const char *fn, long count)
{
	if (strcmp(fn, "mp_parse") == 0) {
		for (long i = 0; i < count; i++)
			if (mp_parse(text, len, &net, &err))
				exit(1);
		return;
	}
	if (mp_parse(text, len, &net, &err))
		exit(1);
	mp_state_init(&net, &st);
	memset(&sig, 0, sizeof sig);
	sig.din_valid = 0xff;
	for (long i = 0; i < count; i++) {
		sig.ft[1] = 1e-4 * (double)(i % 1000); /* Fy below the threshold */
		sig.dist_m = 0.02;
		mp_fired_t f;
		if (mp_eval_step(&net, &st, &sig, 1e-9, &f) || f.trans >= 0)
			exit(1);
	}
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
	const char *only = NULL;
	long count = 1000, repeat = 51;
	for (int i = 1; i + 1 < argc; i += 2) {
		if (strcmp(argv[i], "--only") == 0)
			only = argv[i + 1];
		else if (strcmp(argv[i], "--count") == 0)
			count = strtol(argv[i + 1], NULL, 0);
		else if (strcmp(argv[i], "--repeat") == 0)
			repeat = strtol(argv[i + 1], NULL, 0);
	}
	FILE *f = fopen(PRIMO_SOURCE_DIR "/tests/mp/examples/three_switches.mp", "rb");
	if (!f)
		return 2;
	len = fread(text, 1, sizeof text, f);
	fclose(f);
	if (only) {
		run(only, count);
		printf("fn=%s calls=%ld\n", only, count);
		return 0;
	}
	if (repeat < 1 || repeat > 1001)
		repeat = 51;
	static double t[1001];
	const char *fns[] = { "mp_parse", "mp_eval_step" };
	for (int k = 0; k < 2; k++) {
		long n = k == 0 ? 100 : 10000;
		for (long r = 0; r < repeat; r++) {
			double t0 = now_ns();
			run(fns[k], n);
			t[r] = (now_ns() - t0) / (double)n;
		}
		qsort(t, (size_t)repeat, sizeof t[0], cmp);
		printf("fn=%s calls=%ld bytes=%zu median_ns=%.0f min_ns=%.0f\n", fns[k], n, len, t[repeat / 2], t[0]);
	}
	return 0;
}
