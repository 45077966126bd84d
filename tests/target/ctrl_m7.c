/*
 * tests/target/ctrl_m7.c — the controller firmware (firmware/app) on the
 * Cortex-M7: the board's main loop in lockstep, the way hal/linux/primo_ctrl.c
 * runs it on Linux, with the CAN link over SLCAN (UART0, primo-slcan on the
 * host) — classic CAN only, so the classic profile.
 *
 *   run-m7.sh --uart-socket PATH ctrl_m7.elf MOVES_FILE CYCLE_US
 *   run-m7.sh --uart-socket PATH ctrl_m7_NET.elf MP_FILE CYCLE_US
 *
 * The moves file is read from the host (semihosting). Built with CM7_MP_NET
 * (mk/target.mk: ctrl_m7_NET.elf for tools/mp/NET.mp), the image runs the MP
 * net in its flash instead (hal/cortex-m/cm_mp_net.h: parsed at build time);
 * the MP file named is read only to check that it is the one the image
 * holds (its length and hash), so a stale image is refused. Time passed to the
 * firmware: during boot 1 us per step, plus 20 ms when no frame came for a
 * long wait (so that the boot's timeouts fire, as primo-ctrl does on the
 * wall clock); then exactly one cycle per SYNC: deterministic, so that its
 * RPDOs can be compared with the host build's. The console gets the
 * program's end and its counts, and the cycle timer's count of the worst and
 * the mean cycle (the firmware's work of a cycle: app_rx() of its frames and
 * app_step(); the waiting is not counted) with the timer's calibration —
 * instructions when qemu runs with -icount; the MP image also gives the
 * OTG's share of the worst cycle. Exit status 0 when the program is done.
 */
#include <stdint.h>
#include <string.h>

#include "app/app.h"
#include "cm_board.h"
#ifdef CM7_MP_NET
#include "cm_mp_net.h"
#endif

#define MOVES_MAX 2048u /* the moves program, read whole (demo.moves: 963 bytes) */
#define CMDLINE_MAX 256u
#define RX_MAX 1u /* boot: one frame per step; cycles feed app_rx() directly */
#define IDLE_JUMP_US 20000u
#define BOOT_IDLE_POLLS 2000000u  /* no frame for this many polls: 20 ms pass */
#define CYCLE_RX_POLLS 200000000u /* a cycle's TPDOs must come within this */
#define MAX_STEPS 100000000ul
#define CALIB_ITERS 100000u /* x 2 instructions (subs, bne) */

static app_t g_app;
static kin_model_t g_km;
#ifdef CM7_MP_NET
static mpc_t g_mpc;
#else
static app_program_t g_prog;
static char g_moves[MOVES_MAX];
#endif
static app_cfg_t g_cfg;
static cm_uart_t g_uart;
static cm_can_t g_can;
static co_frame_t g_rx[RX_MAX];
static co_txq_t g_tx;

static void say(const char *s)
{
	cm_console_puts(s);
}

#ifdef CM7_MP_NET
/* The OTG's share of a cycle: the MP image links with --wrap for the two
 * calls mpc makes into the OTG (a plan, otg_calculate; a plan and a sample,
 * otg_cycle), and these count their ticks. The firmware is unchanged. */
static uint32_t g_otg_ticks;

int __real_otg_calculate(const otg_input_t *in, otg_traj_t *out);
int __wrap_otg_calculate(const otg_input_t *in, otg_traj_t *out);
int __real_otg_cycle(const otg_input_t *in, double dt, otg_traj_t *tr, otg_state_t *next);
int __wrap_otg_cycle(const otg_input_t *in, double dt, otg_traj_t *tr, otg_state_t *next);

int __wrap_otg_calculate(const otg_input_t *in, otg_traj_t *out)
{
	const uint32_t t0 = cm_cycles_now();
	const int r = __real_otg_calculate(in, out);
	g_otg_ticks += cm_cycles_since(t0);
	return r;
}

int __wrap_otg_cycle(const otg_input_t *in, double dt, otg_traj_t *tr, otg_state_t *next)
{
	const uint32_t t0 = cm_cycles_now();
	const int r = __real_otg_cycle(in, dt, tr, next);
	g_otg_ticks += cm_cycles_since(t0);
	return r;
}
#endif

static bool to_co(const hal_can_frame_t *h, co_frame_t *c)
{
	if (h->len > CO_FRAME_MAX_DLEN) {
		return false;
	}
	c->id = h->id;
	c->flags = h->flags;
	c->len = h->len;
	memcpy(c->data, h->data, h->len);
	return true;
}

static int send_all(const co_txq_t *tx)
{
	for (uint16_t i = 0; i < tx->n; i++) {
		hal_can_frame_t h;
		memset(&h, 0, sizeof h);
		h.id = tx->f[i].id;
		h.flags = tx->f[i].flags;
		h.len = tx->f[i].len;
		memcpy(h.data, tx->f[i].data, h.len);
		const int rc = cm_can_send(&g_can, &h);
		if (rc != 0) {
			cm_console_u32("ctrl_m7: send failed, id ", h.id);
			say("\n");
			return rc;
		}
	}
	return 0;
}

/* "ctrl_m7 MOVES CYCLE_US": the moves file's path and the cycle */
static int args(char *cmd, const char **moves, uint32_t *cycle_us)
{
	char *w[3] = { 0 };
	int nw = 0;
	for (char *p = cmd; *p != '\0' && nw < 3; p++) {
		if (*p != ' ' && (p == cmd || p[-1] == '\0')) {
			w[nw++] = p;
		}
		if (*p == ' ') {
			*p = '\0';
		}
	}
	for (char *p = cmd; *p != '\0' || p < cmd + CMDLINE_MAX - 1u; p++) {
		if (*p == ' ') {
			*p = '\0';
		}
		if (*p == '\0' && p[1] == '\0') {
			break;
		}
	}
	if (nw < 3) {
		return -1;
	}
	uint32_t c = 0;
	for (const char *s = w[2]; *s != '\0'; s++) {
		if (*s < '0' || *s > '9' || c > 1000000u) {
			return -1;
		}
		c = c * 10u + (uint32_t)(*s - '0');
	}
	*moves = w[1];
	*cycle_us = c;
	return 0;
}

#ifdef CM7_MP_NET
/* the MP file's length and hash against the net in flash; 0 when they match */
static int check_net(int fd)
{
	char buf[256];
	uint32_t h = CM_FNV_BASIS, len = 0;
	for (uint32_t k = 0; k <= cm_mp_net_len / sizeof buf; k++) {
		const long n = cm_host_read(fd, buf, sizeof buf);
		if (n < 0) {
			return -1;
		}
		for (long i = 0; i < n; i++) {
			h = (h ^ (uint8_t)buf[i]) * CM_FNV_PRIME;
		}
		len += (uint32_t)n;
		if ((size_t)n < sizeof buf) {
			break;
		}
	}
	return len == cm_mp_net_len && h == cm_mp_net_hash ? 0 : 1;
}

/* as the host primo-ctrl: every joint MP's pose targets within the joints'
 * limits, else the first that is not, with its MP and line; 0 when all are */
static int net_targets_ok(const mp_net_t *net, const app_cfg_t *cfg)
{
	for (uint16_t k = 0; k < net->n_prims && k < MP_MAX_PRIMS; k++) {
		const mp_prim_t *p = &net->prim[k];
		for (int i = 0; p->space == MP_SPACE_JOINT && i < PRIMO_MAX_AXES; i++) {
			const mp_dof_t *d = &p->dof[i];
			for (uint8_t l = 0; l < d->n && l < MP_MAX_LEVELS; l++) {
				const mp_setpoint_t *sp = &net->sp[d->first + l];
				if (sp->ctrl != MP_CTRL_POSE || sp->hold ||
				    (sp->target >= cfg->q_min_rad[i] && sp->target <= cfg->q_max_rad[i])) {
					continue;
				}
				say("ctrl_m7: MP '");
				say(p->name);
				cm_console_u32("' (line ", p->line);
				cm_console_u32("): q", (uint32_t)i + 1u);
				say(" target outside its limits\n");
				return -1;
			}
		}
	}
	return 0;
}
#endif

static int load(void)
{
	static char cmd[CMDLINE_MAX];
	const char *path;
	uint32_t cycle_us;
	if (cm_host_cmdline(cmd, sizeof cmd) != 0 || args(cmd, &path, &cycle_us) != 0) {
#ifdef CM7_MP_NET
		say("ctrl_m7: usage: ctrl_m7_NET MP_FILE CYCLE_US (semihosting arguments)\n");
#else
		say("ctrl_m7: usage: ctrl_m7 MOVES_FILE CYCLE_US (semihosting arguments)\n");
#endif
		return -1;
	}
#ifdef CM7_MP_NET
	const int fd = cm_host_open(path, "rb");
	if (fd < 0) {
		say("ctrl_m7: cannot open the MP file\n");
		return -1;
	}
	const int same = check_net(fd);
	(void)cm_host_close(fd);
	if (same != 0) {
		say("ctrl_m7: the MP file is not the net in this image (");
		say(cm_mp_net_source);
		say(same < 0 ? "): read error\n" : "): rebuild with make TARGET=cortex-m7\n");
		return -1;
	}
	if (kin_model_init(&g_km) != 0) {
		say("ctrl_m7: the kinematic model does not initialise\n");
		return -1;
	}
	app_cfg_default(&g_cfg, &g_km, CO_PROFILE_CLASSIC, cycle_us);
	g_cfg.bus.sync_first = true; /* lockstep, as the host primo-ctrl */
	/* as the host primo-ctrl --mp: a silent or faulty sensor makes its
	 * controller unavailable, it does not stop the arm; the tool's I/O and
	 * the conveyor's encoder join the bus (not required either) */
	for (int i = 0; i < g_cfg.bus.n_nodes; i++) {
		if (g_cfg.bus.node[i].kind != CO_NODE_DRIVE) {
			g_cfg.bus.node[i].required = false;
		}
	}
	co_master_cfg_add_cell_io(&g_cfg.bus);
	g_cfg.mpc.trace_base_motion = false; /* no trace is written here */
	if (net_targets_ok(&cm_mp_net, &g_cfg) != 0) {
		return -1;
	}
	if (app_init_mp(&g_app, &g_cfg, &g_km, &cm_mp_net, &g_mpc) != 0) {
		say("ctrl_m7: bad configuration\n");
		return -1;
	}
	return 0;
#else
	const int fd = cm_host_open(path, "rb");
	if (fd < 0) {
		say("ctrl_m7: cannot open the moves file\n");
		return -1;
	}
	const long n = cm_host_read(fd, g_moves, sizeof g_moves);
	(void)cm_host_close(fd);
	if (n < 0 || (size_t)n == sizeof g_moves) {
		say("ctrl_m7: cannot read the moves file (or larger than 2 KiB)\n");
		return -1;
	}
	app_parse_err_t pe;
	if (kin_model_init(&g_km) != 0 || app_moves_parse(g_moves, (size_t)n, &g_prog, &pe) != 0) {
		cm_console_u32("ctrl_m7: moves file: error in line ", pe.line);
		say("\n");
		return -1;
	}
	app_cfg_default(&g_cfg, &g_km, CO_PROFILE_CLASSIC, cycle_us);
	g_cfg.bus.sync_first = true; /* lockstep, as the host primo-ctrl */
	if (app_init(&g_app, &g_cfg, &g_km, &g_prog) != 0) {
		say("ctrl_m7: bad configuration\n");
		return -1;
	}
	return 0;
#endif
}

int main(void)
{
	cm_uart_init(&g_uart, CM_UART0_BASE, 25000000u / 115200u);
	cm_can_init(&g_can, &g_uart, false);
	if (load() != 0) {
		return 1;
	}
	/* like an adapter: nothing goes on the bus before the host's 'O' */
	for (uint32_t polls = 0; !g_can.open; polls++) {
		hal_can_frame_t h;
		if (polls == CYCLE_RX_POLLS) {
			say("ctrl_m7: the host never opened the CAN channel (SLCAN 'O')\n");
			return 1;
		}
		(void)cm_can_recv(&g_can, &h, 64u);
	}
	say("ctrl_m7: lockstep, classic profile\n");
	cm_cycles_init();
	const uint32_t c0 = cm_cycles_now();
	uint32_t calib_n = CALIB_ITERS;
	__asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(calib_n) : : "cc");
	const uint32_t calib = cm_cycles_since(c0);
	uint32_t work = 0, worst = 0, worst_cycle = 0;
	uint32_t worst_steady = 0, worst_steady_cycle = 0, switches = 0; /* cycles without a switch */
#ifdef CM7_MP_NET
	uint32_t worst_otg = 0; /* the OTG's ticks in the worst cycle */
#endif
	bool net_started = false;
	uint64_t work_sum = 0;
	uint64_t now = 0, t_boot_end = 0;
	uint32_t lock_cycles = 0, cycles = 0, finish = 0, missing_waits = 0;
	size_t nrx = 0;
	int status = 1;
	for (unsigned long step = 0; step < MAX_STEPS; step++) {
		const bool was_cyclic = app_cyclic(&g_app);
		const uint32_t t_step = cm_cycles_now();
		app_step(&g_app, now, g_rx, nrx, &g_tx);
		work += cm_cycles_since(t_step);
		nrx = 0;
		if (was_cyclic) {
			cycles++;
			work_sum += work;
			if (work > worst) {
				worst = work;
				worst_cycle = cycles;
#ifdef CM7_MP_NET
				worst_otg = g_otg_ticks;
#endif
			}
			const mpc_trace_t *mt = app_mp_trace(&g_app);
			/* the net's start, an MP switch or a DOF's change of controller:
			 * the OTG plans anew */
			const bool switched = mt != (const mpc_trace_t *)0 && (mt->sw >= 0 || !net_started);
			net_started = mt != (const mpc_trace_t *)0;
			switches += switched ? 1u : 0u;
			if (!switched && work > worst_steady) {
				worst_steady = work;
				worst_steady_cycle = cycles;
			}
		}
		work = 0;
#ifdef CM7_MP_NET
		g_otg_ticks = 0;
#endif
		co_event_t ev;
		while (app_event_pop(&g_app, &ev) == 0) {
		}
		if (send_all(&g_tx) != 0) {
			break;
		}
		const enum app_state s = app_state(&g_app);
		if (s == APP_FAULT || s == APP_DONE) {
			/* the host primo-ctrl's end: done and settled, or 20 cycles after a fault */
			const bool over = s == APP_DONE ? app_finished(&g_app) : ++finish > 20u;
			if (over || !app_cyclic(&g_app)) {
				status = s == APP_DONE ? 0 : 1;
				say(s == APP_DONE ? "ctrl_m7: program done" : "ctrl_m7: FAULT, arm at rest");
				break;
			}
		}
		hal_can_frame_t h;
		if (app_cyclic(&g_app)) {
			if (t_boot_end == 0) {
				t_boot_end = now;
			}
			const uint64_t next_now = t_boot_end + (uint64_t)(++lock_cycles) * g_cfg.bus.cycle_us;
			uint32_t polls = 0;
			while (!app_inputs_complete(&g_app) && polls < CYCLE_RX_POLLS) {
				co_frame_t c;
				if (cm_can_recv(&g_can, &h, 64u) == 0 && to_co(&h, &c)) {
					const uint32_t t_rx = cm_cycles_now();
					app_rx(&g_app, &c, next_now);
					work += cm_cycles_since(t_rx);
				} else {
					polls++;
				}
			}
			missing_waits += app_inputs_complete(&g_app) ? 0u : 1u;
			now = next_now;
		} else {
			uint32_t polls = 0;
			while (polls < BOOT_IDLE_POLLS && cm_can_recv(&g_can, &h, 64u) != 0) {
				polls++;
			}
			if (polls < BOOT_IDLE_POLLS && to_co(&h, &g_rx[0])) {
				nrx = 1;
				now += 1u;
			} else {
				now += IDLE_JUMP_US;
			}
		}
	}
	cm_console_u32(", cycles ", cycles);
	cm_console_u32(", incomplete cycles ", missing_waits);
	cm_console_u32(", CAN rx ", g_can.rx_frames);
	cm_console_u32(" tx ", g_can.tx_frames);
	cm_console_u32(" errors ", g_can.rx_errors + g_can.tx_errors);
	cm_console_u32(", stack used ", (uint32_t)(cm_stack_size() - cm_stack_unused()));
	say("\n");
	cm_console_u32("ctrl_m7: worst cycle ticks ", worst);
	cm_console_u32(" (cycle ", worst_cycle);
	cm_console_u32("), mean ", cycles > 0 ? (uint32_t)(work_sum / cycles) : 0u);
	cm_console_u32(", calibration insns ", 2u * CALIB_ITERS);
	cm_console_u32(" ticks ", calib);
	say("\n");
#ifdef CM7_MP_NET
	say("ctrl_m7: start and switch cycles (MP or controller) ");
	cm_console_u32("", switches);
	cm_console_u32(", worst cycle without one ticks ", worst_steady);
	cm_console_u32(" (cycle ", worst_steady_cycle);
	cm_console_u32("), the worst cycle's OTG ticks ", worst_otg);
	say("\n");
#else
	(void)switches;
	(void)worst_steady_cycle;
	(void)net_started;
#endif
	return status;
}
