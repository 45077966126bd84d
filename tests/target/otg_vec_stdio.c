/*
 * tests/target/otg_vec_stdio.c — the OTG test vectors on a hosted target
 * (aarch64 Linux under qemu-aarch64-static): otg_vectors IN.bin OUT.bin,
 * the same loop as the Cortex-M7's (tests/target/otg_vec_m7.c), no timing.
 */
#include <stdio.h>

#include "otg_vec.h"

int main(int argc, char **argv)
{
	static otg_traj_t traj;
	static uint8_t irec[OTG_VEC_IN_SIZE], orec[OTG_VEC_OUT_SIZE];
	if (argc != 3) {
		fprintf(stderr, "usage: %s IN.bin OUT.bin\n", argv[0]);
		return 2;
	}
	FILE *fin = fopen(argv[1], "rb"), *fout = fopen(argv[2], "wb");
	if (fin == NULL || fout == NULL) {
		perror("otg_vectors: open");
		return 1;
	}
	unsigned long cases = 0;
	size_t got;
	while ((got = fread(irec, 1, sizeof irec, fin)) == sizeof irec) {
		otg_input_t in;
		if (otg_vec_decode_input(irec, &in) != 0) {
			fprintf(stderr, "otg_vectors: bad input record %lu\n", cases);
			return 1;
		}
		const int rc = otg_calculate(&in, &traj);
		otg_vec_result_t res;
		otg_vec_make_result(&in, rc, &traj, 0, &res);
		otg_vec_encode_result(&res, orec);
		if (fwrite(orec, 1, sizeof orec, fout) != sizeof orec) {
			perror("otg_vectors: write");
			return 1;
		}
		cases++;
	}
	if (got != 0 || ferror(fin)) {
		fprintf(stderr, "otg_vectors: truncated input after %lu records\n", cases);
		return 1;
	}
	fclose(fin);
	if (fclose(fout) != 0) {
		perror("otg_vectors: close");
		return 1;
	}
	fprintf(stderr, "otg_vectors: %lu cases\n", cases);
	return 0;
}
