/*
 * hal/cortex-m/can_slcan.c — the board's CAN driver: classic CAN frames as
 * SLCAN (Lawicel) lines over a UART, the way USB-CAN adapters speak to a
 * host. On qemu's mps2 (no CAN controller) UART0 is wired to a host socket
 * and tools/primo-slcan bridges it to the bus; on a real MCU this file is
 * replaced by the CAN controller's driver with the same three functions.
 *
 * The board plays the adapter's part: it answers the host's commands (O
 * open, C close, S bit rate, V version, N serial, F flags, Z time stamps)
 * with CR, or BEL when unknown, and exchanges t/T/r/R frame lines.
 */
#include "cm_board.h"

#include "hal/slcan.h"
#include "primo/err.h"

static void cm_can_count(uint32_t *c)
{
	if (*c != UINT32_MAX) {
		(*c)++;
	}
}

static int cm_can_put(cm_can_t *c, const char *s, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		const int rc = cm_uart_putc(c->uart, (uint8_t)s[i], CM_SLCAN_TX_POLLS);
		if (rc != 0) {
			return rc;
		}
	}
	return 0;
}

void cm_can_init(cm_can_t *c, cm_uart_t *uart, bool auto_open)
{
	c->uart = uart;
	c->line_len = 0;
	c->line_bad = false;
	c->open = auto_open;
	c->rx_frames = c->tx_frames = c->rx_errors = c->tx_errors = 0;
}

int cm_can_send(cm_can_t *c, const hal_can_frame_t *f)
{
	char line[SLCAN_LINE_MAX];
	if (!c->open) {
		cm_can_count(&c->tx_errors);
		return PRIMO_ESTATE;
	}
	const int n = slcan_encode(f, line, sizeof line);
	if (n < 0) {
		cm_can_count(&c->tx_errors);
		return n;
	}
	const int rc = cm_can_put(c, line, (size_t)n);
	cm_can_count(rc == 0 ? &c->tx_frames : &c->tx_errors);
	return rc;
}

/* A command line: the answer goes back at once (a lost answer is the
 * host's timeout to handle). */
static void cm_can_command(cm_can_t *c, size_t line_len)
{
	static const char ok[] = "\r", bel[] = "\a", version[] = "V0101\r", serial[] = "NPRM7\r",
			  flags[] = "F00\r";
	const char *answer = bel;
	size_t len = 1;
	const char cmd = line_len > 0 ? c->line[0] : '\0';
	switch (cmd) {
	case 'O': c->open = true; answer = ok; break;
	case 'C': c->open = false; answer = ok; break;
	case 'S':
	case 's':
	case 'Z':
	case 'M':
	case 'm': answer = ok; break;
	case 'V': answer = version; len = sizeof version - 1u; break;
	case 'N': answer = serial; len = sizeof serial - 1u; break;
	case 'F': answer = flags; len = sizeof flags - 1u; break;
	case '\0': answer = ok; break; /* an empty line: the host syncing */
	default: cm_can_count(&c->rx_errors); break;
	}
	(void)cm_can_put(c, answer, len);
}

int cm_can_recv(cm_can_t *c, hal_can_frame_t *f, uint32_t max_bytes)
{
	for (uint32_t i = 0; i < max_bytes; i++) {
		uint8_t b;
		if (cm_uart_getc(c->uart, &b) != 0) {
			return PRIMO_EAGAIN;
		}
		if (b != (uint8_t)SLCAN_CR) {
			if (c->line_len < sizeof c->line) {
				c->line[c->line_len++] = (char)b;
			} else {
				c->line_bad = true;
			}
			continue;
		}
		const bool bad = c->line_bad;
		const size_t len = c->line_len;
		c->line_bad = false;
		c->line_len = 0;
		if (bad) {
			cm_can_count(&c->rx_errors);
			(void)cm_can_put(c, "\a", 1);
			continue;
		}
		const int rc = slcan_decode(c->line, len, f);
		if (rc == PRIMO_ENOTSUP) {
			cm_can_command(c, len);
			continue;
		}
		if (rc != 0 || !c->open) {
			cm_can_count(&c->rx_errors);
			(void)cm_can_put(c, "\a", 1);
			continue;
		}
		cm_can_count(&c->rx_frames);
		return 0;
	}
	return PRIMO_EAGAIN;
}
