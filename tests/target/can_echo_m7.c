/*
 * tests/target/can_echo_m7.c — the Cortex-M7's CAN link end to end: every
 * classic frame received over SLCAN (UART0, hal/cortex-m/can_slcan.c) is
 * sent back with its identifier + 1 and its bytes unchanged; a frame with
 * identifier 0x7FF ends the program (status 0) after its echo (0x000).
 * A test drives it through primo-slcan from the userspace bus
 * (tests/target/slcan-echo.sh). Ends with status 1 when no frame comes for
 * a long time (a bounded wait, never forever).
 */
#include <stdint.h>

#include "cm_board.h"

#define IDLE_POLLS 400000000u
#define QUIT_ID 0x7FFu

int main(void)
{
	static cm_uart_t uart;
	static cm_can_t can;
	cm_uart_init(&uart, CM_UART0_BASE, 25000000u / 115200u);
	cm_can_init(&can, &uart, false);
	cm_console_puts("can_echo: ready\n");
	uint32_t idle = 0;
	while (idle < IDLE_POLLS) {
		hal_can_frame_t f;
		if (cm_can_recv(&can, &f, 64u) != 0) {
			idle++;
			continue;
		}
		idle = 0;
		const bool quit = f.id == QUIT_ID && (f.flags & HAL_CAN_FLAG_EFF) == 0;
		f.id = (f.flags & HAL_CAN_FLAG_EFF) != 0 ? (f.id + 1u) & 0x1FFFFFFFu : (f.id + 1u) & 0x7FFu;
		if (cm_can_send(&can, &f) != 0) {
			cm_console_puts("can_echo: send failed\n");
			return 1;
		}
		if (quit) {
			cm_console_puts("can_echo: done\n");
			return can.rx_errors == 0 ? 0 : 1;
		}
	}
	cm_console_puts("can_echo: no frame for too long\n");
	return 1;
}
