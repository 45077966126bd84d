/*
 * tests/target/fw_vec_m7.c — the firmware vectors (fw_vec.h) on the
 * Cortex-M7:
 *   tests/target/run-m7.sh fw_vectors.elf OUT.bin [SCALE [SUITES]]
 * (SCALE and SUITES as in tests/target/fw_vec_stdio.c) writes the stream to
 * the host file OUT.bin (semihosting). The console gets one summary line
 * with the case counts and the stack's high-water mark, and errors.
 * Exit status 0, 1 on an I/O error, 2 on bad arguments.
 */
#include <stdint.h>
#include <string.h>

#include "cm_board.h"
#include "fw_vec.h"

#define CMDLINE_MAX 256u
#define MAX_WORDS 4

static void put_str(char *buf, size_t *n, const char *s)
{
	for (; *s != '\0' && *n < 100u; s++) {
		buf[(*n)++] = *s;
	}
}

static int sink(void *ctx, const uint8_t *buf, size_t n)
{
	return cm_host_write(*(const int *)ctx, buf, n);
}

static int parse_u32(const char *s, uint32_t *v)
{
	uint32_t x = 0;
	if (*s == '\0') {
		return -1;
	}
	for (int k = 0; *s != '\0' && k < 6; s++, k++) {
		if (*s < '0' || *s > '9') {
			return -1;
		}
		x = 10u * x + (uint32_t)(*s - '0');
	}
	*v = x;
	return *s == '\0' ? 0 : -1;
}

static int parse_suites(const char *s, unsigned *mask)
{
	static const char *const names[] = { "kin", "mp", "co" };
	*mask = 0;
	for (int guard = 0; *s != '\0' && guard < 8; guard++) {
		size_t n = 0;
		while (s[n] != '\0' && s[n] != ',') {
			n++;
		}
		unsigned k = 0;
		while (k < 3u && !(strlen(names[k]) == n && strncmp(names[k], s, n) == 0)) {
			k++;
		}
		if (k == 3u) {
			return -1;
		}
		*mask |= 1u << (FW_VEC_KIN + k);
		s += n + (s[n] == ',' ? 1u : 0u);
	}
	return *mask != 0u && *s == '\0' ? 0 : -1;
}

int main(void)
{
	static char cmd[CMDLINE_MAX];
	static fw_vec_out_t out;
	const char *w[MAX_WORDS] = { 0 };
	int nw = 0;
	if (cm_host_cmdline(cmd, sizeof cmd) == 0) {
		for (char *p = cmd; *p != '\0' && nw < MAX_WORDS;) {
			while (*p == ' ') {
				*p++ = '\0';
			}
			if (*p != '\0') {
				w[nw++] = p;
			}
			while (*p != '\0' && *p != ' ') {
				p++;
			}
		}
	}
	uint32_t scale = 1;
	unsigned mask = (1u << FW_VEC_KIN) | (1u << FW_VEC_MP) | (1u << FW_VEC_CO);
	if (nw < 2 || (nw >= 3 && (parse_u32(w[2], &scale) != 0 || scale < 1u || scale > 1000u)) ||
	    (nw == 4 && parse_suites(w[3], &mask) != 0)) {
		cm_console_puts("fw_vectors: usage: fw_vectors OUT.bin [SCALE (1..1000) [SUITES (kin,mp,co)]]\n");
		return 2;
	}
	int fd = cm_host_open(w[1], "wb");
	if (fd < 0) {
		cm_console_puts("fw_vectors: cannot open the output file\n");
		return 1;
	}
	fw_vec_out_init(&out, sink, &fd);
	const int rc = fw_vec_run_all(&out, mask, scale);
	if (cm_host_close(fd) != 0 || rc != 0) {
		cm_console_puts("fw_vectors: write failed\n");
		return 1;
	}
	char line[160];
	size_t n = 0;
	put_str(line, &n, "fw_vectors: kin ");
	n += cm_fmt_u32(line + n, out.cases[FW_VEC_KIN]);
	put_str(line, &n, ", mp ");
	n += cm_fmt_u32(line + n, out.cases[FW_VEC_MP]);
	put_str(line, &n, ", co ");
	n += cm_fmt_u32(line + n, out.cases[FW_VEC_CO]);
	put_str(line, &n, " cases; stack used ");
	n += cm_fmt_u32(line + n, (uint32_t)(cm_stack_size() - cm_stack_unused()));
	put_str(line, &n, " bytes\n");
	line[n] = '\0';
	cm_console_puts(line);
	return 0;
}
