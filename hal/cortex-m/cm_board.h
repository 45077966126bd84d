/*
 * hal/cortex-m/cm_board.h — the Cortex-M board layer of primo (bare metal,
 * no OS, no heap): what firmware programs on a Cortex-M target call for
 * console, files on the host (semihosting), time and the CAN link.
 *
 * Implemented for ARM's MPS2+ AN500 (Cortex-M7, FPv5-D16), which qemu
 * emulates (-M mps2-an500):
 *   startup.c    vector table, reset (FPU on through CPACR, .data/.bss),
 *                fault handlers, stack painting for the high-water mark
 *   semihost.c   console and host files over ARM semihosting (BKPT 0xAB)
 *   systick.c    the cycle timer (SysTick, CPU clock)
 *   uart_cmsdk.c the CMSDK APB UART driver (UART0 at 0x40004000)
 *   can_slcan.c  the CAN driver: SLCAN (Lawicel) frames over that UART
 * A port to another MCU re-implements these functions (see README,
 * "Targets"); the firmware above them does not change.
 *
 * Every function here is bounded: a wait takes a bound in polls, never
 * forever.
 */
#ifndef CM_BOARD_H
#define CM_BOARD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal/can.h" /* hal_can_frame_t only: the CAN frame of the whole project */

/* ---- startup.c ---- */

/* Called by the reset handler after the FPU, .data and .bss are set up. */
int main(void);

/* Bytes of the stack never written since reset (the stack is painted at
 * reset; the first word that differs from the paint marks the deepest use). */
size_t cm_stack_unused(void);

/* Bytes of the stack region (__stack_top - __stack_bottom). */
size_t cm_stack_size(void);

/* ---- semihost.c: needs a debugger or qemu -semihosting ---- */

/* Writes s (NUL-terminated) to the host console. */
void cm_console_puts(const char *s);

/* Writes n bytes to the host console. */
void cm_console_write(const void *buf, size_t n);

/* Writes x in decimal to buf (1..10 characters, no NUL); returns how many. */
size_t cm_fmt_u32(char *buf, uint32_t x);

/* Writes label, then x in decimal, to the host console. */
void cm_console_u32(const char *label, uint32_t x);

/* Opens a host file: mode "rb" or "wb". Returns a handle >= 0 or -1. */
int cm_host_open(const char *path, const char *mode);

/* Reads up to n bytes: returns the bytes read (0 at end of file) or -1. */
long cm_host_read(int fd, void *buf, size_t n);

/* Writes n bytes: returns 0, or -1 on a short write. */
int cm_host_write(int fd, const void *buf, size_t n);

/* Closes a host file: 0 or -1. */
int cm_host_close(int fd);

/* Copies the command line qemu passes (-semihosting-config arg=...,arg=...;
 * words separated by spaces) into buf, NUL-terminated. @return 0 or -1. */
int cm_host_cmdline(char *buf, size_t size);

/* Ends the program: status 0 is success (qemu exits 0), anything else a
 * failure (qemu exits 1). Does not return. */
void cm_exit(int status) __attribute__((noreturn));

/* ---- systick.c: the cycle timer ---- */

/* Starts SysTick free-running on the processor clock (24 bits). */
void cm_cycles_init(void);

/* The current SysTick count, as an up-counter modulo 2^24. The difference
 * of two readings taken less than 2^24 ticks apart, modulo 2^24, is the
 * elapsed count: cm_cycles_since(). */
uint32_t cm_cycles_now(void);

/* Ticks elapsed since a cm_cycles_now() reading (< 2^24 ticks ago). */
uint32_t cm_cycles_since(uint32_t start);

/* ---- uart_cmsdk.c: CMSDK APB UART ---- */

#define CM_UART0_BASE 0x40004000u

typedef struct cm_uart {
	uintptr_t base;          /* register block */
	uint32_t tx_overruns;    /* saturating: bytes dropped on a TX timeout */
	uint32_t rx_overruns;    /* saturating: RX overrun flags seen */
} cm_uart_t;

/* Enables TX and RX; bauddiv = PCLK / baud (>= 16; qemu ignores it). */
void cm_uart_init(cm_uart_t *u, uintptr_t base, uint32_t bauddiv);

/* Sends one byte, waiting at most max_polls for room. @retval 0,
 * PRIMO_ETIMEDOUT (byte dropped, tx_overruns counted). */
int cm_uart_putc(cm_uart_t *u, uint8_t c, uint32_t max_polls);

/* Receives one byte if one is there. @retval 0 (byte in *c), PRIMO_EAGAIN. */
int cm_uart_getc(cm_uart_t *u, uint8_t *c);

/* ---- can_slcan.c: CAN over the UART, SLCAN (Lawicel) ---- */

#define CM_SLCAN_TX_POLLS 1000000u /* UART polls per byte before a send fails */

typedef struct cm_can {
	cm_uart_t *uart;
	char line[32];          /* receive line being assembled (longest: 28) */
	uint8_t line_len;
	bool line_bad;          /* the line overflowed: discard to its CR */
	bool open;              /* the host sent 'O' (or cm_can_init's auto_open) */
	uint32_t rx_frames;     /* saturating counters */
	uint32_t tx_frames;
	uint32_t rx_errors;     /* malformed lines (answered with BEL) */
	uint32_t tx_errors;     /* frames not sent (UART timeout, closed) */
} cm_can_t;

/* Binds the driver to a UART. auto_open: accept frames before the host's
 * 'O' command (a bridge that does not send one). */
void cm_can_init(cm_can_t *c, cm_uart_t *uart, bool auto_open);

/* Sends a classic CAN frame as an SLCAN line. @retval 0, PRIMO_EINVAL (FD,
 * error frame, len > 8), PRIMO_ESTATE (channel closed), PRIMO_ETIMEDOUT. */
int cm_can_send(cm_can_t *c, const hal_can_frame_t *f);

/* Processes the received bytes (at most max_bytes) and returns the first
 * complete frame. Commands (O, C, S, V, N, F, Z) are answered here.
 * @retval 0 (frame in *f, ts_ns = 0), PRIMO_EAGAIN (no frame yet). */
int cm_can_recv(cm_can_t *c, hal_can_frame_t *f, uint32_t max_bytes);

#endif /* CM_BOARD_H */
