/*
 * The evaluator of the termination conditions: the net's filters updated
 * every cycle, the active MP's transitions in priority order, three-valued
 * logic over unavailable (NaN) signals, and the rotation of vector filter
 * states into a new task frame (the paper, IV-B).
 */
#include "mp_priv.h"

#include <math.h>
#include <string.h>

#define DEBOUNCE_EPS_S 1e-9 /* the sum of many dt may fall short of s by rounding */

static double unknown(void)
{
	return (double)NAN;
}

double mp_sig_value(const mp_state_t *st, const mp_signals_t *sig, uint8_t s, double k)
{
	double v;
	if (s <= MP_SIG_TZ)
		v = sig->ft[s - MP_SIG_FX];
	else if (s == MP_SIG_F)
		v = sqrt(sig->ft[0] * sig->ft[0] + sig->ft[1] * sig->ft[1] + sig->ft[2] * sig->ft[2]);
	else if (s == MP_SIG_DIST)
		v = sig->dist_m;
	else if (s <= MP_SIG_RZ)
		v = sig->pose[s - MP_SIG_X];
	else if (s <= MP_SIG_VZ)
		v = sig->vel[s - MP_SIG_VX];
	else if (s <= MP_SIG_Q6)
		v = sig->q_rad[s - MP_SIG_Q1];
	else if (s == MP_SIG_T)
		v = st->t_s;
	else if (s == MP_SIG_REACHED)
		return sig->reached ? 1.0 : 0.0;
	else if (s < MP_SIG_COUNT) {
		unsigned bit = 1u << (s - MP_SIG_DIN1);
		if (!(sig->din_valid & bit))
			return unknown();
		return (sig->din & bit) ? 1.0 : 0.0;
	} else
		return unknown();
	if (!isfinite(v))
		return unknown();
	return v * k;
}

static double finite_or_unknown(double v)
{
	return isfinite(v) ? v : unknown();
}

double mp_run(const mp_net_t *net, const mp_state_t *st, const mp_signals_t *sig, uint16_t prog,
	      uint16_t n, uint64_t *unavail)
{
	double s[MP_STACK];
	int top = 0; /* values on the stack */
	if ((uint32_t)prog + n > MP_MAX_NODES)
		return unknown();
	for (uint16_t i = 0; i < n; i++) {
		const mp_node_t *nd = &net->node[prog + i];
		if (nd->op == MP_OP_CONST || nd->op == MP_OP_SIG) {
			if (top >= MP_STACK)
				return unknown();
			double v = nd->k;
			if (nd->op == MP_OP_SIG) {
				v = mp_sig_value(st, sig, nd->arg, nd->k);
				if (isnan(v) && unavail && nd->arg < 64)
					*unavail |= (uint64_t)1 << nd->arg;
			}
			s[top++] = v;
			continue;
		}
		if (top < 1)
			return unknown();
		double a = s[top - 1];
		if (nd->op == MP_OP_FILT) {
			if (nd->idx >= MP_MAX_FILTERS)
				return unknown();
			const struct mp_filter_state *fs = &st->f[nd->idx];
			s[top - 1] = fs->out;
			if (isnan(fs->out) && unavail)
				*unavail |= fs->unavail;
			continue;
		}
		if (nd->op == MP_OP_NEG) {
			s[top - 1] = -a;
			continue;
		}
		if (nd->op == MP_OP_ABS) {
			s[top - 1] = fabs(a);
			continue;
		}
		if (nd->op == MP_OP_NOT) {
			s[top - 1] = isnan(a) ? a : 1.0 - a;
			continue;
		}
		if (top < 2)
			return unknown();
		double l = s[top - 2], r = a, v;
		bool na = isnan(l) || isnan(r);
		switch (nd->op) {
		case MP_OP_ADD: v = finite_or_unknown(l + r); break;
		case MP_OP_SUB: v = finite_or_unknown(l - r); break;
		case MP_OP_MUL: v = finite_or_unknown(l * r); break;
		case MP_OP_DIV: v = finite_or_unknown(l / r); break;
		case MP_OP_LT: v = na ? unknown() : (l < r ? 1.0 : 0.0); break;
		case MP_OP_LE: v = na ? unknown() : (l <= r ? 1.0 : 0.0); break;
		case MP_OP_GT: v = na ? unknown() : (l > r ? 1.0 : 0.0); break;
		case MP_OP_GE: v = na ? unknown() : (l >= r ? 1.0 : 0.0); break;
		case MP_OP_EQ: v = na ? unknown() : (l == r ? 1.0 : 0.0); break;
		case MP_OP_NE: v = na ? unknown() : (l != r ? 1.0 : 0.0); break;
		case MP_OP_AND: v = (l == 0.0 || r == 0.0) ? 0.0 : na ? unknown() : 1.0; break;
		case MP_OP_OR: v = (l == 1.0 || r == 1.0) ? 1.0 : na ? unknown() : 0.0; break;
		default: return unknown();
		}
		s[top - 2] = v;
		top--;
	}
	return top == 1 ? s[0] : unknown();
}

void mp_state_init(const mp_net_t *net, mp_state_t *st)
{
	memset(st, 0, sizeof *st);
	st->active = net->n_prims ? net->start : MP_NEXT_ERROR;
	for (int i = 0; i < MP_MAX_FILTERS; i++)
		st->f[i].out = unknown();
}

static void filter_reset(struct mp_filter_state *fs)
{
	for (int l = 0; l < 3; l++)
		fs->y[l] = fs->sum[l] = 0.0;
	fs->count = 0;
	fs->head = 0;
	fs->out = unknown();
}

static void filter_update(const mp_net_t *net, mp_state_t *st, const mp_signals_t *sig, uint16_t i,
			  double dt)
{
	const mp_filter_t *f = &net->filter[i];
	struct mp_filter_state *fs = &st->f[i];
	double x[3] = { 0.0, 0.0, 0.0 };
	int lanes = 1;
	uint64_t un = 0;
	if (f->group) {
		uint8_t s0 = f->group == 1 ? MP_SIG_FX : f->group == 2 ? MP_SIG_TX : MP_SIG_VX;
		double k = f->group == 3 ? 1000.0 : 1.0;
		lanes = 3;
		for (uint8_t l = 0; l < 3; l++) {
			x[l] = mp_sig_value(st, sig, (uint8_t)(s0 + l), k);
			if (isnan(x[l]))
				un |= (uint64_t)1 << (s0 + l);
		}
	} else {
		x[0] = mp_run(net, st, sig, f->prog, f->prog_len, &un);
	}
	fs->unavail = un;
	bool missing = false;
	for (int l = 0; l < lanes; l++)
		missing = missing || isnan(x[l]);
	if (missing) {
		filter_reset(fs);
		return;
	}
	uint8_t c = f->group ? f->comp : 0;
	if (f->kind == MP_FILTER_LOWPASS) {
		if (fs->count == 0) {
			for (int l = 0; l < lanes; l++)
				fs->y[l] = x[l];
			fs->count = 1;
		} else {
			double alpha = dt / (f->param + dt);
			for (int l = 0; l < lanes; l++)
				fs->y[l] += alpha * (x[l] - fs->y[l]);
		}
		fs->out = fs->y[c];
	} else if (f->kind == MP_FILTER_AVG) {
		uint16_t n = f->n;
		if (n == 0 || (uint32_t)f->ring + (uint32_t)n * (uint32_t)lanes > MP_AVG_POOL) {
			filter_reset(fs);
			return;
		}
		double *ring = &st->ring[f->ring];
		uint32_t slot = (uint32_t)fs->head * (uint32_t)lanes;
		if (fs->count == n) {
			for (int l = 0; l < lanes; l++)
				fs->sum[l] -= ring[slot + (uint32_t)l];
		} else {
			fs->count++;
		}
		for (int l = 0; l < lanes; l++) {
			ring[slot + (uint32_t)l] = x[l];
			fs->sum[l] += x[l];
		}
		fs->head = (uint16_t)((fs->head + 1u) % n);
		if (fs->head == 0) {
			/* once per window: the sum again from the samples (no drift) */
			for (int l = 0; l < lanes; l++) {
				double s = 0.0;
				for (uint16_t k = 0; k < fs->count; k++)
					s += ring[(uint32_t)k * (uint32_t)lanes + (uint32_t)l];
				fs->sum[l] = s;
			}
		}
		fs->out = fs->sum[c] / (double)fs->count;
	} else {
		if (x[0] == 1.0) {
			if (fs->count == 0) {
				fs->count = 1;
				fs->y[0] = 0.0;
			} else {
				fs->y[0] += dt;
			}
			fs->out = fs->y[0] >= f->param - DEBOUNCE_EPS_S ? 1.0 : 0.0;
		} else {
			fs->count = 0;
			fs->y[0] = 0.0;
			fs->out = 0.0;
		}
	}
}

int mp_eval_step(const mp_net_t *net, mp_state_t *st, const mp_signals_t *sig, double dt_s,
		 mp_fired_t *fired)
{
	mp_fired_t none = { -1, -1, 0 };
	if (fired)
		*fired = none;
	if (st->active < 0 || st->active >= (int)net->n_prims)
		return PRIMO_ESTATE;
	if (!isfinite(dt_s) || !(dt_s > 0.0))
		return PRIMO_EINVAL;
	for (uint16_t i = 0; i < net->n_filters && i < MP_MAX_FILTERS; i++)
		filter_update(net, st, sig, i, dt_s);
	const mp_prim_t *m = &net->prim[st->active];
	uint64_t un = 0;
	int hit = -1;
	for (uint16_t k = 0; k < m->n_trans && hit < 0; k++) {
		uint16_t ti = (uint16_t)(m->trans + k);
		if (ti >= MP_MAX_TRANS)
			break;
		const mp_transition_t *tr = &net->trans[ti];
		if (mp_run(net, st, sig, tr->prog, tr->prog_len, &un) == 1.0)
			hit = ti;
	}
	st->cycles++;
	if (fired)
		fired->unavailable = un;
	if (hit < 0) {
		st->t_s += dt_s;
		return 0;
	}
	if (fired) {
		fired->trans = (int16_t)hit;
		fired->next = net->trans[hit].next;
	}
	st->active = net->trans[hit].next;
	st->t_s = 0.0;
	return 0;
}

static void rotate(const double r[9], double v[3])
{
	double a = v[0], b = v[1], c = v[2];
	v[0] = r[0] * a + r[1] * b + r[2] * c;
	v[1] = r[3] * a + r[4] * b + r[5] * c;
	v[2] = r[6] * a + r[7] * b + r[8] * c;
}

void mp_filters_transform(const mp_net_t *net, mp_state_t *st, const double r[9])
{
	for (uint16_t i = 0; i < net->n_filters && i < MP_MAX_FILTERS; i++) {
		const mp_filter_t *f = &net->filter[i];
		struct mp_filter_state *fs = &st->f[i];
		if (!f->group || fs->count == 0)
			continue;
		if (f->kind == MP_FILTER_LOWPASS) {
			rotate(r, fs->y);
			fs->out = fs->y[f->comp];
		} else if (f->kind == MP_FILTER_AVG) {
			if ((uint32_t)f->ring + 3u * f->n > MP_AVG_POOL)
				continue;
			for (uint16_t k = 0; k < fs->count && k < f->n; k++)
				rotate(r, &st->ring[f->ring + 3u * k]);
			rotate(r, fs->sum);
			fs->out = fs->sum[f->comp] / (double)fs->count;
		}
	}
}

int mp_eval_condition(const mp_net_t *net, const mp_state_t *st, const mp_signals_t *sig,
		      uint16_t trans, uint64_t *unavailable)
{
	if (trans >= net->n_trans)
		return -1;
	const mp_transition_t *tr = &net->trans[trans];
	double v = mp_run(net, st, sig, tr->prog, tr->prog_len, unavailable);
	return isnan(v) ? -1 : v == 1.0 ? 1 : 0;
}

int mp_select(const mp_net_t *net, int prim, int dof, uint8_t avail)
{
	if (prim < 0 || prim >= (int)net->n_prims || dof < 0 || dof >= MP_DOFS)
		return -1;
	const mp_dof_t *d = &net->prim[prim].dof[dof];
	if (d->n == 0 || (uint32_t)d->first + d->n > net->n_sp)
		return -1;
	for (uint8_t l = 0; l + 1u < d->n && l < MP_MAX_LEVELS; l++) {
		const mp_setpoint_t *sp = &net->sp[d->first + l];
		if ((unsigned)sp->ctrl < 8u && (avail & (1u << sp->ctrl)))
			return d->first + l;
	}
	return d->first + d->n - 1;
}

mp_switch_t mp_switch_kind(const mp_net_t *net, int from, int to)
{
	if (from < 0 || to < 0 || from >= (int)net->n_prims || to >= (int)net->n_prims)
		return MP_SWITCH_END;
	const mp_prim_t *a = &net->prim[from], *b = &net->prim[to];
	if (a->space == MP_SPACE_JOINT)
		return b->space == MP_SPACE_JOINT ? MP_SWITCH_JOINT : MP_SWITCH_TO_TASK;
	if (b->space == MP_SPACE_JOINT)
		return MP_SWITCH_TO_JOINT;
	bool same = a->tf.rf == b->tf.rf && a->tf.anc == b->tf.anc && a->tf.ffc == b->tf.ffc;
	for (int i = 0; i < 6 && same; i++)
		same = a->tf.theta[i] == b->tf.theta[i];
	return same ? MP_SWITCH_SAME_FRAME : MP_SWITCH_NEW_FRAME;
}
