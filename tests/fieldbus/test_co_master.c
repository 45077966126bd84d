/*
 * The CANopen master against scripted nodes: a small fake of each node's SDO
 * server (an object table, writes stored, strings by segmented upload), its
 * boot-up, heartbeat, a CiA 402 power state machine and its TPDOs, with
 * faults injected per test (a node missing, wrong identity, SDO aborts and
 * silence, toggle errors, EMCY, missing TPDOs, FAULT, following error,
 * bus-off, absurd values). Only the public API of co_master.h is used,
 * except for reading the device name the master kept (co_master_priv.h).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../otg/test_rng.h"

#include "fieldbus/co_master.h"
#include "fake_402.h"

#define GOLD_CLASSIC_N 1828u
#define GOLD_CLASSIC_HASH 0xb0bd31eb4f50302eull
#define GOLD_FD_N 1796u
#define GOLD_FD_HASH 0x09183c2f1f18dd5cull

#define FAKE_OBJS 96
#define NNODES (PRIMO_MAX_AXES + 2) /* the default cfg */
#define NMAX (NNODES + 2)           /* with the cell I/O node and the encoder */

typedef struct fake_obj {
	uint16_t idx;
	uint8_t sub;
	uint32_t val;
} fake_obj_t;

typedef struct fake_node {
	uint8_t id;
	bool absent;            /* never answers anything */
	bool drive;
	fake_obj_t obj[FAKE_OBJS];
	int n_obj;
	const char *name;       /* 0x1008 */
	/* segmented upload in progress */
	int seg_pos;
	uint8_t seg_toggle;
	bool seg_bad_toggle;    /* answer the first segment with the wrong toggle */
	/* injected SDO behaviour */
	uint16_t abort_idx;
	uint8_t abort_sub;
	uint32_t abort_code;
	uint16_t drop_idx;
	int drop_n;             /* requests of drop_idx ignored */
	/* CiA 402 */
	uint16_t sw;
	int32_t pos, vel;
	uint16_t last_cw;
	bool fault;
	bool follow_err;
	bool silent_tpdo[4];    /* TPDO n+1 not sent */
	bool no_heartbeat;
	int16_t torque;
	uint8_t nmt;
	enum co_node_kind kind;
	/* the cell I/O node (CiA 401) */
	uint8_t din;            /* its inputs: a change is sent at the next tick */
	uint8_t din_sent;
	uint64_t io_last_tx;    /* its event timer runs from here */
	bool io_silent;         /* sends no TPDO */
	uint8_t dout;           /* applied from the RPDO */
	int n_rpdo;
	uint64_t rpdo_at[64];   /* R.now of the RPDOs received */
	/* the encoder (CiA 406) */
	uint32_t syncs;         /* SYNCs since its NMT start */
	int32_t enc_pos;        /* um */
	int16_t enc_vel;        /* 0.1 mm/s */
	uint8_t tpdo_len;       /* the length its TPDO is sent with (0: the mapping's) */
} fake_node_t;

typedef struct rig {
	co_master_cfg_t cfg;
	co_master_t m;
	co_txq_t tx;
	fake_node_t node[NMAX];
	int nn;              /* fakes in use: R.cfg.n_nodes */
	co_frame_t out[256]; /* from the nodes to the master */
	int n_out;
	co_frame_t sent[512]; /* everything the master sent, in order */
	int n_sent;
	co_event_t ev[64];
	int n_ev;
	uint64_t now;
	uint64_t hash;       /* FNV-1a of every frame the master sent */
	uint32_t n_hashed;
} rig_t;

static rig_t R;

/* ---- the fake nodes ---- */

static fake_obj_t *obj_find(fake_node_t *n, uint16_t idx, uint8_t sub)
{
	for (int i = 0; i < n->n_obj; i++)
		if (n->obj[i].idx == idx && n->obj[i].sub == sub)
			return &n->obj[i];
	return NULL;
}

static void obj_set(fake_node_t *n, uint16_t idx, uint8_t sub, uint32_t v)
{
	fake_obj_t *o = obj_find(n, idx, sub);
	if (o == NULL) {
		assert_true(n->n_obj < FAKE_OBJS);
		o = &n->obj[n->n_obj++];
		o->idx = idx;
		o->sub = sub;
	}
	o->val = v;
}

static uint32_t obj_get(fake_node_t *n, uint16_t idx, uint8_t sub)
{
	fake_obj_t *o = obj_find(n, idx, sub);
	if (o == NULL)
		fail_msg("node %u: object 0x%04X:%u not written", n->id, idx, sub);
	return o != NULL ? o->val : 0u;
}

static co_frame_t *emit(uint32_t id, uint8_t len)
{
	assert_true(R.n_out < 256);
	co_frame_t *f = &R.out[R.n_out++];
	memset(f, 0, sizeof *f);
	f->id = id;
	f->len = len;
	return f;
}

static void put32(uint8_t *d, uint32_t v)
{
	for (int i = 0; i < 4; i++)
		d[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t get32(const uint8_t *d)
{
	return (uint32_t)d[0] | ((uint32_t)d[1] << 8) | ((uint32_t)d[2] << 16) | ((uint32_t)d[3] << 24);
}

static void sdo_abort(fake_node_t *n, const uint8_t *req, uint32_t code)
{
	co_frame_t *r = emit(0x580u + n->id, 8u);
	r->data[0] = 0x80u;
	memcpy(&r->data[1], &req[1], 3);
	put32(&r->data[4], code);
}

static void fake_sdo(fake_node_t *n, const co_frame_t *f)
{
	const uint8_t *d = f->data;
	const uint16_t idx = (uint16_t)(d[1] | (d[2] << 8));
	const uint8_t sub = d[3];
	const uint8_t ccs = d[0] >> 5;
	assert_int_equal(f->len, 8);
	if (ccs == 4u) /* client abort */
		return;
	if (ccs != 3u && n->drop_n > 0 && idx == n->drop_idx) {
		n->drop_n--;
		return;
	}
	if (ccs != 3u && n->abort_code != 0u && idx == n->abort_idx && sub == n->abort_sub) {
		sdo_abort(n, d, n->abort_code);
		return;
	}
	if (ccs == 1u) { /* expedited download */
		assert_true((d[0] & 0x03u) == 0x03u);
		const unsigned len = 4u - ((d[0] >> 2) & 3u);
		uint32_t v = get32(&d[4]);
		if (len < 4u)
			v &= (1u << (8u * len)) - 1u;
		obj_set(n, idx, sub, v);
		co_frame_t *r = emit(0x580u + n->id, 8u);
		r->data[0] = 0x60u;
		memcpy(&r->data[1], &d[1], 3);
	} else if (ccs == 2u) { /* upload initiate */
		if (idx == 0x1008u) {
			const size_t len = strlen(n->name);
			co_frame_t *r = emit(0x580u + n->id, 8u);
			memcpy(&r->data[1], &d[1], 3);
			if (len <= 4u) {
				r->data[0] = (uint8_t)(0x43u | ((4u - len) << 2));
				memcpy(&r->data[4], n->name, len);
			} else {
				r->data[0] = 0x41u;
				put32(&r->data[4], (uint32_t)len);
				n->seg_pos = 0;
				n->seg_toggle = 0u;
			}
			return;
		}
		fake_obj_t *o = obj_find(n, idx, sub);
		co_frame_t *r = emit(0x580u + n->id, 8u);
		r->data[0] = 0x43u;
		memcpy(&r->data[1], &d[1], 3);
		put32(&r->data[4], o != NULL ? o->val : 0u);
	} else if (ccs == 3u) { /* upload segment */
		const uint8_t t = (d[0] >> 4) & 1u;
		assert_int_equal(t, n->seg_toggle);
		const int len = (int)strlen(n->name);
		const int k = len - n->seg_pos < 7 ? len - n->seg_pos : 7;
		const bool last = n->seg_pos + k >= len;
		co_frame_t *r = emit(0x580u + n->id, 8u);
		uint8_t tt = t;
		if (n->seg_bad_toggle)
			tt ^= 1u;
		r->data[0] = (uint8_t)((tt << 4) | ((unsigned)(7 - k) << 1) | (last ? 1u : 0u));
		memcpy(&r->data[1], n->name + n->seg_pos, (size_t)k);
		n->seg_pos += k;
		n->seg_toggle ^= 1u;
	} else {
		sdo_abort(n, d, 0x05040001u);
	}
}

static void fake_tpdos(fake_node_t *n, bool fd)
{
	if (n->absent || n->nmt != 0x05u)
		return;
	if (n->drive) {
		if (n->fault)
			n->sw = 0x0218u;
		const uint16_t sw = (uint16_t)(n->sw | (n->follow_err ? 0x2000u : 0u));
		if (fd) {
			if (n->silent_tpdo[0])
				return;
			co_frame_t *f = emit(0x180u + n->id, 12u);
			f->flags = CO_FRAME_FD | CO_FRAME_BRS;
			f->data[0] = (uint8_t)sw;
			f->data[1] = (uint8_t)(sw >> 8);
			put32(&f->data[2], (uint32_t)n->pos);
			put32(&f->data[6], (uint32_t)n->vel);
			f->data[10] = (uint8_t)n->torque;
			f->data[11] = (uint8_t)((uint16_t)n->torque >> 8);
			return;
		}
		if (!n->silent_tpdo[0]) {
			co_frame_t *f = emit(0x180u + n->id, 6u);
			f->data[0] = (uint8_t)sw;
			f->data[1] = (uint8_t)(sw >> 8);
			put32(&f->data[2], (uint32_t)n->pos);
		}
		if (!n->silent_tpdo[1]) {
			co_frame_t *f = emit(0x280u + n->id, 6u);
			put32(&f->data[0], (uint32_t)n->vel);
			f->data[4] = (uint8_t)n->torque;
			f->data[5] = (uint8_t)((uint16_t)n->torque >> 8);
		}
	} else if (n->kind == CO_NODE_IO) {
		/* event-driven: fake_io_tick() */
	} else if (n->kind == CO_NODE_ENC) {
		/* type 10: on every 10th SYNC since its NMT start, sampled at it */
		n->syncs++;
		if (n->syncs % 10u == 0u && !n->silent_tpdo[0]) {
			co_frame_t *f = emit(0x180u + n->id, n->tpdo_len != 0u ? n->tpdo_len : 6u);
			put32(&f->data[0], (uint32_t)n->enc_pos);
			f->data[4] = (uint8_t)n->enc_vel;
			f->data[5] = (uint8_t)((uint16_t)n->enc_vel >> 8);
		}
	} else if (n->kind == CO_NODE_FT && fd) {
		/* fd: one TPDO of the six values (mN, mN m) and the status */
		if (!n->silent_tpdo[0]) {
			co_frame_t *f = emit(0x180u + n->id, 32u);
			f->flags = CO_FRAME_FD | CO_FRAME_BRS;
			for (unsigned k = 0; k < 6u; k++)
				put32(&f->data[4 * k], (uint32_t)(int32_t)((k % 2u ? -1000 : 1000) * (int)(k + 1u)));
		}
	} else if (n->kind == CO_NODE_FT) {
		for (unsigned k = 0; k < 3u; k++) {
			if (n->silent_tpdo[k])
				continue;
			co_frame_t *f = emit(0x180u + 0x100u * k + n->id, 8u);
			put32(&f->data[0], (uint32_t)(int32_t)(1000 * (int)(2 * k + 1)));
			put32(&f->data[4], (uint32_t)(int32_t)(-1000 * (int)(2 * k + 2)));
		}
	} else {
		if (!n->silent_tpdo[0]) {
			co_frame_t *f = emit(0x180u + n->id, 5u);
			put32(&f->data[0], 123456u);
			f->data[4] = 0x02u;
		}
	}
}

/* the I/O node's TPDO: on a change of its inputs and at its event timer */
static void io_tpdo(fake_node_t *n)
{
	co_frame_t *f = emit(0x180u + n->id, n->tpdo_len != 0u ? n->tpdo_len : 1u);
	f->data[0] = n->din;
	n->din_sent = n->din;
	n->io_last_tx = R.now;
}

static void fake_io_tick(void)
{
	for (int i = 0; i < R.nn; i++) {
		fake_node_t *n = &R.node[i];
		if (n->kind != CO_NODE_IO || n->absent || n->nmt != 0x05u || n->io_silent)
			continue;
		if (n->din != n->din_sent || R.now - n->io_last_tx >= 100000u)
			io_tpdo(n);
	}
}

static void fake_heartbeats(void)
{
	for (int i = 0; i < R.nn; i++) {
		fake_node_t *n = &R.node[i];
		if (n->absent || n->no_heartbeat)
			continue;
		co_frame_t *f = emit(0x700u + n->id, 1u);
		f->data[0] = n->nmt;
	}
}

static void hash_byte(uint8_t b)
{
	R.hash = (R.hash ^ b) * 0x100000001B3ull;
}

static void hash_frame(const co_frame_t *f)
{
	for (int i = 0; i < 4; i++)
		hash_byte((uint8_t)(f->id >> (8 * i)));
	hash_byte(f->flags);
	hash_byte(f->len);
	for (unsigned i = 0; i < f->len; i++)
		hash_byte(f->data[i]);
	R.n_hashed++;
}

/* Every frame the master queued goes to the fakes. */
static void fake_bus(void)
{
	const bool fd = R.cfg.profile == CO_PROFILE_FD;
	for (uint16_t k = 0; k < R.tx.n; k++) {
		const co_frame_t *f = &R.tx.f[k];
		assert_true(R.n_sent < 512);
		R.sent[R.n_sent++] = *f;
		hash_frame(f);
		for (int i = 0; i < R.nn; i++) {
			fake_node_t *n = &R.node[i];
			if (n->absent)
				continue;
			if (f->id == 0x000u) {
				assert_int_equal(f->len, 2);
				if (f->data[1] != 0u && f->data[1] != n->id)
					continue;
				if (f->data[0] == 0x82u || f->data[0] == 0x81u) {
					n->nmt = 0x7Fu;
					co_frame_t *b = emit(0x700u + n->id, 1u);
					b->data[0] = 0u;
				} else if (f->data[0] == 0x01u) {
					n->nmt = 0x05u;
					n->syncs = 0u;
					if (n->kind == CO_NODE_IO && !n->io_silent)
						io_tpdo(n); /* once when entering OPERATIONAL */
				}
			} else if (f->id == 0x600u + n->id) {
				fake_sdo(n, f);
			} else if (f->id == 0x200u + n->id && n->drive) {
				assert_int_equal(f->len, fd ? 12 : 6);
				fake402_controlword(&n->sw, &n->last_cw, &n->fault, (uint16_t)(f->data[0] | f->data[1] << 8));
				if ((n->sw & 0x6Fu) == 0x27u)
					n->pos = (int32_t)get32(&f->data[2]);
			} else if (f->id == 0x200u + n->id && n->kind == CO_NODE_IO) {
				assert_int_equal(f->len, 1);
				assert_int_equal(f->flags, 0);
				if (n->nmt == 0x05u) {
					n->dout = f->data[0];
					assert_true(n->n_rpdo < 64);
					n->rpdo_at[n->n_rpdo++] = R.now;
				}
			} else if (f->id == 0x080u) {
				fake_tpdos(n, fd);
			}
		}
	}
	co_txq_clear(&R.tx);
}

static void deliver(void)
{
	for (int k = 0; k < R.n_out; k++)
		co_master_rx(&R.m, &R.out[k], R.now);
	R.n_out = 0;
}

static void pop_events(void)
{
	co_event_t e;
	while (co_master_event_pop(&R.m, &e) == 0) {
		assert_true(R.n_ev < 64);
		R.ev[R.n_ev++] = e;
	}
}

static void near_(double a, double b, double tol, int line)
{
	const double d = a > b ? a - b : b - a;
	if (!(d <= tol))
		fail_msg("line %d: %.17g and %.17g differ by more than %g", line, a, b, tol);
}
#define assert_double_equal(a, b, tol) near_((a), (b), (tol), __LINE__)

static int count_ev(enum co_event_kind k)
{
	int c = 0;
	for (int i = 0; i < R.n_ev; i++)
		c += R.ev[i].kind == k;
	return c;
}

static const co_event_t *find_ev(enum co_event_kind k)
{
	static const co_event_t none;
	for (int i = 0; i < R.n_ev; i++)
		if (R.ev[i].kind == k)
			return &R.ev[i];
	fail_msg("no %s event", co_event_kind_name(k));
	return &none;
}

static void fake_init(int i)
{
	fake_node_t *n = &R.node[i];
	const co_node_cfg_t *c = &R.cfg.node[i];
	n->id = c->id;
	n->kind = c->kind;
	n->drive = c->kind == CO_NODE_DRIVE;
	obj_set(n, 0x1000u, 0u, c->device_type);
	obj_set(n, 0x1018u, 1u, c->vendor_id);
	obj_set(n, 0x1018u, 2u, c->product_code);
	n->name = n->drive ? "primo servo drive" : "sensor";
	n->sw = 0x0250u;
	n->pos = 1000 * (i + 1);
	n->nmt = 0x7Fu;
	if (c->kind == CO_NODE_IO) {
		n->name = "primo-io";
		obj_set(n, 0x6206u, 1u, 0x00u); /* not the contract's defaults: the master writes them */
		obj_set(n, 0x6207u, 1u, 0xFFu);
	} else if (c->kind == CO_NODE_ENC) {
		n->name = "primo-enc";
		obj_set(n, 0x6005u, 0u, 1000u);
	}
}

static void rig_setup(enum co_profile p, uint32_t cycle_us)
{
	memset(&R, 0, sizeof R);
	R.hash = 0xCBF29CE484222325ull;
	co_master_cfg_default(&R.cfg, p, cycle_us);
	for (int a = 0; a < PRIMO_MAX_AXES; a++) {
		R.cfg.q_min_rad[a] = -2.0;
		R.cfg.q_max_rad[a] = 2.0;
	}
	R.nn = R.cfg.n_nodes;
	for (int i = 0; i < R.nn; i++)
		fake_init(i);
}

/* the default cfg and the cell's I/O node 18 and conveyor encoder 19 */
static void rig_setup_cell(enum co_profile p, uint32_t cycle_us)
{
	rig_setup(p, cycle_us);
	co_master_cfg_add_cell_io(&R.cfg);
	assert_int_equal(R.cfg.n_nodes, NMAX);
	R.nn = R.cfg.n_nodes;
	for (int i = NNODES; i < R.nn; i++)
		fake_init(i);
}

static int rig_init(void) { return co_master_init(&R.m, &R.cfg); }

/* poll until OPERATIONAL or FAILED (1 ms per step); returns the phase */
static enum co_phase boot(int max_ms)
{
	for (int i = 0; i < max_ms; i++) {
		co_master_poll(&R.m, R.now, &R.tx);
		fake_bus();
		deliver();
		pop_events();
		const enum co_phase ph = co_master_phase(&R.m);
		if (ph == CO_PHASE_OPERATIONAL || ph == CO_PHASE_FAILED)
			return ph;
		R.now += 1000u;
	}
	return co_master_phase(&R.m);
}

static void boot_ok(void)
{
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_OPERATIONAL);
}

/* one cycle; heartbeats from the nodes when hb */
static int cycle(co_inputs_t *in, const co_outputs_t *out, bool hb)
{
	assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
	fake_bus();
	fake_io_tick();
	if (hb)
		fake_heartbeats();
	deliver();
	assert_int_equal(co_master_cycle_end(&R.m, R.now, in), 0);
	const int rc = co_master_cycle_outputs(&R.m, out, &R.tx);
	R.n_sent = 0;
	fake_bus();
	deliver();
	pop_events();
	R.now += R.cfg.cycle_us;
	return rc;
}

static const co_frame_t *sent_to(uint32_t id)
{
	static const co_frame_t none;
	for (int k = 0; k < R.n_sent; k++)
		if (R.sent[k].id == id)
			return &R.sent[k];
	fail_msg("nothing sent to 0x%03X", id);
	return &none;
}

static int32_t sent_target(int axis)
{
	const co_frame_t *f = sent_to(0x200u + R.cfg.node[axis].id);
	return (int32_t)get32(&f->data[2]);
}

static uint16_t sent_cw(int axis)
{
	const co_frame_t *f = sent_to(0x200u + R.cfg.node[axis].id);
	return (uint16_t)(f->data[0] | (f->data[1] << 8));
}

static void enable_all(co_inputs_t *in)
{
	co_master_drive_cmd(&R.m, CO_DRIVE_CMD_ENABLE);
	for (int k = 0; k < 10 && !in->all_enabled; k++)
		cycle(in, NULL, false);
	assert_true(in->all_enabled);
}

static void hold_outputs(const co_inputs_t *in, co_outputs_t *out)
{
	memset(out, 0, sizeof *out);
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		out->q_rad[a] = in->drive[a].q_rad;
}

/* ---- boot ---- */

static void test_boot_happy_path(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	assert_int_equal(rig_init(), 0);
	assert_int_equal(co_master_phase(&R.m), CO_PHASE_INIT);
	/* the first poll: NMT reset communication to all */
	co_master_poll(&R.m, R.now, &R.tx);
	assert_true(R.tx.n >= 1);
	assert_int_equal(R.tx.f[0].id, 0x000);
	assert_int_equal(R.tx.f[0].data[0], 0x82);
	assert_int_equal(R.tx.f[0].data[1], 0);
	assert_int_equal(co_master_phase(&R.m), CO_PHASE_BOOT);
	fake_bus();
	deliver();
	assert_int_equal(boot(3000), CO_PHASE_OPERATIONAL);
	assert_int_equal(R.n_ev, 1);
	assert_int_equal(R.ev[0].kind, CO_EV_BOOT_DONE);
	assert_false(R.ev[0].fatal);
	/* the NMT start went out after the configuration */
	bool started = false;
	for (int k = 0; k < R.n_sent; k++)
		started = started || (R.sent[k].id == 0u && R.sent[k].data[0] == 0x01u);
	assert_true(started);
	/* what the drives were told (2 ms cycle, limits +-2 rad) */
	for (int i = 0; i < PRIMO_MAX_AXES; i++) {
		fake_node_t *n = &R.node[i];
		const double u = R.cfg.units_per_rad[i];
		assert_int_equal(obj_get(n, 0x1017u, 0u), 100u);
		assert_int_equal(obj_get(n, 0x1016u, 1u), 0x007F012Cu); /* master 0x7F, 300 ms */
		assert_int_equal(obj_get(n, 0x6007u, 0u), 1u);
		assert_int_equal(obj_get(n, 0x60C2u, 1u), 2u);
		assert_int_equal(obj_get(n, 0x60C2u, 2u), 0xFDu); /* -3 */
		assert_int_equal(obj_get(n, 0x6060u, 0u), 8u);
		assert_int_equal(obj_get(n, 0x6065u, 0u), (uint32_t)(0.01 * u + 0.5));
		assert_int_equal(obj_get(n, 0x6066u, 0u), 10u);
		assert_int_equal((int32_t)obj_get(n, 0x607Du, 1u), (int32_t)(-2.0 * u - 0.5));
		assert_int_equal((int32_t)obj_get(n, 0x607Du, 2u), (int32_t)(2.0 * u + 0.5));
		/* the fake had no mapping: the master wrote the classic one */
		assert_int_equal(obj_get(n, 0x1400u, 1u), 0x200u + n->id);
		assert_int_equal(obj_get(n, 0x1400u, 2u), 1u);
		assert_int_equal(obj_get(n, 0x1600u, 0u), 2u);
		assert_int_equal(obj_get(n, 0x1600u, 1u), 0x60400010u);
		assert_int_equal(obj_get(n, 0x1600u, 2u), 0x607A0020u);
		assert_int_equal(obj_get(n, 0x1800u, 1u), 0x180u + n->id);
		assert_int_equal(obj_get(n, 0x1A00u, 0u), 2u);
		assert_int_equal(obj_get(n, 0x1A00u, 1u), 0x60410010u);
		assert_int_equal(obj_get(n, 0x1A00u, 2u), 0x60640020u);
		assert_int_equal(obj_get(n, 0x1A01u, 1u), 0x606C0020u);
		assert_int_equal(obj_get(n, 0x1A01u, 2u), 0x60770010u);
		/* the name came by segmented upload (17 bytes), "sensor" expedited would be > 4 too */
		assert_string_equal(R.m.node[i].name, "primo servo drive");
	}
	assert_int_equal(obj_get(&R.node[6], 0x1A02u, 2u), 0x20000620u);
	assert_int_equal(obj_get(&R.node[7], 0x1A00u, 1u), 0x21000020u);
	assert_string_equal(R.m.node[6].name, "sensor");
	const co_master_stats_t *st = co_master_stats(&R.m);
	assert_int_equal(st->sdo_aborts, 0);
	assert_int_equal(st->sdo_timeouts, 0);
}

static void test_boot_verified_mapping_not_rewritten(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_FD, 1000u);
	/* drive 1 already carries the fd mapping: it is read, not written */
	fake_node_t *n = &R.node[0];
	static const uint32_t rmap[] = {0x60400010u, 0x607A0020u, 0x60B10020u, 0x60B20010u};
	static const uint32_t tmap[] = {0x60410010u, 0x60640020u, 0x606C0020u, 0x60770010u};
	obj_set(n, 0x1400u, 1u, 0x201u);
	obj_set(n, 0x1400u, 2u, 1u);
	obj_set(n, 0x1600u, 0u, 4u);
	obj_set(n, 0x1800u, 1u, 0x40000181u); /* bit 30 (no RTR) does not matter */
	obj_set(n, 0x1800u, 2u, 1u);
	obj_set(n, 0x1A00u, 0u, 4u);
	for (uint8_t k = 0; k < 4u; k++) {
		obj_set(n, 0x1600u, (uint8_t)(k + 1u), rmap[k]);
		obj_set(n, 0x1A00u, (uint8_t)(k + 1u), tmap[k]);
	}
	boot_ok();
	for (int k = 0; k < R.n_sent; k++) {
		const co_frame_t *f = &R.sent[k];
		if (f->id == 0x601u && (f->data[0] >> 5) == 1u) {
			const uint16_t idx = (uint16_t)(f->data[1] | (f->data[2] << 8));
			assert_true(idx != 0x1400u && idx != 0x1600u && idx != 0x1800u && idx != 0x1A00u);
		}
	}
	assert_int_equal(obj_get(n, 0x1800u, 1u), 0x40000181u);
	/* drive 2 had none: written */
	assert_int_equal(obj_get(&R.node[1], 0x1600u, 4u), 0x60B20010u);
	assert_int_equal(obj_get(&R.node[1], 0x1A00u, 0u), 4u);
	/* fd F/T: one TPDO of the six values and the status */
	assert_int_equal(obj_get(&R.node[6], 0x1A00u, 0u), 7u);
	assert_int_equal(obj_get(&R.node[6], 0x1A00u, 7u), 0x20020008u);
}

static void test_boot_node_missing(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.node[7].absent = true; /* the distance sensor, id 17 */
	R.cfg.boot_timeout_us = 500000u;
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(1000), CO_PHASE_FAILED);
	assert_int_equal(count_ev(CO_EV_BOOT_TIMEOUT), 1);
	const co_event_t *e = find_ev(CO_EV_BOOT_TIMEOUT);
	assert_int_equal(e->node, 17);
	assert_true(e->fatal);
	assert_true(e->time_us >= 500000u && e->time_us <= 501000u);
	/* failed: nothing more is sent */
	R.n_sent = 0;
	for (int i = 0; i < 10; i++) {
		assert_int_equal(co_master_poll(&R.m, R.now, &R.tx), 0);
		fake_bus();
		R.now += 1000u;
	}
	assert_int_equal(R.n_sent, 0);
	co_inputs_t in;
	assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), PRIMO_ESTATE);
	assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), PRIMO_ESTATE);
	assert_int_equal(co_master_cycle_outputs(&R.m, NULL, &R.tx), PRIMO_ESTATE);
}

static void test_boot_two_missing_named(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.node[2].absent = true;
	R.node[6].absent = true;
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	assert_int_equal(count_ev(CO_EV_BOOT_TIMEOUT), 2);
	assert_int_equal(R.ev[0].node, 3);
	assert_int_equal(R.ev[1].node, 16);
}

static void test_boot_node_resets_during_configuration(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	assert_int_equal(rig_init(), 0);
	int boot_ups = 0;
	for (int i = 0; i < 3000 && co_master_phase(&R.m) != CO_PHASE_OPERATIONAL &&
			co_master_phase(&R.m) != CO_PHASE_FAILED;
	     i++) {
		co_master_poll(&R.m, R.now, &R.tx);
		fake_bus();
		/* node 3 boots again twice while it is configured */
		if (co_master_phase(&R.m) == CO_PHASE_CONFIGURE && boot_ups < 2 && i % 5 == 0) {
			co_frame_t *b = emit(0x703u, 1u);
			b->data[0] = 0u;
			boot_ups++;
		}
		deliver();
		pop_events();
		R.now += 1000u;
	}
	assert_int_equal(co_master_phase(&R.m), CO_PHASE_OPERATIONAL);
	assert_int_equal(count_ev(CO_EV_NODE_STATE), 2);
	assert_false(find_ev(CO_EV_NODE_STATE)->fatal);
	assert_int_equal(find_ev(CO_EV_NODE_STATE)->node, 3);
	/* its identity was read again: three times in all */
	int reads = 0;
	for (int k = 0; k < R.n_sent; k++)
		reads += R.sent[k].id == 0x603u && R.sent[k].data[0] == 0x40u && R.sent[k].data[1] == 0x00u &&
			 R.sent[k].data[2] == 0x10u;
	assert_int_equal(reads, 3);
	assert_int_equal(obj_get(&R.node[2], 0x6060u, 0u), 8u);

	/* one that keeps rebooting fails the boot */
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	assert_int_equal(rig_init(), 0);
	for (int i = 0; i < 3000 && co_master_phase(&R.m) != CO_PHASE_FAILED; i++) {
		co_master_poll(&R.m, R.now, &R.tx);
		fake_bus();
		if (co_master_phase(&R.m) == CO_PHASE_IDENTIFY || co_master_phase(&R.m) == CO_PHASE_CONFIGURE) {
			co_frame_t *b = emit(0x705u, 1u);
			b->data[0] = 0u;
		}
		deliver();
		pop_events();
		R.now += 1000u;
	}
	assert_int_equal(co_master_phase(&R.m), CO_PHASE_FAILED);
	assert_int_equal(count_ev(CO_EV_NODE_STATE), CO_BOOT_RESTARTS + 1);
	assert_true(R.ev[R.n_ev - 1].fatal);
	assert_int_equal(R.ev[R.n_ev - 1].node, 5);
}

static void test_boot_wrong_device_type(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	obj_set(&R.node[4], 0x1000u, 0u, 0x00040192u); /* a stepper, not a servo */
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	const co_event_t *e = find_ev(CO_EV_IDENTITY);
	assert_int_equal(e->node, 5);
	assert_int_equal(e->code, 0x1000);
	assert_int_equal(e->detail, 0x00040192u);
	assert_true(e->fatal);
	assert_int_equal(count_ev(CO_EV_BOOT_DONE), 0);
}

static void test_boot_wrong_identity(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	obj_set(&R.node[6], 0x1018u, 2u, 0x404Du); /* the distance sensor's product at the F/T's ID */
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	const co_event_t *e = find_ev(CO_EV_IDENTITY);
	assert_int_equal(e->node, 16);
	assert_int_equal(e->code, 0x1018);
	assert_int_equal(e->sub, 2);
	assert_int_equal(e->detail, 0x404Du);
	/* identification comes before any configuration write */
	for (int k = 0; k < R.n_sent; k++)
		assert_false((R.sent[k].id & 0x780u) == 0x600u && (R.sent[k].data[0] >> 5) == 1u);
}

static void test_boot_sdo_abort(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.node[1].abort_idx = 0x6060u;
	R.node[1].abort_sub = 0u;
	R.node[1].abort_code = 0x06090030u;
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	const co_event_t *e = find_ev(CO_EV_SDO_ABORT);
	assert_int_equal(e->node, 2);
	assert_int_equal(e->code, 0x6060);
	assert_int_equal(e->sub, 0);
	assert_int_equal(e->detail, 0x06090030u);
	assert_string_equal(co_sdo_abort_text(e->detail), "value outside the permitted values");
	assert_int_equal(co_master_stats(&R.m)->sdo_aborts, 1);
}

static void test_sdo_abort_texts(void **state)
{
	(void)state;
	static const uint32_t codes[] = {
		0x05030000u, 0x05040000u, 0x05040001u, 0x05040002u, 0x05040003u, 0x05040004u, 0x05040005u,
		0x06010000u, 0x06010001u, 0x06010002u, 0x06020000u, 0x06040041u, 0x06040042u, 0x06040043u,
		0x06040047u, 0x06060000u, 0x06070010u, 0x06070012u, 0x06070013u, 0x06090011u, 0x06090030u,
		0x06090031u, 0x06090032u, 0x06090036u, 0x060A0023u, 0x08000000u, 0x08000020u, 0x08000021u,
		0x08000022u, 0x08000023u, 0x08000024u};
	const size_t n = sizeof codes / sizeof codes[0];
	for (size_t i = 0; i < n; i++) {
		assert_string_not_equal(co_sdo_abort_text(codes[i]), "unknown SDO abort code");
		for (size_t j = 0; j < i; j++)
			assert_string_not_equal(co_sdo_abort_text(codes[i]), co_sdo_abort_text(codes[j]));
	}
	assert_string_equal(co_sdo_abort_text(0x06020000u), "no such object in the object dictionary");
	assert_string_equal(co_sdo_abort_text(0x05040000u), "SDO protocol timed out");
	assert_string_equal(co_sdo_abort_text(0x06090011u), "no such sub-index");
	assert_string_equal(co_sdo_abort_text(0x12345678u), "unknown SDO abort code");
}

static void test_boot_optional_name_abort(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	/* a node without 0x1008: the name stays empty, the boot goes on */
	R.node[3].abort_idx = 0x1008u;
	R.node[3].abort_sub = 0u;
	R.node[3].abort_code = 0x06020000u;
	boot_ok();
	assert_string_equal(R.m.node[3].name, "");
	assert_string_equal(R.m.node[2].name, "primo servo drive");
}

static void test_boot_sdo_timeout_retry(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.sdo_retries = 2u;
	R.node[0].drop_idx = 0x6065u;
	R.node[0].drop_n = 2; /* two requests lost, the third answered */
	boot_ok();
	const co_master_stats_t *st = co_master_stats(&R.m);
	assert_int_equal(st->sdo_timeouts, 2);
	assert_int_equal(count_ev(CO_EV_SDO_TIMEOUT), 0);
	assert_int_equal(obj_get(&R.node[0], 0x6065u, 0u), (uint32_t)(0.01 * R.cfg.units_per_rad[0] + 0.5));
	/* each retry came one SDO timeout (100 ms) after the one before */
	int tries = 0;
	for (int k = 0; k < R.n_sent; k++)
		tries += R.sent[k].id == 0x601u && R.sent[k].data[1] == 0x65u && R.sent[k].data[2] == 0x60u;
	assert_int_equal(tries, 3);
}

static void test_boot_sdo_timeout_gives_up(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.sdo_retries = 2u;
	R.node[5].drop_idx = 0x60C2u;
	R.node[5].drop_n = 3;
	assert_int_equal(rig_init(), 0);
	const uint64_t t0 = R.now;
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	const co_event_t *e = find_ev(CO_EV_SDO_TIMEOUT);
	assert_int_equal(e->node, 6);
	assert_int_equal(e->code, 0x60C2);
	assert_int_equal(e->sub, 1);
	assert_true(e->fatal);
	assert_true(e->time_us - t0 >= 300000u);
	assert_int_equal(co_master_stats(&R.m)->sdo_timeouts, 3);
}

static void test_segmented_upload_long_name(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.node[2].name = "a drive whose name is longer than the master keeps";
	R.node[6].name = "1234567"; /* exactly one segment */
	R.node[7].name = "abcd";    /* expedited */
	boot_ok();
	assert_string_equal(R.m.node[2].name, "a drive whose name is longer th");
	assert_int_equal(strlen(R.m.node[2].name), CO_NAME_LEN - 1);
	assert_string_equal(R.m.node[6].name, "1234567");
	assert_string_equal(R.m.node[7].name, "abcd");
}

static void test_segmented_upload_toggle_error(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.node[1].seg_bad_toggle = true;
	boot_ok(); /* the name is optional: aborted, the boot goes on */
	assert_string_equal(R.m.node[1].name, "");
	bool aborted = false;
	for (int k = 0; k < R.n_sent; k++)
		if (R.sent[k].id == 0x602u && R.sent[k].data[0] == 0x80u) {
			aborted = true;
			assert_int_equal(get32(&R.sent[k].data[4]), 0x05030000u);
			assert_int_equal(R.sent[k].data[1], 0x08);
			assert_int_equal(R.sent[k].data[2], 0x10);
		}
	assert_true(aborted);
}

/* ---- the cycle ---- */

static void test_cycle_inputs_decoded(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	R.node[2].vel = 166885; /* 0.01 rad/s */
	R.node[2].torque = -123;
	co_inputs_t in;
	cycle(&in, NULL, false);
	assert_int_equal(in.wc, 16);
	assert_int_equal(in.wc_expected, 16);
	assert_true(co_master_stats(&R.m)->cycles == 1u);
	for (int a = 0; a < PRIMO_MAX_AXES; a++) {
		assert_true(in.drive[a].fresh);
		assert_int_equal(in.drive[a].statusword, 0x0250);
		assert_int_equal(in.drive[a].state, CO_402_SWITCH_ON_DISABLED);
		assert_double_equal(in.drive[a].q_rad, 1000.0 * (a + 1) / R.cfg.units_per_rad[a], 1e-15);
	}
	assert_double_equal(in.drive[2].dq_rad_s, 166885.0 / R.cfg.units_per_rad[2], 1e-15);
	assert_double_equal(in.drive[2].torque_permille, -123.0, 0.0);
	assert_true(in.ft_fresh);
	assert_double_equal(in.wrench[0], 1.0, 1e-12);
	assert_double_equal(in.wrench[1], -2.0, 1e-12);
	assert_double_equal(in.wrench[5], -6.0, 1e-12);
	assert_true(in.dist_fresh);
	assert_double_equal(in.dist_m, 0.123456, 1e-12);
	assert_int_equal(in.dist_status, 2);
	assert_false(in.all_enabled);
	/* the SYNC: 0x080, no data */
	co_master_cycle_begin(&R.m, R.now, &R.tx);
	assert_int_equal(R.tx.f[0].id, 0x080);
	assert_int_equal(R.tx.f[0].len, 0);
	assert_false(co_master_cycle_complete(&R.m));
	fake_bus();
	deliver();
	assert_true(co_master_cycle_complete(&R.m));
	assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), 0);
	assert_false(co_master_cycle_complete(&R.m));
	/* a TPDO after cycle_end is late: counted, ignored */
	co_frame_t late = {0x181u, 0u, 6u, {0x37, 0x12, 0xFF, 0xFF, 0xFF, 0x7F}};
	co_master_rx(&R.m, &late, R.now);
	assert_int_equal(co_master_stats(&R.m)->tpdo_late, 1);
	assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), PRIMO_ESTATE);
}

static void test_enable_sequence_target_is_actual(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	co_outputs_t out;
	cycle(&in, NULL, false);
	/* DISABLE is the default: shutdown */
	cycle(&in, NULL, false);
	assert_int_equal(sent_cw(0), 0x0006);
	co_master_drive_cmd(&R.m, CO_DRIVE_CMD_ENABLE);
	/* the app asks for 0.5 rad everywhere while the drives are not enabled:
	 * in range, but the drives get their actual positions */
	memset(&out, 0, sizeof out);
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		out.q_rad[a] = 0.5;
	static const uint16_t expect_cw[] = {0x0007, 0x000F};
	for (int k = 0; k < 2; k++) {
		assert_int_equal(cycle(&in, &out, false), 0);
		for (int a = 0; a < PRIMO_MAX_AXES; a++) {
			assert_int_equal(sent_cw(a), expect_cw[k]);
			assert_int_equal(sent_target(a), 1000 * (a + 1));
		}
	}
	cycle(&in, NULL, false);
	assert_true(in.all_enabled);
	/* now enabled: a set-point half a cycle's maximum step away is taken */
	const double u = R.cfg.units_per_rad[0];
	hold_outputs(&in, &out);
	out.q_rad[0] += 0.5 * R.cfg.max_abs_velocity_rad_s * 2e-3;
	assert_int_equal(cycle(&in, &out, false), 0);
	assert_int_equal(sent_target(0), (int32_t)(out.q_rad[0] * u + 0.5));
	assert_int_equal(sent_cw(0), 0x000F);
	/* the jump to 0.5 rad is refused, the last valid set-point repeated */
	const int32_t last = sent_target(0);
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		out.q_rad[a] = 0.5;
	assert_int_equal(cycle(&in, &out, false), PRIMO_ERANGE);
	assert_int_equal(sent_target(0), last);
	assert_int_equal(sent_target(1), 2000);
	assert_int_equal(co_master_stats(&R.m)->setpoints_refused, 1);
}

static void test_setpoints_never_bad(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_FD, 1000u);
	boot_ok();
	co_inputs_t in;
	co_outputs_t out;
	cycle(&in, NULL, false);
	enable_all(&in);
	hold_outputs(&in, &out);
	assert_int_equal(cycle(&in, &out, false), 0);
	int32_t last[PRIMO_MAX_AXES];
	for (int a = 0; a < PRIMO_MAX_AXES; a++)
		last[a] = sent_target(a);
	const double nan = 0.0 / 0.0, inf = 1.0 / 0.0;
	struct {
		int axis;
		double q_off, dq;
		int rc;
	} bad[] = {
		{0, nan, 0.0, PRIMO_ENONFINITE},
		{5, inf, 0.0, PRIMO_ENONFINITE},
		{2, 0.0, nan, PRIMO_ENONFINITE},
		{3, 5.0, 0.0, PRIMO_ERANGE},    /* beyond q_max */
		{4, -5.0, 0.0, PRIMO_ERANGE},   /* below q_min */
		{1, 0.02, 0.0, PRIMO_ERANGE},   /* 20 mrad in 1 ms: 20 rad/s > 10 */
		{1, 0.0, 11.0, PRIMO_ERANGE},   /* velocity offset beyond the maximum */
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		hold_outputs(&in, &out);
		out.q_rad[bad[i].axis] += bad[i].q_off;
		out.dq_ff_rad_s[bad[i].axis] = bad[i].dq;
		assert_int_equal(cycle(&in, &out, false), bad[i].rc);
		for (int a = 0; a < PRIMO_MAX_AXES; a++) {
			assert_int_equal(sent_target(a), last[a]);
			const co_frame_t *f = sent_to(0x200u + R.cfg.node[a].id);
			assert_int_equal(f->len, 12);
			assert_int_equal(f->flags, CO_FRAME_FD | CO_FRAME_BRS);
			assert_int_equal(get32(&f->data[6]), 0u);
		}
	}
	assert_int_equal(co_master_stats(&R.m)->setpoints_refused, 7);
	/* a valid one with a velocity offset goes out */
	hold_outputs(&in, &out);
	out.dq_ff_rad_s[1] = 1.0;
	assert_int_equal(cycle(&in, &out, false), 0);
	assert_int_equal((int32_t)get32(&sent_to(0x202u)->data[6]), (int32_t)(R.cfg.units_per_rad[1] + 0.5));
}

static void test_fault_reset(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	cycle(&in, NULL, false);
	enable_all(&in);
	/* drive 4 faults: its EMCY first, then the statusword */
	R.node[3].fault = true;
	co_frame_t emcy = {0x084u, 0u, 8u, {0x11, 0x86, 0x20, 0, 0, 0, 0, 0}};
	co_master_rx(&R.m, &emcy, R.now);
	cycle(&in, NULL, false);
	assert_int_equal(in.drive[3].state, CO_402_FAULT);
	assert_false(in.all_enabled);
	const co_event_t *e = find_ev(CO_EV_DRIVE_FAULT);
	assert_int_equal(e->node, 4);
	assert_int_equal(e->code, 0x8611);
	assert_true(e->fatal);
	/* the fault stays: reported once */
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_DRIVE_FAULT), 1);
	/* ENABLE does not reset a fault */
	assert_int_equal(sent_cw(3), 0x0000);
	co_master_drive_cmd(&R.m, CO_DRIVE_CMD_FAULT_RESET);
	cycle(&in, NULL, false);
	assert_int_equal(sent_cw(3), 0x0000); /* bit 7 low first ... */
	cycle(&in, NULL, false);
	assert_int_equal(sent_cw(3), 0x0080); /* ... then the rising edge */
	/* then shutdown, switch on, enable: the others stay enabled throughout */
	for (int k = 0; k < 6 && !in.all_enabled; k++) {
		cycle(&in, NULL, false);
		assert_int_equal(sent_cw(0), 0x000F);
		if (in.drive[3].state != CO_402_OPERATION_ENABLED)
			assert_int_equal(sent_target(3), 4000);
	}
	assert_true(in.all_enabled);
	/* a second fault is reported again */
	R.node[3].fault = true;
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_DRIVE_FAULT), 2);
}

static void test_quick_stop_and_disable(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	cycle(&in, NULL, false);
	enable_all(&in);
	co_master_drive_cmd(&R.m, CO_DRIVE_CMD_QUICK_STOP);
	cycle(&in, NULL, false);
	assert_int_equal(sent_cw(0), 0x0002);
	/* disabled while quick stop is active: out of it only through switch on
	 * disabled (transition 12: disable voltage), then shutdown (2) */
	co_master_drive_cmd(&R.m, CO_DRIVE_CMD_DISABLE);
	cycle(&in, NULL, false);
	assert_int_equal(in.drive[0].state, CO_402_QUICK_STOP_ACTIVE);
	assert_int_equal(sent_cw(0), 0x0000);
	cycle(&in, NULL, false);
	assert_int_equal(in.drive[0].state, CO_402_SWITCH_ON_DISABLED);
	assert_int_equal(sent_cw(0), 0x0006);
	cycle(&in, NULL, false);
	assert_int_equal(in.drive[0].state, CO_402_READY_TO_SWITCH_ON);
	/* a quick stop held: the fake drive halts and goes on to switch on
	 * disabled by itself (option code 0x605A = 2) */
	enable_all(&in);
	co_master_drive_cmd(&R.m, CO_DRIVE_CMD_QUICK_STOP);
	cycle(&in, NULL, false);
	cycle(&in, NULL, false);
	assert_int_equal(in.drive[0].state, CO_402_QUICK_STOP_ACTIVE);
	cycle(&in, NULL, false);
	assert_int_equal(in.drive[0].state, CO_402_SWITCH_ON_DISABLED);
	assert_int_equal(sent_cw(0), 0x0002);
}

static void test_emcy_decode(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	R.n_ev = 0;
	co_frame_t f = {0x083u, 0u, 8u, {0x05, 0x73, 0x81, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE}};
	co_master_rx(&R.m, &f, 4242u);
	co_frame_t reset = {0x083u, 0u, 8u, {0, 0, 0, 0, 0, 0, 0, 0}};
	co_master_rx(&R.m, &reset, 4243u);
	co_frame_t unknown = {0x0A0u, 0u, 8u, {0x11, 0x86, 0, 0, 0, 0, 0, 0}}; /* node 32: not ours */
	co_master_rx(&R.m, &unknown, 4244u);
	pop_events();
	assert_int_equal(R.n_ev, 2);
	assert_int_equal(R.ev[0].kind, CO_EV_EMCY);
	assert_int_equal(R.ev[0].node, 3);
	assert_int_equal(R.ev[0].code, 0x7305);
	assert_int_equal(R.ev[0].detail, 0xCCBBAA81u);
	assert_int_equal(R.ev[0].time_us, 4242u);
	assert_true(R.ev[0].fatal);
	assert_int_equal(R.ev[1].code, 0x0000);
	assert_false(R.ev[1].fatal);
	assert_int_equal(co_master_stats(&R.m)->emcy, 2);
	assert_string_equal(co_emcy_text(0x7305), "incremental encoder 1 fault");
	assert_string_equal(co_emcy_text(0x8611), "following error");
	assert_string_equal(co_emcy_text(0x8130), "life guard or heartbeat error");
	assert_string_equal(co_emcy_text(0x8250), "RPDO timeout");
	assert_string_equal(co_emcy_text(0x8210), "PDO not processed: length error");
	assert_string_equal(co_emcy_text(0x0000), "error reset or no error");
	assert_string_equal(co_emcy_text(0x2345), "current");      /* class */
	assert_string_equal(co_emcy_text(0x4321), "temperature");  /* class */
	assert_string_equal(co_emcy_text(0x0123), "unknown error code");
	assert_string_equal(co_event_kind_name(CO_EV_EMCY), "emergency");
	assert_string_equal(co_phase_name(CO_PHASE_CONFIGURE), "configure");
}

static void test_heartbeat_loss(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	R.n_ev = 0;
	co_inputs_t in;
	/* heartbeats every 50 cycles (100 ms); node 5 stops after the first */
	for (int k = 0; k < 400; k++) {
		if (k == 1)
			R.node[4].no_heartbeat = true;
		cycle(&in, NULL, k % 50 == 0);
	}
	assert_int_equal(count_ev(CO_EV_HEARTBEAT_LOST), 1);
	const co_event_t *e = find_ev(CO_EV_HEARTBEAT_LOST);
	assert_int_equal(e->node, 5);
	assert_true(e->fatal);
	/* back: cleared, a second loss is reported again */
	R.node[4].no_heartbeat = false;
	cycle(&in, NULL, true);
	R.node[4].no_heartbeat = true;
	for (int k = 0; k < 200; k++)
		cycle(&in, NULL, k % 50 == 49);
	assert_int_equal(count_ev(CO_EV_HEARTBEAT_LOST), 2);
	/* a boot-up in operation: the node reset */
	co_frame_t boot_up = {0x702u, 0u, 1u, {0}};
	co_master_rx(&R.m, &boot_up, R.now);
	co_frame_t preop = {0x703u, 0u, 1u, {0x7F}};
	co_master_rx(&R.m, &preop, R.now);
	co_master_rx(&R.m, &preop, R.now); /* the same state again: once */
	pop_events();
	assert_int_equal(count_ev(CO_EV_NODE_STATE), 2);
}

static void test_tpdo_missing(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.max_missed_tpdo = 3u;
	boot_ok();
	R.n_ev = 0;
	co_inputs_t in;
	cycle(&in, NULL, false);
	/* once: counted, no event; the values stay, not fresh */
	R.node[1].silent_tpdo[1] = true;
	R.node[1].vel = 777;
	cycle(&in, NULL, false);
	assert_int_equal(in.wc, 15);
	assert_false(in.drive[1].fresh);
	assert_true(in.drive[0].fresh);
	assert_double_equal(in.drive[1].dq_rad_s, 0.0, 0.0);
	assert_int_equal(co_master_stats(&R.m)->tpdo_missing, 1);
	R.node[1].silent_tpdo[1] = false;
	cycle(&in, NULL, false);
	assert_true(in.drive[1].fresh);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 0);
	/* three in a row: the fault event, once, at the third */
	R.node[6].silent_tpdo[2] = true; /* F/T TPDO3 0x390 */
	cycle(&in, NULL, false);
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 0);
	assert_false(in.ft_fresh);
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
	const co_event_t *e = find_ev(CO_EV_TPDO_MISSING);
	assert_int_equal(e->node, 16);
	assert_int_equal(e->code, 0x390);
	assert_true(e->fatal);
	for (int k = 0; k < 5; k++)
		cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
	assert_int_equal(co_master_stats(&R.m)->tpdo_missing, 9);
}

/* a sensor that is not required (an MP net's): its silence is reported,
 * not fatal, and once declared silent its TPDO is not waited for */
static bool cycle_complete_after_bus(co_inputs_t *in)
{
	assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
	fake_bus();
	fake_io_tick();
	deliver();
	const bool complete = co_master_cycle_complete(&R.m);
	assert_int_equal(co_master_cycle_end(&R.m, R.now, in), 0);
	(void)co_master_cycle_outputs(&R.m, NULL, &R.tx);
	R.n_sent = 0;
	fake_bus();
	deliver();
	pop_events();
	R.now += R.cfg.cycle_us;
	return complete;
}

static void test_sensor_not_required_silent(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.max_missed_tpdo = 3u;
	R.cfg.node[6].required = false; /* the F/T sensor, node 16 */
	boot_ok();
	R.n_ev = 0;
	co_inputs_t in;
	assert_true(cycle_complete_after_bus(&in));
	R.node[6].silent_tpdo[2] = true;
	assert_false(cycle_complete_after_bus(&in)); /* waited for: missed 1 */
	assert_false(cycle_complete_after_bus(&in));
	assert_false(cycle_complete_after_bus(&in)); /* the third: the event */
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
	const co_event_t *e = find_ev(CO_EV_TPDO_MISSING);
	assert_int_equal(e->node, 16);
	assert_false(e->fatal);
	assert_false(in.ft_fresh);
	assert_true(cycle_complete_after_bus(&in)); /* silent: not waited for */
	assert_true(cycle_complete_after_bus(&in));
	/* back: fresh again, and waited for again */
	R.node[6].silent_tpdo[2] = false;
	assert_true(cycle_complete_after_bus(&in));
	assert_true(in.ft_fresh);
	assert_true(cycle_complete_after_bus(&in));
	/* a drive is always required, whatever its flag says */
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.max_missed_tpdo = 3u;
	R.cfg.node[0].required = false;
	boot_ok();
	R.n_ev = 0;
	R.node[0].silent_tpdo[1] = true;
	for (int k = 0; k < 3; k++)
		assert_false(cycle_complete_after_bus(&in));
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
	assert_true(find_ev(CO_EV_TPDO_MISSING)->fatal);
	assert_false(cycle_complete_after_bus(&in)); /* still waited for */
}

static void test_following_error(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_FD, 1000u);
	boot_ok();
	co_inputs_t in;
	cycle(&in, NULL, false);
	enable_all(&in);
	R.node[5].follow_err = true;
	cycle(&in, NULL, false);
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_FOLLOWING_ERROR), 1);
	const co_event_t *e = find_ev(CO_EV_FOLLOWING_ERROR);
	assert_int_equal(e->node, 6);
	assert_true(e->fatal);
	assert_int_equal(e->detail & 0x2000u, 0x2000u);
}

static void test_bus_off_and_errors(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	R.n_ev = 0;
	co_frame_t passive = {CO_ERR_CRTL, CO_FRAME_ERR, 8u, {0, 0x20, 0, 0, 0, 0, 0, 0}};
	co_master_rx(&R.m, &passive, 10u);
	co_frame_t off = {CO_ERR_BUSOFF, CO_FRAME_ERR, 8u, {0}};
	co_master_rx(&R.m, &off, 11u);
	co_master_rx(&R.m, &off, 12u); /* still bus-off: once */
	co_frame_t restarted = {CO_ERR_RESTARTED, CO_FRAME_ERR, 8u, {0}};
	co_master_rx(&R.m, &restarted, 13u);
	co_master_rx(&R.m, &off, 13u); /* bus-off again after the restart */
	co_master_bus_state(&R.m, 0, 13u);
	co_master_bus_state(&R.m, 3, 14u); /* the board's status says it again */
	pop_events();
	assert_int_equal(R.n_ev, 4);
	assert_int_equal(R.ev[0].kind, CO_EV_BUS_ERROR);
	assert_false(R.ev[0].fatal);
	assert_int_equal(R.ev[0].detail, 2);
	assert_int_equal(R.ev[1].kind, CO_EV_BUS_OFF);
	assert_true(R.ev[1].fatal);
	assert_int_equal(R.ev[1].node, 0);
	assert_int_equal(R.ev[1].time_us, 11u);
	assert_int_equal(R.ev[2].kind, CO_EV_BUS_OFF);
	assert_int_equal(R.ev[2].time_us, 13u);
	assert_int_equal(R.ev[3].kind, CO_EV_BUS_OFF);
	assert_int_equal(R.ev[3].time_us, 14u);
	assert_int_equal(co_master_stats(&R.m)->bus_errors, 5);
}

static void test_absurd_inputs(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	cycle(&in, NULL, false);
	R.n_ev = 0;
	/* a velocity beyond the configured maximum (10 rad/s) */
	R.node[0].vel = (int32_t)(11.0 * R.cfg.units_per_rad[0]);
	cycle(&in, NULL, false);
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 1);
	assert_int_equal(R.ev[0].node, 1);
	assert_int_equal(R.ev[0].code, 0x281);
	assert_true(R.ev[0].fatal);
	R.node[0].vel = 0;
	/* a position jump of 1 rad in one cycle */
	R.node[2].pos += (int32_t)R.cfg.units_per_rad[2];
	cycle(&in, NULL, false);
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 2);
	assert_int_equal(R.ev[1].node, 3);
	assert_int_equal(R.ev[1].code, 0x183);
	/* a TPDO too short: ignored, reported, counted as missing */
	co_master_cycle_begin(&R.m, R.now, &R.tx);
	co_txq_clear(&R.tx);
	co_frame_t shortf = {0x185u, 0u, 3u, {0x37, 0x12, 0}};
	co_master_rx(&R.m, &shortf, R.now);
	co_master_cycle_end(&R.m, R.now, &in);
	pop_events();
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 3);
	assert_int_equal(R.ev[2].code, 0x185);
	assert_int_equal(in.wc, 0);
	/* a negative distance */
	co_master_cycle_outputs(&R.m, NULL, &R.tx);
	co_txq_clear(&R.tx);
	co_master_cycle_begin(&R.m, R.now, &R.tx);
	co_txq_clear(&R.tx);
	co_frame_t dist = {0x191u, 0u, 5u, {0xFF, 0xFF, 0xFF, 0xFF, 0}};
	co_master_rx(&R.m, &dist, R.now);
	co_master_cycle_end(&R.m, R.now, &in);
	pop_events();
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 4);
	assert_int_equal(R.ev[3].node, 17);
}

static void test_garbage_frames_ignored(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	cycle(&in, NULL, false);
	R.n_ev = 0;
	const uint32_t before = co_master_stats(&R.m)->frames_ignored;
	co_frame_t g[] = {
		{0x181u, CO_FRAME_RTR, 0u, {0}},
		{0x1ABCDEu, CO_FRAME_EFF, 8u, {0}},
		{0x581u, 0u, 3u, {0x60, 0, 0}},      /* SDO of the wrong length, none pending */
		{0x701u, 0u, 2u, {5, 5}},            /* heartbeat of the wrong length */
		{0x7FFu, 0u, 1u, {5}},               /* a node we do not manage */
		{0x123u, 0u, 8u, {0}},
		{0x081u, 0u, 1u, {0}},               /* EMCY too short */
	};
	for (size_t i = 0; i < sizeof g / sizeof g[0]; i++)
		co_master_rx(&R.m, &g[i], R.now);
	pop_events();
	assert_int_equal(R.n_ev, 0);
	assert_int_equal(co_master_stats(&R.m)->frames_ignored - before, sizeof g / sizeof g[0]);
	cycle(&in, NULL, false);
	assert_int_equal(in.wc, 16);
}

static void test_event_queue_overflow(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_frame_t f = {0x081u, 0u, 8u, {0x00, 0x10, 0x01, 0, 0, 0, 0, 0}};
	for (int k = 0; k < CO_EVQ_LEN + 5; k++)
		co_master_rx(&R.m, &f, (uint64_t)k);
	assert_int_equal(co_master_stats(&R.m)->events_dropped, 5);
	co_event_t e;
	assert_int_equal(co_master_event_pop(&R.m, &e), 0);
	assert_int_equal(e.time_us, 0u); /* the oldest kept */
	int n = 1;
	while (co_master_event_pop(&R.m, &e) == 0)
		n++;
	assert_int_equal(n, CO_EVQ_LEN);
	assert_int_equal(co_master_event_pop(&R.m, &e), PRIMO_EAGAIN);
}

static void test_master_heartbeat(void **state)
{
	(void)state;
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	int hb = 0;
	/* 100 cycles of 2 ms: the master's heartbeat (100 ms) twice, with the SYNC */
	for (int k = 0; k < 100; k++) {
		R.n_sent = 0;
		assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
		for (uint16_t i = 0; i < R.tx.n; i++)
			if (R.tx.f[i].id == 0x77Fu) {
				hb++;
				assert_int_equal(R.tx.f[i].len, 1);
				assert_int_equal(R.tx.f[i].data[0], 0x05);
			}
		fake_bus();
		deliver();
		co_master_cycle_end(&R.m, R.now, &in);
		co_master_cycle_outputs(&R.m, NULL, &R.tx);
		fake_bus();
		deliver();
		R.now += 2000u;
	}
	assert_int_equal(hb, 2);
}

static void test_init_rejects_bad_config(void **state)
{
	(void)state;
	co_master_cfg_t c;
	co_master_t m;
	co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 1000u);
	assert_int_equal(co_master_init(&m, &c), 0);
	assert_int_equal(co_master_init(&m, NULL), PRIMO_EINVAL);
#define BAD(stmt)                                                      \
	do {                                                           \
		co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 1000u);  \
		stmt;                                                  \
		assert_int_equal(co_master_init(&m, &c), PRIMO_EINVAL); \
	} while (0)
	BAD(c.cycle_us = 1234u);          /* not value x 10^index with value <= 255 */
	BAD(c.cycle_us = 50u);
	BAD(c.q_min_rad[2] = 0.0 / 0.0);
	BAD(c.q_max_rad[2] = c.q_min_rad[2]);
	BAD(c.units_per_rad[0] = 0.0);
	BAD(c.units_per_rad[0] = 1e12);   /* the limits overflow 32 bits */
	BAD(c.node[3].id = 2u);           /* duplicate */
	BAD(c.node[3].id = 0u);
	BAD(c.node[3].id = 0x7Fu);        /* the master's own */
	BAD(c.node[3].axis = 2u);         /* axis twice, axis 3 missing */
	BAD(c.n_nodes = 0u);
	BAD(c.n_nodes = CO_MAX_NODES + 1u);
	BAD(c.profile = (enum co_profile)7);
	BAD(c.max_abs_velocity_rad_s = 0.0);
	BAD(c.following_window_rad = -1.0);
	BAD(c.abort_connection = 4);
	BAD(c.node[7].kind = CO_NODE_FT); /* two F/T sensors */
#undef BAD
	/* 0x60C2 of some cycles */
	co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 250u);
	assert_int_equal(co_master_init(&m, &c), 0);
	co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 100000u);
	assert_int_equal(co_master_init(&m, &c), 0);
}

static void test_402_decode(void **state)
{
	(void)state;
	/* the statuswords of primo-plant's drive (plant/drive/README.md) */
	assert_int_equal(co_402_decode(0x0250), CO_402_SWITCH_ON_DISABLED);
	assert_int_equal(co_402_decode(0x0231), CO_402_READY_TO_SWITCH_ON);
	assert_int_equal(co_402_decode(0x0233), CO_402_SWITCHED_ON);
	assert_int_equal(co_402_decode(0x1237), CO_402_OPERATION_ENABLED);
	assert_int_equal(co_402_decode(0x3237), CO_402_OPERATION_ENABLED); /* + following error */
	assert_int_equal(co_402_decode(0x0217), CO_402_QUICK_STOP_ACTIVE);
	assert_int_equal(co_402_decode(0x021F), CO_402_FAULT_REACTION_ACTIVE);
	assert_int_equal(co_402_decode(0x0218), CO_402_FAULT);
	assert_int_equal(co_402_decode(0x0000), CO_402_NOT_READY);
	assert_int_equal(co_402_decode(0x0001), CO_402_UNKNOWN);
	assert_string_equal(co_402_state_name(CO_402_OPERATION_ENABLED), "operation enabled");
	assert_string_equal(co_402_state_name((enum co_402_state)99), "unknown");
}


/* ---- the cell's I/O node 18 and conveyor encoder 19 ---- */

#define IO 8  /* their fakes (and cfg.node[] indices) */
#define ENC 9

static void cell_boot(enum co_profile p, uint32_t cycle_us)
{
	rig_setup_cell(p, cycle_us);
	boot_ok();
	assert_int_equal(count_ev(CO_EV_BOOT_DONE), 1);
	assert_int_equal(R.n_ev, 1);
	R.n_ev = 0;
}

/* one cycle with the nodes' heartbeats every 100 ms */
static int cycle_hb(co_inputs_t *in, const co_outputs_t *out)
{
	return cycle(in, out, R.now % 100000u < R.cfg.cycle_us);
}

/* the SDO downloads the master sent to node id, in order */
static int sdo_writes(uint8_t id, uint16_t *idx, uint8_t *sub, uint32_t *val, int max)
{
	int n = 0;
	for (int k = 0; k < R.n_sent && n < max; k++) {
		const co_frame_t *f = &R.sent[k];
		if (f->id != 0x600u + id || (f->data[0] >> 5) != 1u)
			continue;
		idx[n] = (uint16_t)(f->data[1] | (f->data[2] << 8));
		sub[n] = f->data[3];
		val[n] = get32(&f->data[4]);
		n++;
	}
	return n;
}

static int find_write(const uint16_t *idx, const uint8_t *sub, int n, uint16_t i, uint8_t s)
{
	for (int k = 0; k < n; k++)
		if (idx[k] == i && sub[k] == s)
			return k;
	return -1;
}

static void test_cell_boot(void **state)
{
	(void)state;
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	assert_int_equal(R.cfg.node[IO].id, 18);
	assert_int_equal(R.cfg.node[IO].kind, CO_NODE_IO);
	assert_int_equal(R.cfg.node[IO].device_type, 0x00030191u);
	assert_int_equal(R.cfg.node[IO].product_code, 0x0401u);
	assert_false(R.cfg.node[IO].required);
	assert_int_equal(R.cfg.node[ENC].id, 19);
	assert_int_equal(R.cfg.node[ENC].kind, CO_NODE_ENC);
	assert_int_equal(R.cfg.node[ENC].device_type, 0x00050196u);
	assert_int_equal(R.cfg.node[ENC].product_code, 0x0406u);
	assert_int_equal(R.cfg.node[ENC].vendor_id, 0xA5u);
	boot_ok();
	assert_int_equal(R.n_ev, 1);
	fake_node_t *io = &R.node[IO], *enc = &R.node[ENC];
	/* the I/O node: heartbeats, error mode / value, RPDO1 and TPDO1 (the fake had none) */
	assert_int_equal(obj_get(io, 0x1017u, 0u), 100u);
	assert_int_equal(obj_get(io, 0x1016u, 1u), 0x007F012Cu);
	assert_int_equal(obj_get(io, 0x6206u, 1u), 0xFFu);
	assert_int_equal(obj_get(io, 0x6207u, 1u), 0x00u);
	assert_int_equal(obj_get(io, 0x1400u, 1u), 0x212u);
	assert_int_equal(obj_get(io, 0x1400u, 2u), 255u);
	assert_int_equal(obj_get(io, 0x1600u, 0u), 1u);
	assert_int_equal(obj_get(io, 0x1600u, 1u), 0x62000108u);
	assert_int_equal(obj_get(io, 0x1800u, 1u), 0x192u);
	assert_int_equal(obj_get(io, 0x1800u, 2u), 255u);
	assert_int_equal(obj_get(io, 0x1800u, 3u), 10u);
	assert_int_equal(obj_get(io, 0x1800u, 5u), 100u);
	assert_int_equal(obj_get(io, 0x1A00u, 0u), 1u);
	assert_int_equal(obj_get(io, 0x1A00u, 1u), 0x60000108u);
	assert_string_equal(R.m.node[IO].name, "primo-io");
	/* the error outputs come before the PDOs; the timers while TPDO1 is not valid */
	uint16_t idx[64];
	uint8_t sub[64];
	uint32_t val[64];
	int n = sdo_writes(18u, idx, sub, val, 64);
	const int em = find_write(idx, sub, n, 0x6206u, 1u), ev = find_write(idx, sub, n, 0x6207u, 1u);
	const int rp = find_write(idx, sub, n, 0x1400u, 1u);
	assert_true(em >= 0 && ev == em + 1 && rp > ev);
	int first = -1, last = -1;
	for (int k = 0; k < n; k++)
		if (idx[k] == 0x1800u && sub[k] == 1u) {
			if (first < 0)
				first = k;
			last = k;
		}
	assert_true(first >= 0 && last > first);
	assert_int_equal(val[first], 0x80000192u);
	assert_int_equal(val[last], 0x192u);
	const int inh = find_write(idx, sub, n, 0x1800u, 3u), tmr = find_write(idx, sub, n, 0x1800u, 5u);
	assert_true(inh > first && inh < last && tmr > first && tmr < last);
	/* the encoder: its measuring step read (not written), TPDO1 every 10th SYNC */
	assert_int_equal(obj_get(enc, 0x1017u, 0u), 100u);
	assert_int_equal(obj_get(enc, 0x1800u, 1u), 0x193u);
	assert_int_equal(obj_get(enc, 0x1800u, 2u), 10u);
	assert_int_equal(obj_get(enc, 0x1A00u, 0u), 2u);
	assert_int_equal(obj_get(enc, 0x1A00u, 1u), 0x60040020u);
	assert_int_equal(obj_get(enc, 0x1A00u, 2u), 0x60300110u);
	n = sdo_writes(19u, idx, sub, val, 64);
	assert_int_equal(find_write(idx, sub, n, 0x6005u, 0u), -1);
	assert_int_equal(find_write(idx, sub, n, 0x1400u, 1u), -1); /* no RPDO */
	assert_int_equal(find_write(idx, sub, n, 0x6206u, 1u), -1);
	bool read_step = false;
	for (int k = 0; k < R.n_sent; k++)
		read_step = read_step || (R.sent[k].id == 0x613u && R.sent[k].data[0] == 0x40u &&
					  R.sent[k].data[1] == 0x05u && R.sent[k].data[2] == 0x60u);
	assert_true(read_step);
	/* the drives and sensors were configured as without the cell nodes */
	assert_int_equal(obj_get(&R.node[0], 0x6060u, 0u), 8u);
	assert_int_equal(obj_get(&R.node[7], 0x1A00u, 1u), 0x21000020u);
	/* the I/O TPDO sent on entering OPERATIONAL (before the master's first
	 * poll in OPERATIONAL) was taken: the inputs are valid at the first cycle */
	co_inputs_t in;
	cycle(&in, NULL, false);
	assert_true(in.din_valid);
	assert_int_equal(in.din, 0);
	assert_int_equal(co_master_stats(&R.m)->io_tpdos, 1);
	/* the working counter counts the cyclic TPDOs only */
	assert_int_equal(in.wc, 16);
	assert_int_equal(in.wc_expected, 16);
	assert_false(in.enc_valid);
	assert_int_equal(in.enc_age_cycles, UINT32_MAX);
}

static void test_cell_boot_verified_not_rewritten(void **state)
{
	(void)state;
	rig_setup_cell(CO_PROFILE_FD, 1000u);
	fake_node_t *io = &R.node[IO], *enc = &R.node[ENC];
	/* both already carry the contract's PDOs: read, not written */
	obj_set(io, 0x1400u, 1u, 0x212u);
	obj_set(io, 0x1400u, 2u, 255u);
	obj_set(io, 0x1600u, 0u, 1u);
	obj_set(io, 0x1600u, 1u, 0x62000108u);
	obj_set(io, 0x1800u, 1u, 0x40000192u);
	obj_set(io, 0x1800u, 2u, 255u);
	obj_set(io, 0x1800u, 3u, 10u);
	obj_set(io, 0x1800u, 5u, 100u);
	obj_set(io, 0x1A00u, 0u, 1u);
	obj_set(io, 0x1A00u, 1u, 0x60000108u);
	obj_set(enc, 0x1800u, 1u, 0x193u);
	obj_set(enc, 0x1800u, 2u, 10u);
	obj_set(enc, 0x1A00u, 0u, 2u);
	obj_set(enc, 0x1A00u, 1u, 0x60040020u);
	obj_set(enc, 0x1A00u, 2u, 0x60300110u);
	boot_ok();
	uint16_t idx[64];
	uint8_t sub[64];
	uint32_t val[64];
	for (uint8_t id = 18u; id <= 19u; id++) {
		const int n = sdo_writes(id, idx, sub, val, 64);
		for (int k = 0; k < n; k++)
			assert_true(idx[k] != 0x1400u && idx[k] != 0x1600u && idx[k] != 0x1800u && idx[k] != 0x1A00u);
	}
	/* the error outputs are written every boot */
	assert_int_equal(obj_get(io, 0x6206u, 1u), 0xFFu);
	assert_int_equal(obj_get(io, 0x6207u, 1u), 0x00u);

	/* only the I/O TPDO's event timer differs (0: no timer): TPDO1 is rewritten, RPDO1 not */
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	io = &R.node[IO];
	obj_set(io, 0x1400u, 1u, 0x212u);
	obj_set(io, 0x1400u, 2u, 255u);
	obj_set(io, 0x1600u, 0u, 1u);
	obj_set(io, 0x1600u, 1u, 0x62000108u);
	obj_set(io, 0x1800u, 1u, 0x192u);
	obj_set(io, 0x1800u, 2u, 255u);
	obj_set(io, 0x1800u, 3u, 10u);
	obj_set(io, 0x1800u, 5u, 0u);
	obj_set(io, 0x1A00u, 0u, 1u);
	obj_set(io, 0x1A00u, 1u, 0x60000108u);
	/* and the encoder's type is 1 (every SYNC): rewritten to 10 */
	obj_set(&R.node[ENC], 0x1800u, 2u, 1u);
	boot_ok();
	const int n = sdo_writes(18u, idx, sub, val, 64);
	assert_int_equal(find_write(idx, sub, n, 0x1400u, 1u), -1);
	assert_true(find_write(idx, sub, n, 0x1800u, 5u) >= 0);
	assert_int_equal(obj_get(io, 0x1800u, 5u), 100u);
	assert_int_equal(obj_get(io, 0x1800u, 1u), 0x192u);
	assert_int_equal(obj_get(&R.node[ENC], 0x1800u, 2u), 10u);
}

static void test_cell_boot_identity_mismatch(void **state)
{
	(void)state;
	static const struct {
		int node;
		uint16_t idx;
		uint8_t sub;
		uint32_t val;
		uint8_t id;
	} bad[] = {
		{IO, 0x1000u, 0u, 0x00020191u, 18u},  /* CiA 401 with outputs only */
		{IO, 0x1018u, 2u, 0x0406u, 18u},      /* the encoder's product at the I/O node's ID */
		{ENC, 0x1000u, 0u, 0x00010196u, 19u}, /* a rotary encoder */
		{ENC, 0x1018u, 1u, 0x000000A6u, 19u},
		{ENC, 0x6005u, 0u, 10000u, 19u},      /* steps of 10 um: every position would be wrong */
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
		obj_set(&R.node[bad[i].node], bad[i].idx, bad[i].sub, bad[i].val);
		assert_int_equal(rig_init(), 0);
		assert_int_equal(boot(3000), CO_PHASE_FAILED);
		assert_int_equal(count_ev(CO_EV_IDENTITY), 1);
		const co_event_t *e = find_ev(CO_EV_IDENTITY);
		assert_int_equal(e->node, bad[i].id);
		assert_int_equal(e->code, bad[i].idx);
		assert_int_equal(e->sub, bad[i].sub);
		assert_int_equal(e->detail, bad[i].val);
		assert_true(e->fatal);
		assert_int_equal(count_ev(CO_EV_BOOT_DONE), 0);
	}
	/* an encoder without 0x6005: the abort is named */
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	R.node[ENC].abort_idx = 0x6005u;
	R.node[ENC].abort_sub = 0u;
	R.node[ENC].abort_code = 0x06020000u;
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	const co_event_t *e = find_ev(CO_EV_SDO_ABORT);
	assert_int_equal(e->node, 19);
	assert_int_equal(e->code, 0x6005);
}

static void test_cell_boot_node_missing(void **state)
{
	(void)state;
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	R.node[IO].absent = true;
	R.cfg.boot_timeout_us = 500000u;
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(1000), CO_PHASE_FAILED);
	assert_int_equal(count_ev(CO_EV_BOOT_TIMEOUT), 1);
	const co_event_t *e = find_ev(CO_EV_BOOT_TIMEOUT);
	assert_int_equal(e->node, 18);
	assert_true(e->fatal);
	assert_int_equal(e->detail, 500000u);
	/* both missing: both named, in cfg order */
	rig_setup_cell(CO_PROFILE_FD, 1000u);
	R.node[IO].absent = true;
	R.node[ENC].absent = true;
	assert_int_equal(rig_init(), 0);
	assert_int_equal(boot(3000), CO_PHASE_FAILED);
	assert_int_equal(count_ev(CO_EV_BOOT_TIMEOUT), 2);
	assert_int_equal(R.ev[0].node, 18);
	assert_int_equal(R.ev[1].node, 19);
}

static void test_cell_din_decode_and_validity(void **state)
{
	(void)state;
	cell_boot(CO_PROFILE_CLASSIC, 2000u);
	fake_node_t *io = &R.node[IO];
	co_inputs_t in;
	cycle_hb(&in, NULL);
	assert_true(in.din_valid);
	/* a change is sent at once and decoded at that cycle's end */
	io->din = 0x05u; /* gripper closed, conveyor light barrier */
	cycle_hb(&in, NULL);
	assert_int_equal(in.din, 0x05);
	assert_true(in.din_valid);
	io->din = 0xA2u;
	cycle_hb(&in, NULL);
	assert_int_equal(in.din, 0xA2);
	/* without changes, the event timer keeps it valid */
	for (int k = 0; k < 500; k++) {
		cycle_hb(&in, NULL);
		assert_true(in.din_valid);
		assert_int_equal(in.din, 0xA2);
	}
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 0);
	const uint32_t n_io = co_master_stats(&R.m)->io_tpdos;
	assert_true(n_io >= 2u + 500u * 2u / 100u && n_io <= 4u + 500u * 2u / 100u);
	/* silent: valid until 3 x 100 ms after its last TPDO, then a non-fatal event, once */
	io->io_silent = true;
	const uint64_t t_last = io->io_last_tx;
	uint64_t t_invalid = 0;
	for (int k = 0; k < 400; k++) {
		const uint64_t t = R.now;
		cycle_hb(&in, NULL);
		if (!in.din_valid && t_invalid == 0u)
			t_invalid = t;
		if (t_invalid == 0u)
			assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 0);
	}
	assert_true(t_invalid >= t_last + 300000u && t_invalid < t_last + 300000u + 2000u);
	assert_int_equal(in.din, 0xA2); /* the last value stays, not valid */
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
	const co_event_t *e = find_ev(CO_EV_TPDO_MISSING);
	assert_int_equal(e->node, 18);
	assert_int_equal(e->code, 0x192);
	assert_false(e->fatal);
	assert_int_equal(e->detail, 300u);
	assert_int_equal(e->time_us, t_invalid);
	/* the other nodes are not concerned */
	assert_int_equal(count_ev(CO_EV_HEARTBEAT_LOST), 0);
	/* back: valid at its first TPDO; a second silence is reported again */
	io->io_silent = false;
	cycle_hb(&in, NULL);
	assert_true(in.din_valid);
	io->io_silent = true;
	for (int k = 0; k < 200; k++)
		cycle_hb(&in, NULL);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 2);
	assert_false(R.ev[R.n_ev - 1].fatal);
	io->io_silent = false;
	cycle_hb(&in, NULL);
	assert_true(in.din_valid);
	/* a TPDO between two cycles (event-driven) is taken, not counted late */
	const uint32_t late = co_master_stats(&R.m)->tpdo_late;
	co_frame_t between = {0x192u, 0u, 1u, {0x11}};
	co_master_rx(&R.m, &between, R.now - 1000u);
	cycle_hb(&in, NULL);
	assert_int_equal(in.din, 0x11);
	assert_int_equal(co_master_stats(&R.m)->tpdo_late, late);
	/* not OPERATIONAL (its heartbeat says pre-operational): not valid, reported, not fatal */
	R.n_ev = 0;
	io->nmt = 0x7Fu;
	for (int k = 0; k < 60; k++)
		cycle_hb(&in, NULL);
	assert_false(in.din_valid);
	assert_int_equal(count_ev(CO_EV_NODE_STATE), 1);
	assert_int_equal(find_ev(CO_EV_NODE_STATE)->node, 18);
	assert_false(find_ev(CO_EV_NODE_STATE)->fatal);
	io->nmt = 0x05u;
	for (int k = 0; k < 60; k++)
		cycle_hb(&in, NULL);
	assert_true(in.din_valid);
	/* its heartbeat lost: not valid, reported, not fatal */
	R.n_ev = 0;
	io->no_heartbeat = true;
	for (int k = 0; k < 250; k++)
		cycle_hb(&in, NULL);
	assert_false(in.din_valid);
	assert_int_equal(count_ev(CO_EV_HEARTBEAT_LOST), 1);
	assert_int_equal(find_ev(CO_EV_HEARTBEAT_LOST)->node, 18);
	assert_false(find_ev(CO_EV_HEARTBEAT_LOST)->fatal);
	/* an EMCY of the node: reported, not fatal */
	co_frame_t emcy = {0x092u, 0u, 8u, {0x00, 0x50, 0x01, 0, 0, 0, 0, 0}};
	co_master_rx(&R.m, &emcy, R.now);
	pop_events();
	assert_false(find_ev(CO_EV_EMCY)->fatal);

	/* required: the same conditions are fatal */
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.node[IO].required = true;
	boot_ok();
	R.n_ev = 0;
	R.node[IO].io_silent = true;
	for (int k = 0; k < 200; k++)
		cycle_hb(&in, NULL);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
	assert_true(find_ev(CO_EV_TPDO_MISSING)->fatal);
	co_master_rx(&R.m, &emcy, R.now);
	pop_events();
	assert_true(find_ev(CO_EV_EMCY)->fatal);
}

static int io_rpdos_sent(uint8_t *val)
{
	int n = 0;
	for (int k = 0; k < R.n_sent; k++)
		if (R.sent[k].id == 0x212u) {
			assert_int_equal(R.sent[k].len, 1);
			assert_int_equal(R.sent[k].flags, 0);
			assert_int_equal(k, R.n_sent - 1); /* after the drives' RPDOs */
			*val = R.sent[k].data[0];
			n++;
		}
	return n;
}

static void test_cell_rpdo_on_change_and_refresh(void **state)
{
	(void)state;
	for (int pr = 0; pr < 2; pr++) {
		const bool fd = pr == 1;
		const uint32_t cyc = fd ? 1000u : 2000u;
		cell_boot(fd ? CO_PROFILE_FD : CO_PROFILE_CLASSIC, cyc);
		fake_node_t *io = &R.node[IO];
		co_inputs_t in;
		co_outputs_t out;
		uint8_t v = 0xEEu;
		/* the first call sends the value before any (0) */
		cycle_hb(&in, NULL);
		assert_int_equal(io_rpdos_sent(&v), 1);
		assert_int_equal(v, 0);
		assert_int_equal(io->n_rpdo, 1);
		/* unchanged: again only after 100 ms */
		const int per = (int)(100000u / cyc);
		hold_outputs(&in, &out);
		for (int k = 1; k < 3 * per; k++) {
			hold_outputs(&in, &out);
			cycle_hb(&in, &out);
			assert_int_equal(io_rpdos_sent(&v), k % per == 0 ? 1 : 0);
		}
		assert_int_equal(io->n_rpdo, 3);
		assert_int_equal(io->rpdo_at[1] - io->rpdo_at[0], 100000u);
		assert_int_equal(io->rpdo_at[2] - io->rpdo_at[1], 100000u);
		/* a change: at once, and the refresh counts from it */
		hold_outputs(&in, &out);
		out.dout = 0x03u; /* close the gripper, run the conveyor */
		cycle_hb(&in, &out);
		assert_int_equal(io_rpdos_sent(&v), 1);
		assert_int_equal(v, 0x03);
		assert_int_equal(io->dout, 0x03);
		const uint64_t t_change = io->rpdo_at[io->n_rpdo - 1];
		for (int k = 1; k < per; k++) {
			hold_outputs(&in, &out);
			out.dout = 0x03u;
			cycle_hb(&in, &out);
			assert_int_equal(io_rpdos_sent(&v), 0);
		}
		hold_outputs(&in, &out);
		out.dout = 0x03u;
		cycle_hb(&in, &out);
		assert_int_equal(io_rpdos_sent(&v), 1);
		assert_int_equal(io->rpdo_at[io->n_rpdo - 1] - t_change, 100000u);
		/* changes in consecutive cycles (from 3): each one sent */
		for (uint8_t d = 0; d < 4u; d++) {
			hold_outputs(&in, &out);
			out.dout = d;
			cycle_hb(&in, &out);
			assert_int_equal(io_rpdos_sent(&v), 1);
			assert_int_equal(io->dout, d);
		}
		/* a refused set (NaN) and a hold (NULL) keep the last value */
		hold_outputs(&in, &out);
		out.q_rad[2] = 0.0 / 0.0;
		out.dout = 0x00u;
		assert_int_equal(cycle_hb(&in, &out), PRIMO_ENONFINITE);
		assert_int_equal(io_rpdos_sent(&v), 0);
		cycle_hb(&in, NULL);
		assert_int_equal(io_rpdos_sent(&v), 0);
		assert_int_equal(io->dout, 0x03);
		assert_int_equal(co_master_stats(&R.m)->io_rpdos, (uint32_t)io->n_rpdo);
	}
	/* a tx queue too small for it: ENOSPC, and it goes out at the next call */
	cell_boot(CO_PROFILE_CLASSIC, 2000u);
	co_inputs_t in;
	co_outputs_t out;
	cycle_hb(&in, NULL);
	assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
	fake_bus();
	deliver();
	assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), 0);
	hold_outputs(&in, &out);
	out.dout = 0x01u;
	R.tx.n = CO_TXQ_LEN - PRIMO_MAX_AXES;
	assert_int_equal(co_master_cycle_outputs(&R.m, &out, &R.tx), PRIMO_ENOSPC);
	co_txq_clear(&R.tx);
	assert_int_equal(co_master_cycle_outputs(&R.m, &out, &R.tx), 0);
	assert_int_equal(R.tx.f[R.tx.n - 1].id, 0x212u);
	assert_int_equal(R.tx.f[R.tx.n - 1].data[0], 0x01u);
	co_txq_clear(&R.tx);
}

static void test_cell_encoder_decode(void **state)
{
	(void)state;
	cell_boot(CO_PROFILE_FD, 1000u);
	fake_node_t *enc = &R.node[ENC];
	enc->enc_pos = -123456;  /* -0.123456 m: behind the start */
	enc->enc_vel = -200;     /* -20 mm/s */
	co_inputs_t in;
	/* 1 in 10: the fake counts SYNCs from its NMT start */
	int fresh = 0;
	for (int k = 1; k <= 100; k++) {
		cycle_hb(&in, NULL);
		assert_int_equal(in.wc, 8);
		assert_int_equal(in.wc_expected, 8);
		if (k < 10) {
			assert_false(in.enc_valid);
			assert_false(in.enc_fresh);
			assert_int_equal(in.enc_age_cycles, UINT32_MAX);
			continue;
		}
		assert_true(in.enc_valid);
		assert_int_equal(in.enc_fresh, k % 10 == 0);
		assert_int_equal(in.enc_age_cycles, (uint32_t)(k % 10));
		fresh += in.enc_fresh;
		assert_double_equal(in.enc_pos_m, -0.123456, 1e-15);
		assert_double_equal(in.enc_vel_m_s, -0.02, 1e-15);
	}
	assert_int_equal(fresh, 10);
	assert_int_equal(co_master_stats(&R.m)->enc_tpdos, 10u);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 0);
	/* the whole int32 range, no wrap; the int16 speed to its ends */
	static const struct {
		int32_t pos;
		int16_t vel;
	} v[] = {{INT32_MAX, INT16_MAX}, {INT32_MIN, INT16_MIN}, {-1, -1}, {250000, 200}, {0, 0}};
	for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
		enc->enc_pos = v[i].pos;
		enc->enc_vel = v[i].vel;
		for (int k = 0; k < 10; k++)
			cycle_hb(&in, NULL);
		assert_true(in.enc_fresh);
		assert_double_equal(in.enc_pos_m, (double)v[i].pos * 1e-6, 1e-12);
		assert_double_equal(in.enc_vel_m_s, (double)v[i].vel * 1e-4, 1e-15);
	}
	/* it sends in the classic profile as in fd: 6 bytes, no FD flags */
	cell_boot(CO_PROFILE_CLASSIC, 2000u);
	R.node[ENC].enc_pos = 42;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	assert_true(in.enc_fresh && in.enc_valid);
	assert_double_equal(in.enc_pos_m, 42e-6, 1e-18);
	assert_int_equal(in.wc, 16);
}

static void test_cell_encoder_missing(void **state)
{
	(void)state;
	for (int req = 0; req < 2; req++) {
		rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
		R.cfg.node[ENC].required = req == 1;
		boot_ok();
		R.n_ev = 0;
		fake_node_t *enc = &R.node[ENC];
		co_inputs_t in;
		for (int k = 0; k < 10; k++)
			cycle_hb(&in, NULL);
		assert_true(in.enc_fresh);
		/* one missing sample: still valid (age 19 at most), no event */
		enc->silent_tpdo[0] = true;
		for (int k = 0; k < 10; k++)
			cycle_hb(&in, NULL);
		enc->silent_tpdo[0] = false;
		for (int k = 0; k < 10; k++) {
			cycle_hb(&in, NULL);
			assert_true(in.enc_valid);
		}
		assert_true(in.enc_fresh);
		assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 0);
		/* three in a row: valid up to age 29, then the event, once */
		enc->silent_tpdo[0] = true;
		for (int k = 1; k <= 60; k++) {
			cycle_hb(&in, NULL);
			assert_int_equal(in.enc_age_cycles, (uint32_t)k);
			assert_int_equal(in.enc_valid, k < 30);
			assert_int_equal(count_ev(CO_EV_TPDO_MISSING), k < 30 ? 0 : 1);
		}
		const co_event_t *e = find_ev(CO_EV_TPDO_MISSING);
		assert_int_equal(e->node, 19);
		assert_int_equal(e->code, 0x193);
		assert_int_equal(e->detail, 30u);
		assert_int_equal(e->fatal, req == 1);
		/* back, then silent again: reported again */
		enc->silent_tpdo[0] = false;
		for (int k = 0; k < 10; k++)
			cycle_hb(&in, NULL);
		assert_true(in.enc_valid);
		enc->silent_tpdo[0] = true;
		for (int k = 0; k < 40; k++)
			cycle_hb(&in, NULL);
		assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 2);
		/* the cyclic TPDOs were all there throughout */
		assert_int_equal(co_master_stats(&R.m)->tpdo_missing, 0u);
	}
	/* max_missed_tpdo 5: the event after 50 cycles; valid stays 3 x 10 */
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	R.cfg.max_missed_tpdo = 5u;
	boot_ok();
	R.n_ev = 0;
	co_inputs_t in;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	R.node[ENC].silent_tpdo[0] = true;
	for (int k = 1; k <= 50; k++) {
		cycle_hb(&in, NULL);
		assert_int_equal(in.enc_valid, k < 30);
		assert_int_equal(count_ev(CO_EV_TPDO_MISSING), k < 50 ? 0 : 1);
	}
	/* never any sample: the event 30 cycles after the start */
	rig_setup_cell(CO_PROFILE_CLASSIC, 2000u);
	R.node[ENC].silent_tpdo[0] = true;
	boot_ok();
	R.n_ev = 0;
	for (int k = 1; k <= 30; k++) {
		cycle_hb(&in, NULL);
		assert_false(in.enc_valid);
		assert_int_equal(count_ev(CO_EV_TPDO_MISSING), k < 30 ? 0 : 1);
	}
}

static void test_cell_encoder_late_and_duplicate(void **state)
{
	(void)state;
	cell_boot(CO_PROFILE_CLASSIC, 2000u);
	co_inputs_t in;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	assert_true(in.enc_fresh);
	R.node[ENC].silent_tpdo[0] = true;
	for (int k = 0; k < 5; k++)
		cycle_hb(&in, NULL);
	assert_int_equal(in.enc_age_cycles, 5u);
	/* a sample after its cycle's end (the board's wait ended first): taken
	 * at the next cycle's end, one cycle old */
	co_frame_t s = {0x193u, 0u, 6u, {0x10, 0x27, 0, 0, 0x64, 0}}; /* 10000 um, 100 x 0.1 mm/s */
	co_master_rx(&R.m, &s, R.now);
	cycle_hb(&in, NULL);
	assert_true(in.enc_fresh);
	assert_int_equal(in.enc_age_cycles, 1u);
	assert_double_equal(in.enc_pos_m, 0.01, 1e-15);
	assert_double_equal(in.enc_vel_m_s, 0.01, 1e-15);
	cycle_hb(&in, NULL);
	assert_false(in.enc_fresh);
	assert_int_equal(in.enc_age_cycles, 2u);
	/* two samples of one SYNC: two senders of 0x193; the second ignored */
	R.n_ev = 0;
	assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
	fake_bus();
	deliver();
	co_frame_t a = {0x193u, 0u, 6u, {1, 0, 0, 0, 0, 0}}, b = {0x193u, 0u, 6u, {2, 0, 0, 0, 0, 0}};
	co_master_rx(&R.m, &a, R.now);
	co_master_rx(&R.m, &b, R.now);
	assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), 0);
	pop_events();
	assert_int_equal(count_ev(CO_EV_DUPLICATE), 1);
	assert_int_equal(find_ev(CO_EV_DUPLICATE)->node, 19);
	assert_int_equal(find_ev(CO_EV_DUPLICATE)->code, 0x193);
	assert_false(find_ev(CO_EV_DUPLICATE)->fatal);
	assert_true(in.enc_fresh);
	assert_double_equal(in.enc_pos_m, 1e-6, 1e-18);
	assert_int_equal(in.enc_age_cycles, 0u);
}

static void test_cell_bad_frame_reported(void **state)
{
	(void)state;
	cell_boot(CO_PROFILE_CLASSIC, 2000u);
	co_inputs_t in;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	assert_true(in.enc_fresh && in.din_valid);
	const double pos = in.enc_pos_m;
	/* the I/O node with 2 bytes, the encoder with 8: not decoded, reported */
	R.node[IO].tpdo_len = 2u;
	R.node[IO].din = 0x0Fu;
	R.node[ENC].tpdo_len = 8u;
	R.node[ENC].enc_pos = 777777;
	const uint32_t ign = co_master_stats(&R.m)->frames_ignored;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	assert_false(in.enc_fresh);
	assert_double_equal(in.enc_pos_m, pos, 0.0);
	assert_int_equal(in.din, 0x00);
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 2);
	for (int i = 0; i < R.n_ev; i++)
		if (R.ev[i].kind == CO_EV_BAD_INPUT) {
			assert_false(R.ev[i].fatal);
			if (R.ev[i].node == 18) {
				assert_int_equal(R.ev[i].code, 0x192);
				assert_int_equal(R.ev[i].detail, 2u);
			} else {
				assert_int_equal(R.ev[i].node, 19);
				assert_int_equal(R.ev[i].code, 0x193);
				assert_int_equal(R.ev[i].detail, 8u);
			}
		}
	assert_int_equal(co_master_stats(&R.m)->frames_ignored - ign, 2u);
	/* again and again: reported once */
	R.node[IO].din = 0x1Fu;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 2);
	/* good frames again: decoded; a later bad one reported again */
	R.node[IO].tpdo_len = 0u;
	R.node[ENC].tpdo_len = 0u;
	R.node[IO].din = 0x0Eu;
	for (int k = 0; k < 10; k++)
		cycle_hb(&in, NULL);
	assert_true(in.enc_fresh);
	assert_double_equal(in.enc_pos_m, 0.777777, 1e-15);
	assert_int_equal(in.din, 0x0E);
	co_frame_t shortf = {0x193u, 0u, 4u, {0}};
	co_master_rx(&R.m, &shortf, R.now);
	pop_events();
	assert_int_equal(count_ev(CO_EV_BAD_INPUT), 3);
	/* silent too long with only bad frames: not valid */
	R.node[IO].tpdo_len = 3u;
	for (int k = 0; k < 200; k++)
		cycle_hb(&in, NULL);
	assert_false(in.din_valid);
	assert_int_equal(count_ev(CO_EV_TPDO_MISSING), 1);
}

static void test_cell_cfg(void **state)
{
	(void)state;
	co_master_cfg_t c;
	co_master_t m;
	co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 1000u);
	co_master_cfg_add_cell_io(&c);
	assert_int_equal(c.n_nodes, PRIMO_MAX_AXES + 4);
	assert_int_equal(co_master_init(&m, &c), 0);
	/* twice: the second has no room (12 nodes) or duplicates the IDs */
	co_master_cfg_add_cell_io(&c);
	assert_int_equal(co_master_init(&m, &c), PRIMO_EINVAL);
	co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 1000u);
	c.n_nodes = CO_MAX_NODES - 1u;
	co_master_cfg_add_cell_io(&c);
	assert_int_equal(c.n_nodes, 0);
	assert_int_equal(co_master_init(&m, &c), PRIMO_EINVAL);
	/* two I/O nodes, two encoders */
	co_master_cfg_default(&c, CO_PROFILE_CLASSIC, 1000u);
	co_master_cfg_add_cell_io(&c);
	c.node[c.n_nodes - 1].kind = CO_NODE_IO;
	assert_int_equal(co_master_init(&m, &c), PRIMO_EINVAL);
	c.node[c.n_nodes - 2].kind = CO_NODE_ENC;
	c.node[c.n_nodes - 1].kind = CO_NODE_ENC;
	assert_int_equal(co_master_init(&m, &c), PRIMO_EINVAL);
	c.node[c.n_nodes - 1].kind = (enum co_node_kind)9;
	assert_int_equal(co_master_init(&m, &c), PRIMO_EINVAL);
	/* without the cell nodes the new inputs say "none" and no RPDO goes to 0x212 */
	rig_setup(CO_PROFILE_CLASSIC, 2000u);
	boot_ok();
	co_inputs_t in;
	for (int k = 0; k < 20; k++)
		cycle(&in, NULL, false);
	assert_false(in.din_valid);
	assert_false(in.enc_valid);
	assert_false(in.enc_fresh);
	assert_int_equal(in.enc_age_cycles, UINT32_MAX);
	assert_int_equal(co_master_stats(&R.m)->io_rpdos, 0u);
	/* frames of 18 / 19 are not ours */
	const uint32_t ign = co_master_stats(&R.m)->frames_ignored;
	co_frame_t f = {0x193u, 0u, 6u, {0}};
	co_master_rx(&R.m, &f, R.now);
	assert_int_equal(co_master_stats(&R.m)->frames_ignored - ign, 1u);
	assert_string_equal(co_event_kind_name(CO_EV_TPDO_MISSING), "TPDO missing");
}

/* The default cfg (no cell I/O nodes) sends, frame for frame, what it sent
 * before the I/O node and the encoder joined the master: boot, enable, 200
 * cycles with heartbeats, set-points moving. The hashes were taken from the
 * master before that change (commit 603b1dd). */
static void default_run(enum co_profile p, uint32_t cycle_us)
{
	rig_setup(p, cycle_us);
	boot_ok();
	co_inputs_t in;
	co_outputs_t out;
	cycle(&in, NULL, true);
	enable_all(&in);
	for (int k = 0; k < 200; k++) {
		hold_outputs(&in, &out);
		out.q_rad[k % PRIMO_MAX_AXES] += 1e-4;
		cycle(&in, &out, k % 50 == 0);
	}
}

static void test_default_cfg_frames_unchanged(void **state)
{
	(void)state;
	default_run(CO_PROFILE_CLASSIC, 2000u);
	printf("  classic: %u frames, hash 0x%016llx\n", R.n_hashed, (unsigned long long)R.hash);
	assert_int_equal(R.n_hashed, GOLD_CLASSIC_N);
	assert_true(R.hash == GOLD_CLASSIC_HASH);
	default_run(CO_PROFILE_FD, 1000u);
	printf("  fd: %u frames, hash 0x%016llx\n", R.n_hashed, (unsigned long long)R.hash);
	assert_int_equal(R.n_hashed, GOLD_FD_N);
	assert_true(R.hash == GOLD_FD_HASH);
}

/* ---- seeded random hunt ---- */

static uint64_t env_u64(const char *name, uint64_t dflt)
{
	const char *v = getenv(name);
	return v != NULL && *v != '\0' ? strtoull(v, NULL, 0) : dflt;
}

/* a frame of random content with an identifier the master listens to */
static void noise_frame(uint64_t *rs, co_frame_t *f)
{
	static const uint32_t base[] = {0x080u, 0x180u, 0x280u, 0x380u, 0x580u, 0x700u, 0x000u};
	memset(f, 0, sizeof *f);
	const uint32_t pick = (uint32_t)(rng_next(rs) % 8u);
	const uint32_t node = (uint32_t)(rng_next(rs) % 20u);
	f->id = pick < 7u ? base[pick] + node : (uint32_t)(rng_next(rs) % 0x800u);
	const uint64_t fl = rng_next(rs) % 16u;
	f->flags = fl == 0u ? CO_FRAME_ERR : fl == 1u ? CO_FRAME_FD : fl == 2u ? CO_FRAME_RTR : 0u;
	if (f->flags == CO_FRAME_ERR)
		f->id = (uint32_t)(rng_next(rs) % 0x200u);
	f->len = (uint8_t)(rng_next(rs) % (f->flags == CO_FRAME_FD ? 65u : 9u));
	for (unsigned i = 0; i < f->len; i++)
		f->data[i] = (uint8_t)rng_next(rs);
}

/* Random noise frames during boot and cycles, TPDOs dropped, drives faulted,
 * random set-points (smooth, or NaN, inf, huge, jumps): the master never
 * sends a set-point that is non-finite, outside the limits or a jump beyond
 * the maximum velocity to an enabled drive, nor a target other than the
 * actual position to a drive that is not enabled; a failed boot says why. */
static void test_random_hunt(void **state)
{
	(void)state;
	const uint64_t seed = env_u64("CO_RANDOM_SEED", 1u);
	const uint64_t cases = env_u64("CO_RANDOM_CASES", 300u);
	uint64_t rs = seed;
	unsigned booted = 0, failed = 0, refused = 0;
	for (uint64_t c = 0; c < cases; c++) {
		const uint64_t case_seed = rng_next(&rs);
		uint64_t r = case_seed;
		const bool fd = rng_next(&r) % 2u == 0u;
		rig_setup(fd ? CO_PROFILE_FD : CO_PROFILE_CLASSIC, fd ? 1000u : 2000u);
		R.cfg.boot_timeout_us = 200000u;
		R.cfg.sdo_timeout_us = 20000u;
		const double noise_p = uni(&r, 0.0, 0.3);
		if (rng_next(&r) % 4u == 0u) {
			fake_node_t *n = &R.node[rng_next(&r) % (uint64_t)R.nn];
			n->drop_idx = (uint16_t)(rng_next(&r) % 2u == 0u ? 0x6065u : 0x1000u);
			n->drop_n = (int)(rng_next(&r) % 4u);
		}
		assert_int_equal(rig_init(), 0);
		bool why = false;
		for (int i = 0; i < 2000; i++) {
			co_master_poll(&R.m, R.now, &R.tx);
			fake_bus();
			if (uni(&r, 0.0, 1.0) < noise_p) {
				assert_true(R.n_out < 256);
				noise_frame(&r, &R.out[R.n_out++]);
			}
			deliver();
			pop_events();
			for (int e = 0; e < R.n_ev; e++)
				why = why || R.ev[e].fatal;
			R.n_ev = 0;
			R.n_sent = 0;
			const enum co_phase ph = co_master_phase(&R.m);
			if (ph == CO_PHASE_OPERATIONAL || ph == CO_PHASE_FAILED)
				break;
			R.now += 1000u;
		}
		if (co_master_phase(&R.m) != CO_PHASE_OPERATIONAL) {
			assert_int_equal(co_master_phase(&R.m), CO_PHASE_FAILED);
			assert_true(why);
			failed++;
			continue;
		}
		booted++;
		co_master_drive_cmd(&R.m, CO_DRIVE_CMD_ENABLE);
		co_inputs_t in;
		memset(&in, 0, sizeof in);
		double q[PRIMO_MAX_AXES] = {0}, q_ok[PRIMO_MAX_AXES] = {0};
		int32_t last[PRIMO_MAX_AXES] = {0};
		bool have_last[PRIMO_MAX_AXES] = {false};
		for (int k = 0; k < 150; k++) {
			assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
			if (rng_next(&r) % 50u == 0u)
				R.node[rng_next(&r) % PRIMO_MAX_AXES].fault = true;
			for (int i = 0; i < R.nn; i++)
				for (int t = 0; t < 3; t++)
					R.node[i].silent_tpdo[t] = uni(&r, 0.0, 1.0) < 0.02;
			fake_bus();
			while (uni(&r, 0.0, 1.0) < noise_p && R.n_out < 256)
				noise_frame(&r, &R.out[R.n_out++]);
			deliver();
			assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), 0);
			assert_true(in.wc <= in.wc_expected);
			if (k % 40 == 39)
				co_master_drive_cmd(&R.m, (enum co_drive_cmd)(rng_next(&r) % 4u));
			co_outputs_t out;
			memset(&out, 0, sizeof out);
			for (int a = 0; a < PRIMO_MAX_AXES; a++) {
				if (k == 0 || in.drive[a].state != CO_402_OPERATION_ENABLED)
					q[a] = in.drive[a].q_rad;
				/* up to 0.9 of the maximum velocity */
				q[a] += uni(&r, -0.9, 0.9) * R.cfg.max_abs_velocity_rad_s * R.cfg.cycle_us * 1e-6;
				out.q_rad[a] = q[a];
				out.dq_ff_rad_s[a] = uni(&r, -1.0, 1.0);
				const uint64_t bad = rng_next(&r) % 150u;
				if (bad == 0u)
					out.q_rad[a] = 0.0 / 0.0;
				else if (bad == 1u)
					out.q_rad[a] = (rng_next(&r) % 2u ? 1.0 : -1.0) / 0.0;
				else if (bad == 2u)
					out.q_rad[a] = uni(&r, -1e12, 1e12);
				else if (bad == 3u)
					out.q_rad[a] += uni(&r, -1.0, 1.0);
				else if (bad == 4u)
					out.dq_ff_rad_s[a] = uni(&r, -1e3, 1e3);
			}
			const int rc = co_master_cycle_outputs(&R.m, rng_next(&r) % 20u == 0u ? NULL : &out, &R.tx);
			assert_true(rc == 0 || rc == PRIMO_ENONFINITE || rc == PRIMO_ERANGE);
			refused += rc != 0;
			for (int a = 0; a < PRIMO_MAX_AXES; a++) /* the app goes on from what was accepted */
				q[a] = rc == 0 ? q[a] : q_ok[a];
			if (rc == 0)
				memcpy(q_ok, q, sizeof q);
			for (uint16_t i = 0; i < R.tx.n; i++) {
				const co_frame_t *f = &R.tx.f[i];
				if ((f->id & 0x780u) != 0x200u)
					continue;
				int a = -1;
				for (int j = 0; j < PRIMO_MAX_AXES; j++)
					if (R.cfg.node[j].id == (f->id & 0x7Fu))
						a = j;
				assert_true(a >= 0);
				const double u = R.cfg.units_per_rad[a];
				const int32_t tgt = (int32_t)get32(&f->data[2]);
				if (in.drive[a].state == CO_402_OPERATION_ENABLED) {
					if (!(tgt >= R.cfg.q_min_rad[a] * u - 1.0 && tgt <= R.cfg.q_max_rad[a] * u + 1.0) ||
					    (have_last[a] &&
					     fabs((double)tgt - (double)last[a]) >
						     R.cfg.max_abs_velocity_rad_s * R.cfg.cycle_us * 1e-6 * u + 1.0))
						fail_msg("seed %llu case %llu (case seed 0x%llx) cycle %d axis %d: target %d, last %d",
							 (unsigned long long)seed, (unsigned long long)c,
							 (unsigned long long)case_seed, k, a, tgt, last[a]);
					if (fd) {
						const int32_t v = (int32_t)get32(&f->data[6]);
						assert_true(fabs((double)v) <= R.cfg.max_abs_velocity_rad_s * u + 1.0);
					}
				} else {
					/* the actual position, clamped into the limits */
					double act = in.drive[a].q_rad * u;
					act = act < R.cfg.q_min_rad[a] * u ? R.cfg.q_min_rad[a] * u : act;
					act = act > R.cfg.q_max_rad[a] * u ? R.cfg.q_max_rad[a] * u : act;
					assert_true(fabs((double)tgt - act) <= 1.0);
				}
				assert_true(tgt >= R.cfg.q_min_rad[a] * u && tgt <= R.cfg.q_max_rad[a] * u);
				last[a] = tgt;
				have_last[a] = true;
			}
			fake_bus();
			deliver();
			pop_events();
			R.n_ev = 0;
			R.n_sent = 0;
			R.now += R.cfg.cycle_us;
		}
	}
	printf("  seed %llu: %llu cases, %u booted, %u boots failed (with their events), %u set-point sets refused\n",
	       (unsigned long long)seed, (unsigned long long)cases, booted, failed, refused);
	assert_true(booted > cases / 4u);
}

/* The cell nodes under noise: random inputs, silences, wrong lengths, noise
 * frames (also at 0x192 / 0x193), random outputs. The output RPDO goes out
 * at the first call, on every change of an accepted dout and at the latest
 * 100 ms after the one before, never otherwise, always 1 byte of the last
 * accepted value; din_valid only with a well-formed I/O TPDO within 300 ms,
 * din its value; enc_fresh only with a well-formed encoder TPDO since the
 * last cycle, its value; enc_valid only with an age below 30 cycles; the
 * working counter never counts them; events of 18 / 19 fatal only when
 * required. */
/* what the hunt delivered: the last well-formed I/O TPDO, the encoder's since the last cycle */
static struct {
	bool io_any;
	uint64_t io_at;
	uint8_t io_val;
	int32_t enc[64];
	int n_enc;
} H;

static void hunt_track(void)
{
	for (int i = 0; i < R.n_out; i++) {
		const co_frame_t *f = &R.out[i];
		if ((f->flags & (CO_FRAME_ERR | CO_FRAME_EFF | CO_FRAME_RTR)) != 0u)
			continue;
		if (f->id == 0x192u && f->len == 1u) {
			H.io_any = true;
			H.io_at = R.now;
			H.io_val = f->data[0];
		} else if (f->id == 0x193u && f->len == 6u && H.n_enc < 64) {
			H.enc[H.n_enc++] = (int32_t)get32(f->data);
		}
	}
}

static void test_random_hunt_cell(void **state)
{
	(void)state;
	const uint64_t seed = env_u64("CO_RANDOM_SEED", 1u);
	const uint64_t cases = env_u64("CO_RANDOM_CASES", 300u) / 3u + 1u;
	uint64_t rs = seed ^ 0xCE11u;
	unsigned booted = 0, rpdos = 0, invalid = 0, fresh = 0;
	for (uint64_t c = 0; c < cases; c++) {
		const uint64_t case_seed = rng_next(&rs);
		uint64_t r = case_seed;
		const bool fd = rng_next(&r) % 2u == 0u;
		const uint32_t cyc = fd ? 1000u : 2000u;
		rig_setup_cell(fd ? CO_PROFILE_FD : CO_PROFILE_CLASSIC, cyc);
		R.cfg.node[IO].required = rng_next(&r) % 2u == 0u;
		R.cfg.node[ENC].required = rng_next(&r) % 2u == 0u;
		R.cfg.boot_timeout_us = 200000u;
		R.cfg.sdo_timeout_us = 20000u;
		const double noise_p = uni(&r, 0.0, 0.3);
		assert_int_equal(rig_init(), 0);
		memset(&H, 0, sizeof H);
		for (int i = 0; i < 2000; i++) {
			co_master_poll(&R.m, R.now, &R.tx);
			fake_bus();
			if (uni(&r, 0.0, 1.0) < noise_p)
				noise_frame(&r, &R.out[R.n_out++]);
			hunt_track();
			deliver();
			pop_events();
			R.n_ev = 0;
			R.n_sent = 0;
			const enum co_phase ph = co_master_phase(&R.m);
			if (ph == CO_PHASE_OPERATIONAL || ph == CO_PHASE_FAILED)
				break;
			R.now += 1000u;
		}
		if (co_master_phase(&R.m) != CO_PHASE_OPERATIONAL)
			continue;
		booted++;
		fake_node_t *io = &R.node[IO], *enc = &R.node[ENC];
		H.n_enc = 0; /* (in START, before any SYNC: none) */
		bool rp_any = false;
		uint64_t rp_at = 0;
		uint8_t rp_val = 0, accepted = 0;
		co_inputs_t in;
		for (int k = 0; k < 400; k++) {
			if (rng_next(&r) % 20u == 0u)
				io->din = (uint8_t)rng_next(&r);
			if (rng_next(&r) % 100u == 0u)
				io->io_silent = !io->io_silent;
			if (rng_next(&r) % 100u == 0u)
				enc->silent_tpdo[0] = !enc->silent_tpdo[0];
			if (rng_next(&r) % 150u == 0u)
				io->tpdo_len = (uint8_t)(rng_next(&r) % 3u);
			if (rng_next(&r) % 150u == 0u)
				enc->tpdo_len = (uint8_t)(rng_next(&r) % 2u == 0u ? 0u : 1u + rng_next(&r) % 8u);
			enc->enc_pos = (int32_t)(uint32_t)rng_next(&r);
			enc->enc_vel = (int16_t)(uint16_t)rng_next(&r);
			assert_int_equal(co_master_cycle_begin(&R.m, R.now, &R.tx), 0);
			fake_bus();
			fake_io_tick();
			if (R.now % 100000u < cyc)
				fake_heartbeats();
			while (uni(&r, 0.0, 1.0) < noise_p && R.n_out < 256)
				noise_frame(&r, &R.out[R.n_out++]);
			hunt_track();
			deliver();
			assert_int_equal(co_master_cycle_end(&R.m, R.now, &in), 0);
			assert_int_equal(in.wc_expected, fd ? 8 : 16);
			assert_true(in.wc <= in.wc_expected);
			if (in.din_valid) {
				assert_true(H.io_any && R.now - H.io_at < 300000u);
				assert_int_equal(in.din, H.io_val);
			} else {
				invalid++;
			}
			if (in.enc_fresh) {
				bool found = false;
				for (int i = 0; i < H.n_enc; i++)
					found = found || fabs((double)H.enc[i] * 1e-6 - in.enc_pos_m) < 1e-9;
				assert_true(found);
				assert_true(in.enc_age_cycles <= 1u);
				fresh++;
			}
			H.n_enc = 0;
			if (in.enc_valid)
				assert_true(in.enc_age_cycles < 30u);
			co_outputs_t out;
			hold_outputs(&in, &out);
			out.dout = rng_next(&r) % 10u == 0u ? (uint8_t)rng_next(&r) : accepted;
			if (rng_next(&r) % 30u == 0u)
				out.q_rad[rng_next(&r) % PRIMO_MAX_AXES] = 0.0 / 0.0;
			const bool null_out = rng_next(&r) % 20u == 0u;
			R.n_sent = 0;
			const int rc = co_master_cycle_outputs(&R.m, null_out ? NULL : &out, &R.tx);
			if (!null_out && rc == 0)
				accepted = out.dout;
			for (uint16_t i = 0; i < R.tx.n; i++) {
				const co_frame_t *f = &R.tx.f[i];
				if (f->id != 0x212u)
					continue;
				assert_int_equal(f->len, 1);
				assert_int_equal(f->flags, 0);
				assert_int_equal(f->data[0], accepted);
				assert_true(!rp_any || f->data[0] != rp_val || R.now - rp_at >= 100000u);
				rp_any = true;
				rp_at = R.now;
				rp_val = f->data[0];
				rpdos++;
			}
			assert_true(rp_any && R.now - rp_at < 100000u && rp_val == accepted);
			fake_bus();
			hunt_track();
			deliver();
			pop_events();
			for (int e = 0; e < R.n_ev; e++)
				if (R.ev[e].node == 18u || R.ev[e].node == 19u)
					assert_true(!R.ev[e].fatal || R.cfg.node[R.ev[e].node == 18u ? IO : ENC].required);
			R.n_ev = 0;
			R.now += cyc;
		}
	}
	printf("  seed %llu: %llu cases, %u booted, %u output RPDOs, %u cycles din not valid, %u encoder samples\n",
	       (unsigned long long)seed, (unsigned long long)cases, booted, rpdos, invalid, fresh);
	assert_true(booted > cases / 4u);
	assert_true(fresh > 0u && invalid > 0u);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_boot_happy_path),
		cmocka_unit_test(test_boot_verified_mapping_not_rewritten),
		cmocka_unit_test(test_boot_node_missing),
		cmocka_unit_test(test_boot_two_missing_named),
		cmocka_unit_test(test_boot_node_resets_during_configuration),
		cmocka_unit_test(test_boot_wrong_device_type),
		cmocka_unit_test(test_boot_wrong_identity),
		cmocka_unit_test(test_boot_sdo_abort),
		cmocka_unit_test(test_sdo_abort_texts),
		cmocka_unit_test(test_boot_optional_name_abort),
		cmocka_unit_test(test_boot_sdo_timeout_retry),
		cmocka_unit_test(test_boot_sdo_timeout_gives_up),
		cmocka_unit_test(test_segmented_upload_long_name),
		cmocka_unit_test(test_segmented_upload_toggle_error),
		cmocka_unit_test(test_cycle_inputs_decoded),
		cmocka_unit_test(test_enable_sequence_target_is_actual),
		cmocka_unit_test(test_setpoints_never_bad),
		cmocka_unit_test(test_fault_reset),
		cmocka_unit_test(test_quick_stop_and_disable),
		cmocka_unit_test(test_emcy_decode),
		cmocka_unit_test(test_heartbeat_loss),
		cmocka_unit_test(test_tpdo_missing),
		cmocka_unit_test(test_sensor_not_required_silent),
		cmocka_unit_test(test_following_error),
		cmocka_unit_test(test_bus_off_and_errors),
		cmocka_unit_test(test_absurd_inputs),
		cmocka_unit_test(test_garbage_frames_ignored),
		cmocka_unit_test(test_event_queue_overflow),
		cmocka_unit_test(test_master_heartbeat),
		cmocka_unit_test(test_init_rejects_bad_config),
		cmocka_unit_test(test_402_decode),
		cmocka_unit_test(test_cell_boot),
		cmocka_unit_test(test_cell_boot_verified_not_rewritten),
		cmocka_unit_test(test_cell_boot_identity_mismatch),
		cmocka_unit_test(test_cell_boot_node_missing),
		cmocka_unit_test(test_cell_din_decode_and_validity),
		cmocka_unit_test(test_cell_rpdo_on_change_and_refresh),
		cmocka_unit_test(test_cell_encoder_decode),
		cmocka_unit_test(test_cell_encoder_missing),
		cmocka_unit_test(test_cell_encoder_late_and_duplicate),
		cmocka_unit_test(test_cell_bad_frame_reported),
		cmocka_unit_test(test_cell_cfg),
		cmocka_unit_test(test_default_cfg_frames_unchanged),
		cmocka_unit_test(test_random_hunt),
		cmocka_unit_test(test_random_hunt_cell),
	};
	return cmocka_run_group_tests_name("co_master", tests, NULL, NULL);
}
