/*
 * primo-ctrl — the controller firmware (firmware/app) on a Linux host: the
 * board's main loop. It owns the CAN channel (HAL), the time, the log and
 * the trace; the firmware gets frames and time in and gives frames out.
 *
 *   primo-ctrl --can SPEC (--moves FILE | --mp FILE) [--profile classic|fd]
 *              [--cycle-us N] [--mode lockstep|realtime] [--log FILE] [--trace FILE] ...
 *   primo-ctrl --replay LOG (--moves FILE | --mp FILE) [same options as the run]
 *
 * Time passed to the firmware (and written into the log): lockstep — during
 * boot 1 µs per frame, and 100 ms for a wait of 100 ms without one (so that
 * the boot's timeouts fire), then exactly one cycle per SYNC: deterministic;
 * realtime — the monotonic clock since the start.
 */
#include "app/app.h"
#include "hal/board.h"
#include "hal/can.h"
#include "hal/can_text.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "primo-ctrl"
#define MAX_RX 256
#define IDLE_JUMP_US 100000 /* lockstep boot: a wait this long without a frame advances time by it */

static volatile sig_atomic_t g_sig;

static void on_signal(int s)
{
	g_sig = s;
}

typedef struct opts {
	const char *can, *moves, *mp, *log, *trace, *replay;
	bool naive; /* --switching naive */
	bool no_io; /* --no-io: the cell has no I/O node and encoder */
	enum co_profile profile;
	uint32_t cycle_us;
	bool realtime, quiet, stats;
	uint32_t rx_timeout_ms;
	uint32_t max_cycles;
	uint32_t max_missed; /* 0 = the master's default */
	int rt_prio;
	double q_check_tol;
} opts_t;

static void usage(FILE *f)
{
	fprintf(f,
		"usage: " PROG " --can SPEC (--moves FILE | --mp FILE) [options]\n"
		"       " PROG " --replay LOG (--moves FILE | --mp FILE) [the run's --profile, --cycle-us, --mode,\n"
		"                  --switching]\n"
		"  --can SPEC          simbus:PATH, socketcan:IFNAME, loopback:N\n"
		"  --moves FILE        the moves program (joint / cart lines; see README)\n"
		"  --mp FILE           an MP net (Manipulation Primitives; firmware/mp/README.md)\n"
		"  --no-io             with --mp: the cell has no I/O node (18) and conveyor encoder (19)\n"
		"  --switching S       continuous (default: every new controller starts from the commanded\n"
		"                      state of motion) or naive (from the measured state, acceleration 0:\n"
		"                      for comparison)\n"
		"  --profile P         classic (default: CAN 2.0A, 8-byte PDOs) or fd (CAN FD 12-byte PDOs)\n"
		"  --cycle-us N        SYNC period, 250..100000 (default 1000; classic needs >= 2000 for 6 axes)\n"
		"  --mode M            lockstep (default: SYNC, wait for the TPDOs, compute, send) or\n"
		"                      realtime (absolute periodic wake-ups on the monotonic clock)\n"
		"  --log FILE          candump -L log of every frame received (rx) and sent (tx),\n"
		"                      stamped with the controller's time (the input of --replay)\n"
		"  --trace FILE        CSV of the commanded and measured joint state per cycle\n"
		"  --rx-timeout-ms N   lockstep: wait at most N ms (wall clock) for a cycle's TPDOs (default\n"
		"                      5000: a loaded host never makes a healthy cycle miss; after 3 cycles\n"
		"                      in a row in which nothing came at all, 2 ms until frames come again)\n"
		"  --max-cycles N      stop (through the OTG) after N cycles (0 = no limit)\n"
		"  --max-missed N      a TPDO missing N cycles in a row is a fault (default 3)\n"
		"  --rt-prio N         realtime: SCHED_FIFO priority (default 80)\n"
		"  --stats             counters at exit\n"
		"  --quiet             only faults and the summary\n"
		"  --replay LOG        feed LOG's received frames to the firmware offline and compare\n"
		"                      the frames it sends with LOG's (exit 0 when equal bit for bit)\n"
		"exit status: 0 program done (replay: equal), 1 fault or run-time failure, 2 bad arguments\n");
}

static int bad(const char *what, const char *arg)
{
	fprintf(stderr, PROG ": %s%s%s%s\n", what, arg ? " '" : "", arg ? arg : "", arg ? "'" : "");
	fprintf(stderr, "try '" PROG " --help'\n");
	return 2;
}

static bool parse_u32(const char *s, uint32_t lo, uint32_t hi, uint32_t *out)
{
	if (!s || !*s)
		return false;
	char *end;
	errno = 0;
	unsigned long v = strtoul(s, &end, 10);
	if (errno || *end || s[0] == '-' || v < lo || v > hi)
		return false;
	*out = (uint32_t)v;
	return true;
}

static int parse_args(int argc, char **argv, opts_t *o)
{
	memset(o, 0, sizeof *o);
	o->profile = CO_PROFILE_CLASSIC;
	o->cycle_us = 1000;
	o->rx_timeout_ms = 5000;
	o->rt_prio = 80;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_ARG()                                         \
	do {                                               \
		if (!v)                                    \
			return bad("missing value for", a); \
		i++;                                       \
	} while (0)
		if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
			usage(stdout);
			exit(0);
		} else if (!strcmp(a, "--can")) {
			NEED_ARG();
			o->can = v;
		} else if (!strcmp(a, "--moves")) {
			NEED_ARG();
			o->moves = v;
		} else if (!strcmp(a, "--mp")) {
			NEED_ARG();
			o->mp = v;
		} else if (!strcmp(a, "--no-io")) {
			o->no_io = true;
		} else if (!strcmp(a, "--switching")) {
			NEED_ARG();
			if (!strcmp(v, "continuous"))
				o->naive = false;
			else if (!strcmp(v, "naive"))
				o->naive = true;
			else
				return bad("--switching: expected continuous or naive, got", v);
		} else if (!strcmp(a, "--log")) {
			NEED_ARG();
			o->log = v;
		} else if (!strcmp(a, "--trace")) {
			NEED_ARG();
			o->trace = v;
		} else if (!strcmp(a, "--replay")) {
			NEED_ARG();
			o->replay = v;
		} else if (!strcmp(a, "--profile")) {
			NEED_ARG();
			if (!strcmp(v, "classic"))
				o->profile = CO_PROFILE_CLASSIC;
			else if (!strcmp(v, "fd"))
				o->profile = CO_PROFILE_FD;
			else
				return bad("--profile: expected classic or fd, got", v);
		} else if (!strcmp(a, "--mode")) {
			NEED_ARG();
			if (!strcmp(v, "lockstep"))
				o->realtime = false;
			else if (!strcmp(v, "realtime"))
				o->realtime = true;
			else
				return bad("--mode: expected lockstep or realtime, got", v);
		} else if (!strcmp(a, "--cycle-us")) {
			NEED_ARG();
			if (!parse_u32(v, 250, 100000, &o->cycle_us))
				return bad("--cycle-us: expected an integer 250..100000, got", v);
		} else if (!strcmp(a, "--rx-timeout-ms")) {
			NEED_ARG();
			if (!parse_u32(v, 1, 60000, &o->rx_timeout_ms))
				return bad("--rx-timeout-ms: expected an integer 1..60000, got", v);
		} else if (!strcmp(a, "--max-cycles")) {
			NEED_ARG();
			if (!parse_u32(v, 0, 0xFFFFFFFFu, &o->max_cycles))
				return bad("--max-cycles: expected a non-negative integer, got", v);
		} else if (!strcmp(a, "--max-missed")) {
			NEED_ARG();
			if (!parse_u32(v, 1, 255, &o->max_missed))
				return bad("--max-missed: expected an integer 1..255, got", v);
		} else if (!strcmp(a, "--rt-prio")) {
			NEED_ARG();
			uint32_t p;
			if (!parse_u32(v, 1, 99, &p))
				return bad("--rt-prio: expected an integer 1..99, got", v);
			o->rt_prio = (int)p;
		} else if (!strcmp(a, "--stats")) {
			o->stats = true;
		} else if (!strcmp(a, "--quiet")) {
			o->quiet = true;
		} else {
			return bad("unknown option", a);
		}
#undef NEED_ARG
	}
	if (!o->moves && !o->mp)
		return bad("--moves FILE or --mp FILE is required", NULL);
	if (o->moves && o->mp)
		return bad("--moves and --mp exclude each other", NULL);
	if (!o->replay && !o->can)
		return bad("--can SPEC is required (or --replay LOG)", NULL);
	if (o->replay && o->can)
		return bad("--replay and --can exclude each other", NULL);
	if (o->can) {
		char msg[160];
		if (hal_can_spec_check(o->can, msg, sizeof msg))
			return bad(msg, NULL);
	}
	return 0;
}

/* ---------- the moves file ---------- */

static app_program_t g_prog;  /* the board's static instances (STYLE: only here) */
static app_t g_app;
static kin_model_t g_km;
static mp_net_t g_net;
static mpc_t g_mpc;

/* the whole file into buf; 0, or 1 with the reason printed */
static int read_file(const char *path, char *buf, size_t size, size_t *n_out)
{
	FILE *f = fopen(path, "rb");
	if (!f) {
		fprintf(stderr, PROG ": %s: %s\n", path, strerror(errno));
		return 1;
	}
	size_t n = fread(buf, 1, size, f);
	const bool more = n == size && fgetc(f) != EOF;
	const bool err = ferror(f) != 0;
	fclose(f);
	if (err) {
		fprintf(stderr, PROG ": %s: read error\n", path);
		return 1;
	}
	if (more) {
		fprintf(stderr, PROG ": %s: larger than %zu bytes\n", path, size);
		return 1;
	}
	*n_out = n;
	return 0;
}

static int load_mp(const char *path)
{
	static char buf[1 << 18];
	size_t n;
	if (read_file(path, buf, sizeof buf, &n))
		return 1;
	mp_parse_err_t pe;
	if (mp_parse(buf, n, &g_net, &pe) != 0) {
		if (pe.line)
			fprintf(stderr, "%s:%u:%u: %s\n", path, pe.line, pe.col, pe.msg);
		else
			fprintf(stderr, "%s: %s\n", path, pe.msg);
		return 1;
	}
	return 0;
}

/* the firmware's init for the moves program or the MP net */
static int init_app(const opts_t *o, app_cfg_t *cfg)
{
	cfg->mpc.naive = o->naive;
	int rc = o->mp ? app_init_mp(&g_app, cfg, &g_km, &g_net, &g_mpc) : app_init(&g_app, cfg, &g_km, &g_prog);
	if (rc)
		fprintf(stderr, PROG ": bad configuration: %s\n", primo_strerror(rc));
	return rc;
}

static int load_moves(const char *path)
{
	static char buf[1 << 20];
	size_t n;
	if (read_file(path, buf, sizeof buf, &n))
		return 1;
	app_parse_err_t pe;
	if (app_moves_parse(buf, n, &g_prog, &pe) != 0) {
		fprintf(stderr, "%s:%u:%u: %s\n", path, pe.line, pe.col, pe.msg);
		return 1;
	}
	return 0;
}

/* ---------- reports ---------- */

static void print_event(const co_event_t *ev, const opts_t *o)
{
	if (o->quiet && !ev->fatal)
		return;
	const double t = (double)ev->time_us * 1e-6;
	FILE *f = ev->fatal ? stderr : stdout;
	switch (ev->kind) {
	case CO_EV_BOOT_DONE:
		fprintf(f, PROG ": [%.6f s] boot done: every node configured and OPERATIONAL\n", t);
		break;
	case CO_EV_EMCY:
		fprintf(f, PROG ": [%.6f s] EMCY node %u: 0x%04X %s (error register 0x%02X)\n", t, ev->node,
			ev->code, co_emcy_text(ev->code), (unsigned)(ev->detail & 0xFFu));
		break;
	case CO_EV_SDO_ABORT:
		fprintf(f, PROG ": [%.6f s] SDO abort node %u 0x%04X:%u: 0x%08" PRIX32 " %s\n", t, ev->node,
			ev->code, ev->sub, ev->detail, co_sdo_abort_text(ev->detail));
		break;
	case CO_EV_SDO_TIMEOUT:
		fprintf(f, PROG ": [%.6f s] SDO timeout node %u 0x%04X:%u\n", t, ev->node, ev->code, ev->sub);
		break;
	case CO_EV_IDENTITY:
		fprintf(f, PROG ": [%.6f s] node %u: object 0x%04X:%u reads 0x%08" PRIX32 ", not the expected value\n",
			t, ev->node, ev->code, ev->sub, ev->detail);
		break;
	case CO_EV_TPDO_MISSING:
		fprintf(f, PROG ": [%.6f s] node %u: TPDO 0x%03X missing %" PRIu32 " cycles in a row\n", t, ev->node,
			ev->code, ev->detail);
		break;
	case CO_EV_DRIVE_FAULT:
		fprintf(f, PROG ": [%.6f s] drive node %u in FAULT: 0x%04X %s\n", t, ev->node, ev->code,
			co_emcy_text(ev->code));
		break;
	default:
		fprintf(f, PROG ": [%.6f s] %s node %u (code 0x%04X, detail 0x%08" PRIX32 ")\n", t,
			co_event_kind_name(ev->kind), ev->node, ev->code, ev->detail);
		break;
	}
}

static void print_fault(app_t *a)
{
	const app_fault_t *ft = app_fault(a);
	char where[64] = "";
	if (g_app.net && ft->move != 0xFFFFu && ft->move < g_net.n_prims)
		snprintf(where, sizeof where, ", MP '%s' (line %u)", g_net.prim[ft->move].name, g_net.prim[ft->move].line);
	else if (!g_app.net && ft->move != 0xFFFFu && ft->move < g_prog.n)
		snprintf(where, sizeof where, ", move %u (line %u)", ft->move + 1u, g_prog.move[ft->move].line);
	fprintf(stderr, PROG ": FAULT at %.6f s (cycle %" PRIu32 "%s): %s", (double)ft->time_us * 1e-6, ft->cycle,
		where, app_cause_name(ft->cause));
	if (ft->cause == APP_CAUSE_BUS || (ft->cause == APP_CAUSE_BOOT && ft->ev.kind != CO_EV_BOOT_DONE)) {
		const co_event_t *ev = &ft->ev;
		fprintf(stderr, ": %s, node %u", co_event_kind_name(ev->kind), ev->node);
		if (ev->kind == CO_EV_EMCY || ev->kind == CO_EV_DRIVE_FAULT)
			fprintf(stderr, ", 0x%04X %s", ev->code, co_emcy_text(ev->code));
		else if (ev->kind == CO_EV_SDO_ABORT)
			fprintf(stderr, ", 0x%04X:%u abort 0x%08" PRIX32 " %s", ev->code, ev->sub, ev->detail,
				co_sdo_abort_text(ev->detail));
		else if (ev->kind == CO_EV_TPDO_MISSING)
			fprintf(stderr, ", TPDO 0x%03X", ev->code);
	}
	if (ft->cause == APP_CAUSE_LIMIT || ft->cause == APP_CAUSE_IK)
		fprintf(stderr, " (joint %u)", ft->axis + 1u);
	fprintf(stderr, "\n");
}

/* ---------- log and trace ---------- */

typedef struct io {
	hal_can_chan_t ch;
	bool open;
	FILE *log, *trace;
	uint64_t frames_tx, frames_rx, send_fail;
} io_t;

static void to_hal(const co_frame_t *c, hal_can_frame_t *h, uint64_t now_us)
{
	memset(h, 0, sizeof *h);
	h->id = c->id;
	h->flags = c->flags;
	h->len = c->len;
	memcpy(h->data, c->data, c->len);
	h->ts_ns = now_us * 1000u;
}

static void to_co(const hal_can_frame_t *h, co_frame_t *c)
{
	c->id = h->id;
	c->flags = h->flags;
	c->len = h->len > CO_FRAME_MAX_DLEN ? (uint8_t)CO_FRAME_MAX_DLEN : h->len;
	memcpy(c->data, h->data, c->len);
}

static void log_frame(io_t *io, const co_frame_t *c, const char *dir, uint64_t now_us)
{
	if (!io->log)
		return;
	hal_can_frame_t h;
	to_hal(c, &h, now_us);
	char line[HAL_CAN_TEXT_MAX];
	if (hal_can_text_format_log(line, sizeof line, &h, dir) > 0)
		fprintf(io->log, "%s\n", line);
}

static void trace_cols(FILE *f, const char *name)
{
	for (int i = 1; i <= 6; i++)
		fprintf(f, ",%s%d", name, i);
}

static void trace_vals(FILE *f, const double *v, int digits)
{
	for (int i = 0; i < 6; i++) {
		fputc(',', f);
		if (isfinite(v[i]))
			fprintf(f, "%.*g", digits, v[i]);
		else
			fputs("nan", f);
	}
}

/* the MP controller's columns (--mp) */
static void trace_mp_header(FILE *f)
{
	fprintf(f, ",mp,mp_name,space,switch,sel");
	static const char *const names[] = {"c", "cv", "ca", "cj", "m", "vmax", "amax", "jmax", "sp", "F", "bv", "ba"};
	for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
		trace_cols(f, names[k]);
	fprintf(f, ",dist,din,dout,ef_x,ef_y,ef_z,ef_v,xa,ya,za");
}

static void trace_mp_line(FILE *f, const mpc_trace_t *t)
{
	const char *name = t->mp == MP_NEXT_SUCCESS ? "success"
			   : t->mp == MP_NEXT_ERROR ? "error"
			   : (t->mp >= 0 && t->mp < (int)g_net.n_prims) ? g_net.prim[t->mp].name : "";
	fprintf(f, ",%d,%s,%s,%s,%.6s", t->mp, name, t->joint ? "joint" : "task", mpc_switch_name(t->sw), t->sel);
	trace_vals(f, t->c, 12);
	trace_vals(f, t->cv, 12);
	trace_vals(f, t->ca, 12);
	trace_vals(f, t->cj, 9);
	trace_vals(f, t->m, 9);
	trace_vals(f, t->vmax, 6);
	trace_vals(f, t->amax, 6);
	trace_vals(f, t->jmax, 6);
	trace_vals(f, t->sp, 9);
	trace_vals(f, t->ft, 6);
	trace_vals(f, t->bv, 12);
	trace_vals(f, t->ba, 12);
	if (isfinite(t->dist_m))
		fprintf(f, ",%.6g", t->dist_m);
	else
		fputs(",nan", f);
	fprintf(f, ",%u,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", t->din, t->dout, t->ef_p[0], t->ef_p[1], t->ef_p[2],
		t->ef_v, t->tcp_act[0], t->tcp_act[1], t->tcp_act[2]);
}

static void trace_header(FILE *f, bool mp)
{
	fprintf(f, "cycle,t_s,state,move,switched,cart,ik_flags");
	for (int i = 1; i <= 6; i++)
		fprintf(f, ",q%d", i);
	for (int i = 1; i <= 6; i++)
		fprintf(f, ",dq%d", i);
	for (int i = 1; i <= 6; i++)
		fprintf(f, ",ddq%d", i);
	for (int i = 1; i <= 6; i++)
		fprintf(f, ",qa%d", i);
	fprintf(f, ",x,y,z,rx,ry,rz");
	if (mp)
		trace_mp_header(f);
	fputc('\n', f);
}

static void trace_line(FILE *f, const app_trace_t *t, double cycle_s, bool mp)
{
	fprintf(f, "%" PRIu32 ",%.6f,%s,%d,%d,%d,%" PRIu32, t->cycle, (double)t->cycle * cycle_s, app_state_name(t->state),
		t->move, t->switched ? 1 : 0, t->cart ? 1 : 0, t->ik_flags);
	for (int i = 0; i < 6; i++)
		fprintf(f, ",%.17g", t->q[i]);
	for (int i = 0; i < 6; i++)
		fprintf(f, ",%.17g", t->dq[i]);
	for (int i = 0; i < 6; i++)
		fprintf(f, ",%.17g", t->ddq[i]);
	for (int i = 0; i < 6; i++)
		fprintf(f, ",%.9g", t->q_act[i]);
	for (int i = 0; i < 6; i++)
		fprintf(f, ",%.12g", t->x[i]);
	if (mp) {
		static mpc_trace_t idle = {0};
		const mpc_trace_t *m = app_mp_trace(&g_app);
		if (!m) {
			/* before the net starts: the joints at rest, nothing selected */
			idle.mp = -1;
			idle.joint = true;
			idle.sw = -1;
			memcpy(idle.sel, "PPPPPP", 6);
			for (int i = 0; i < 6; i++) {
				idle.c[i] = idle.m[i] = t->q[i];
				idle.ft[i] = (double)NAN;
			}
			idle.dist_m = (double)NAN;
			m = &idle;
		}
		trace_mp_line(f, m);
	}
	fputc('\n', f);
}

/* sends a step's frames, all at once (hal_can_send_batch: one datagram on
 * simbus); a frame the HAL refuses is counted and reported, the rest go on */
static int send_all(io_t *io, const co_txq_t *tx, uint64_t now_us)
{
	static hal_can_frame_t h[sizeof tx->f / sizeof tx->f[0]];
	for (uint16_t i = 0; i < tx->n; i++) {
		to_hal(&tx->f[i], &h[i], now_us);
		h[i].ts_ns = 0;
	}
	size_t i = 0;
	for (uint32_t guard = 0; i < tx->n && guard <= tx->n; guard++) {
		size_t sent = 0;
		const int rc = hal_can_send_batch(&io->ch, &h[i], tx->n - i, 100000, &sent);
		for (size_t k = 0; k < sent; k++) {
			io->frames_tx++;
			log_frame(io, &tx->f[i + k], "tx", now_us);
		}
		i += sent;
		if (rc == 0)
			break;
		io->send_fail++;
		fprintf(stderr, PROG ": send of 0x%03" PRIX32 " failed: %s\n", h[i].id, primo_strerror(rc));
		if (rc == PRIMO_ECLOSED || rc == PRIMO_EIO)
			return rc;
		i++; /* refused: counted, the next ones still go */
	}
	return 0;
}

/* ---------- the run ---------- */

static int run(const opts_t *o, app_cfg_t *cfg)
{
	io_t io;
	memset(&io, 0, sizeof io);
	hal_can_config_t cc = {o->can, "primo-ctrl", false};
	char msg[200];
	if (hal_can_open_msg(&io.ch, &cc, msg, sizeof msg) != 0) {
		fprintf(stderr, PROG ": %s\n", msg);
		return 1;
	}
	if (o->log && !(io.log = fopen(o->log, "w"))) {
		fprintf(stderr, PROG ": %s: %s\n", o->log, strerror(errno));
		hal_can_close(&io.ch);
		return 1;
	}
	if (o->trace && !(io.trace = fopen(o->trace, "w"))) {
		fprintf(stderr, PROG ": %s: %s\n", o->trace, strerror(errno));
		hal_can_close(&io.ch);
		return 1;
	}
	/* the log is flushed once per step (after its frames were sent): every
	 * line whole and on disk up to a crash, one write per cycle */
	static char logbuf[1 << 16];
	if (io.log)
		setvbuf(io.log, logbuf, _IOFBF, sizeof logbuf);
	if (io.trace)
		trace_header(io.trace, o->mp != NULL);
	int rc;
	if (init_app(o, cfg))
		return 1;
	if (o->realtime) {
		char rtmsg[200];
		const int got = hal_board_rt_setup(o->rt_prio, rtmsg, sizeof rtmsg);
		if (got != 3)
			fprintf(stderr, PROG ": realtime: %s\n", rtmsg);
	}
	if (!o->quiet)
		printf(PROG ": %s, %s profile, cycle %" PRIu32 " us, %s%u %s, on %s\n",
		       o->realtime ? "realtime" : "lockstep", o->profile == CO_PROFILE_FD ? "fd" : "classic",
		       o->cycle_us, o->mp ? "an MP net of " : "", o->mp ? g_net.n_prims : g_prog.n,
		       o->mp ? "MPs" : "moves", o->can);
	fflush(stdout);

	static co_frame_t rx[MAX_RX];    /* frames for the next step */
	static co_frame_t rxlog[MAX_RX]; /* frames already fed (lockstep), to log */
	size_t nlog = 0;
	uint32_t lock_cycles = 0;
	static co_txq_t tx;
	uint64_t now = 0, t_boot_end = 0;
	const uint64_t t0 = hal_board_now_us();
	uint64_t next_wake = 0;
	uint32_t cycles = 0, finish_cycles = 0;
	uint64_t lat_max = 0, lat_sum = 0, late = 0, lat_n = 0;
	static uint32_t lat_hist[1001]; /* µs buckets, the last one is ">= 1000" */
	bool stop_sent = false, fault_printed = false, max_reached = false;
	uint32_t empty_run = 0;
	int exit_rc = 0;
	size_t nrx = 0;
	for (;;) {
		if (g_sig && !stop_sent) {
			fprintf(stderr, PROG ": signal %d: stopping the arm\n", (int)g_sig);
			app_request_stop(&g_app, now);
			stop_sent = true;
			g_sig = 0;
		} else if (g_sig && stop_sent) {
			fprintf(stderr, PROG ": second signal: exit now\n");
			exit_rc = 1;
			break;
		}
		if (o->max_cycles && cycles >= o->max_cycles && !stop_sent) {
			app_request_stop(&g_app, now);
			stop_sent = true;
			max_reached = true;
		}
		hal_can_status_t st;
		if (hal_can_get_status(&io.ch, &st) == 0)
			co_master_bus_state(app_master(&g_app), (int)st.state, now);
		const bool was_cyclic = app_cyclic(&g_app);
		app_step(&g_app, now, rx, nrx, &tx);
		for (size_t i = 0; i < nrx; i++)
			log_frame(&io, &rx[i], "rx", now);
		for (size_t i = 0; i < nlog; i++)
			log_frame(&io, &rxlog[i], "rx", now);
		nrx = nlog = 0;
		if (was_cyclic) {
			cycles++;
			if (io.trace)
				trace_line(io.trace, app_trace(&g_app), cfg->cycle_s, o->mp != NULL);
		}
		co_event_t ev;
		while (app_event_pop(&g_app, &ev) == 0)
			print_event(&ev, o);
		const enum app_state s = app_state(&g_app);
		if (s == APP_FAULT && !fault_printed && app_fault(&g_app)->cause != APP_CAUSE_COMMAND) {
			print_fault(&g_app);
			fault_printed = true;
		}
		rc = send_all(&io, &tx, now);
		if (rc) {
			fprintf(stderr, PROG ": the bus is gone (%s)\n", primo_strerror(rc));
			exit_rc = 1;
			break;
		}
		if (io.log)
			fflush(io.log);
		if (s == APP_FAULT || s == APP_DONE) {
			/* a few cycles more so that the drives take the last command */
			const bool over = s == APP_DONE ? app_finished(&g_app) : ++finish_cycles > 20u;
			if (over || !app_cyclic(&g_app)) {
				exit_rc = s == APP_DONE ? 0 : 1;
				if (s == APP_DONE && !o->quiet && o->mp)
					printf(PROG ": MP net done: success, %" PRIu32 " cycles\n", cycles);
				else if (s == APP_DONE && !o->quiet)
					printf(PROG ": program done: %u moves, %" PRIu32 " cycles\n", g_prog.n, cycles);
				if (s == APP_FAULT && app_fault(&g_app)->cause == APP_CAUSE_COMMAND && max_reached) {
					printf(PROG ": stopped after --max-cycles %" PRIu32 "; arm at rest, drives quick-stopped\n",
					       o->max_cycles);
					exit_rc = 0;
				} else if (s == APP_FAULT && app_fault(&g_app)->cause == APP_CAUSE_COMMAND)
					fprintf(stderr, PROG ": stopped on request; arm at rest, drives quick-stopped\n");
				else if (s == APP_FAULT && app_fault(&g_app)->cause == APP_CAUSE_BOOT)
					fprintf(stderr, PROG ": the boot failed: no drive was enabled\n");
				else if (s == APP_FAULT)
					fprintf(stderr, PROG ": arm at rest, drives quick-stopped\n");
				break;
			}
		}

		/* wait for the next step's frames */
		if (app_cyclic(&g_app)) {
			if (t_boot_end == 0)
				t_boot_end = now;
			if (!o->realtime) {
				/* after cycles in a row without any frame (the plant is gone:
				 * the fault is raised by then), 2 ms: the stop runs on */
				const int32_t tmo_us = (int32_t)(empty_run >= 3u ? 2000u : o->rx_timeout_ms * 1000u);
				const size_t nlog0 = nlog;
				const uint64_t deadline = hal_board_now_us() + (uint64_t)tmo_us;
				/* the time of the next step: exactly one cycle per SYNC */
				const uint64_t next_now = t_boot_end + (uint64_t)(++lock_cycles) * cfg->bus.cycle_us;
				bool closed = false;
				while (!app_inputs_complete(&g_app)) {
					const uint64_t wnow = hal_board_now_us();
					if (wnow >= deadline)
						break;
					hal_can_frame_t h;
					int r = hal_can_recv(&io.ch, &h, (int32_t)(deadline - wnow));
					if (r == 0) {
						/* fed at once (to see the working counter complete),
						 * logged with the step that closes the cycle */
						co_frame_t c;
						to_co(&h, &c);
						app_rx(&g_app, &c, next_now);
						if (nlog < MAX_RX)
							rxlog[nlog++] = c;
						io.frames_rx++;
					} else if (r == PRIMO_ECLOSED || r == PRIMO_EIO) {
						closed = true;
						break;
					} else if (r != PRIMO_ETIMEDOUT && r != PRIMO_EAGAIN) {
						break;
					}
				}
				empty_run = nlog == nlog0 ? empty_run + 1u : 0u;
				if (closed) {
					fprintf(stderr, PROG ": the bus is gone (the hub closed the connection)\n");
					exit_rc = 1;
					break;
				}
				now = next_now;
			} else {
				if (next_wake == 0)
					next_wake = hal_board_now_us() + cfg->bus.cycle_us;
				hal_board_sleep_until(next_wake);
				const uint64_t w = hal_board_now_us();
				const uint64_t lat = w > next_wake ? w - next_wake : 0;
				lat_hist[lat > 1000 ? 1000 : lat]++;
				lat_sum += lat;
				lat_n++;
				if (lat > lat_max)
					lat_max = lat;
				if (lat > cfg->bus.cycle_us / 2)
					late++;
				next_wake += cfg->bus.cycle_us;
				if (w > next_wake + 10u * cfg->bus.cycle_us)
					next_wake = w + cfg->bus.cycle_us;
				hal_can_frame_t h;
				int r;
				while (nrx < MAX_RX && (r = hal_can_recv(&io.ch, &h, 0)) == 0) {
					to_co(&h, &rx[nrx++]);
					io.frames_rx++;
				}
				now = w - t0;
			}
		} else {
			/* boot: one frame per step */
			hal_can_frame_t h;
			int r = hal_can_recv(&io.ch, &h, o->realtime ? 1000 : IDLE_JUMP_US);
			const uint64_t wnow = hal_board_now_us();
			if (r == 0) {
				to_co(&h, &rx[nrx++]);
				io.frames_rx++;
			} else if (r == PRIMO_ECLOSED || r == PRIMO_EIO) {
				fprintf(stderr, PROG ": the bus is gone (%s)\n", primo_strerror(r));
				exit_rc = 1;
				break;
			}
			if (o->realtime)
				now = wnow - t0 > now ? wnow - t0 : now + 1;
			else
				now += r == 0 ? 1u : (uint64_t)IDLE_JUMP_US;
		}
	}
	if (o->realtime) {
		uint64_t acc = 0, p50 = 0, p99 = 0;
		for (int i = 0; i <= 1000; i++) {
			acc += lat_hist[i];
			if (!p50 && acc * 2 >= lat_n)
				p50 = (uint64_t)i;
			if (!p99 && acc * 100 >= lat_n * 99)
				p99 = (uint64_t)i;
		}
		printf(PROG ": realtime: %" PRIu64 " wake-ups, latency p50 %" PRIu64 " us, p99 %" PRIu64
		       " us, max %" PRIu64 " us, mean %.1f us; %" PRIu64 " deadline misses (> half a cycle late)\n",
		       lat_n, p50, p99, lat_max, lat_n ? (double)lat_sum / (double)lat_n : 0.0, late);
	}
	const co_master_stats_t *ms = co_master_stats(app_master(&g_app));
	const app_stats_t *as = app_stats(&g_app);
	if (o->stats || !o->quiet) {
		printf(PROG ": %" PRIu32 " cycles, TPDOs missing %" PRIu32 ", late %" PRIu32 ", EMCY %" PRIu32
		       ", SDO %" PRIu32 " (aborts %" PRIu32 ", timeouts %" PRIu32 "), frames rx %" PRIu64 " tx %" PRIu64
		       ", send failures %" PRIu64 ", switches %" PRIu32 ", IK damped %" PRIu32
		       ", Cartesian plans slowed for the joint limits %" PRIu32 ", OTG fallbacks %" PRIu32 "\n",
		       ms->cycles, ms->tpdo_missing, ms->tpdo_late, ms->emcy, ms->sdo_requests, ms->sdo_aborts,
		       ms->sdo_timeouts, io.frames_rx, io.frames_tx, io.send_fail, as->switches, as->ik_dls_cycles,
		       as->cart_slowed, as->otg_errors);
	}
	fflush(stdout);
	if (io.log)
		fclose(io.log);
	if (io.trace)
		fclose(io.trace);
	hal_can_close(&io.ch);
	return exit_rc;
}

/* ---------- replay ---------- */

static int replay(const opts_t *o, app_cfg_t *cfg)
{
	FILE *f = fopen(o->replay, "r");
	if (!f) {
		fprintf(stderr, PROG ": %s: %s\n", o->replay, strerror(errno));
		return 1;
	}
	if (init_app(o, cfg)) {
		fclose(f);
		return 1;
	}
	static co_frame_t rx[MAX_RX];
	static co_frame_t want[CO_TXQ_LEN * 4];
	size_t nrx = 0, nwant = 0;
	uint64_t ts = 0, steps = 0, compared = 0, lineno = 0, step_line = 0;
	bool have_step = false;
	uint64_t step_ns_sum = 0, step_ns_max = 0, step_n = 0, step_max_at = 0;
	static uint32_t step_hist[1000]; /* µs buckets */
	char line[512];
	int result = 0;
	/* a step = the log lines of one timestamp: its rx, then its tx */
	for (bool eof = false; !eof && result == 0;) {
		hal_can_frame_t h;
		char iface[16];
		bool got = false;
		if (fgets(line, sizeof line, f)) {
			lineno++;
			if (line[0] == '\n' || line[0] == '#')
				continue;
			if (hal_can_text_parse_log(line, &h, iface, sizeof iface) != 0) {
				fprintf(stderr, PROG ": %s:%" PRIu64 ": not a candump -L line\n", o->replay, lineno);
				result = 1;
				break;
			}
			got = true;
		} else {
			eof = true;
		}
		const uint64_t lts = got ? h.ts_ns / 1000u : 0;
		if (have_step && (!got || lts != ts)) {
			static co_txq_t tx;
			const bool cyc = app_cyclic(&g_app);
			const uint64_t w0 = hal_board_now_ns();
			app_step(&g_app, ts, rx, nrx, &tx);
			const uint64_t dw = hal_board_now_ns() - w0;
			if (cyc) {
				step_ns_sum += dw;
				step_n++;
				if (dw > step_ns_max) {
					step_ns_max = dw;
					step_max_at = ts;
				}
				step_hist[dw / 1000u > 999u ? 999u : dw / 1000u]++;
			}
			steps++;
			size_t k = 0;
			for (; k < tx.n && k < nwant; k++) {
				const co_frame_t *a = &tx.f[k], *b = &want[k];
				if (a->id != b->id || a->len != b->len || (a->flags & 0x1Fu) != (b->flags & 0x1Fu) ||
				    memcmp(a->data, b->data, a->len) != 0) {
					hal_can_frame_t ha, hb;
					to_hal(a, &ha, ts);
					to_hal(b, &hb, ts);
					char sa[HAL_CAN_TEXT_MAX], sb[HAL_CAN_TEXT_MAX];
					hal_can_text_format_frame(sa, sizeof sa, &ha);
					hal_can_text_format_frame(sb, sizeof sb, &hb);
					fprintf(stderr,
						PROG ": replay differs at %.6f s (log line %" PRIu64 "): the log sent %s, the firmware sends %s\n",
						(double)ts * 1e-6, step_line, sb, sa);
					result = 1;
					break;
				}
				compared++;
			}
			if (result == 0 && tx.n != nwant) {
				fprintf(stderr, PROG ": replay differs at %.6f s (log line %" PRIu64 "): the log sent %zu frames, the firmware sends %u\n",
					(double)ts * 1e-6, step_line, nwant, tx.n);
				result = 1;
			}
			nrx = nwant = 0;
			have_step = false;
		}
		if (!got)
			break;
		if (!have_step) {
			ts = lts;
			have_step = true;
			step_line = lineno;
		}
		co_frame_t c;
		to_co(&h, &c);
		if (!strcmp(iface, "rx")) {
			if (nwant) {
				fprintf(stderr, PROG ": %s:%" PRIu64 ": an rx line after the tx lines of the same step\n",
					o->replay, lineno);
				result = 1;
				break;
			}
			if (nrx < MAX_RX)
				rx[nrx++] = c;
		} else if (!strcmp(iface, "tx")) {
			if (nwant < sizeof want / sizeof want[0])
				want[nwant++] = c;
		} else {
			fprintf(stderr, PROG ": %s:%" PRIu64 ": interface '%s' (expected rx or tx: a primo-ctrl --log)\n",
				o->replay, lineno, iface);
			result = 1;
			break;
		}
	}
	fclose(f);
	if (result == 0)
		printf(PROG ": replay of %s: %" PRIu64 " steps, %" PRIu64 " frames sent, all equal bit for bit; final state %s\n",
		       o->replay, steps, compared, app_state_name(app_state(&g_app)));
	if (result == 0 && o->stats && step_n) {
		uint64_t acc = 0, p99 = 0;
		for (int i = 0; i < 1000; i++) {
			acc += step_hist[i];
			if (acc * 100 >= step_n * 99) {
				p99 = (uint64_t)i + 1u;
				break;
			}
		}
		printf(PROG ": cycle compute (app_step of the cyclic phase, %" PRIu64 " cycles): mean %.2f us, "
		       "p99 < %" PRIu64 " us, max %.2f us (at %.6f s)\n",
		       step_n, (double)step_ns_sum / (double)step_n * 1e-3, p99, (double)step_ns_max * 1e-3,
		       (double)step_max_at * 1e-6);
	}
	return result;
}

/* a joint target within the planning limits, else the file's line and what
 * is out (who: "joint 2", "MP 'home': q2") */
static bool target_ok(const char *path, unsigned line, const char *who, double q, const app_cfg_t *cfg, int i)
{
	if (q >= cfg->q_min_rad[i] && q <= cfg->q_max_rad[i])
		return true;
	fprintf(stderr, "%s:%u: %s target %.3f deg outside its limits [%.3f, %.3f] deg\n", path, line, who,
		q * 180 / M_PI, cfg->q_min_rad[i] * 180 / M_PI, cfg->q_max_rad[i] * 180 / M_PI);
	return false;
}

static bool moves_targets_ok(const char *path, const app_cfg_t *cfg)
{
	for (uint16_t k = 0; k < g_prog.n; k++) {
		const app_move_t *mv = &g_prog.move[k];
		for (int i = 0; mv->kind == APP_MOVE_JOINT && i < PRIMO_MAX_AXES; i++) {
			char who[32];
			snprintf(who, sizeof who, "joint %d", i + 1);
			if (!target_ok(path, mv->line, who, mv->q_rad[i], cfg, i))
				return false;
		}
	}
	return true;
}

/* the pose targets of the joint MPs */
static bool mp_targets_ok(const char *path, const app_cfg_t *cfg)
{
	for (uint16_t k = 0; k < g_net.n_prims; k++) {
		const mp_prim_t *p = &g_net.prim[k];
		for (int i = 0; p->space == MP_SPACE_JOINT && i < PRIMO_MAX_AXES; i++) {
			const mp_dof_t *d = &p->dof[i];
			for (uint8_t l = 0; l < d->n; l++) {
				const mp_setpoint_t *sp = &g_net.sp[d->first + l];
				char who[MP_NAME_MAX + 16];
				snprintf(who, sizeof who, "MP '%s': q%d", p->name, i + 1);
				if (sp->ctrl == MP_CTRL_POSE && !sp->hold && !target_ok(path, p->line, who, sp->target, cfg, i))
					return false;
			}
		}
	}
	return true;
}

int main(int argc, char **argv)
{
	opts_t o;
	int rc = parse_args(argc, argv, &o);
	if (rc)
		return rc;
	if (kin_model_init(&g_km) != 0) {
		fprintf(stderr, PROG ": the kinematics table is not a 6R arm with a spherical wrist\n");
		return 1;
	}
	if (o.mp ? load_mp(o.mp) : load_moves(o.moves))
		return 1;
	static app_cfg_t cfg;
	app_cfg_default(&cfg, &g_km, o.profile, o.cycle_us);
	if (o.max_missed)
		cfg.bus.max_missed_tpdo = (uint8_t)o.max_missed;
	cfg.bus.sync_first = !o.realtime;
	if (o.mp) {
		/* an MP net: a silent or faulty sensor makes its controller
		 * unavailable (the next level takes over), it does not stop the arm */
		for (int i = 0; i < cfg.bus.n_nodes; i++)
			if (cfg.bus.node[i].kind != CO_NODE_DRIVE)
				cfg.bus.node[i].required = false;
		/* the tool's I/O and the conveyor's encoder (not required either) */
		if (!o.no_io)
			co_master_cfg_add_cell_io(&cfg.bus);
	}
	if (o.mp ? !mp_targets_ok(o.mp, &cfg) : !moves_targets_ok(o.moves, &cfg))
		return 1;
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
	if (o.replay)
		return replay(&o, &cfg);
	return run(&o, &cfg);
}
