/*
 * tests/target/fw_vec_stdio.c — the firmware vectors (fw_vec.h) on a hosted
 * build: the host's reference (build/tests/target/fw_vectors) and aarch64
 * Linux under qemu-aarch64-static:
 *   fw_vectors OUT.bin [SCALE [SUITES]]
 * SCALE (default 1) multiplies the case counts; SUITES is a list of kin, mp,
 * co (default all, comma-separated). The same loop as the Cortex-M7's
 * (tests/target/fw_vec_m7.c).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_vec.h"

static int sink(void *ctx, const uint8_t *buf, size_t n)
{
	return fwrite(buf, 1, n, (FILE *)ctx) == n ? 0 : -1;
}

static int parse_suites(const char *s, unsigned *mask)
{
	static const char *const names[] = { "kin", "mp", "co" };
	*mask = 0;
	while (*s != '\0') {
		const char *e = strchr(s, ',');
		const size_t n = e != NULL ? (size_t)(e - s) : strlen(s);
		unsigned k = 0;
		while (k < 3u && !(strlen(names[k]) == n && strncmp(names[k], s, n) == 0)) {
			k++;
		}
		if (k == 3u) {
			return -1;
		}
		*mask |= 1u << (FW_VEC_KIN + k);
		s += n + (e != NULL ? 1u : 0u);
	}
	return *mask != 0u ? 0 : -1;
}

int main(int argc, char **argv)
{
	static fw_vec_out_t out;
	unsigned long scale = 1;
	unsigned mask = (1u << FW_VEC_KIN) | (1u << FW_VEC_MP) | (1u << FW_VEC_CO);
	char *end = NULL;
	if (argc < 2 || argc > 4 ||
	    (argc >= 3 && ((scale = strtoul(argv[2], &end, 10)) < 1u || scale > 1000u || *end != '\0')) ||
	    (argc == 4 && parse_suites(argv[3], &mask) != 0)) {
		fprintf(stderr, "usage: %s OUT.bin [SCALE (1..1000) [SUITES (kin,mp,co)]]\n", argv[0]);
		return 2;
	}
	FILE *f = fopen(argv[1], "wb");
	if (f == NULL) {
		perror(argv[1]);
		return 1;
	}
	fw_vec_out_init(&out, sink, f);
	const int rc = fw_vec_run_all(&out, mask, (uint32_t)scale);
	if (fclose(f) != 0 || rc != 0) {
		fprintf(stderr, "fw_vectors: writing %s failed\n", argv[1]);
		return 1;
	}
	fprintf(stderr, "fw_vectors: kin %lu, mp %lu, co %lu cases\n", (unsigned long)out.cases[FW_VEC_KIN],
		(unsigned long)out.cases[FW_VEC_MP], (unsigned long)out.cases[FW_VEC_CO]);
	return 0;
}
