/*
 * hal/cortex-m/startup.c — vector table and reset of the Cortex-M7 board
 * (ARMv7-M; the layout comes from hal/cortex-m/mps2-an500.ld).
 *
 * Reset: the FPU is enabled first (CPACR: CP10/CP11 full access; nothing
 * before it may touch a floating-point register), then .data is copied from
 * flash, .bss zeroed and the unused stack painted for cm_stack_unused();
 * main()'s return value ends the program through cm_exit().
 * Every other exception ends the program with a message on the console: the
 * firmware polls, it enables no interrupt.
 */
#include "cm_board.h"

#include <stdint.h>

#define CM_SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define CM_SCB_CFSR (*(volatile uint32_t *)0xE000ED28u)
#define CM_SCB_HFSR (*(volatile uint32_t *)0xE000ED2Cu)
#define CM_CPACR_CP10_CP11_FULL (0xFu << 20)
#define CM_STACK_PAINT 0xA5C3A5C3u
#define CM_STACK_PAINT_MARGIN 64u /* bytes below the reset handler's sp left alone */
#define CM_IRQS 32u               /* external interrupts of the AN500 (unused) */

extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
extern uint32_t __stack_bottom[], __stack_top[];

void cm_reset_handler(void) __attribute__((noreturn));
void cm_fault_handler(void);

typedef void (*cm_handler)(void);

struct cm_vectors {
	const uint32_t *initial_sp;
	cm_handler exc[15];
	cm_handler irq[CM_IRQS];
};

#define CM_VEC_FAULTS                                                                  \
	{ cm_reset_handler, cm_fault_handler, cm_fault_handler, cm_fault_handler,        \
	  cm_fault_handler, cm_fault_handler, 0, 0, 0, 0, cm_fault_handler,              \
	  cm_fault_handler, 0, cm_fault_handler, cm_fault_handler }

#define CM_IRQ2 cm_fault_handler, cm_fault_handler
#define CM_IRQ8 CM_IRQ2, CM_IRQ2, CM_IRQ2, CM_IRQ2

__attribute__((section(".vectors"), used)) static const struct cm_vectors cm_vector_table = {
	.initial_sp = __stack_top,
	.exc = CM_VEC_FAULTS,
	.irq = { CM_IRQ8, CM_IRQ8, CM_IRQ8, CM_IRQ8 },
};

static uintptr_t cm_current_sp(void)
{
	uintptr_t sp;
	__asm__ volatile("mov %0, sp" : "=r"(sp));
	return sp;
}

void cm_reset_handler(void)
{
	CM_SCB_CPACR |= CM_CPACR_CP10_CP11_FULL;
	__asm__ volatile("dsb\n\tisb" ::: "memory");

	const uint32_t *src = __data_load;
	for (uint32_t *dst = __data_start; dst < __data_end; dst++) {
		*dst = *src++;
	}
	for (uint32_t *dst = __bss_start; dst < __bss_end; dst++) {
		*dst = 0;
	}
	const uintptr_t paint_end = cm_current_sp() - CM_STACK_PAINT_MARGIN;
	for (volatile uint32_t *w = __stack_bottom; (uintptr_t)w < paint_end; w++) {
		*w = CM_STACK_PAINT;
	}
	cm_exit(main());
}

size_t cm_stack_size(void)
{
	return (size_t)((uintptr_t)__stack_top - (uintptr_t)__stack_bottom);
}

size_t cm_stack_unused(void)
{
	const volatile uint32_t *w = __stack_bottom;
	while ((uintptr_t)w < (uintptr_t)__stack_top && *w == CM_STACK_PAINT) {
		w++;
	}
	return (size_t)((uintptr_t)w - (uintptr_t)__stack_bottom);
}

static void cm_put_hex(const char *label, uint32_t v)
{
	char buf[20];
	size_t n = 0;
	while (label[n] != '\0' && n < 8u) {
		buf[n] = label[n];
		n++;
	}
	for (int i = 7; i >= 0; i--) {
		buf[n++] = "0123456789abcdef"[(v >> (4 * i)) & 0xFu];
	}
	buf[n] = '\0';
	cm_console_puts(buf);
}

void cm_fault_handler(void)
{
	uint32_t ipsr;
	__asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
	cm_put_hex("\nexc 0x", ipsr & 0x1FFu);
	cm_put_hex(" cfsr 0x", CM_SCB_CFSR);
	cm_put_hex(" hfsr 0x", CM_SCB_HFSR);
	cm_console_puts("\nprimo: unexpected exception, stopped\n");
	cm_exit(1);
}
