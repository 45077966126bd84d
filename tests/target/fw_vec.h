/*
 * tests/target/fw_vec.h — the firmware's test vectors beyond the OTG's, run
 * alike on the host, the Cortex-M7 (qemu, semihosting file) and aarch64
 * (qemu-aarch64-static): kinematics (kin_vec.c), the MP parser and
 * evaluator (mp_vec.c), the CANopen / CiA 402 master (co_vec.c). Every
 * input is made on the target itself from one integer generator (splitmix64)
 * and exact arithmetic, so every build computes the same cases; the results
 * go out as a stream of tagged little-endian items that
 * tests/target/fw_vec_cmp.py compares:
 *
 *   'C' u8 suite, u32 case   a case begins (suites: FW_VEC_KIN, _MP, _CO)
 *   'i' i32                  an integer: return code, flag, count
 *   'd' f64                  a double (its bits)
 *   'a' f64                  a double that is ill-conditioned by nature (the
 *                            smallest singular value at a singularity, zero up
 *                            to rounding): compared by absolute difference
 *   's' u16 n, n bytes       a byte string: a CAN frame, an error message
 *
 * Integers and strings must be equal; doubles are compared bit for bit, and
 * where they differ, relatively (fw_vec_cmp.py: |x - y| / max(|x|, |y|, 1)).
 */
#ifndef FW_VEC_H
#define FW_VEC_H

#include <stddef.h>
#include <stdint.h>

enum fw_vec_suite { FW_VEC_KIN = 1, FW_VEC_MP = 2, FW_VEC_CO = 3 };

#define FW_VEC_BUF 4096u

/* The output: items are buffered and handed to sink(ctx, buf, n), which
 * returns 0 or -1 (then the writer stops and reports the failure). */
typedef int (*fw_vec_sink_fn)(void *ctx, const uint8_t *buf, size_t n);

typedef struct fw_vec_out {
	fw_vec_sink_fn sink;
	void *ctx;
	uint8_t buf[FW_VEC_BUF];
	size_t n;
	int failed;
	uint32_t cases[4]; /* per suite */
} fw_vec_out_t;

void fw_vec_out_init(fw_vec_out_t *o, fw_vec_sink_fn sink, void *ctx);
void fw_vec_case(fw_vec_out_t *o, enum fw_vec_suite s, uint32_t index);
void fw_vec_i32(fw_vec_out_t *o, int32_t x);
void fw_vec_f64(fw_vec_out_t *o, double x);
void fw_vec_f64s(fw_vec_out_t *o, const double *x, size_t n);
void fw_vec_f64_abs(fw_vec_out_t *o, double x);
void fw_vec_bytes(fw_vec_out_t *o, const void *p, size_t n);
/* @retval 0, -1 (a sink call failed) */
int fw_vec_flush(fw_vec_out_t *o);

/* The generator: splitmix64, and doubles from it by exact operations. */
typedef struct fw_vec_rng {
	uint64_t s;
} fw_vec_rng_t;

uint64_t fw_vec_next(fw_vec_rng_t *r);
/* uniform in [lo, hi): lo + (hi - lo) u, u a multiple of 2^-53 */
double fw_vec_uniform(fw_vec_rng_t *r, double lo, double hi);
/* 0 .. n - 1 (n >= 1) */
uint32_t fw_vec_below(fw_vec_rng_t *r, uint32_t n);

/* The suites; scale 1 is the default size (a few seconds on the M7). */
void kin_vec_run(fw_vec_out_t *o, uint32_t scale);
void mp_vec_run(fw_vec_out_t *o, uint32_t scale);
void co_vec_run(fw_vec_out_t *o, uint32_t scale);

/* every suite in mask (bit FW_VEC_*) in order; @retval 0, -1 (output failed) */
int fw_vec_run_all(fw_vec_out_t *o, unsigned mask, uint32_t scale);

#endif /* FW_VEC_H */
