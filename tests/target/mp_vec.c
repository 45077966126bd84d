/*
 * tests/target/mp_vec.c — MP parser and evaluator vectors (fw_vec.h). The
 * texts are the example nets (tools/mp/ *.mp) and the parser's corpus
 * (tests/mp/corpus/ *.mp), compiled in ($(BUILD)/gen/mp_vec_texts.h, made by
 * mk/target.mk). Each text is parsed as it is and in MP_VEC_MUTANTS mutated
 * forms (a byte deleted, inserted or replaced, a number replaced, a line
 * doubled or dropped, the text cut): return code, error line, column and
 * message, and of a net that parses its every field. Every net that parses
 * is then evaluated over a scripted signal sequence (random walks, NaNs for
 * silent sensors, digital inputs toggling): per cycle the return code, the
 * transition fired, its target, the unavailable signals and every filter's
 * output; an ended net starts again.
 */
#include "fw_vec.h"

#include <math.h>
#include <string.h>

#include "mp/mp.h"
#include "mp_vec_texts.h"

#define MP_VEC_MUTANTS 40u
#define MP_VEC_TEXT_MAX 8192u
#define MP_VEC_CYCLES 1500u /* an example net's sequence (a mutant's: a tenth) */
#define MP_VEC_SEED 0x6D705F7665637331ull

static mp_net_t net;
static mp_state_t st;
static char text[MP_VEC_TEXT_MAX];

static const char ins_chars[] = "0123456789.-+ ()<>=!\n\t#,abcdefgijklmnopqrstuvwxyzFT";
static const char *const numbers[] = { "0", "-0", "1e309", "1e-320", "99999999999", "-1", "0.5", "nan",
				       "inf", "3.", ".5e", "1000000", "-1e300" };

static size_t line_start(const char *s, size_t pos)
{
	while (pos > 0 && s[pos - 1] != '\n') {
		pos--;
	}
	return pos;
}

static size_t line_end(const char *s, size_t len, size_t pos)
{
	while (pos < len && s[pos] != '\n') {
		pos++;
	}
	return pos < len ? pos + 1 : len;
}

/* one mutation of text[0..len) in place; returns the new length */
static size_t mutate(fw_vec_rng_t *r, size_t len)
{
	if (len == 0) {
		return 0;
	}
	const size_t pos = fw_vec_below(r, (uint32_t)len);
	switch (fw_vec_below(r, 7)) {
	case 0: /* delete a byte */
		memmove(text + pos, text + pos + 1, len - pos - 1);
		return len - 1;
	case 1: /* insert a byte */
		if (len + 1 >= MP_VEC_TEXT_MAX) {
			return len;
		}
		memmove(text + pos + 1, text + pos, len - pos);
		text[pos] = ins_chars[fw_vec_below(r, sizeof ins_chars - 1)];
		return len + 1;
	case 2: /* replace a byte */
		text[pos] = ins_chars[fw_vec_below(r, sizeof ins_chars - 1)];
		return len;
	case 3: { /* replace the number at or after pos */
		size_t a = pos;
		while (a < len && !(text[a] >= '0' && text[a] <= '9')) {
			a++;
		}
		size_t b = a;
		while (b < len && ((text[b] >= '0' && text[b] <= '9') || text[b] == '.')) {
			b++;
		}
		const char *num = numbers[fw_vec_below(r, sizeof numbers / sizeof numbers[0])];
		const size_t nl = strlen(num);
		if (a == len || len - (b - a) + nl >= MP_VEC_TEXT_MAX) {
			return len;
		}
		memmove(text + a + nl, text + b, len - b);
		memcpy(text + a, num, nl);
		return len - (b - a) + nl;
	}
	case 4: { /* double a line */
		const size_t a = line_start(text, pos), b = line_end(text, len, pos);
		if (len + (b - a) >= MP_VEC_TEXT_MAX) {
			return len;
		}
		memmove(text + b + (b - a), text + b, len - b);
		memcpy(text + b, text + a, b - a);
		return len + (b - a);
	}
	case 5: { /* drop a line */
		const size_t a = line_start(text, pos), b = line_end(text, len, pos);
		memmove(text + a, text + b, len - b);
		return len - (b - a);
	}
	default: /* cut the text */
		return pos;
	}
}

static void emit_net(fw_vec_out_t *o)
{
	const int32_t counts[] = { net.n_prims, net.n_trans, net.n_sp, net.n_nodes, net.n_filters, net.n_ring,
				   net.start };
	for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) {
		fw_vec_i32(o, counts[i]);
	}
	for (unsigned i = 0; i < net.n_prims && i < MP_MAX_PRIMS; i++) {
		const mp_prim_t *p = &net.prim[i];
		fw_vec_bytes(o, p->name, strlen(p->name));
		fw_vec_i32(o, (int32_t)p->space);
		fw_vec_f64s(o, p->tf.theta, 6);
		fw_vec_i32(o, (int32_t)p->tf.rf | (int32_t)p->tf.anc << 8 | (int32_t)p->tf.ffc << 16);
		for (int d = 0; d < MP_DOFS; d++) {
			fw_vec_i32(o, p->dof[d].first | p->dof[d].n << 16);
		}
		fw_vec_i32(o, p->do_mask | p->do_value << 8);
		fw_vec_i32(o, p->trans | p->n_trans << 16);
		fw_vec_i32(o, p->line);
	}
	for (unsigned i = 0; i < net.n_trans && i < MP_MAX_TRANS; i++) {
		const mp_transition_t *t = &net.trans[i];
		fw_vec_i32(o, t->prog | t->prog_len << 16);
		fw_vec_i32(o, t->next);
		fw_vec_i32(o, t->line);
	}
	for (unsigned i = 0; i < net.n_sp && i < MP_MAX_SETPOINTS; i++) {
		const mp_setpoint_t *s = &net.sp[i];
		fw_vec_i32(o, (int32_t)s->ctrl | (s->hold ? 0x100 : 0));
		const double v[] = { s->target, s->v_max, s->a_max, s->j_max, s->gain };
		fw_vec_f64s(o, v, 5);
	}
	for (unsigned i = 0; i < net.n_nodes && i < MP_MAX_NODES; i++) {
		const mp_node_t *nd = &net.node[i];
		fw_vec_i32(o, nd->op | nd->arg << 8 | nd->idx << 16);
		fw_vec_f64(o, nd->k);
	}
	for (unsigned i = 0; i < net.n_filters && i < MP_MAX_FILTERS; i++) {
		const mp_filter_t *f = &net.filter[i];
		fw_vec_i32(o, (int32_t)f->kind | f->group << 8 | f->comp << 16);
		fw_vec_i32(o, f->prog | f->prog_len << 16);
		fw_vec_f64(o, f->param);
		fw_vec_i32(o, f->ring | f->n << 16);
		fw_vec_i32(o, f->line | f->col << 16);
	}
	/* the selection matrix for every controller set */
	for (unsigned i = 0; i < net.n_prims && i < MP_MAX_PRIMS; i++) {
		for (int d = 0; d < MP_DOFS; d++) {
			for (uint8_t avail = 0; avail < 16u; avail = (uint8_t)(avail + 5u)) {
				fw_vec_i32(o, mp_select(&net, (int)i, d, avail));
			}
		}
	}
}

/* a bounded random walk */
static double walk(fw_vec_rng_t *r, double x, double step, double lo, double hi)
{
	x += fw_vec_uniform(r, -step, step);
	return x < lo ? lo : (x > hi ? hi : x);
}

static void eval(fw_vec_out_t *o, fw_vec_rng_t *r, uint32_t cycles)
{
	const double nan = NAN;
	mp_signals_t sig;
	memset(&sig, 0, sizeof sig);
	double ft[6] = { 0 }, dist = 0.2, pose[6] = { 0 }, vel[3] = { 0 }, q[6] = { 0 };
	uint32_t reached_left = 0;
	mp_state_init(&net, &st);
	const double dt = fw_vec_uniform(r, 0.5e-3, 4e-3);
	fw_vec_f64(o, dt);
	for (uint32_t c = 0; c < cycles; c++) {
		for (int i = 0; i < 6; i++) {
			ft[i] = walk(r, ft[i], 1.5, -30.0, 30.0);
			pose[i] = walk(r, pose[i], 2e-3, -0.5, 0.5);
			q[i] = walk(r, q[i], 2e-3, -3.0, 3.0);
			sig.ft[i] = fw_vec_below(r, 200) == 0 ? nan : ft[i];
			sig.pose[i] = pose[i];
			sig.q_rad[i] = q[i];
		}
		for (int i = 0; i < 3; i++) {
			vel[i] = walk(r, vel[i], 5e-3, -0.2, 0.2);
			sig.vel[i] = vel[i];
		}
		dist = walk(r, dist, 0.01, 0.0, 0.5);
		sig.dist_m = fw_vec_below(r, 100) == 0 ? nan : dist;
		if (reached_left > 0) {
			reached_left--;
		} else if (fw_vec_below(r, 150) == 0) {
			reached_left = 1u + fw_vec_below(r, 30);
		}
		sig.reached = reached_left > 0;
		if (fw_vec_below(r, 50) == 0) {
			sig.din ^= (uint8_t)(1u << fw_vec_below(r, 8));
		}
		sig.din_valid = fw_vec_below(r, 300) == 0 ? 0x0Fu : 0xFFu;
		mp_fired_t fired;
		const int rc = mp_eval_step(&net, &st, &sig, dt, &fired);
		fw_vec_i32(o, rc);
		if (rc == 0) {
			fw_vec_i32(o, fired.trans);
			fw_vec_i32(o, fired.next);
			fw_vec_i32(o, (int32_t)(uint32_t)fired.unavailable);
			fw_vec_i32(o, (int32_t)(uint32_t)(fired.unavailable >> 32));
			for (unsigned f = 0; f < net.n_filters && f < MP_MAX_FILTERS; f++) {
				fw_vec_f64(o, st.f[f].out);
			}
		} else {
			fw_vec_i32(o, st.active);
			mp_state_init(&net, &st);
		}
	}
	fw_vec_f64(o, st.t_s);
}

void mp_vec_run(fw_vec_out_t *o, uint32_t scale)
{
	fw_vec_rng_t rng = { MP_VEC_SEED };
	uint32_t k = 0;
	for (size_t t = 0; t < MP_VEC_N_TEXTS; t++) {
		const uint32_t mutants = MP_VEC_MUTANTS * scale;
		for (uint32_t v = 0; v <= mutants; v++) {
			size_t len = mp_vec_texts[t].len < MP_VEC_TEXT_MAX ? mp_vec_texts[t].len : MP_VEC_TEXT_MAX;
			memcpy(text, mp_vec_texts[t].text, len);
			const uint32_t n_mut = v == 0 ? 0u : 1u + fw_vec_below(&rng, 3);
			for (uint32_t j = 0; j < n_mut; j++) {
				len = mutate(&rng, len);
			}
			fw_vec_case(o, FW_VEC_MP, k++);
			fw_vec_bytes(o, mp_vec_texts[t].name, strlen(mp_vec_texts[t].name));
			fw_vec_i32(o, (int32_t)v);
			mp_parse_err_t err;
			memset(&err, 0, sizeof err);
			const int rc = mp_parse(text, len, &net, &err);
			fw_vec_i32(o, rc);
			fw_vec_i32(o, (int32_t)err.line);
			fw_vec_i32(o, (int32_t)err.col);
			err.msg[sizeof err.msg - 1] = '\0';
			fw_vec_bytes(o, err.msg, strlen(err.msg));
			if (rc == 0) {
				emit_net(o);
				eval(o, &rng, v == 0 ? MP_VEC_CYCLES : MP_VEC_CYCLES / 10u);
			}
		}
	}
}
