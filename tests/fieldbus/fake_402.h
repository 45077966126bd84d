/*
 * tests/fieldbus/fake_402.h — the CiA 402 power state machine of the fake
 * drives that the master's tests script (tests/fieldbus/test_co_master.c on
 * the host, tests/target/co_vec.c on the targets): the statusword a drive
 * answers with after a controlword, as an inline function so that both
 * (one of them freestanding) share it.
 *
 * States by statusword (bits 0-6 masked by 0x6F): switch on disabled 0x50,
 * ready to switch on 0x21, switched on 0x23, operation enabled 0x27, quick
 * stop active 0x07, fault 0x08 (0x0218 with the voltage and warning bits).
 * A fault stays until a rising edge of the fault-reset bit 7.
 */
#ifndef PRIMO_TESTS_FAKE_402_H
#define PRIMO_TESTS_FAKE_402_H

#include <stdbool.h>
#include <stdint.h>

/* the drive's statusword *sw after controlword cw; *last_cw and *fault
 * are its memory (the fake node's fields) */
static inline void fake402_controlword(uint16_t *sw, uint16_t *last_cw, bool *fault, uint16_t cw)
{
	const uint16_t s = *sw & 0x6Fu;
	if (*fault) {
		if ((cw & 0x80u) != 0u && (*last_cw & 0x80u) == 0u) {
			*fault = false;
			*sw = 0x0250u;
		} else {
			*sw = 0x0218u;
		}
	} else if ((cw & 0x02u) == 0u) {
		*sw = 0x0250u; /* disable voltage */
	} else if ((cw & 0x04u) == 0u) {
		*sw = s == 0x27u ? 0x0217u : 0x0250u; /* quick stop */
	} else if ((cw & 0x8Fu) == 0x06u) {
		*sw = 0x0231u; /* shutdown */
	} else if ((cw & 0x8Fu) == 0x07u && (s == 0x21u || s == 0x23u)) {
		*sw = 0x0233u; /* switch on */
	} else if ((cw & 0x8Fu) == 0x0Fu && (s == 0x23u || s == 0x27u)) {
		*sw = 0x1237u; /* enable operation */
	}
	*last_cw = cw;
}

#endif
