/*
 * hal/cortex-m/systick.c — the cycle timer: SysTick free-running on the
 * processor clock. Under qemu -icount shift=0 (one instruction = 1 ns of
 * virtual time) its count is proportional to instructions executed; the
 * test programs calibrate the ratio against a loop of known length.
 * On a real Cortex-M7 the DWT cycle counter (DWT_CYCCNT) is the finer
 * choice; qemu does not emulate it.
 */
#include "cm_board.h"

#include <stdint.h>

#define CM_SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define CM_SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define CM_SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define CM_SYST_ENABLE 0x1u
#define CM_SYST_CLKSOURCE_CPU 0x4u
#define CM_SYST_MASK 0xFFFFFFu

void cm_cycles_init(void)
{
	CM_SYST_CSR = 0;
	CM_SYST_RVR = CM_SYST_MASK;
	CM_SYST_CVR = 0;
	CM_SYST_CSR = CM_SYST_ENABLE | CM_SYST_CLKSOURCE_CPU;
}

uint32_t cm_cycles_now(void)
{
	return (CM_SYST_MASK - CM_SYST_CVR) & CM_SYST_MASK; /* SysTick counts down */
}

uint32_t cm_cycles_since(uint32_t start)
{
	return (cm_cycles_now() - start) & CM_SYST_MASK;
}
