/*
 * tests/target/otg_vec_run.c — the OTG vector records (otg_vec.h). C99,
 * freestanding: built for the host, the Cortex-M7 and aarch64 alike.
 */
#include "otg_vec.h"

#include <string.h>

#include "primo/err.h"

static void put_u32(uint8_t *p, uint32_t x)
{
	for (unsigned i = 0; i < 4u; i++) {
		p[i] = (uint8_t)(x >> (8u * i));
	}
}

static uint32_t get_u32(const uint8_t *p)
{
	uint32_t x = 0;
	for (unsigned i = 0; i < 4u; i++) {
		x |= (uint32_t)p[i] << (8u * i);
	}
	return x;
}

static void put_u64(uint8_t *p, uint64_t x)
{
	for (unsigned i = 0; i < 8u; i++) {
		p[i] = (uint8_t)(x >> (8u * i));
	}
}

static uint64_t get_u64(const uint8_t *p)
{
	uint64_t x = 0;
	for (unsigned i = 0; i < 8u; i++) {
		x |= (uint64_t)p[i] << (8u * i);
	}
	return x;
}

static uint64_t dbits(double d)
{
	uint64_t u;
	memcpy(&u, &d, sizeof u);
	return u;
}

static double bitsd(uint64_t u)
{
	double d;
	memcpy(&d, &u, sizeof d);
	return d;
}

static void put_dv(uint8_t **p, const double *x, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		put_u64(*p, dbits(x[i]));
		*p += 8;
	}
}

static void get_dv(const uint8_t **p, double *x, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		x[i] = bitsd(get_u64(*p));
		*p += 8;
	}
}

void otg_vec_encode_input(const otg_input_t *in, uint8_t rec[OTG_VEC_IN_SIZE])
{
	memset(rec, 0, OTG_VEC_IN_SIZE);
	rec[0] = in->ndof;
	rec[1] = (uint8_t)in->iface;
	rec[2] = (uint8_t)in->sync;
	rec[3] = in->has_vmin ? 1u : 0u;
	rec[4] = in->has_amin ? 1u : 0u;
	for (int i = 0; i < OTG_MAX_DOF; i++) {
		rec[5 + i] = in->selected[i] ? 1u : 0u;
	}
	uint8_t *p = rec + 16;
	const double *const fields[] = { in->p0, in->v0, in->a0, in->pt, in->vt, in->at,
					 in->vmax, in->amax, in->jmax, in->vmin, in->amin };
	for (size_t f = 0; f < sizeof fields / sizeof fields[0]; f++) {
		put_dv(&p, fields[f], OTG_MAX_DOF);
		p += 8u * (OTG_VEC_DOF - OTG_MAX_DOF);
	}
	put_dv(&p, &in->min_duration_s, 1);
}

int otg_vec_decode_input(const uint8_t rec[OTG_VEC_IN_SIZE], otg_input_t *in)
{
	if (rec[0] < 1u || rec[0] > OTG_MAX_DOF || rec[1] > 1u || rec[2] > 3u) {
		return PRIMO_EINVAL;
	}
	otg_input_init(in, rec[0]);
	in->iface = rec[1] == 0 ? OTG_IFACE_POSITION : OTG_IFACE_VELOCITY;
	static const enum otg_sync syncs[] = { OTG_SYNC_TIME, OTG_SYNC_PHASE, OTG_SYNC_TIME_IF_NECESSARY,
					       OTG_SYNC_NONE };
	in->sync = syncs[rec[2]];
	in->has_vmin = rec[3] != 0;
	in->has_amin = rec[4] != 0;
	for (int i = 0; i < OTG_MAX_DOF; i++) {
		in->selected[i] = rec[5 + i] != 0;
	}
	const uint8_t *p = rec + 16;
	double *const fields[] = { in->p0, in->v0, in->a0, in->pt, in->vt, in->at,
				   in->vmax, in->amax, in->jmax, in->vmin, in->amin };
	for (size_t f = 0; f < sizeof fields / sizeof fields[0]; f++) {
		get_dv(&p, fields[f], OTG_MAX_DOF);
		p += 8u * (OTG_VEC_DOF - OTG_MAX_DOF);
	}
	get_dv(&p, &in->min_duration_s, 1);
	return 0;
}

static void fnv(uint64_t *h, double d)
{
	const uint64_t u = dbits(d);
	for (unsigned i = 0; i < 8u; i++) {
		*h ^= (u >> (8u * i)) & 0xFFu;
		*h *= 0x100000001B3ull;
	}
}

void otg_vec_make_result(const otg_input_t *in, int rc, const otg_traj_t *tr, uint32_t ticks,
			 otg_vec_result_t *res)
{
	memset(res, 0, sizeof *res);
	res->rc = (int32_t)rc;
	res->flags = tr->flags;
	res->sync_used = (uint32_t)tr->sync_used;
	res->ticks = ticks;
	res->ndof = in->ndof;
	res->duration_s = tr->duration_s;
	uint64_t h = 0xCBF29CE484222325ull;
	fnv(&h, tr->duration_s);
	for (int i = 0; i < in->ndof; i++) {
		const otg_dof_traj_t *d = &tr->dof[i];
		const int nseg = d->nseg <= OTG_MAX_SEGMENTS ? d->nseg : OTG_MAX_SEGMENTS;
		res->nseg[i] = d->nseg;
		res->dof_min_s[i] = tr->dof_min_duration_s[i];
		res->end_s[i] = nseg > 0 ? d->end_s : 0.0;
		fnv(&h, res->dof_min_s[i]);
		for (int k = 0; k < nseg; k++) {
			fnv(&h, d->seg[k].t0_s);
			fnv(&h, d->seg[k].p);
			fnv(&h, d->seg[k].v);
			fnv(&h, d->seg[k].a);
			fnv(&h, d->seg[k].j);
		}
		if (nseg > 0) {
			fnv(&h, d->end_s);
			fnv(&h, d->p_end);
			fnv(&h, d->v_end);
			fnv(&h, d->a_end);
		}
	}
	res->hash = h;
	for (int k = 0; k < OTG_VEC_SAMPLES; k++) {
		otg_state_t s;
		otg_traj_at(tr, tr->duration_s * (double)(k + 1) / (double)OTG_VEC_SAMPLES, &s);
		for (int i = 0; i < in->ndof; i++) {
			res->p[k][i] = s.p[i];
			res->v[k][i] = s.v[i];
			res->a[k][i] = s.a[i];
		}
	}
}

void otg_vec_encode_result(const otg_vec_result_t *res, uint8_t rec[OTG_VEC_OUT_SIZE])
{
	memset(rec, 0, OTG_VEC_OUT_SIZE);
	put_u32(rec + 0, (uint32_t)res->rc);
	put_u32(rec + 4, res->flags);
	put_u32(rec + 8, res->sync_used);
	put_u32(rec + OTG_VEC_TICKS_OFFSET, res->ticks);
	put_u64(rec + 16, res->hash);
	rec[24] = res->ndof;
	memcpy(rec + 25, res->nseg, OTG_VEC_DOF);
	uint8_t *p = rec + 40;
	put_dv(&p, &res->duration_s, 1);
	put_dv(&p, res->dof_min_s, OTG_VEC_DOF);
	put_dv(&p, res->end_s, OTG_VEC_DOF);
	for (int k = 0; k < OTG_VEC_SAMPLES; k++) {
		put_dv(&p, res->p[k], OTG_VEC_DOF);
		put_dv(&p, res->v[k], OTG_VEC_DOF);
		put_dv(&p, res->a[k], OTG_VEC_DOF);
	}
}

void otg_vec_decode_result(const uint8_t rec[OTG_VEC_OUT_SIZE], otg_vec_result_t *res)
{
	memset(res, 0, sizeof *res);
	res->rc = (int32_t)get_u32(rec + 0);
	res->flags = get_u32(rec + 4);
	res->sync_used = get_u32(rec + 8);
	res->ticks = get_u32(rec + OTG_VEC_TICKS_OFFSET);
	res->hash = get_u64(rec + 16);
	res->ndof = rec[24];
	memcpy(res->nseg, rec + 25, OTG_VEC_DOF);
	const uint8_t *p = rec + 40;
	get_dv(&p, &res->duration_s, 1);
	get_dv(&p, res->dof_min_s, OTG_VEC_DOF);
	get_dv(&p, res->end_s, OTG_VEC_DOF);
	for (int k = 0; k < OTG_VEC_SAMPLES; k++) {
		get_dv(&p, res->p[k], OTG_VEC_DOF);
		get_dv(&p, res->v[k], OTG_VEC_DOF);
		get_dv(&p, res->a[k], OTG_VEC_DOF);
	}
}
