/* The Linux board: CLOCK_MONOTONIC, clock_nanosleep(TIMER_ABSTIME),
 * SCHED_FIFO and mlockall where permitted. */
#include "hal/board.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

uint64_t hal_board_now_us(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

int hal_board_sleep_until(uint64_t t_us)
{
	struct timespec ts;
	ts.tv_sec = (time_t)(t_us / 1000000u);
	ts.tv_nsec = (long)(t_us % 1000000u) * 1000L;
	return clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == 0 ? 0 : -1;
}

int hal_board_rt_setup(int prio, char *msg, size_t msg_size)
{
	int got = 0;
	char a[96] = "", b[96] = "";
	struct sched_param sp;
	memset(&sp, 0, sizeof sp);
	sp.sched_priority = prio;
	if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
		got |= 1;
	else
		snprintf(a, sizeof a, "SCHED_FIFO %d not permitted (%s): running SCHED_OTHER", prio, strerror(errno));
	if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
		got |= 2;
	else
		snprintf(b, sizeof b, "mlockall not permitted (%s): memory not locked", strerror(errno));
	if (msg && msg_size)
		snprintf(msg, msg_size, "%s%s%s", a, (a[0] && b[0]) ? "; " : "", b);
	return got;
}
