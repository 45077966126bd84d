/* Wake-up latency of the Linux board's periodic loop (hal/linux/board.c), as
 * primo-ctrl --mode realtime uses it: absolute wake-ups every period, the
 * lateness of each, p50/p99/max (cyclictest's figure).
 *   ctrl_wakeup_bench [SECONDS [PERIOD_US]] */
#include "hal/board.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
	const double secs = argc > 1 ? atof(argv[1]) : 10.0;
	const uint64_t period = argc > 2 ? (uint64_t)atoi(argv[2]) : 1000u;
	if (!(secs > 0) || period < 50) {
		fprintf(stderr, "usage: ctrl_wakeup_bench [SECONDS [PERIOD_US >= 50]]\n");
		return 2;
	}
	char msg[200];
	const int rt = hal_board_rt_setup(80, msg, sizeof msg);
	static uint32_t hist[10001];
	const uint64_t n = (uint64_t)(secs * 1e6 / (double)period);
	uint64_t next = hal_board_now_us() + period, max = 0, late = 0;
	for (uint64_t k = 0; k < n; k++) {
		hal_board_sleep_until(next);
		const uint64_t now = hal_board_now_us();
		const uint64_t lat = now > next ? now - next : 0;
		hist[lat > 10000 ? 10000 : lat]++;
		if (lat > max)
			max = lat;
		if (lat > period / 2)
			late++;
		next += period;
	}
	uint64_t acc = 0, p50 = 0, p99 = 0;
	int have50 = 0, have99 = 0;
	for (int i = 0; i <= 10000; i++) {
		acc += hist[i];
		if (!have50 && acc * 2 >= n) { p50 = (uint64_t)i; have50 = 1; }
		if (!have99 && acc * 100 >= n * 99) { p99 = (uint64_t)i; have99 = 1; }
	}
	printf("wake-up latency over %.0f s at %" PRIu64 " us (%s%s): p50 %" PRIu64 " us, p99 %" PRIu64 " us, max %" PRIu64
	       " us; %" PRIu64 " of %" PRIu64 " more than half a period late\n",
	       secs, period, (rt & 1) ? "SCHED_FIFO 80" : "SCHED_OTHER", (rt & 2) ? ", mlockall" : "", p50, p99, max,
	       late, n);
	if (rt != 3)
		printf("  (%s)\n", msg);
	return 0;
}
