/*
 * tests/target/fw_vec_out.c — the vector stream (fw_vec.h) and its
 * generator. C99, freestanding: the host, the Cortex-M7 and aarch64 alike.
 */
#include "fw_vec.h"

#include <string.h>

void fw_vec_out_init(fw_vec_out_t *o, fw_vec_sink_fn sink, void *ctx)
{
	memset(o, 0, sizeof *o);
	o->sink = sink;
	o->ctx = ctx;
}

int fw_vec_flush(fw_vec_out_t *o)
{
	if (o->n > 0 && !o->failed && o->sink(o->ctx, o->buf, o->n) != 0) {
		o->failed = 1;
	}
	o->n = 0;
	return o->failed ? -1 : 0;
}

static void put(fw_vec_out_t *o, const uint8_t *p, size_t n)
{
	for (size_t k = 0; k < n; k++) {
		if (o->n == FW_VEC_BUF) {
			(void)fw_vec_flush(o);
		}
		o->buf[o->n++] = p[k];
	}
}

static void put_le(fw_vec_out_t *o, uint64_t x, unsigned bytes)
{
	uint8_t b[8];
	for (unsigned i = 0; i < bytes; i++) {
		b[i] = (uint8_t)(x >> (8u * i));
	}
	put(o, b, bytes);
}

void fw_vec_case(fw_vec_out_t *o, enum fw_vec_suite s, uint32_t index)
{
	const uint8_t h[2] = { 'C', (uint8_t)s };
	put(o, h, 2);
	put_le(o, index, 4);
	o->cases[(unsigned)s & 3u]++;
}

void fw_vec_i32(fw_vec_out_t *o, int32_t x)
{
	const uint8_t t = 'i';
	put(o, &t, 1);
	put_le(o, (uint32_t)x, 4);
}

static void put_f64(fw_vec_out_t *o, uint8_t tag, double x)
{
	uint64_t u;
	memcpy(&u, &x, sizeof u);
	put(o, &tag, 1);
	put_le(o, u, 8);
}

void fw_vec_f64(fw_vec_out_t *o, double x)
{
	put_f64(o, 'd', x);
}

void fw_vec_f64_abs(fw_vec_out_t *o, double x)
{
	put_f64(o, 'a', x);
}

void fw_vec_f64s(fw_vec_out_t *o, const double *x, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		fw_vec_f64(o, x[i]);
	}
}

void fw_vec_bytes(fw_vec_out_t *o, const void *p, size_t n)
{
	const uint8_t t = 's';
	const size_t m = n <= 0xFFFFu ? n : 0xFFFFu;
	put(o, &t, 1);
	put_le(o, m, 2);
	put(o, (const uint8_t *)p, m);
}

uint64_t fw_vec_next(fw_vec_rng_t *r)
{
	uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
	return z ^ (z >> 31);
}

double fw_vec_uniform(fw_vec_rng_t *r, double lo, double hi)
{
	const double u = (double)(fw_vec_next(r) >> 11) * 0x1p-53;
	return lo + (hi - lo) * u;
}

uint32_t fw_vec_below(fw_vec_rng_t *r, uint32_t n)
{
	return (uint32_t)((fw_vec_next(r) >> 32) % n);
}

int fw_vec_run_all(fw_vec_out_t *o, unsigned mask, uint32_t scale)
{
	if ((mask & (1u << FW_VEC_KIN)) != 0u) {
		kin_vec_run(o, scale);
	}
	if ((mask & (1u << FW_VEC_MP)) != 0u) {
		mp_vec_run(o, scale);
	}
	if ((mask & (1u << FW_VEC_CO)) != 0u) {
		co_vec_run(o, scale);
	}
	return fw_vec_flush(o);
}
