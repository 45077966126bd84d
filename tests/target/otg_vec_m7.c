/*
 * tests/target/otg_vec_m7.c — the OTG test vectors on the Cortex-M7:
 *   qemu-system-arm -M mps2-an500 -semihosting-config enable=on,target=native,\
 *     arg=otg_vectors,arg=IN.bin,arg=OUT.bin -kernel otg_vectors.elf
 * reads input records from IN.bin (host file, semihosting), runs
 * otg_calculate() on each, timing it with the cycle timer, and writes the
 * result records to OUT.bin. The console gets one line of the timer's
 * calibration (a loop of known instruction count), one summary line with the
 * stack's high-water mark, and errors. Exit status 0, or 1 on an I/O error.
 */
#include <stdint.h>
#include <string.h>

#include "cm_board.h"
#include "otg_vec.h"

#define CALIB_ITERS 100000u /* x 2 instructions (subs, bne) */
#define CMDLINE_MAX 256u
#define MAX_CASES 10000000ul

static otg_traj_t traj; /* static: keeps the stack figure the OTG's own */

static void say(const char *a, uint32_t x, const char *b, uint32_t y, const char *c)
{
	char line[160];
	size_t n = 0;
	const char *const parts[] = { a, b, c };
	const uint32_t nums[] = { x, y };
	for (size_t i = 0; i < 3u; i++) {
		for (const char *s = parts[i]; *s != '\0' && n < 120u; s++) {
			line[n++] = *s;
		}
		if (i < 2u) {
			n += cm_fmt_u32(line + n, nums[i]);
		}
	}
	line[n] = '\0';
	cm_console_puts(line);
}

static uint32_t calibrate(void)
{
	const uint32_t t0 = cm_cycles_now();
	uint32_t n = CALIB_ITERS;
	__asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
	return cm_cycles_since(t0);
}

/* the second and third words of the command line */
static int split_args(char *cmd, const char **in, const char **out)
{
	const char *w[3] = { 0 };
	int nw = 0;
	for (char *p = cmd; *p != '\0' && nw < 3;) {
		while (*p == ' ') {
			*p++ = '\0';
		}
		if (*p == '\0') {
			break;
		}
		w[nw++] = p;
		while (*p != '\0' && *p != ' ') {
			p++;
		}
	}
	for (char *p = cmd; *p != '\0'; p++) {
		if (*p == ' ') {
			*p = '\0';
		}
	}
	if (nw < 3) {
		return -1;
	}
	*in = w[1];
	*out = w[2];
	return 0;
}

int main(void)
{
	static char cmd[CMDLINE_MAX];
	static uint8_t irec[OTG_VEC_IN_SIZE], orec[OTG_VEC_OUT_SIZE];
	const char *in_path, *out_path;
	if (cm_host_cmdline(cmd, sizeof cmd) != 0 || split_args(cmd, &in_path, &out_path) != 0) {
		cm_console_puts("otg_vectors: usage: otg_vectors IN.bin OUT.bin (semihosting arguments)\n");
		return 1;
	}
	const int fin = cm_host_open(in_path, "rb");
	const int fout = cm_host_open(out_path, "wb");
	if (fin < 0 || fout < 0) {
		cm_console_puts("otg_vectors: cannot open the input or the output file\n");
		return 1;
	}
	cm_cycles_init();
	say("calibration: ", 2u * CALIB_ITERS, " instructions in ", calibrate(), " ticks\n");
	uint32_t cases = 0;
	for (unsigned long k = 0; k < MAX_CASES; k++) {
		const long got = cm_host_read(fin, irec, sizeof irec);
		if (got == 0) {
			break;
		}
		otg_input_t in;
		if (got != (long)sizeof irec || otg_vec_decode_input(irec, &in) != 0) {
			say("otg_vectors: bad input record ", cases, "", 0, "\n");
			return 1;
		}
		const uint32_t t0 = cm_cycles_now();
		const int rc = otg_calculate(&in, &traj);
		const uint32_t ticks = cm_cycles_since(t0);
		otg_vec_result_t res;
		otg_vec_make_result(&in, rc, &traj, ticks, &res);
		otg_vec_encode_result(&res, orec);
		if (cm_host_write(fout, orec, sizeof orec) != 0) {
			cm_console_puts("otg_vectors: write failed\n");
			return 1;
		}
		cases++;
	}
	(void)cm_host_close(fin);
	if (cm_host_close(fout) != 0) {
		cm_console_puts("otg_vectors: close failed\n");
		return 1;
	}
	say("otg_vectors: ", cases, " cases; stack used ",
	    (uint32_t)(cm_stack_size() - cm_stack_unused()), " bytes\n");
	return 0;
}
