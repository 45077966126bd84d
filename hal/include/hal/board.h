/*
 * hal/board.h — the board services the controller's main loop needs besides
 * CAN: time, the periodic wake-up and the real-time set-up. One header, one
 * implementation per target chosen at link time (hal/linux/board.c, ...).
 * The firmware itself never calls these: the board passes time in.
 */
#ifndef HAL_BOARD_H
#define HAL_BOARD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Monotonic time in µs since an arbitrary start. */
uint64_t hal_board_now_us(void);

/* Sleeps until the absolute monotonic time t_us (returns early on a
 * signal). @retval 0, or -1 when interrupted */
int hal_board_sleep_until(uint64_t t_us);

/* Real-time set-up: SCHED_FIFO at prio (1..99) and mlockall. Each part
 * that is not permitted is reported in msg (one line, e.g. "SCHED_FIFO not
 * permitted (EPERM): running SCHED_OTHER"). @return bit 0 = FIFO set,
 * bit 1 = memory locked */
int hal_board_rt_setup(int prio, char *msg, size_t msg_size);

#ifdef __cplusplus
}
#endif

#endif /* HAL_BOARD_H */
