/*
 * bench_co_master — the CANopen master's cost per control cycle: SYNC
 * (cycle_begin), every expected TPDO received (co_master_rx), the working
 * counter and decoding (cycle_end) and the RPDOs of set-points
 * (cycle_outputs), for the cell's 6 drives + F/T + distance sensor in the
 * classic (16 TPDOs) and the fd profile (8 TPDOs). The master is booted
 * first against a minimal scripted responder (boot-ups, SDO answers).
 * --cell adds the cell's I/O node 18 and conveyor encoder 19: the encoder's
 * TPDO in every 10th cycle, the I/O node's every 100 ms (its event timer),
 * the output RPDO as the master sends it (every 100 ms, the value constant).
 *
 *   co_master_bench [--profile classic|fd] [--cell] [--cycles N]
 *       prints: profile=... cell=0|1 tpdos=... ns_per_cycle=... (median of 21 runs)
 *   co_master_bench --profile P [--cell] --count N --quiet
 *       N cycles of bench_cycle() only (for callgrind --toggle-collect=bench_cycle)
 */
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fieldbus/co_master.h"

static co_master_t M;
static co_master_cfg_t C;
static co_txq_t TX;
static co_frame_t TP[CO_MAX_TPDO];
static int NTP;
static bool CELL;
static co_frame_t F_ENC, F_IO;
static uint32_t IO_EVERY; /* cycles per 100 ms */
static uint32_t K;        /* cycles run */

static uint32_t rd32(const uint8_t *d)
{
	return (uint32_t)d[0] | ((uint32_t)d[1] << 8) | ((uint32_t)d[2] << 16) | ((uint32_t)d[3] << 24);
}

static void wr32(uint8_t *d, uint32_t v)
{
	for (int i = 0; i < 4; i++)
		d[i] = (uint8_t)(v >> (8 * i));
}

/* answers the master's boot frames: boot-ups on NMT reset, SDO uploads from
 * the identity (everything else reads 0: the mapping gets rewritten), every
 * download acknowledged */
static void respond(uint64_t now)
{
	co_frame_t out[CO_TXQ_LEN * 2];
	int n = 0;
	for (uint16_t k = 0; k < TX.n; k++) {
		const co_frame_t *f = &TX.f[k];
		if (f->id == 0u && f->data[0] == 0x82u) {
			for (int i = 0; i < C.n_nodes; i++) {
				co_frame_t *b = &out[n++];
				memset(b, 0, sizeof *b);
				b->id = 0x700u + C.node[i].id;
				b->len = 1u;
			}
		} else if ((f->id & 0x780u) == 0x600u) {
			const uint32_t id = f->id & 0x7Fu;
			const co_node_cfg_t *nc = NULL;
			for (int i = 0; i < C.n_nodes; i++)
				if (C.node[i].id == id)
					nc = &C.node[i];
			if (nc == NULL)
				continue;
			co_frame_t *r = &out[n++];
			memset(r, 0, sizeof *r);
			r->id = 0x580u + id;
			r->len = 8u;
			memcpy(&r->data[1], &f->data[1], 3);
			const uint16_t idx = (uint16_t)(f->data[1] | (f->data[2] << 8));
			const uint8_t sub = f->data[3];
			if ((f->data[0] >> 5) == 1u) {
				r->data[0] = 0x60u;
			} else {
				uint32_t v = 0u;
				if (idx == 0x1000u)
					v = nc->device_type;
				else if (idx == 0x1018u && sub == 1u)
					v = nc->vendor_id;
				else if (idx == 0x1018u && sub == 2u)
					v = nc->product_code;
				else if (idx == 0x6005u && nc->kind == CO_NODE_ENC)
					v = 1000u; /* the encoder's measuring step, nm */
				r->data[0] = 0x43u;
				wr32(&r->data[4], v);
			}
		}
	}
	co_txq_clear(&TX);
	for (int i = 0; i < n; i++)
		co_master_rx(&M, &out[i], now);
}

static int boot(enum co_profile p)
{
	co_master_cfg_default(&C, p, p == CO_PROFILE_FD ? 1000u : 2000u);
	if (CELL)
		co_master_cfg_add_cell_io(&C);
	C.node_heartbeat_ms = 0u; /* the responder sends no heartbeats: no monitoring */
	if (co_master_init(&M, &C) != 0)
		return -1;
	uint64_t now = 0;
	for (int i = 0; i < 1000 && co_master_phase(&M) != CO_PHASE_OPERATIONAL; i++) {
		co_master_poll(&M, now, &TX);
		respond(now);
		now += 1000u;
	}
	if (co_master_phase(&M) != CO_PHASE_OPERATIONAL)
		return -1;
	co_event_t e;
	while (co_master_event_pop(&M, &e) == 0) {
	}
	/* the TPDOs of one cycle, every drive OPERATION ENABLED */
	const bool fd = p == CO_PROFILE_FD;
	NTP = 0;
	for (int i = 0; i < C.n_nodes; i++) {
		const co_node_cfg_t *nc = &C.node[i];
		if (nc->kind == CO_NODE_IO || nc->kind == CO_NODE_ENC)
			continue; /* not every cycle: bench_cycle() */
		const int count = nc->kind == CO_NODE_DRIVE ? (fd ? 1 : 2) : nc->kind == CO_NODE_FT ? (fd ? 1 : 3) : 1;
		for (int k = 0; k < count; k++) {
			co_frame_t *f = &TP[NTP++];
			memset(f, 0, sizeof *f);
			f->id = 0x180u + 0x100u * (uint32_t)k + nc->id;
			f->len = 8u;
			if (nc->kind == CO_NODE_DRIVE && k == 0) {
				f->data[0] = 0x37u;
				f->data[1] = 0x12u;
				wr32(&f->data[2], 1000u * nc->id);
				f->len = fd ? 12u : 6u;
			} else if (nc->kind == CO_NODE_FT && fd) {
				f->len = 32u;
			} else if (nc->kind == CO_NODE_DIST) {
				f->len = 5u;
			}
			if (f->len > 8u)
				f->flags = CO_FRAME_FD | CO_FRAME_BRS;
		}
	}
	memset(&F_ENC, 0, sizeof F_ENC);
	F_ENC.id = 0x193u;
	F_ENC.len = 6u;
	wr32(&F_ENC.data[0], 123456u);
	F_ENC.data[4] = 200u;
	memset(&F_IO, 0, sizeof F_IO);
	F_IO.id = 0x192u;
	F_IO.len = 1u;
	F_IO.data[0] = 0x05u;
	IO_EVERY = 100000u / C.cycle_us;
	return 0;
}

static volatile uint32_t sink;

/* one control cycle of the master; the set-points hold the actual positions */
__attribute__((noinline)) void bench_cycle(uint64_t now);
__attribute__((noinline)) void bench_cycle(uint64_t now)
{
	co_inputs_t in;
	co_outputs_t out;
	co_master_cycle_begin(&M, now, &TX);
	for (int k = 0; k < NTP; k++)
		co_master_rx(&M, &TP[k], now);
	if (CELL) {
		if (K % 10u == 0u)
			co_master_rx(&M, &F_ENC, now);
		if (K % IO_EVERY == 0u)
			co_master_rx(&M, &F_IO, now);
	}
	K++;
	co_master_cycle_end(&M, now, &in);
	for (int a = 0; a < PRIMO_MAX_AXES; a++) {
		out.q_rad[a] = in.drive[a].q_rad;
		out.dq_ff_rad_s[a] = 0.0;
	}
	out.dout = 0x03u;
	sink += in.din + (uint32_t)in.enc_valid;
	co_master_cycle_outputs(&M, &out, &TX);
	sink += rd32(&TX.f[TX.n - 1].data[2]);
	co_txq_clear(&TX);
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_d(const void *a, const void *b)
{
	const double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
	enum co_profile p = CO_PROFILE_CLASSIC;
	long cycles = 20000, count = -1;
	for (int i = 1; i < argc; i++) {
		if (strcmp(argv[i], "--profile") == 0 && i + 1 < argc) {
			const char *v = argv[++i];
			if (strcmp(v, "classic") == 0) {
				p = CO_PROFILE_CLASSIC;
			} else if (strcmp(v, "fd") == 0) {
				p = CO_PROFILE_FD;
			} else {
				fprintf(stderr, "co_master_bench: unknown profile \"%s\" (classic or fd)\n", v);
				return 2;
			}
		} else if (strcmp(argv[i], "--cycles") == 0 && i + 1 < argc) {
			cycles = strtol(argv[++i], NULL, 10);
		} else if (strcmp(argv[i], "--count") == 0 && i + 1 < argc) {
			count = strtol(argv[++i], NULL, 10);
		} else if (strcmp(argv[i], "--cell") == 0) {
			CELL = true;
		} else if (strcmp(argv[i], "--quiet") == 0) {
		} else {
			fprintf(stderr,
				"usage: co_master_bench [--profile classic|fd] [--cell] [--cycles N] [--count N --quiet]\n");
			return 2;
		}
	}
	if (boot(p) != 0) {
		fprintf(stderr, "co_master_bench: the master did not boot against the responder\n");
		return 1;
	}
	const uint64_t cyc = C.cycle_us;
	uint64_t t = 1000000u;
	if (count >= 0) {
		for (long k = 0; k < count; k++, t += cyc)
			bench_cycle(t);
		return 0;
	}
	if (cycles < 1)
		cycles = 1;
	double runs[21];
	for (int r = 0; r < 21; r++) {
		const double t0 = now_s();
		for (long k = 0; k < cycles; k++, t += cyc)
			bench_cycle(t);
		runs[r] = (now_s() - t0) / (double)cycles;
	}
	qsort(runs, 21, sizeof runs[0], cmp_d);
	const co_master_stats_t *st = co_master_stats(&M);
	if (st->tpdo_missing != 0u || st->setpoints_refused != 0u) {
		fprintf(stderr, "co_master_bench: %u TPDOs missing, %u set-points refused\n", st->tpdo_missing,
			st->setpoints_refused);
		return 1;
	}
	co_event_t e;
	if (CELL && (st->enc_tpdos == 0u || st->io_tpdos == 0u || st->io_rpdos == 0u ||
		     co_master_event_pop(&M, &e) == 0)) {
		fprintf(stderr, "co_master_bench: the cell nodes were not served (%u encoder, %u I/O TPDOs, %u RPDOs)\n",
			st->enc_tpdos, st->io_tpdos, st->io_rpdos);
		return 1;
	}
	printf("profile=%s cell=%d tpdos=%d ns_per_cycle=%.0f min_ns=%.0f\n", p == CO_PROFILE_FD ? "fd" : "classic",
	       CELL ? 1 : 0, NTP, runs[10] * 1e9, runs[0] * 1e9);
	return 0;
}
