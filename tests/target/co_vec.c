/*
 * tests/target/co_vec.c — CANopen / CiA 402 master vectors (fw_vec.h). The
 * master (firmware/fieldbus) runs in closed loop with scripted fake nodes
 * (an SDO server of expedited transfers, NMT, heartbeats, the CiA 402 power
 * state machine, TPDOs on SYNC, EMCY) through a set of scenarios: boots
 * (happy, a node missing, a wrong device type, an SDO abort), enabling,
 * motion, a drive fault and its reset, quick stop, disable, a lost
 * heartbeat, silent TPDOs, bus errors, garbage frames, refused set-points,
 * the cell's I/O node and encoder. Every frame the master sends goes out
 * byte for byte, with every event and the decoded inputs of every cycle.
 */
#include "fw_vec.h"

#include <math.h>
#include <string.h>

#include "fieldbus/co_master.h"
#include "../fieldbus/fake_402.h"

#define CO_VEC_OBJS 64
#define CO_VEC_NODES CO_MAX_NODES
#define CO_VEC_OUTQ 128
#define CO_VEC_BOOT_MS 4000u

typedef struct fake_node {
	uint8_t id;
	enum co_node_kind kind;
	bool absent, no_hb, silent;
	uint8_t nmt;
	uint16_t n_obj;
	uint16_t oidx[CO_VEC_OBJS];
	uint8_t osub[CO_VEC_OBJS];
	uint32_t oval[CO_VEC_OBJS];
	uint16_t abort_idx;
	uint16_t sw, last_cw;
	bool fault;
	int32_t pos, vel;
	int16_t torque;
	uint32_t syncs;
	uint8_t din, din_sent, dout;
	uint64_t hb_last, io_last;
} fake_node_t;

typedef struct rig {
	co_master_cfg_t cfg;
	co_master_t m;
	co_txq_t tx;
	fake_node_t node[CO_VEC_NODES];
	co_frame_t outq[CO_VEC_OUTQ];
	uint16_t n_out;
	uint32_t spilled; /* answers that found the queue full (part of the stream) */
	uint64_t now;
	fw_vec_out_t *o;
} rig_t;

static rig_t R;

static void put32(uint8_t *d, uint32_t v)
{
	for (unsigned i = 0; i < 4u; i++) {
		d[i] = (uint8_t)(v >> (8u * i));
	}
}

static uint32_t get32(const uint8_t *d)
{
	return (uint32_t)d[0] | (uint32_t)d[1] << 8 | (uint32_t)d[2] << 16 | (uint32_t)d[3] << 24;
}

static co_frame_t *emit(uint32_t id, uint8_t len)
{
	if (R.n_out == CO_VEC_OUTQ) {
		static co_frame_t spill; /* written, never delivered */
		R.spilled++;
		return &spill;
	}
	co_frame_t *f = &R.outq[R.n_out++];
	memset(f, 0, sizeof *f);
	f->id = id;
	f->len = len;
	return f;
}

static uint32_t *obj(fake_node_t *n, uint16_t idx, uint8_t sub, bool create)
{
	for (uint16_t i = 0; i < n->n_obj; i++) {
		if (n->oidx[i] == idx && n->osub[i] == sub) {
			return &n->oval[i];
		}
	}
	if (!create || n->n_obj == CO_VEC_OBJS) {
		return NULL;
	}
	n->oidx[n->n_obj] = idx;
	n->osub[n->n_obj] = sub;
	n->oval[n->n_obj] = 0;
	return &n->oval[n->n_obj++];
}

static void obj_set(fake_node_t *n, uint16_t idx, uint8_t sub, uint32_t v)
{
	uint32_t *p = obj(n, idx, sub, true);
	if (p != NULL) {
		*p = v;
	}
}

static void sdo_reply(fake_node_t *n, const uint8_t *req, uint8_t cmd, uint32_t v)
{
	co_frame_t *r = emit(0x580u + n->id, 8u);
	r->data[0] = cmd;
	memcpy(&r->data[1], &req[1], 3);
	put32(&r->data[4], v);
}

static void fake_sdo(fake_node_t *n, const co_frame_t *f)
{
	const uint8_t *d = f->data;
	const uint16_t idx = (uint16_t)(d[1] | d[2] << 8);
	const uint8_t sub = d[3], ccs = (uint8_t)(d[0] >> 5);
	if (f->len != 8u || ccs == 4u) {
		return;
	}
	if (n->abort_idx != 0u && idx == n->abort_idx) {
		sdo_reply(n, d, 0x80u, 0x06090030u);
	} else if (ccs == 1u && (d[0] & 0x03u) == 0x03u) {
		const unsigned len = 4u - ((d[0] >> 2) & 3u);
		uint32_t v = get32(&d[4]);
		if (len < 4u) {
			v &= (1u << (8u * len)) - 1u;
		}
		obj_set(n, idx, sub, v);
		sdo_reply(n, d, 0x60u, 0u);
	} else if (ccs == 2u && idx == 0x1008u) {
		/* a four-letter name, expedited */
		sdo_reply(n, d, 0x43u, (uint32_t)'n' | (uint32_t)'o' << 8 | (uint32_t)'d' << 16 |
					       (uint32_t)('A' + n->id % 26u) << 24);
	} else if (ccs == 2u) {
		const uint32_t *p = obj(n, idx, sub, false);
		sdo_reply(n, d, 0x43u, p != NULL ? *p : 0u);
	} else {
		sdo_reply(n, d, 0x80u, 0x05040001u);
	}
}

static void put_sw_pos(uint8_t *d, const fake_node_t *n)
{
	d[0] = (uint8_t)n->sw;
	d[1] = (uint8_t)(n->sw >> 8);
	put32(&d[2], (uint32_t)n->pos);
}

static void fake_sync(fake_node_t *n, bool fd)
{
	if (n->nmt != 0x05u || n->silent) {
		return;
	}
	n->syncs++;
	if (n->kind == CO_NODE_DRIVE) {
		if (fd) {
			co_frame_t *f = emit(0x180u + n->id, 12u);
			f->flags = CO_FRAME_FD | CO_FRAME_BRS;
			put_sw_pos(f->data, n);
			put32(&f->data[6], (uint32_t)n->vel);
			f->data[10] = (uint8_t)n->torque;
			f->data[11] = (uint8_t)((uint16_t)n->torque >> 8);
		} else {
			put_sw_pos(emit(0x180u + n->id, 6u)->data, n);
			co_frame_t *f = emit(0x280u + n->id, 6u);
			put32(&f->data[0], (uint32_t)n->vel);
			f->data[4] = (uint8_t)n->torque;
			f->data[5] = (uint8_t)((uint16_t)n->torque >> 8);
		}
	} else if (n->kind == CO_NODE_FT) {
		const int32_t w[6] = { 1500 + (int32_t)n->syncs, -2500, 9000 - 3 * (int32_t)n->syncs, 120, -340,
				       (int32_t)n->syncs % 77 };
		if (fd) {
			co_frame_t *f = emit(0x180u + n->id, 32u);
			f->flags = CO_FRAME_FD | CO_FRAME_BRS;
			for (unsigned k = 0; k < 6u; k++) {
				put32(&f->data[4 * k], (uint32_t)w[k]);
			}
		} else {
			for (unsigned k = 0; k < 3u; k++) {
				co_frame_t *f = emit(0x180u + 0x100u * k + n->id, 8u);
				put32(&f->data[0], (uint32_t)w[2 * k]);
				put32(&f->data[4], (uint32_t)w[2 * k + 1]);
			}
		}
	} else if (n->kind == CO_NODE_DIST) {
		co_frame_t *f = emit(0x180u + n->id, 5u);
		put32(&f->data[0], 120000u + 37u * n->syncs);
		f->data[4] = (uint8_t)(n->syncs % 50u == 0u ? 0x02u : 0x00u);
	} else if (n->kind == CO_NODE_ENC && n->syncs % CO_ENC_SYNC_DIV == 0u) {
		co_frame_t *f = emit(0x180u + n->id, 6u);
		put32(&f->data[0], 250000u + 1000u * n->syncs);
		f->data[4] = 0x10u;
		f->data[5] = 0x27u;
	}
}

static void fake_timers(void)
{
	for (int i = 0; i < R.cfg.n_nodes; i++) {
		fake_node_t *n = &R.node[i];
		if (n->absent) {
			continue;
		}
		if (!n->no_hb && n->nmt != 0u && R.now - n->hb_last >= 100000u) {
			emit(0x700u + n->id, 1u)->data[0] = n->nmt;
			n->hb_last = R.now;
		}
		if (n->kind == CO_NODE_IO && n->nmt == 0x05u && !n->silent &&
		    (n->din != n->din_sent || R.now - n->io_last >= 100000u)) {
			emit(0x180u + n->id, 1u)->data[0] = n->din;
			n->din_sent = n->din;
			n->io_last = R.now;
		}
	}
}

static void emit_frame(const co_frame_t *f)
{
	uint8_t b[6 + CO_FRAME_MAX_DLEN];
	put32(b, f->id);
	b[4] = f->flags;
	b[5] = f->len;
	const unsigned len = f->len <= CO_FRAME_MAX_DLEN ? f->len : CO_FRAME_MAX_DLEN;
	memcpy(&b[6], f->data, len);
	fw_vec_bytes(R.o, b, 6u + len);
}

static void nmt(fake_node_t *n, uint8_t cmd)
{
	if (cmd == 0x81u || cmd == 0x82u) {
		n->nmt = 0x7Fu;
		emit(0x700u + n->id, 1u)->data[0] = 0u;
	} else if (cmd == 0x01u) {
		n->nmt = 0x05u;
		n->syncs = 0;
	} else if (cmd == 0x80u) {
		n->nmt = 0x7Fu;
	} else if (cmd == 0x02u) {
		n->nmt = 0x04u;
	}
}

/* every frame the master queued: out to the stream, and to the fakes */
static void bus(void)
{
	const bool fd = R.cfg.profile == CO_PROFILE_FD;
	for (uint16_t k = 0; k < R.tx.n && k < CO_TXQ_LEN; k++) {
		const co_frame_t *f = &R.tx.f[k];
		emit_frame(f);
		for (int i = 0; i < R.cfg.n_nodes; i++) {
			fake_node_t *n = &R.node[i];
			if (n->absent) {
				continue;
			}
			if (f->id == 0x000u && f->len == 2u && (f->data[1] == 0u || f->data[1] == n->id)) {
				nmt(n, f->data[0]);
			} else if (f->id == 0x600u + n->id) {
				fake_sdo(n, f);
			} else if (f->id == 0x200u + n->id && n->kind == CO_NODE_DRIVE && f->len >= 6u) {
				fake402_controlword(&n->sw, &n->last_cw, &n->fault, (uint16_t)(f->data[0] | f->data[1] << 8));
				if ((n->sw & 0x6Fu) == 0x27u) {
					const int32_t t = (int32_t)get32(&f->data[2]);
					n->vel = t - n->pos;
					n->pos = t;
					n->torque = (int16_t)(n->vel / 4);
				}
			} else if (f->id == 0x200u + n->id && n->kind == CO_NODE_IO && f->len == 1u) {
				n->dout = f->data[0];
			} else if (f->id == 0x080u) {
				fake_sync(n, fd);
			}
		}
	}
	co_txq_clear(&R.tx);
}

static void deliver(void)
{
	for (uint16_t k = 0; k < R.n_out; k++) {
		co_master_rx(&R.m, &R.outq[k], R.now);
	}
	R.n_out = 0;
}

static void events(void)
{
	co_event_t e;
	for (int k = 0; k < 64 && co_master_event_pop(&R.m, &e) == 0; k++) {
		fw_vec_i32(R.o, 0x45560000 | (int32_t)e.kind << 8 | (e.fatal ? 1 : 0));
		fw_vec_i32(R.o, e.node | e.sub << 8 | e.code << 16);
		fw_vec_i32(R.o, (int32_t)e.detail);
		fw_vec_i32(R.o, (int32_t)(uint32_t)e.time_us);
	}
}

static void setup(enum co_profile p, uint32_t cycle_us, bool cell)
{
	memset(&R.cfg, 0, sizeof R.cfg);
	memset(R.node, 0, sizeof R.node);
	R.n_out = 0;
	R.spilled = 0;
	R.now = 0;
	co_txq_clear(&R.tx);
	co_master_cfg_default(&R.cfg, p, cycle_us);
	if (cell) {
		co_master_cfg_add_cell_io(&R.cfg);
	}
	for (int a = 0; a < PRIMO_MAX_AXES; a++) {
		R.cfg.q_min_rad[a] = -2.5;
		R.cfg.q_max_rad[a] = 2.5;
	}
	for (int i = 0; i < R.cfg.n_nodes && i < CO_VEC_NODES; i++) {
		fake_node_t *n = &R.node[i];
		const co_node_cfg_t *c = &R.cfg.node[i];
		n->id = c->id;
		n->kind = c->kind;
		obj_set(n, 0x1000u, 0, c->device_type);
		obj_set(n, 0x1018u, 1, c->vendor_id);
		obj_set(n, 0x1018u, 2, c->product_code);
		if (c->kind == CO_NODE_ENC) {
			obj_set(n, 0x6005u, 0, 1000u);
		}
		n->sw = 0x0250u;
		n->pos = 50000 * (i + 1) - 170000;
	}
}

/* boots; returns the phase it ended in */
static enum co_phase boot(void)
{
	fw_vec_i32(R.o, co_master_init(&R.m, &R.cfg));
	enum co_phase ph = co_master_phase(&R.m);
	for (uint32_t ms = 0; ms < CO_VEC_BOOT_MS; ms++) {
		fw_vec_i32(R.o, co_master_poll(&R.m, R.now, &R.tx));
		bus();
		fake_timers();
		deliver();
		events();
		ph = co_master_phase(&R.m);
		if (ph == CO_PHASE_OPERATIONAL || ph == CO_PHASE_FAILED) {
			break;
		}
		R.now += 1000u;
	}
	fw_vec_i32(R.o, (int32_t)ph);
	fw_vec_i32(R.o, (int32_t)(uint32_t)R.now);
	return ph;
}

static void emit_inputs(int rc, const co_inputs_t *in)
{
	fw_vec_i32(R.o, rc);
	for (int a = 0; a < R.cfg.n_axes && a < PRIMO_MAX_AXES; a++) {
		const co_drive_in_t *d = &in->drive[a];
		fw_vec_i32(R.o, d->statusword | (int32_t)d->state << 16 | (d->fresh ? 1 << 24 : 0));
		fw_vec_f64(R.o, d->q_rad);
		fw_vec_f64(R.o, d->dq_rad_s);
		fw_vec_f64(R.o, d->torque_permille);
	}
	fw_vec_f64s(R.o, in->wrench, 6);
	fw_vec_f64(R.o, in->dist_m);
	fw_vec_f64(R.o, in->enc_pos_m);
	fw_vec_f64(R.o, in->enc_vel_m_s);
	fw_vec_i32(R.o, in->ft_status | in->dist_status << 8 | in->din << 16 |
				(in->ft_fresh ? 1 << 24 : 0) | (in->dist_fresh ? 1 << 25 : 0) |
				(in->din_valid ? 1 << 26 : 0) | (in->enc_fresh ? 1 << 27 : 0) |
				(in->enc_valid ? 1 << 28 : 0) | (in->all_enabled ? 1 << 29 : 0));
	fw_vec_i32(R.o, in->wc | in->wc_expected << 16);
}

/* what a scripted cycle does besides the cycle itself */
typedef void (*co_vec_script_fn)(uint32_t c, co_outputs_t *out, const co_inputs_t *in, bool *use_out);

/* one cycle: SYNC, TPDOs, inputs, outputs, poll */
static void cycle(uint32_t c, co_vec_script_fn script)
{
	static co_inputs_t in;
	co_outputs_t out;
	fw_vec_i32(R.o, co_master_cycle_begin(&R.m, R.now, &R.tx));
	bus();
	fake_timers();
	deliver();
	const int rc = co_master_cycle_end(&R.m, R.now, &in);
	emit_inputs(rc, &in);
	/* a slow triangle sweep of every joint from where it stands (no libm:
	 * the frames must not depend on the C library's rounding) */
	memset(&out, 0, sizeof out);
	for (int a = 0; a < PRIMO_MAX_AXES; a++) {
		const double ph = (double)((c + 17u * (uint32_t)a) % 100u) / 50.0 - 1.0;
		const double tri = ph < 0.0 ? -ph : ph;
		out.q_rad[a] = in.drive[a].q_rad + 1e-4 * (tri - 0.5) * (double)(a + 1);
		out.dq_ff_rad_s[a] = 0.1 * (tri - 0.5);
	}
	out.dout = (uint8_t)(c / 50u);
	bool use_out = true;
	script(c, &out, &in, &use_out);
	fw_vec_i32(R.o, co_master_cycle_outputs(&R.m, use_out ? &out : NULL, &R.tx));
	bus();
	deliver();
	fw_vec_i32(R.o, co_master_poll(&R.m, R.now, &R.tx));
	bus();
	deliver();
	events();
	R.now += R.cfg.cycle_us;
}

static void run_cycles(uint32_t n, co_vec_script_fn script)
{
	for (uint32_t c = 0; c < n; c++) {
		cycle(c, script);
	}
	const co_master_stats_t *s = co_master_stats(&R.m);
	const uint32_t v[] = { s->cycles, s->tpdo_missing, s->tpdo_late, s->emcy, s->sdo_requests, s->sdo_aborts,
			       s->sdo_timeouts, s->frames_rx, s->frames_tx, s->frames_ignored, s->events_dropped,
			       s->bus_errors, s->setpoints_refused, s->io_tpdos, s->enc_tpdos, s->io_rpdos };
	for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
		fw_vec_i32(R.o, (int32_t)v[i]);
	}
}

/* enable, move, a fault on drive 3 and its reset, refused set-points,
 * quick stop, disable */
static void script_drives(uint32_t c, co_outputs_t *out, const co_inputs_t *in, bool *use_out)
{
	(void)in;
	if (c == 0) {
		co_master_drive_cmd(&R.m, CO_DRIVE_CMD_ENABLE);
	} else if (c == 60) {
		out->q_rad[1] = NAN;
	} else if (c == 61) {
		out->q_rad[4] = 9.0;
	} else if (c == 62) {
		out->q_rad[0] += 0.5; /* a step beyond the velocity limit */
	} else if (c == 63) {
		*use_out = false;
	} else if (c == 80) {
		fake_node_t *n = &R.node[2];
		n->fault = true;
		co_frame_t *f = emit(0x080u + n->id, 8u);
		f->data[0] = 0x10;
		f->data[1] = 0x23; /* 0x2310: continuous over-current */
		f->data[2] = 0x03;
		f->data[3] = 0xAB;
	} else if (c == 100) {
		co_master_drive_cmd(&R.m, CO_DRIVE_CMD_FAULT_RESET);
	} else if (c == 140) {
		co_master_drive_cmd(&R.m, CO_DRIVE_CMD_QUICK_STOP);
	} else if (c == 160) {
		co_master_drive_cmd(&R.m, CO_DRIVE_CMD_DISABLE);
	}
}

/* the sensors: heartbeat lost, TPDOs silent, bus errors, garbage frames */
static void script_faults(uint32_t c, co_outputs_t *out, const co_inputs_t *in, bool *use_out)
{
	script_drives(c > 10u ? 10u : c, out, in, use_out);
	if (c == 40) {
		R.node[PRIMO_MAX_AXES].no_hb = true;
		R.node[PRIMO_MAX_AXES].silent = true;
	} else if (c == 50) {
		R.node[1].silent = true;
	} else if (c == 58) {
		R.node[1].silent = false;
	} else if (c == 70) {
		co_frame_t *f = emit(0x0040u, 8u); /* error frame: controller error passive */
		f->flags = CO_FRAME_ERR;
		f->id = CO_ERR_CRTL;
		f->data[1] = 0x10u;
		co_master_bus_state(&R.m, 2, R.now);
	} else if (c == 75) {
		emit(0x123u, 3u)->data[0] = 0x55u;
		emit(0x180u + R.node[0].id, 2u)->data[0] = 0x37u; /* too short */
		emit(0x700u + R.node[3].id, 1u)->data[0] = 0x00u; /* a boot-up while operational */
	} else if (c == 90) {
		co_master_bus_state(&R.m, 0, R.now);
	} else if (c == 110) {
		co_frame_t *f = emit(0x0040u, 8u);
		f->flags = CO_FRAME_ERR;
		f->id = CO_ERR_BUSOFF;
		co_master_bus_state(&R.m, 3, R.now);
	}
}

/* the cell I/O node's inputs change; its outputs follow out->dout */
static void script_cell(uint32_t c, co_outputs_t *out, const co_inputs_t *in, bool *use_out)
{
	script_drives(c > 10u ? 10u : c, out, in, use_out);
	for (int i = 0; i < R.cfg.n_nodes; i++) {
		if (R.node[i].kind == CO_NODE_IO && c % 37u == 5u) {
			R.node[i].din = (uint8_t)(R.node[i].din + 0x15u);
		}
		if (R.node[i].kind == CO_NODE_IO && c == 150u) {
			R.node[i].silent = true;
		}
	}
}

typedef struct co_vec_scenario {
	enum co_profile profile;
	uint32_t cycle_us;
	bool cell;
	uint8_t absent, bad_type, abort_node; /* node index + 1, 0 = none */
	uint16_t abort_idx;
	uint32_t cycles;
	co_vec_script_fn script;
} co_vec_scenario_t;

static const co_vec_scenario_t scenarios[] = {
	{ CO_PROFILE_CLASSIC, 2000u, false, 0, 0, 0, 0, 200, script_drives },
	{ CO_PROFILE_FD, 1000u, false, 0, 0, 0, 0, 200, script_drives },
	{ CO_PROFILE_FD, 1000u, false, 0, 0, 0, 0, 160, script_faults },
	{ CO_PROFILE_CLASSIC, 4000u, false, 0, 0, 0, 0, 160, script_faults },
	{ CO_PROFILE_CLASSIC, 2000u, true, 0, 0, 0, 0, 260, script_cell },
	{ CO_PROFILE_FD, 1000u, true, 0, 0, 0, 0, 200, script_cell },
	{ CO_PROFILE_CLASSIC, 2000u, false, 8, 0, 0, 0, 0, script_drives },
	{ CO_PROFILE_FD, 1000u, false, 0, 2, 0, 0, 0, script_drives },
	{ CO_PROFILE_CLASSIC, 2000u, false, 0, 0, 4, 0x6065u, 0, script_drives },
	{ CO_PROFILE_CLASSIC, 2000u, true, 10, 0, 0, 0, 50, script_cell },
};

void co_vec_run(fw_vec_out_t *o, uint32_t scale)
{
	R.o = o;
	uint32_t k = 0;
	for (uint32_t rep = 0; rep < scale; rep++) {
		for (size_t s = 0; s < sizeof scenarios / sizeof scenarios[0]; s++) {
			const co_vec_scenario_t *sc = &scenarios[s];
			fw_vec_case(o, FW_VEC_CO, k++);
			setup(sc->profile, sc->cycle_us + 250u * rep, sc->cell);
			if (sc->absent != 0u) {
				R.node[sc->absent - 1u].absent = true;
			}
			if (sc->bad_type != 0u) {
				obj_set(&R.node[sc->bad_type - 1u], 0x1000u, 0, R.cfg.node[sc->bad_type - 1u].device_type ^ 0x10000u);
			}
			if (sc->abort_node != 0u) {
				R.node[sc->abort_node - 1u].abort_idx = sc->abort_idx;
			}
			if (boot() == CO_PHASE_OPERATIONAL) {
				run_cycles(sc->cycles, sc->script);
			}
			fw_vec_i32(o, (int32_t)R.spilled);
		}
	}
}
