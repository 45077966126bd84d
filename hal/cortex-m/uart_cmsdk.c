/*
 * hal/cortex-m/uart_cmsdk.c — polled driver of the ARM CMSDK APB UART
 * (MPS2 UART0..4; qemu's cmsdk-apb-uart). One byte of buffering each way:
 * the caller polls.
 */
#include "cm_board.h"

#include <stdint.h>

#include "primo/err.h"

#define CM_UART_DATA 0x00u
#define CM_UART_STATE 0x04u
#define CM_UART_CTRL 0x08u
#define CM_UART_INTCLEAR 0x0Cu
#define CM_UART_BAUDDIV 0x10u

#define CM_UART_STATE_TXFULL 0x1u
#define CM_UART_STATE_RXFULL 0x2u
#define CM_UART_STATE_RXOVR 0x8u
#define CM_UART_CTRL_TXEN 0x1u
#define CM_UART_CTRL_RXEN 0x2u

static volatile uint32_t *cm_uart_reg(const cm_uart_t *u, uint32_t off)
{
	return (volatile uint32_t *)(u->base + off);
}

static void cm_sat_inc(uint32_t *c)
{
	if (*c != UINT32_MAX) {
		(*c)++;
	}
}

void cm_uart_init(cm_uart_t *u, uintptr_t base, uint32_t bauddiv)
{
	u->base = base;
	u->tx_overruns = 0;
	u->rx_overruns = 0;
	*cm_uart_reg(u, CM_UART_CTRL) = 0;
	*cm_uart_reg(u, CM_UART_BAUDDIV) = bauddiv < 16u ? 16u : bauddiv;
	*cm_uart_reg(u, CM_UART_STATE) = CM_UART_STATE_RXOVR | 0x4u; /* clear overrun flags */
	*cm_uart_reg(u, CM_UART_CTRL) = CM_UART_CTRL_TXEN | CM_UART_CTRL_RXEN;
}

int cm_uart_putc(cm_uart_t *u, uint8_t c, uint32_t max_polls)
{
	for (uint32_t i = 0; i < max_polls; i++) {
		if ((*cm_uart_reg(u, CM_UART_STATE) & CM_UART_STATE_TXFULL) == 0) {
			*cm_uart_reg(u, CM_UART_DATA) = c;
			return 0;
		}
	}
	cm_sat_inc(&u->tx_overruns);
	return PRIMO_ETIMEDOUT;
}

int cm_uart_getc(cm_uart_t *u, uint8_t *c)
{
	const uint32_t st = *cm_uart_reg(u, CM_UART_STATE);
	if ((st & CM_UART_STATE_RXOVR) != 0) {
		cm_sat_inc(&u->rx_overruns);
		*cm_uart_reg(u, CM_UART_STATE) = CM_UART_STATE_RXOVR;
	}
	if ((st & CM_UART_STATE_RXFULL) == 0) {
		return PRIMO_EAGAIN;
	}
	*c = (uint8_t)(*cm_uart_reg(u, CM_UART_DATA) & 0xFFu);
	return 0;
}
