/*
 * tests/target/otg_vec.h — the OTG test vectors that run on the targets:
 * inputs and results as fixed-size little-endian records, so that a host
 * run, a Cortex-M7 run (qemu, semihosting files) and an aarch64 run can be
 * compared byte for byte.
 *
 * Input record (OTG_VEC_IN_SIZE bytes): ndof, iface, sync, has_vmin,
 * has_amin, selected[8], 3 bytes 0; then 8 doubles each of p0, v0, a0, pt,
 * vt, at, vmax, amax, jmax, vmin, amin; then min_duration_s.
 * Result record (OTG_VEC_OUT_SIZE bytes): see otg_vec_result_t; "ticks" is
 * the target's cycle-timer count of the one otg_calculate() call (0 where
 * not measured) and is not part of the comparison.
 */
#ifndef OTG_VEC_H
#define OTG_VEC_H

#include <stddef.h>
#include <stdint.h>

#include "otg/otg.h"

#define OTG_VEC_DOF 8 /* the record's DOF slots (OTG_MAX_DOF may not exceed it) */
#define OTG_VEC_SAMPLES 4 /* states sampled at k T / 4, k = 1..4 */
#define OTG_VEC_IN_SIZE (16u + 11u * 8u * OTG_VEC_DOF + 8u)
#define OTG_VEC_OUT_SIZE (40u + 8u + 16u * OTG_VEC_DOF + 8u * 3u * OTG_VEC_DOF * OTG_VEC_SAMPLES)
#define OTG_VEC_TICKS_OFFSET 12u

/* C99: a negative array size if OTG_MAX_DOF outgrows the records */
typedef char otg_vec_dof_check[(OTG_MAX_DOF <= OTG_VEC_DOF) ? 1 : -1];

typedef struct otg_vec_result {
	int32_t rc;
	uint32_t flags;
	uint32_t sync_used;
	uint32_t ticks;
	uint64_t hash;          /* FNV-1a of every segment of every DOF, bit for bit */
	uint8_t ndof;
	uint8_t nseg[OTG_VEC_DOF];
	double duration_s;
	double dof_min_s[OTG_VEC_DOF];
	double end_s[OTG_VEC_DOF];
	double p[OTG_VEC_SAMPLES][OTG_VEC_DOF], v[OTG_VEC_SAMPLES][OTG_VEC_DOF],
		a[OTG_VEC_SAMPLES][OTG_VEC_DOF];
} otg_vec_result_t;

/* Record <-> input. decode: 0, or PRIMO_EINVAL (bad ndof or enum). */
void otg_vec_encode_input(const otg_input_t *in, uint8_t rec[OTG_VEC_IN_SIZE]);
int otg_vec_decode_input(const uint8_t rec[OTG_VEC_IN_SIZE], otg_input_t *in);

/* The result of otg_calculate(in) = rc into tr, taken ticks timer counts. */
void otg_vec_make_result(const otg_input_t *in, int rc, const otg_traj_t *tr, uint32_t ticks,
			 otg_vec_result_t *res);

/* Record <-> result. */
void otg_vec_encode_result(const otg_vec_result_t *res, uint8_t rec[OTG_VEC_OUT_SIZE]);
void otg_vec_decode_result(const uint8_t rec[OTG_VEC_OUT_SIZE], otg_vec_result_t *res);

#endif /* OTG_VEC_H */
