/*
 * tests/target/fake_uart.h — the CMSDK UART functions of the board layer
 * (hal/cortex-m/cm_board.h) over in-memory buffers, so that the board's
 * SLCAN driver (hal/cortex-m/can_slcan.c) runs in host unit tests.
 */
#ifndef FAKE_UART_H
#define FAKE_UART_H

#include <stdbool.h>
#include <stddef.h>

#define FAKE_UART_BUF 4096u

typedef struct fake_uart {
	char rx[FAKE_UART_BUF]; /* bytes the board will receive */
	size_t rx_len, rx_pos;
	char tx[FAKE_UART_BUF]; /* bytes the board sent */
	size_t tx_len;
	bool tx_stuck;          /* TX FIFO never drains: every putc times out */
} fake_uart_t;

extern fake_uart_t fake_uart;

void fake_uart_reset(void);
void fake_uart_feed(const char *s);

#endif /* FAKE_UART_H */
