/*
 * tests/target/fw_main_m7.c — the Cortex-M7 firmware image's main until the
 * application's control cycle (firmware/app) provides one (CM7_FW_MAIN in
 * mk/target.mk): a 1 ms cycle of the OTG for 6 axes, from rest to a target,
 * switched abruptly to another target in mid-motion (the paper's switch), and
 * fed back from the commanded state like the position controller will.
 * Prints on the console the cycles run and the cycle timer's largest count
 * of one cycle with the calibration of the timer, and the stack's
 * high-water mark. Exit status 0 when both motions end at their targets.
 */
#include <stdint.h>

#include "cm_board.h"
#include "otg/otg.h"

#define AXES 6
#define DT_S 0.001
#define MAX_CYCLES 20000u
#define SWITCH_CYCLE 400u
#define CALIB_ITERS 100000u

static otg_traj_t traj;

int main(void)
{
	static const double vmax[AXES] = { 2.0, 2.0, 2.5, 4.0, 4.0, 5.0 };
	static const double amax[AXES] = { 8.0, 8.0, 10.0, 15.0, 15.0, 20.0 };
	static const double jmax[AXES] = { 60.0, 60.0, 80.0, 120.0, 120.0, 150.0 };
	static const double goal1[AXES] = { 1.2, -0.7, 0.9, -2.0, 1.1, 2.5 };
	static const double goal2[AXES] = { -0.4, 0.3, 1.6, 0.5, -1.0, -1.5 };
	otg_input_t in;
	otg_input_init(&in, AXES);
	for (int i = 0; i < AXES; i++) {
		in.vmax[i] = vmax[i];
		in.amax[i] = amax[i];
		in.jmax[i] = jmax[i];
		in.pt[i] = goal1[i];
	}
	cm_cycles_init();
	const uint32_t c0 = cm_cycles_now();
	uint32_t n = CALIB_ITERS;
	__asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
	const uint32_t calib = cm_cycles_since(c0);

	uint32_t worst = 0, cycles = 0;
	int errors = 0;
	bool switched = false, done = false;
	for (uint32_t k = 0; k < MAX_CYCLES && !done; k++) {
		if (k == SWITCH_CYCLE) {
			for (int i = 0; i < AXES; i++) {
				in.pt[i] = goal2[i];
			}
			switched = true;
		}
		otg_state_t next;
		const uint32_t t0 = cm_cycles_now();
		const int rc = otg_cycle(&in, DT_S, &traj, &next);
		const uint32_t dt = cm_cycles_since(t0);
		worst = dt > worst ? dt : worst;
		errors += rc != 0 ? 1 : 0;
		for (int i = 0; i < AXES; i++) {
			in.p0[i] = next.p[i];
			in.v0[i] = next.v[i];
			in.a0[i] = next.a[i];
		}
		cycles++;
		done = switched && traj.duration_s <= DT_S;
	}
	cm_console_u32("primo-fw: cycles ", cycles);
	cm_console_u32(" errors ", (uint32_t)errors);
	cm_console_u32(" worst cycle ticks ", worst);
	cm_console_u32(" calibration insns ", 2u * CALIB_ITERS);
	cm_console_u32(" ticks ", calib);
	cm_console_u32(" stack used ", (uint32_t)(cm_stack_size() - cm_stack_unused()));
	cm_console_puts("\n");
	return (done && errors == 0) ? 0 : 1;
}
