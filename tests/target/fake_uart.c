/*
 * tests/target/fake_uart.c — see fake_uart.h.
 */
#include "fake_uart.h"

#include <string.h>

#include "cm_board.h"
#include "primo/err.h"

fake_uart_t fake_uart;

void fake_uart_reset(void)
{
	memset(&fake_uart, 0, sizeof fake_uart);
}

void fake_uart_feed(const char *s)
{
	const size_t n = strlen(s);
	memcpy(fake_uart.rx + fake_uart.rx_len, s, n);
	fake_uart.rx_len += n;
}

void cm_uart_init(cm_uart_t *u, uintptr_t base, uint32_t bauddiv)
{
	(void)bauddiv;
	u->base = base;
	u->tx_overruns = u->rx_overruns = 0;
}

int cm_uart_putc(cm_uart_t *u, uint8_t c, uint32_t max_polls)
{
	(void)max_polls;
	if (fake_uart.tx_stuck || fake_uart.tx_len == FAKE_UART_BUF) {
		u->tx_overruns++;
		return PRIMO_ETIMEDOUT;
	}
	fake_uart.tx[fake_uart.tx_len++] = (char)c;
	return 0;
}

int cm_uart_getc(cm_uart_t *u, uint8_t *c)
{
	(void)u;
	if (fake_uart.rx_pos == fake_uart.rx_len) {
		return PRIMO_EAGAIN;
	}
	*c = (uint8_t)fake_uart.rx[fake_uart.rx_pos++];
	return 0;
}
