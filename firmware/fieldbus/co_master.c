/*
 * fieldbus/co_master.c — the CANopen master: boot (NMT reset communication,
 * boot-ups, identity check, SDO configuration, PDO verification/remapping,
 * NMT start), the SDO client (expedited both ways, segmented upload), the
 * cycle (SYNC, working counter, TPDO decoding, RPDOs of set-points), CiA 402
 * sequencing, the cell's CiA 401 I/O node and CiA 406 conveyor encoder
 * (event-driven and 1-in-10 TPDOs outside the working counter, the output
 * RPDO), and the fault monitors (EMCY, heartbeat, drive state,
 * following error, bus state, absurd inputs). No heap, no clock: time and
 * frames come in through the calls.
 */
#include <string.h>

#include "fieldbus/co_master.h"

/* boot steps */
enum { CO_STEP_READ_CHECK = 0, CO_STEP_READ_STR, CO_STEP_WRITE };
#define CO_STEPF_OPTIONAL 0x01u /* an abort skips the step */
#define CO_STEPF_IDENTITY 0x02u /* a mismatch is an identity error */
#define CO_STEPF_VERIFY 0x04u   /* a mismatch or abort: remap PDO slot `pdo` */
#define CO_STEPF_REMAP 0x08u    /* only when PDO slot `pdo` needs remapping */
#define CO_STEPF_COBID 0x10u    /* compare bits 31, 29 and 0-10 only */

/* SDO client states */
enum {
	CO_SDO_IDLE = 0,
	CO_SDO_WAIT_DL,   /* expedited download sent */
	CO_SDO_WAIT_UP,   /* upload initiate sent */
	CO_SDO_SEG_SEND,  /* next upload segment request to send */
	CO_SDO_WAIT_SEG,  /* upload segment request sent */
	CO_SDO_OK,        /* done; value / buf hold the result */
	CO_SDO_ABORTED,   /* the server aborted: value = code */
	CO_SDO_CLIENT_ABORT /* the client must abort: value = code */
};

/* TPDO kinds */
enum {
	CO_TP_DRV_C1 = 0, /* classic: 0x6041, 0x6064 */
	CO_TP_DRV_C2,     /* classic: 0x606C, 0x6077 */
	CO_TP_DRV_FD,     /* fd: 0x6041, 0x6064, 0x606C, 0x6077 */
	CO_TP_FT_C1,      /* classic: Fx, Fy / Fz, Tx / Ty, Tz */
	CO_TP_FT_C2,
	CO_TP_FT_C3,
	CO_TP_FT_FD,      /* fd: the six values and 0x2002 */
	CO_TP_DIST        /* 0x2100, 0x2101 */
};

/* latched conditions per node (an event each time one sets) */
#define CO_LATCH_HB 0x001u
#define CO_LATCH_NMT 0x002u
#define CO_LATCH_FAULT 0x004u
#define CO_LATCH_FOLLOW 0x008u
#define CO_LATCH_VEL 0x010u
#define CO_LATCH_JUMP 0x020u
#define CO_LATCH_SHORT 0x040u
#define CO_LATCH_RANGE 0x080u
#define CO_LATCH_DUP 0x100u
#define CO_LATCH_MISS 0x200u /* cell I/O / encoder: no TPDO for its liveness period */

#define CO_NMT_PREOP 0x7Fu
#define CO_NMT_OPERATIONAL 0x05u

#define PI_D 3.14159265358979323846

static const uint32_t map_drv_rpdo_c[] = {0x60400010u, 0x607A0020u};
static const uint32_t map_drv_rpdo_fd[] = {0x60400010u, 0x607A0020u, 0x60B10020u, 0x60B20010u};
static const uint32_t map_drv_t1_c[] = {0x60410010u, 0x60640020u};
static const uint32_t map_drv_t2_c[] = {0x606C0020u, 0x60770010u};
static const uint32_t map_drv_t1_fd[] = {0x60410010u, 0x60640020u, 0x606C0020u, 0x60770010u};
static const uint32_t map_ft_c[3][2] = {
	{0x20000120u, 0x20000220u}, {0x20000320u, 0x20000420u}, {0x20000520u, 0x20000620u}};
static const uint32_t map_ft_fd[] = {0x20000120u, 0x20000220u, 0x20000320u, 0x20000420u,
				     0x20000520u, 0x20000620u, 0x20020008u};
static const uint32_t map_dist[] = {0x21000020u, 0x21010008u};
static const uint32_t map_io_rpdo[] = {0x62000108u};
static const uint32_t map_io_tpdo[] = {0x60000108u};
static const uint32_t map_enc[] = {0x60040020u, 0x60300110u};
/* the encoder's measuring step 0x6005 the decoding assumes (nm) */
#define CO_ENC_STEP_NM 1000u

/* ---- small helpers ---- */

static bool is_finite(double x) { return x == x && x - x == 0.0; }

static double fabs_d(double x) { return x < 0.0 ? -x : x; }

static int32_t round_i32(double x) { return (int32_t)(x < 0.0 ? x - 0.5 : x + 0.5); }

static uint16_t get_u16(const uint8_t *d) { return (uint16_t)(d[0] | (d[1] << 8)); }

static uint32_t get_u32(const uint8_t *d)
{
	return (uint32_t)d[0] | ((uint32_t)d[1] << 8) | ((uint32_t)d[2] << 16) | ((uint32_t)d[3] << 24);
}

static int32_t get_i32(const uint8_t *d) { return (int32_t)get_u32(d); }

static void put_u16(uint8_t *d, uint16_t v)
{
	d[0] = (uint8_t)v;
	d[1] = (uint8_t)(v >> 8);
}

static void put_u32(uint8_t *d, uint32_t v)
{
	d[0] = (uint8_t)v;
	d[1] = (uint8_t)(v >> 8);
	d[2] = (uint8_t)(v >> 16);
	d[3] = (uint8_t)(v >> 24);
}

static double cycle_s(const co_master_t *m) { return (double)m->cfg.cycle_us * 1e-6; }

static void event(co_master_t *m, enum co_event_kind kind, bool fatal, uint8_t node, uint16_t code,
		  uint8_t sub, uint32_t detail, uint64_t now_us)
{
	if (m->ev_n >= CO_EVQ_LEN) {
		if (m->stats.events_dropped < UINT32_MAX)
			m->stats.events_dropped++;
		return;
	}
	co_event_t *e = &m->ev[(m->ev_head + m->ev_n) % CO_EVQ_LEN];
	m->ev_n++;
	e->kind = kind;
	e->fatal = fatal;
	e->node = node;
	e->sub = sub;
	e->code = code;
	e->detail = detail;
	e->time_us = now_us;
}

static void inc(uint32_t *c)
{
	if (*c < UINT32_MAX)
		(*c)++;
}

/* Are the events of node i during operation fatal? A drive's always; a
 * sensor's, the cell I/O node's and the encoder's only when their cfg says
 * `required` (else the inputs are marked not valid and the application
 * decides: an MP net's controller of that sensor becomes unavailable). */
static bool node_fatal(const co_master_t *m, int i)
{
	const co_node_cfg_t *n = &m->cfg.node[i];
	return n->kind == CO_NODE_DRIVE || n->required;
}

static co_frame_t *tx_slot(co_master_t *m, co_txq_t *tx)
{
	if (tx->n >= CO_TXQ_LEN)
		return NULL;
	co_frame_t *f = &tx->f[tx->n++];
	memset(f, 0, sizeof *f);
	inc(&m->stats.frames_tx);
	return f;
}

static int node_index(const co_master_t *m, uint32_t id)
{
	for (int i = 0; i < m->cfg.n_nodes; i++)
		if (m->cfg.node[i].id == id)
			return i;
	return -1;
}

/* 0x60C2: cycle = value x 10^index s, value 1..255, index -6..0 */
static bool period_code(uint32_t cycle_us, uint8_t *value, int8_t *index)
{
	uint32_t v = cycle_us;
	int idx = -6;
	for (int i = 0; i < 6 && v % 10u == 0u; i++) {
		v /= 10u;
		idx++;
	}
	if (v == 0u || v > 255u)
		return false;
	*value = (uint8_t)v;
	*index = (int8_t)idx;
	return true;
}

/* ---- configuration ---- */

void co_master_cfg_default(co_master_cfg_t *cfg, enum co_profile profile, uint32_t cycle_us)
{
	memset(cfg, 0, sizeof *cfg);
	cfg->n_nodes = PRIMO_MAX_AXES + 2;
	for (uint8_t a = 0; a < PRIMO_MAX_AXES; a++) {
		co_node_cfg_t *n = &cfg->node[a];
		n->id = (uint8_t)(a + 1u);
		n->kind = CO_NODE_DRIVE;
		n->axis = a;
		n->device_type = 0x00020192u;
		n->vendor_id = 0x000000A5u;
		n->product_code = 0x402u;
		n->required = true;
	}
	cfg->node[PRIMO_MAX_AXES] = (co_node_cfg_t){16u, CO_NODE_FT, 0u, 0x00000194u, 0x000000A5u, 0x404Fu, true};
	cfg->node[PRIMO_MAX_AXES + 1] = (co_node_cfg_t){17u, CO_NODE_DIST, 0u, 0x00000194u, 0x000000A5u, 0x404Du, true};
	cfg->n_axes = PRIMO_MAX_AXES;
	cfg->profile = profile;
	cfg->cycle_us = cycle_us;
	cfg->master_id = 0x7Fu;
	cfg->node_heartbeat_ms = 100u;
	cfg->master_heartbeat_ms = 100u;
	cfg->hb_timeout_us = 0u;
	cfg->boot_timeout_us = 2000000u;
	cfg->sdo_timeout_us = 100000u;
	cfg->sdo_retries = 2u;
	cfg->max_missed_tpdo = 3u;
	cfg->abort_connection = 1;
	for (int a = 0; a < PRIMO_MAX_AXES; a++) {
		cfg->units_per_rad[a] = 1048576.0 * 100.0 / (2.0 * PI_D);
		cfg->q_min_rad[a] = -PI_D;
		cfg->q_max_rad[a] = PI_D;
	}
	cfg->following_window_rad = 0.01;
	cfg->following_timeout_ms = 10u;
	cfg->max_abs_velocity_rad_s = 10.0;
}

void co_master_cfg_add_cell_io(co_master_cfg_t *cfg)
{
	if (cfg->n_nodes > CO_MAX_NODES - 2u) {
		cfg->n_nodes = 0u; /* refused by co_master_init */
		return;
	}
	cfg->node[cfg->n_nodes++] = (co_node_cfg_t){18u, CO_NODE_IO, 0u, 0x00030191u, 0x000000A5u, 0x0401u, false};
	cfg->node[cfg->n_nodes++] = (co_node_cfg_t){19u, CO_NODE_ENC, 0u, 0x00050196u, 0x000000A5u, 0x0406u, false};
}

static int check_cfg(const co_master_cfg_t *c)
{
	uint8_t v;
	int8_t ix;
	if (c->n_nodes == 0u || c->n_nodes > CO_MAX_NODES || c->n_axes > PRIMO_MAX_AXES)
		return PRIMO_EINVAL;
	if (c->profile != CO_PROFILE_CLASSIC && c->profile != CO_PROFILE_FD)
		return PRIMO_EINVAL;
	if (c->cycle_us < 100u || c->cycle_us > 1000000u || !period_code(c->cycle_us, &v, &ix))
		return PRIMO_EINVAL;
	if (c->master_id < 1u || c->master_id > 127u || c->boot_timeout_us == 0u || c->sdo_timeout_us == 0u)
		return PRIMO_EINVAL;
	if (c->abort_connection < 0 || c->abort_connection > 3)
		return PRIMO_EINVAL;
	if (!is_finite(c->following_window_rad) || c->following_window_rad < 0.0 ||
	    !is_finite(c->max_abs_velocity_rad_s) || c->max_abs_velocity_rad_s <= 0.0)
		return PRIMO_EINVAL;
	unsigned axes_seen = 0u, ft = 0u, dist = 0u, io = 0u, enc = 0u;
	for (int i = 0; i < c->n_nodes; i++) {
		const co_node_cfg_t *n = &c->node[i];
		if (n->id < 1u || n->id > 127u || (n->id == c->master_id && c->master_heartbeat_ms != 0u))
			return PRIMO_EINVAL;
		for (int j = 0; j < i; j++)
			if (c->node[j].id == n->id)
				return PRIMO_EINVAL;
		if (n->kind == CO_NODE_DRIVE) {
			if (n->axis >= c->n_axes || (axes_seen & (1u << n->axis)) != 0u)
				return PRIMO_EINVAL;
			axes_seen |= 1u << n->axis;
		} else if (n->kind == CO_NODE_FT) {
			ft++;
		} else if (n->kind == CO_NODE_DIST) {
			dist++;
		} else if (n->kind == CO_NODE_IO) {
			io++;
		} else if (n->kind == CO_NODE_ENC) {
			enc++;
		} else {
			return PRIMO_EINVAL;
		}
	}
	if (axes_seen != (1u << c->n_axes) - 1u || ft > 1u || dist > 1u || io > 1u || enc > 1u)
		return PRIMO_EINVAL;
	for (int a = 0; a < c->n_axes; a++) {
		const double u = c->units_per_rad[a], lo = c->q_min_rad[a], hi = c->q_max_rad[a];
		if (!is_finite(u) || u <= 0.0 || !is_finite(lo) || !is_finite(hi) || !(lo < hi))
			return PRIMO_EINVAL;
		if (fabs_d(lo * u) > 2147483000.0 || fabs_d(hi * u) > 2147483000.0 ||
		    c->following_window_rad * u > 4294967000.0 || c->max_abs_velocity_rad_s * u > 2147483000.0)
			return PRIMO_EINVAL;
	}
	return 0;
}

/* ---- the boot sequence of a node ---- */

static void add_step(co_node_state_t *ns, uint8_t op, uint16_t index, uint8_t sub, uint8_t len,
		     uint32_t value, uint8_t pdo, uint8_t flags)
{
	if (ns->n_steps >= CO_BOOT_MAX_SDO)
		return; /* cannot happen: the longest sequence is below the bound (checked in init) */
	co_step_t *s = &ns->steps[ns->n_steps++];
	s->index = index;
	s->sub = sub;
	s->op = op;
	s->len = len;
	s->value = value;
	s->pdo = pdo;
	s->flags = flags;
}

/* The communication parameters of a PDO beyond its COB-ID: transmission
 * type (0x1x00:2), and for an event-driven TPDO its inhibit time (:3, 100 us)
 * and event timer (:5, ms) when `timers`. */
typedef struct co_pdo_comm {
	uint8_t type;
	bool timers;
	uint16_t inhibit_100us, event_ms;
} co_pdo_comm_t;

static const co_pdo_comm_t comm_sync1 = {1u, false, 0u, 0u};

/* Verify PDO `num` (1..4) of the node, and the steps that remap it when it
 * differs. The timers can be written only while the PDO is not valid: they
 * come between its COB-ID with bit 31 and the valid one. */
static void add_pdo_comm(co_node_state_t *ns, bool tpdo, unsigned num, uint32_t cob, const uint32_t *map,
			 unsigned n, uint8_t slot, const co_pdo_comm_t *pc)
{
	const uint16_t comm = (uint16_t)((tpdo ? 0x1800u : 0x1400u) + num - 1u);
	const uint16_t mapi = (uint16_t)(comm + 0x200u);
	add_step(ns, CO_STEP_READ_CHECK, comm, 1u, 4u, cob, slot, CO_STEPF_VERIFY | CO_STEPF_COBID);
	add_step(ns, CO_STEP_READ_CHECK, comm, 2u, 1u, pc->type, slot, CO_STEPF_VERIFY);
	if (pc->timers) {
		add_step(ns, CO_STEP_READ_CHECK, comm, 3u, 2u, pc->inhibit_100us, slot, CO_STEPF_VERIFY);
		add_step(ns, CO_STEP_READ_CHECK, comm, 5u, 2u, pc->event_ms, slot, CO_STEPF_VERIFY);
	}
	add_step(ns, CO_STEP_READ_CHECK, mapi, 0u, 1u, n, slot, CO_STEPF_VERIFY);
	for (unsigned i = 0; i < n; i++)
		add_step(ns, CO_STEP_READ_CHECK, mapi, (uint8_t)(i + 1u), 4u, map[i], slot, CO_STEPF_VERIFY);
	add_step(ns, CO_STEP_WRITE, comm, 1u, 4u, cob | 0x80000000u, slot, CO_STEPF_REMAP);
	add_step(ns, CO_STEP_WRITE, mapi, 0u, 1u, 0u, slot, CO_STEPF_REMAP);
	for (unsigned i = 0; i < n; i++)
		add_step(ns, CO_STEP_WRITE, mapi, (uint8_t)(i + 1u), 4u, map[i], slot, CO_STEPF_REMAP);
	add_step(ns, CO_STEP_WRITE, mapi, 0u, 1u, n, slot, CO_STEPF_REMAP);
	add_step(ns, CO_STEP_WRITE, comm, 2u, 1u, pc->type, slot, CO_STEPF_REMAP);
	if (pc->timers) {
		add_step(ns, CO_STEP_WRITE, comm, 3u, 2u, pc->inhibit_100us, slot, CO_STEPF_REMAP);
		add_step(ns, CO_STEP_WRITE, comm, 5u, 2u, pc->event_ms, slot, CO_STEPF_REMAP);
	}
	add_step(ns, CO_STEP_WRITE, comm, 1u, 4u, cob, slot, CO_STEPF_REMAP);
}

/* a PDO of the cycle: synchronous, every SYNC (type 1) */
static void add_pdo(co_node_state_t *ns, bool tpdo, unsigned num, uint32_t cob, const uint32_t *map,
		    unsigned n, uint8_t slot)
{
	add_pdo_comm(ns, tpdo, num, cob, map, n, slot, &comm_sync1);
}

/* Switch off TPDO `num` (1..4), which the profile does not use: its COB-ID
 * with bit 31 (not valid). A node without that PDO aborts: skipped. */
static void off_tpdo(co_node_state_t *ns, unsigned num, uint32_t id)
{
	const uint32_t cob = 0x180u + 0x100u * (num - 1u) + id;
	add_step(ns, CO_STEP_WRITE, (uint16_t)(0x1800u + num - 1u), 1u, 4u, cob | 0x80000000u, 0u, CO_STEPF_OPTIONAL);
}

static void add_tpdo(co_master_t *m, uint8_t node, uint16_t cob, uint8_t kind, uint8_t len)
{
	co_tpdo_t *t = &m->tpdo[m->n_tpdo++];
	memset(t, 0, sizeof *t);
	t->cob_id = cob;
	t->node = node;
	t->kind = kind;
	t->len = len;
}

static uint8_t n_identify_steps(const co_node_cfg_t *n)
{
	return (uint8_t)(2u + (n->vendor_id != 0u) + (n->product_code != 0u));
}

static void build_node(co_master_t *m, uint8_t i)
{
	const co_master_cfg_t *c = &m->cfg;
	const co_node_cfg_t *n = &c->node[i];
	co_node_state_t *ns = &m->node[i];
	const uint32_t id = n->id;
	const bool fd = c->profile == CO_PROFILE_FD;

	add_step(ns, CO_STEP_READ_CHECK, 0x1000u, 0u, 4u, n->device_type, 0u, CO_STEPF_IDENTITY);
	if (n->vendor_id != 0u)
		add_step(ns, CO_STEP_READ_CHECK, 0x1018u, 1u, 4u, n->vendor_id, 0u, CO_STEPF_IDENTITY);
	if (n->product_code != 0u)
		add_step(ns, CO_STEP_READ_CHECK, 0x1018u, 2u, 4u, n->product_code, 0u, CO_STEPF_IDENTITY);
	add_step(ns, CO_STEP_READ_STR, 0x1008u, 0u, 0u, 0u, 0u, CO_STEPF_OPTIONAL);
	/* n_identify_steps() counts the steps above */

	add_step(ns, CO_STEP_WRITE, 0x1017u, 0u, 2u, c->node_heartbeat_ms, 0u, 0u);
	if (c->master_heartbeat_ms != 0u)
		add_step(ns, CO_STEP_WRITE, 0x1016u, 1u, 4u,
			 ((uint32_t)c->master_id << 16) | (uint32_t)(3u * c->master_heartbeat_ms > 0xFFFFu
									  ? 0xFFFFu
									  : 3u * c->master_heartbeat_ms),
			 0u, 0u);
	if (n->kind == CO_NODE_DRIVE) {
		const double u = c->units_per_rad[n->axis];
		uint8_t pv = 1u;
		int8_t pi = -3;
		(void)period_code(c->cycle_us, &pv, &pi);
		add_step(ns, CO_STEP_WRITE, 0x6007u, 0u, 2u, (uint16_t)c->abort_connection, 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x60C2u, 1u, 1u, pv, 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x60C2u, 2u, 1u, (uint8_t)pi, 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x6060u, 0u, 1u, 8u, 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x6065u, 0u, 4u, (uint32_t)(c->following_window_rad * u + 0.5), 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x6066u, 0u, 2u, c->following_timeout_ms, 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x607Du, 1u, 4u, (uint32_t)round_i32(c->q_min_rad[n->axis] * u), 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x607Du, 2u, 4u, (uint32_t)round_i32(c->q_max_rad[n->axis] * u), 0u, 0u);
		if (fd) {
			add_pdo(ns, false, 1u, 0x200u + id, map_drv_rpdo_fd, 4u, 1u);
			add_pdo(ns, true, 1u, 0x180u + id, map_drv_t1_fd, 4u, 2u);
			add_tpdo(m, i, (uint16_t)(0x180u + id), CO_TP_DRV_FD, 12u);
			for (unsigned k = 2u; k <= 4u; k++)
				off_tpdo(ns, k, id);
		} else {
			add_pdo(ns, false, 1u, 0x200u + id, map_drv_rpdo_c, 2u, 1u);
			add_pdo(ns, true, 1u, 0x180u + id, map_drv_t1_c, 2u, 2u);
			add_pdo(ns, true, 2u, 0x280u + id, map_drv_t2_c, 2u, 3u);
			add_tpdo(m, i, (uint16_t)(0x180u + id), CO_TP_DRV_C1, 6u);
			add_tpdo(m, i, (uint16_t)(0x280u + id), CO_TP_DRV_C2, 6u);
			off_tpdo(ns, 3u, id);
			off_tpdo(ns, 4u, id);
		}
	} else if (n->kind == CO_NODE_FT) {
		if (fd) {
			add_pdo(ns, true, 1u, 0x180u + id, map_ft_fd, 7u, 1u);
			add_tpdo(m, i, (uint16_t)(0x180u + id), CO_TP_FT_FD, 25u);
			for (unsigned k = 2u; k <= 4u; k++)
				off_tpdo(ns, k, id);
		} else {
			for (unsigned k = 0; k < 3u; k++) {
				add_pdo(ns, true, k + 1u, 0x180u + 0x100u * k + id, map_ft_c[k], 2u, (uint8_t)(k + 1u));
				add_tpdo(m, i, (uint16_t)(0x180u + 0x100u * k + id), (uint8_t)(CO_TP_FT_C1 + k), 8u);
			}
			off_tpdo(ns, 4u, id);
		}
	} else if (n->kind == CO_NODE_DIST) {
		add_pdo(ns, true, 1u, 0x180u + id, map_dist, 2u, 1u);
		add_tpdo(m, i, (uint16_t)(0x180u + id), CO_TP_DIST, 5u);
		/* (the distance sensor has one TPDO) */
	} else if (n->kind == CO_NODE_IO) {
		/* on a device failure (the master's heartbeat lost, NMT stop or
		 * reset) every output takes its error value 0: tool off, belt stopped */
		static const co_pdo_comm_t rp = {255u, false, 0u, 0u};
		static const co_pdo_comm_t tp = {255u, true, CO_IO_INHIBIT_100US, CO_IO_EVENT_TIMER_MS};
		add_step(ns, CO_STEP_WRITE, 0x6206u, 1u, 1u, 0xFFu, 0u, 0u);
		add_step(ns, CO_STEP_WRITE, 0x6207u, 1u, 1u, 0x00u, 0u, 0u);
		add_pdo_comm(ns, false, 1u, 0x200u + id, map_io_rpdo, 1u, 1u, &rp);
		add_pdo_comm(ns, true, 1u, 0x180u + id, map_io_tpdo, 1u, 2u, &tp);
		/* its TPDO is event-driven: not one of the cycle's (m->tpdo) */
	} else {
		/* the encoder: its position in 1 um steps, or the decoding is wrong */
		static const co_pdo_comm_t tp = {(uint8_t)CO_ENC_SYNC_DIV, false, 0u, 0u};
		add_step(ns, CO_STEP_READ_CHECK, 0x6005u, 0u, 4u, CO_ENC_STEP_NM, 0u, CO_STEPF_IDENTITY);
		add_pdo_comm(ns, true, 1u, 0x180u + id, map_enc, 2u, 1u, &tp);
		/* one TPDO in CO_ENC_SYNC_DIV cycles: not one of the cycle's */
	}
}

int co_master_init(co_master_t *m, const co_master_cfg_t *cfg)
{
	if (m == NULL || cfg == NULL)
		return PRIMO_EINVAL;
	int rc = check_cfg(cfg);
	if (rc != 0)
		return rc;
	memset(m, 0, sizeof *m);
	m->cfg = *cfg;
	m->phase = CO_PHASE_INIT;
	m->cmd = CO_DRIVE_CMD_DISABLE;
	m->ft_node = -1;
	m->dist_node = -1;
	m->io_node = -1;
	m->enc_node = -1;
	m->hb_timeout_us = cfg->hb_timeout_us != 0u ? cfg->hb_timeout_us : 3000u * cfg->node_heartbeat_ms;
	for (uint8_t i = 0; i < cfg->n_nodes; i++) {
		const co_node_cfg_t *n = &cfg->node[i];
		build_node(m, i);
		if (n->kind == CO_NODE_DRIVE) {
			co_axis_state_t *ax = &m->axis[n->axis];
			const double u = cfg->units_per_rad[n->axis];
			ax->node = i;
			ax->state = CO_402_UNKNOWN;
			ax->lim_lo = round_i32(cfg->q_min_rad[n->axis] * u);
			if ((double)ax->lim_lo < cfg->q_min_rad[n->axis] * u)
				ax->lim_lo++;
			ax->lim_hi = round_i32(cfg->q_max_rad[n->axis] * u);
			if ((double)ax->lim_hi > cfg->q_max_rad[n->axis] * u)
				ax->lim_hi--;
		} else if (n->kind == CO_NODE_FT) {
			m->ft_node = (int8_t)i;
		} else if (n->kind == CO_NODE_DIST) {
			m->dist_node = (int8_t)i;
		} else if (n->kind == CO_NODE_IO) {
			m->io_node = (int8_t)i;
			m->has_cell = true;
		} else {
			m->enc_node = (int8_t)i;
			m->has_cell = true;
		}
	}
	return 0;
}

enum co_phase co_master_phase(const co_master_t *m) { return m->phase; }

const co_master_stats_t *co_master_stats(const co_master_t *m) { return &m->stats; }

void co_master_drive_cmd(co_master_t *m, enum co_drive_cmd cmd)
{
	if (cmd != m->cmd)
		for (int a = 0; a < m->cfg.n_axes; a++)
			m->axis[a].reset_phase = 0u;
	m->cmd = cmd;
}

int co_master_event_pop(co_master_t *m, co_event_t *ev)
{
	if (m->ev_n == 0u)
		return PRIMO_EAGAIN;
	*ev = m->ev[m->ev_head];
	m->ev_head = (uint8_t)((m->ev_head + 1u) % CO_EVQ_LEN);
	m->ev_n--;
	return 0;
}

/* ---- SDO client ---- */

static void fail(co_master_t *m) { m->phase = CO_PHASE_FAILED; }

static int sdo_send_request(co_master_t *m, uint8_t i, co_txq_t *tx, uint64_t now_us)
{
	co_node_state_t *ns = &m->node[i];
	const co_step_t *s = &ns->steps[ns->step];
	co_frame_t *f = tx_slot(m, tx);
	if (f == NULL)
		return PRIMO_ENOSPC;
	f->id = 0x600u + m->cfg.node[i].id;
	f->len = 8u;
	f->data[1] = (uint8_t)s->index;
	f->data[2] = (uint8_t)(s->index >> 8);
	f->data[3] = s->sub;
	if (s->op == CO_STEP_WRITE) {
		f->data[0] = (uint8_t)(0x23u | ((4u - s->len) << 2));
		put_u32(&f->data[4], s->value);
		ns->sdo.state = CO_SDO_WAIT_DL;
	} else {
		f->data[0] = 0x40u;
		ns->sdo.state = CO_SDO_WAIT_UP;
	}
	ns->sdo.len = 0u;
	ns->sdo.segments = 0u;
	ns->sdo.toggle = 0u;
	ns->sdo.deadline_us = now_us + m->cfg.sdo_timeout_us;
	inc(&m->stats.sdo_requests);
	return 0;
}

static int sdo_send_abort(co_master_t *m, uint8_t i, uint32_t code, co_txq_t *tx)
{
	co_node_state_t *ns = &m->node[i];
	const co_step_t *s = &ns->steps[ns->step];
	co_frame_t *f = tx_slot(m, tx);
	if (f == NULL)
		return PRIMO_ENOSPC;
	f->id = 0x600u + m->cfg.node[i].id;
	f->len = 8u;
	f->data[0] = 0x80u;
	f->data[1] = (uint8_t)s->index;
	f->data[2] = (uint8_t)(s->index >> 8);
	f->data[3] = s->sub;
	put_u32(&f->data[4], code);
	return 0;
}

static void sdo_rx(co_master_t *m, uint8_t i, const co_frame_t *f)
{
	co_node_state_t *ns = &m->node[i];
	co_sdo_t *sdo = &ns->sdo;
	if (f->len != 8u || sdo->state == CO_SDO_IDLE || sdo->state >= CO_SDO_OK ||
	    sdo->state == CO_SDO_SEG_SEND || ns->step >= ns->n_steps) {
		inc(&m->stats.frames_ignored);
		return;
	}
	const co_step_t *s = &ns->steps[ns->step];
	const uint8_t cs = f->data[0];
	const bool same = get_u16(&f->data[1]) == s->index && f->data[3] == s->sub;
	if (cs == 0x80u) {
		/* an abort of a segment carries the multiplexer of the transfer too */
		if (!same) {
			inc(&m->stats.frames_ignored);
			return;
		}
		sdo->value = get_u32(&f->data[4]);
		sdo->state = CO_SDO_ABORTED;
		return;
	}
	switch (sdo->state) {
	case CO_SDO_WAIT_DL:
		if (cs != 0x60u || !same) {
			inc(&m->stats.frames_ignored);
			return;
		}
		sdo->state = CO_SDO_OK;
		return;
	case CO_SDO_WAIT_UP:
		if ((cs & 0xE0u) != 0x40u || !same) {
			inc(&m->stats.frames_ignored);
			return;
		}
		if ((cs & 0x02u) != 0u) { /* expedited */
			const unsigned n = (cs & 0x01u) != 0u ? 4u - ((cs >> 2) & 3u) : 4u;
			uint32_t v = get_u32(&f->data[4]);
			if (n < 4u)
				v &= (1u << (8u * n)) - 1u;
			sdo->value = v;
			if (s->op == CO_STEP_READ_STR) {
				for (unsigned k = 0; k < n && k + 1u < CO_NAME_LEN; k++)
					sdo->buf[k] = (char)f->data[4 + k];
				sdo->len = (uint16_t)n;
			}
			sdo->state = CO_SDO_OK;
		} else if (s->op == CO_STEP_READ_STR) {
			sdo->state = CO_SDO_SEG_SEND;
		} else {
			/* a number that does not come expedited is not the object we expect */
			sdo->value = 0x06070010u;
			sdo->state = CO_SDO_CLIENT_ABORT;
		}
		return;
	case CO_SDO_WAIT_SEG:
		if ((cs & 0xE0u) != 0x00u) {
			inc(&m->stats.frames_ignored);
			return;
		}
		if (((cs >> 4) & 1u) != sdo->toggle) {
			sdo->value = 0x05030000u;
			sdo->state = CO_SDO_CLIENT_ABORT;
			return;
		}
		{
			const unsigned n = 7u - ((cs >> 1) & 7u);
			for (unsigned k = 0; k < n; k++) {
				if ((unsigned)sdo->len + 1u < CO_NAME_LEN)
					sdo->buf[sdo->len] = (char)f->data[1 + k];
				if (sdo->len < UINT16_MAX)
					sdo->len++;
			}
		}
		sdo->toggle ^= 1u;
		if ((cs & 0x01u) != 0u) {
			sdo->state = CO_SDO_OK;
		} else if (++sdo->segments >= CO_SDO_MAX_SEGMENTS) {
			sdo->value = 0x05040005u;
			sdo->state = CO_SDO_CLIENT_ABORT;
		} else {
			sdo->state = CO_SDO_SEG_SEND;
		}
		return;
	default:
		inc(&m->stats.frames_ignored);
		return;
	}
}

static uint32_t len_mask(uint8_t len) { return len >= 4u ? 0xFFFFFFFFu : (1u << (8u * len)) - 1u; }

/* The outcome of the current step; false when the boot failed. */
static bool step_done(co_master_t *m, uint8_t i, uint64_t now_us)
{
	co_node_state_t *ns = &m->node[i];
	const co_step_t *s = &ns->steps[ns->step];
	const uint8_t id = m->cfg.node[i].id;
	co_sdo_t *sdo = &ns->sdo;
	if (sdo->state == CO_SDO_ABORTED) {
		inc(&m->stats.sdo_aborts);
		if ((s->flags & CO_STEPF_VERIFY) != 0u) {
			ns->remap |= (uint8_t)(1u << s->pdo);
		} else if ((s->flags & CO_STEPF_OPTIONAL) == 0u) {
			event(m, CO_EV_SDO_ABORT, true, id, s->index, s->sub, sdo->value, now_us);
			return false;
		}
	} else if (s->op == CO_STEP_READ_CHECK) {
		uint32_t v = sdo->value & len_mask(s->len), want = s->value & len_mask(s->len);
		if ((s->flags & CO_STEPF_COBID) != 0u) {
			v &= 0xA00007FFu;
			want &= 0xA00007FFu;
		}
		if (v != want) {
			if ((s->flags & CO_STEPF_VERIFY) != 0u) {
				ns->remap |= (uint8_t)(1u << s->pdo);
			} else {
				event(m, CO_EV_IDENTITY, true, id, s->index, s->sub, sdo->value, now_us);
				return false;
			}
		}
	} else if (s->op == CO_STEP_READ_STR) {
		const unsigned n = sdo->len < CO_NAME_LEN - 1u ? sdo->len : CO_NAME_LEN - 1u;
		memcpy(ns->name, sdo->buf, n);
		ns->name[n] = '\0';
	}
	sdo->state = CO_SDO_IDLE;
	sdo->retries = 0u;
	ns->step++;
	return true;
}

static bool step_skipped(const co_node_state_t *ns, const co_step_t *s)
{
	return (s->flags & CO_STEPF_REMAP) != 0u && (ns->remap & (1u << s->pdo)) == 0u;
}

/* Advances node i's boot sequence up to `limit` steps. @retval 0, ENOSPC, or 1 (boot failed) */
static int node_boot_poll(co_master_t *m, uint8_t i, uint8_t limit, uint64_t now_us, co_txq_t *tx)
{
	co_node_state_t *ns = &m->node[i];
	co_sdo_t *sdo = &ns->sdo;
	const uint8_t id = m->cfg.node[i].id;
	for (int guard = 0; guard < 2 * CO_BOOT_MAX_SDO + 2; guard++) {
		switch (sdo->state) {
		case CO_SDO_OK:
		case CO_SDO_ABORTED:
			if (!step_done(m, i, now_us))
				return 1;
			break;
		case CO_SDO_CLIENT_ABORT:
			if (sdo_send_abort(m, i, sdo->value, tx) != 0)
				return PRIMO_ENOSPC;
			if ((ns->steps[ns->step].flags & CO_STEPF_OPTIONAL) != 0u) {
				sdo->state = CO_SDO_IDLE;
				ns->step++;
				break;
			}
			event(m, CO_EV_SDO_ABORT, true, id, ns->steps[ns->step].index, ns->steps[ns->step].sub,
			      sdo->value, now_us);
			return 1;
		case CO_SDO_SEG_SEND: {
			co_frame_t *f = tx_slot(m, tx);
			if (f == NULL)
				return PRIMO_ENOSPC;
			f->id = 0x600u + id;
			f->len = 8u;
			f->data[0] = (uint8_t)(0x60u | (sdo->toggle << 4));
			sdo->state = CO_SDO_WAIT_SEG;
			sdo->deadline_us = now_us + m->cfg.sdo_timeout_us;
			return 0;
		}
		case CO_SDO_WAIT_DL:
		case CO_SDO_WAIT_UP:
		case CO_SDO_WAIT_SEG:
			if (now_us < sdo->deadline_us)
				return 0;
			inc(&m->stats.sdo_timeouts);
			if (sdo->state == CO_SDO_WAIT_SEG && sdo_send_abort(m, i, 0x05040000u, tx) != 0)
				return PRIMO_ENOSPC;
			if (sdo->retries >= m->cfg.sdo_retries) {
				event(m, CO_EV_SDO_TIMEOUT, true, id, ns->steps[ns->step].index,
				      ns->steps[ns->step].sub, 0u, now_us);
				return 1;
			}
			sdo->retries++;
			sdo->state = CO_SDO_IDLE;
			if (sdo_send_request(m, i, tx, now_us) != 0)
				return PRIMO_ENOSPC;
			return 0;
		default: /* idle: the next step */
			for (int k = 0; k < CO_BOOT_MAX_SDO && ns->step < ns->n_steps &&
					step_skipped(ns, &ns->steps[ns->step]);
			     k++)
				ns->step++;
			if (ns->step >= limit)
				return 0;
			return sdo_send_request(m, i, tx, now_us);
		}
	}
	return 0;
}

static int master_heartbeat(co_master_t *m, uint64_t now_us, co_txq_t *tx)
{
	if (m->cfg.master_heartbeat_ms == 0u || now_us < m->hb_next_us)
		return 0;
	co_frame_t *f = tx_slot(m, tx);
	if (f == NULL)
		return PRIMO_ENOSPC;
	f->id = 0x700u + m->cfg.master_id;
	f->len = 1u;
	f->data[0] = m->phase == CO_PHASE_OPERATIONAL ? CO_NMT_OPERATIONAL : CO_NMT_PREOP;
	const uint64_t period = 1000u * (uint64_t)m->cfg.master_heartbeat_ms;
	m->hb_next_us = (m->hb_next_us + period > now_us) ? m->hb_next_us + period : now_us + period;
	return 0;
}

static int nmt(co_master_t *m, uint8_t cs, co_txq_t *tx)
{
	co_frame_t *f = tx_slot(m, tx);
	if (f == NULL)
		return PRIMO_ENOSPC;
	f->id = 0x000u;
	f->len = 2u;
	f->data[0] = cs;
	f->data[1] = 0u; /* all nodes */
	return 0;
}

static void heartbeat_check(co_master_t *m, uint64_t now_us)
{
	if (m->hb_timeout_us == 0u)
		return;
	for (int i = 0; i < m->cfg.n_nodes; i++) {
		co_node_state_t *ns = &m->node[i];
		if ((ns->latched & CO_LATCH_HB) == 0u && now_us > ns->hb_last_us + m->hb_timeout_us) {
			ns->latched |= CO_LATCH_HB;
			event(m, CO_EV_HEARTBEAT_LOST, node_fatal(m, i), m->cfg.node[i].id, 0u, 0u,
			      (uint32_t)((now_us - ns->hb_last_us) / 1000u), now_us);
		}
	}
}

static void enter_operational(co_master_t *m, uint64_t now_us)
{
	m->phase = CO_PHASE_OPERATIONAL;
	for (int i = 0; i < m->cfg.n_nodes; i++) {
		m->node[i].hb_last_us = now_us; /* monitoring starts now */
		m->node[i].nmt_state = CO_NMT_OPERATIONAL;
	}
	if (!m->din_have)
		m->io_ref_us = now_us; /* the I/O node's liveness is watched from now */
	event(m, CO_EV_BOOT_DONE, false, 0u, 0u, 0u, 0u, now_us);
}

int co_master_poll(co_master_t *m, uint64_t now_us, co_txq_t *tx)
{
	int rc = 0;
	switch (m->phase) {
	case CO_PHASE_INIT:
		if (m->cfg.sync_first) {
			/* lockstep: a SYNC first makes a lockstep plant keep simulated
			 * time from here on (its timers otherwise run on the wall clock
			 * until the first SYNC) */
			co_frame_t *f = tx_slot(m, tx);
			if (f == NULL)
				return PRIMO_ENOSPC;
			f->id = 0x080u;
			f->len = 0u;
		}
		if (nmt(m, 0x82u, tx) != 0) /* reset communication: every node sends its boot-up */
			return PRIMO_ENOSPC;
		m->phase = CO_PHASE_BOOT;
		m->phase_start_us = now_us;
		m->hb_next_us = now_us;
		break;
	case CO_PHASE_BOOT: {
		bool all = true;
		for (int i = 0; i < m->cfg.n_nodes; i++)
			all = all && m->node[i].booted;
		if (all) {
			m->phase = CO_PHASE_IDENTIFY;
		} else if (now_us >= m->phase_start_us && now_us - m->phase_start_us >= m->cfg.boot_timeout_us) {
			for (int i = 0; i < m->cfg.n_nodes; i++)
				if (!m->node[i].booted)
					event(m, CO_EV_BOOT_TIMEOUT, true, m->cfg.node[i].id, 0u, 0u,
					      m->cfg.boot_timeout_us, now_us);
			fail(m);
			return 0;
		}
		break;
	}
	case CO_PHASE_START:
		enter_operational(m, now_us);
		break;
	default:
		break;
	}
	if (m->phase == CO_PHASE_IDENTIFY || m->phase == CO_PHASE_CONFIGURE) {
		for (int pass = 0; pass < 2; pass++) {
			bool all_done = true;
			for (uint8_t i = 0; i < m->cfg.n_nodes; i++) {
				co_node_state_t *ns = &m->node[i];
				const uint8_t limit = m->phase == CO_PHASE_IDENTIFY
							      ? n_identify_steps(&m->cfg.node[i])
							      : ns->n_steps;
				const int r = node_boot_poll(m, i, limit, now_us, tx);
				if (r == 1) {
					fail(m);
					return 0;
				}
				if (r != 0)
					rc = r;
				all_done = all_done && ns->step >= limit && ns->sdo.state == CO_SDO_IDLE;
			}
			if (!all_done || rc != 0)
				break;
			if (m->phase == CO_PHASE_IDENTIFY) {
				m->phase = CO_PHASE_CONFIGURE;
				continue;
			}
			if (nmt(m, 0x01u, tx) != 0)
				return PRIMO_ENOSPC;
			m->phase = CO_PHASE_START;
			break;
		}
	}
	if (m->phase == CO_PHASE_OPERATIONAL)
		heartbeat_check(m, now_us);
	if (m->phase != CO_PHASE_FAILED && master_heartbeat(m, now_us, tx) != 0)
		rc = PRIMO_ENOSPC;
	return rc;
}

/* ---- receive ---- */

static void rx_error_frame(co_master_t *m, const co_frame_t *f, uint64_t now_us)
{
	inc(&m->stats.bus_errors);
	if ((f->id & CO_ERR_BUSOFF) != 0u) {
		co_master_bus_state(m, 3, now_us);
	} else if ((f->id & CO_ERR_RESTARTED) != 0u) {
		co_master_bus_state(m, 0, now_us);
	} else if ((f->id & CO_ERR_CRTL) != 0u && f->len >= 2u) {
		const uint8_t c = f->data[1];
		int st = 0;
		if ((c & 0x30u) != 0u)
			st = 2;
		else if ((c & 0x0Cu) != 0u)
			st = 1;
		co_master_bus_state(m, st, now_us);
	}
}

static void rx_heartbeat(co_master_t *m, int i, const co_frame_t *f, uint64_t now_us)
{
	co_node_state_t *ns = &m->node[i];
	const uint8_t id = m->cfg.node[i].id;
	if (f->len != 1u) {
		inc(&m->stats.frames_ignored);
		return;
	}
	const uint8_t st = f->data[0] & 0x7Fu;
	ns->hb_last_us = now_us;
	ns->hb_seen = true;
	ns->latched &= ~CO_LATCH_HB;
	switch (m->phase) {
	case CO_PHASE_BOOT:
		ns->booted = true;
		break;
	case CO_PHASE_IDENTIFY:
	case CO_PHASE_CONFIGURE:
		if (st != 0u)
			break;
		/* it reset while being configured (e.g. it powered up just after our
		 * reset communication): its sequence starts again, a few times */
		if (ns->restarts < CO_BOOT_RESTARTS) {
			ns->restarts++;
			ns->step = 0u;
			ns->remap = 0u;
			memset(&ns->sdo, 0, sizeof ns->sdo);
			event(m, CO_EV_NODE_STATE, false, id, 0u, 0u, st, now_us);
		} else {
			event(m, CO_EV_NODE_STATE, true, id, 0u, 0u, st, now_us);
			fail(m);
		}
		break;
	case CO_PHASE_START:
		if (st == 0u) { /* reset after its configuration: it lost it */
			event(m, CO_EV_NODE_STATE, true, id, 0u, 0u, st, now_us);
			fail(m);
		}
		break;
	case CO_PHASE_OPERATIONAL:
		if (st == 0u || st != ns->nmt_state) {
			if (st != CO_NMT_OPERATIONAL)
				event(m, CO_EV_NODE_STATE, node_fatal(m, i), id, 0u, 0u, st, now_us);
			ns->nmt_state = st;
		}
		break;
	default:
		break;
	}
}

static void rx_emcy(co_master_t *m, int i, const co_frame_t *f, uint64_t now_us)
{
	if (f->len < 3u) {
		inc(&m->stats.frames_ignored);
		return;
	}
	uint8_t d[8] = {0};
	memcpy(d, f->data, f->len < 8u ? f->len : 8u);
	const uint16_t code = get_u16(d);
	inc(&m->stats.emcy);
	m->node[i].last_emcy = code;
	event(m, CO_EV_EMCY, code != 0u && node_fatal(m, i), m->cfg.node[i].id, code, 0u,
	      (uint32_t)d[2] | ((uint32_t)d[3] << 8) | ((uint32_t)d[4] << 16) | ((uint32_t)d[5] << 24), now_us);
}

static void rx_tpdo(co_master_t *m, co_tpdo_t *t, const co_frame_t *f, uint64_t now_us)
{
	if (!m->in_cycle) {
		inc(&m->stats.tpdo_late);
		return;
	}
	if (f->len < t->len) {
		co_node_state_t *ns = &m->node[t->node];
		inc(&m->stats.frames_ignored);
		if ((ns->latched & CO_LATCH_SHORT) == 0u) {
			ns->latched |= CO_LATCH_SHORT;
			event(m, CO_EV_BAD_INPUT, node_fatal(m, t->node), m->cfg.node[t->node].id, t->cob_id, 0u, f->len,
			      now_us);
		}
		return;
	}
	if (t->got) {
		/* a synchronous TPDO comes once per SYNC: a second one is another
		 * sender with this COB-ID (a duplicate node-ID, a rogue node) */
		co_node_state_t *ns = &m->node[t->node];
		inc(&m->stats.frames_ignored);
		if ((ns->latched & CO_LATCH_DUP) == 0u) {
			ns->latched |= CO_LATCH_DUP;
			event(m, CO_EV_DUPLICATE, true, m->cfg.node[t->node].id, t->cob_id, 0u, 0u, now_us);
		}
		return;
	}
	memcpy(t->data, f->data, t->len);
	t->got = true;
	m->wc++;
}

/* A TPDO of the I/O node or the encoder with another length than its
 * mapping: not decoded, reported (again after a good one). */
static void rx_cell_bad(co_master_t *m, int i, const co_frame_t *f, uint64_t now_us)
{
	co_node_state_t *ns = &m->node[i];
	inc(&m->stats.frames_ignored);
	if ((ns->latched & CO_LATCH_SHORT) == 0u) {
		ns->latched |= CO_LATCH_SHORT;
		event(m, CO_EV_BAD_INPUT, node_fatal(m, i), m->cfg.node[i].id, (uint16_t)f->id, 0u, f->len, now_us);
	}
}

/* The I/O node's TPDO1 (event-driven: any time from NMT start on). */
static void rx_io(co_master_t *m, const co_frame_t *f, uint64_t now_us)
{
	const int i = m->io_node;
	if (f->len != 1u) {
		rx_cell_bad(m, i, f, now_us);
		return;
	}
	m->node[i].latched &= ~(CO_LATCH_SHORT | CO_LATCH_MISS);
	m->din_raw = f->data[0];
	m->din_have = true;
	m->io_ref_us = now_us;
	inc(&m->stats.io_tpdos);
}

/* The encoder's TPDO1: sampled at the last SYNC sent (it may come after
 * that cycle's end: then it is one cycle old at the next). */
static void rx_enc(co_master_t *m, const co_frame_t *f, uint64_t now_us)
{
	const int i = m->enc_node;
	co_node_state_t *ns = &m->node[i];
	if (f->len != 6u) {
		rx_cell_bad(m, i, f, now_us);
		return;
	}
	if (m->enc_rx_any && m->enc_rx_sync == m->sync_count) {
		/* a second sample of one SYNC: another sender with this COB-ID */
		inc(&m->stats.frames_ignored);
		if ((ns->latched & CO_LATCH_DUP) == 0u) {
			ns->latched |= CO_LATCH_DUP;
			event(m, CO_EV_DUPLICATE, node_fatal(m, i), m->cfg.node[i].id, (uint16_t)f->id, 0u, 0u, now_us);
		}
		return;
	}
	ns->latched &= ~CO_LATCH_SHORT;
	m->enc_rx_any = true;
	m->enc_rx_sync = m->sync_count;
	m->enc_rx_pos_um = get_i32(&f->data[0]);
	m->enc_rx_vel = (int16_t)get_u16(&f->data[4]);
	m->enc_pending = true;
}

void co_master_rx(co_master_t *m, const co_frame_t *f, uint64_t now_us)
{
	inc(&m->stats.frames_rx);
	if ((f->flags & CO_FRAME_ERR) != 0u) {
		rx_error_frame(m, f, now_us);
		return;
	}
	if ((f->flags & (CO_FRAME_EFF | CO_FRAME_RTR)) != 0u || f->len > CO_FRAME_MAX_DLEN) {
		inc(&m->stats.frames_ignored);
		return;
	}
	const uint32_t id = f->id;
	const uint32_t fn = id & 0x780u, nid = id & 0x7Fu;
	if (fn == 0x700u || fn == 0x580u || (fn == 0x080u && nid != 0u)) {
		const int i = node_index(m, nid);
		if (i < 0) {
			inc(&m->stats.frames_ignored);
			return;
		}
		if (fn == 0x700u)
			rx_heartbeat(m, i, f, now_us);
		else if (fn == 0x580u)
			sdo_rx(m, (uint8_t)i, f);
		else
			rx_emcy(m, i, f, now_us);
		return;
	}
	if (m->has_cell && fn == 0x180u && (m->phase == CO_PHASE_OPERATIONAL || m->phase == CO_PHASE_START)) {
		if (m->io_node >= 0 && nid == m->cfg.node[m->io_node].id) {
			rx_io(m, f, now_us);
			return;
		}
		if (m->enc_node >= 0 && nid == m->cfg.node[m->enc_node].id) {
			rx_enc(m, f, now_us);
			return;
		}
	}
	if (m->phase == CO_PHASE_OPERATIONAL)
		for (int k = 0; k < m->n_tpdo; k++)
			if (m->tpdo[k].cob_id == id) {
				rx_tpdo(m, &m->tpdo[k], f, now_us);
				return;
			}
	inc(&m->stats.frames_ignored);
}

void co_master_bus_state(co_master_t *m, int state, uint64_t now_us)
{
	if (state == m->bus_state)
		return;
	if (state >= 3)
		event(m, CO_EV_BUS_OFF, true, 0u, 0u, 0u, (uint32_t)state, now_us);
	else if (state > 0)
		event(m, CO_EV_BUS_ERROR, false, 0u, 0u, 0u, (uint32_t)state, now_us);
	m->bus_state = state;
}

/* ---- the cycle ---- */

int co_master_cycle_begin(co_master_t *m, uint64_t now_us, co_txq_t *tx)
{
	if (m->phase != CO_PHASE_OPERATIONAL)
		return PRIMO_ESTATE;
	co_frame_t *f = tx_slot(m, tx);
	if (f == NULL)
		return PRIMO_ENOSPC;
	f->id = 0x080u;
	f->len = 0u;
	/* a node that is not required and has been silent for max_missed_tpdo
	 * cycles is not waited for (its TPDO still counts when it comes back) */
	const uint8_t max_missed = m->cfg.max_missed_tpdo > 0u ? m->cfg.max_missed_tpdo : 1u;
	m->wc_silent = 0u;
	for (int k = 0; k < m->n_tpdo; k++) {
		m->tpdo[k].got = false;
		if (m->tpdo[k].missed >= max_missed && !node_fatal(m, m->tpdo[k].node))
			m->wc_silent++;
	}
	m->wc = 0u;
	m->in_cycle = true;
	m->sync_count++;
	inc(&m->stats.cycles);
	return master_heartbeat(m, now_us, tx);
}

bool co_master_cycle_complete(const co_master_t *m)
{
	return m->in_cycle && (uint32_t)m->wc + m->wc_silent >= m->n_tpdo;
}

static void latch(co_master_t *m, uint8_t node, uint32_t bit, bool on, enum co_event_kind kind,
		  uint16_t code, uint32_t detail, uint64_t now_us)
{
	co_node_state_t *ns = &m->node[node];
	if (!on) {
		ns->latched &= ~bit;
		return;
	}
	if ((ns->latched & bit) != 0u)
		return;
	ns->latched |= bit;
	event(m, kind, node_fatal(m, node), m->cfg.node[node].id, code, 0u, detail, now_us);
}

static void decode_tpdo(co_master_t *m, const co_tpdo_t *t)
{
	const co_node_cfg_t *n = &m->cfg.node[t->node];
	co_axis_state_t *ax = n->kind == CO_NODE_DRIVE ? &m->axis[n->axis] : NULL;
	const uint8_t *d = t->data;
	switch (t->kind) {
	case CO_TP_DRV_FD:
		ax->vel = get_i32(&d[6]);
		ax->torque = (int16_t)get_u16(&d[10]);
		/* fall through */
	case CO_TP_DRV_C1:
		ax->statusword = get_u16(&d[0]);
		ax->pos = get_i32(&d[2]);
		ax->have_pos = true;
		break;
	case CO_TP_DRV_C2:
		ax->vel = get_i32(&d[0]);
		ax->torque = (int16_t)get_u16(&d[4]);
		break;
	case CO_TP_FT_C1:
	case CO_TP_FT_C2:
	case CO_TP_FT_C3: {
		const int k = 2 * (t->kind - CO_TP_FT_C1);
		m->ft_raw[k] = get_i32(&d[0]);
		m->ft_raw[k + 1] = get_i32(&d[4]);
		break;
	}
	case CO_TP_FT_FD:
		for (int k = 0; k < 6; k++)
			m->ft_raw[k] = get_i32(&d[4 * k]);
		m->ft_status = d[24];
		break;
	default:
		m->dist_um = get_i32(&d[0]);
		m->dist_status = d[4];
		break;
	}
}

/* the node is OPERATIONAL by its heartbeats (and they have not stopped) */
static bool node_alive(const co_master_t *m, int i)
{
	const co_node_state_t *ns = &m->node[i];
	return ns->nmt_state == CO_NMT_OPERATIONAL && (ns->latched & CO_LATCH_HB) == 0u;
}

static void io_end(co_master_t *m, uint64_t now_us, co_inputs_t *in)
{
	const int i = m->io_node;
	co_node_state_t *ns = &m->node[i];
	const uint64_t period = 1000u * (uint64_t)CO_IO_EVENT_TIMER_MS * CO_CELL_VALID_PERIODS;
	const uint64_t since = now_us >= m->io_ref_us ? now_us - m->io_ref_us : 0u;
	const bool recent = since < period;
	in->din = m->din_raw;
	in->din_valid = m->din_have && recent && node_alive(m, i);
	if (!recent && (ns->latched & CO_LATCH_MISS) == 0u) {
		ns->latched |= CO_LATCH_MISS;
		event(m, CO_EV_TPDO_MISSING, node_fatal(m, i), m->cfg.node[i].id, (uint16_t)(0x180u + m->cfg.node[i].id),
		      0u, (uint32_t)(since / 1000u), now_us);
	}
}

static void enc_end(co_master_t *m, uint64_t now_us, co_inputs_t *in)
{
	const int i = m->enc_node;
	co_node_state_t *ns = &m->node[i];
	if (m->enc_pending) {
		m->enc_pending = false;
		m->enc_pos_um = m->enc_rx_pos_um;
		m->enc_vel_raw = m->enc_rx_vel;
		m->enc_sync = m->enc_rx_sync;
		m->enc_have = true;
		ns->latched &= ~CO_LATCH_MISS;
		in->enc_fresh = true;
		inc(&m->stats.enc_tpdos);
	}
	/* SYNCs since the sample's (or since NMT start before the first) */
	const uint32_t age = m->sync_count - m->enc_sync;
	const uint32_t missing = (m->cfg.max_missed_tpdo > 0u ? m->cfg.max_missed_tpdo : 1u) * CO_ENC_SYNC_DIV;
	in->enc_pos_m = (double)m->enc_pos_um * 1e-6;
	in->enc_vel_m_s = (double)m->enc_vel_raw * 1e-4;
	in->enc_age_cycles = m->enc_have ? age : UINT32_MAX;
	in->enc_valid = m->enc_have && age < CO_CELL_VALID_PERIODS * CO_ENC_SYNC_DIV;
	if (age >= missing && (ns->latched & CO_LATCH_MISS) == 0u) {
		ns->latched |= CO_LATCH_MISS;
		event(m, CO_EV_TPDO_MISSING, node_fatal(m, i), m->cfg.node[i].id, (uint16_t)(0x180u + m->cfg.node[i].id),
		      0u, age, now_us);
	}
}

int co_master_cycle_end(co_master_t *m, uint64_t now_us, co_inputs_t *in)
{
	if (m->phase != CO_PHASE_OPERATIONAL || !m->in_cycle)
		return PRIMO_ESTATE;
	m->in_cycle = false;
	bool node_fresh[CO_MAX_NODES];
	uint8_t node_missed[CO_MAX_NODES];
	for (int i = 0; i < CO_MAX_NODES; i++) {
		node_fresh[i] = true;
		node_missed[i] = 0u;
	}
	for (int k = 0; k < m->n_tpdo; k++) {
		co_tpdo_t *t = &m->tpdo[k];
		if (t->got) {
			t->missed = 0u;
			t->reported = false;
			decode_tpdo(m, t);
			continue;
		}
		node_fresh[t->node] = false;
		inc(&m->stats.tpdo_missing);
		if (t->missed < UINT8_MAX)
			t->missed++;
		if (t->missed > node_missed[t->node])
			node_missed[t->node] = t->missed;
		if (!t->reported && t->missed >= (m->cfg.max_missed_tpdo > 0u ? m->cfg.max_missed_tpdo : 1u)) {
			t->reported = true;
			event(m, CO_EV_TPDO_MISSING, node_fatal(m, t->node), m->cfg.node[t->node].id, t->cob_id, 0u, t->missed,
			      now_us);
		}
	}
	memset(in, 0, sizeof *in);
	bool all_enabled = m->cfg.n_axes > 0u;
	for (int a = 0; a < m->cfg.n_axes; a++) {
		co_axis_state_t *ax = &m->axis[a];
		const uint8_t ni = ax->node;
		const double u = m->cfg.units_per_rad[a];
		ax->fresh = node_fresh[ni] && ax->have_pos;
		if (ax->have_pos)
			ax->state = co_402_decode(ax->statusword);
		if (ax->fresh) {
			const double v = (double)ax->vel / u;
			latch(m, ni, CO_LATCH_VEL, fabs_d(v) > m->cfg.max_abs_velocity_rad_s, CO_EV_BAD_INPUT,
			      (uint16_t)((m->cfg.profile == CO_PROFILE_FD ? 0x180u : 0x280u) + m->cfg.node[ni].id),
			      (uint32_t)ax->vel, now_us);
			if (ax->prev_valid) {
				const double dq = fabs_d((double)ax->pos - (double)ax->prev_pos) / u;
				const double lim = m->cfg.max_abs_velocity_rad_s * cycle_s(m) *
						   (double)(node_missed[ni] + 1u) * 2.0;
				latch(m, ni, CO_LATCH_JUMP, dq > lim, CO_EV_BAD_INPUT,
				      (uint16_t)(0x180u + m->cfg.node[ni].id), (uint32_t)ax->pos, now_us);
			}
			ax->prev_pos = ax->pos;
			ax->prev_valid = true;
			const bool faulted = ax->state == CO_402_FAULT || ax->state == CO_402_FAULT_REACTION_ACTIVE;
			latch(m, ni, CO_LATCH_FAULT, faulted, CO_EV_DRIVE_FAULT, m->node[ni].last_emcy,
			      ax->statusword, now_us);
			latch(m, ni, CO_LATCH_FOLLOW,
			      ax->state == CO_402_OPERATION_ENABLED && (ax->statusword & 0x2000u) != 0u,
			      CO_EV_FOLLOWING_ERROR, 0u, ax->statusword, now_us);
		}
		co_drive_in_t *d = &in->drive[a];
		d->statusword = ax->statusword;
		d->state = ax->state;
		d->q_rad = (double)ax->pos / u;
		d->dq_rad_s = (double)ax->vel / u;
		d->torque_permille = (double)ax->torque;
		d->fresh = ax->fresh;
		all_enabled = all_enabled && ax->state == CO_402_OPERATION_ENABLED;
	}
	if (m->ft_node >= 0) {
		in->ft_fresh = node_fresh[m->ft_node];
		for (int k = 0; k < 6; k++)
			in->wrench[k] = (double)m->ft_raw[k] * 1e-3;
		in->ft_status = m->ft_status;
	}
	if (m->dist_node >= 0) {
		in->dist_fresh = node_fresh[m->dist_node];
		in->dist_m = (double)m->dist_um * 1e-6;
		in->dist_status = m->dist_status;
		if (in->dist_fresh)
			latch(m, (uint8_t)m->dist_node, CO_LATCH_RANGE, m->dist_um < 0, CO_EV_BAD_INPUT,
			      (uint16_t)(0x180u + m->cfg.node[m->dist_node].id), (uint32_t)m->dist_um, now_us);
	}
	in->wc = m->wc;
	in->wc_expected = m->n_tpdo;
	in->all_enabled = all_enabled;
	heartbeat_check(m, now_us);
	m->cycle_now_us = now_us;
	in->enc_age_cycles = UINT32_MAX;
	if (m->io_node >= 0)
		io_end(m, now_us, in);
	if (m->enc_node >= 0)
		enc_end(m, now_us, in);
	return 0;
}

static uint16_t controlword(co_master_t *m, co_axis_state_t *ax)
{
	const enum co_402_state s = ax->state;
	switch (m->cmd) {
	case CO_DRIVE_CMD_QUICK_STOP:
		return s == CO_402_FAULT || s == CO_402_FAULT_REACTION_ACTIVE ? 0x0000u : 0x0002u;
	case CO_DRIVE_CMD_DISABLE:
		return s == CO_402_FAULT || s == CO_402_FAULT_REACTION_ACTIVE || s == CO_402_QUICK_STOP_ACTIVE
			       ? 0x0000u
			       : 0x0006u;
	case CO_DRIVE_CMD_FAULT_RESET:
		if (s == CO_402_FAULT) {
			ax->reset_phase ^= 1u;
			return ax->reset_phase != 0u ? 0x0000u : 0x0080u;
		}
		/* fall through */ /* reset done: enable */
	case CO_DRIVE_CMD_ENABLE:
	default:
		switch (s) {
		case CO_402_SWITCH_ON_DISABLED: return 0x0006u;
		case CO_402_READY_TO_SWITCH_ON: return 0x0007u;
		case CO_402_SWITCHED_ON:
		case CO_402_OPERATION_ENABLED:
		case CO_402_QUICK_STOP_ACTIVE: return 0x000Fu;
		default: return 0x0000u;
		}
	}
}

/* @retval 0, PRIMO_ENONFINITE, PRIMO_ERANGE */
static int check_outputs(const co_master_t *m, const co_outputs_t *out)
{
	const bool fd = m->cfg.profile == CO_PROFILE_FD;
	int rc = 0;
	for (int a = 0; a < m->cfg.n_axes; a++) {
		const co_axis_state_t *ax = &m->axis[a];
		const double q = out->q_rad[a], v = fd ? out->dq_ff_rad_s[a] : 0.0;
		if (!is_finite(q) || !is_finite(v))
			return PRIMO_ENONFINITE;
		if (q < m->cfg.q_min_rad[a] || q > m->cfg.q_max_rad[a] || fabs_d(v) > m->cfg.max_abs_velocity_rad_s) {
			rc = PRIMO_ERANGE;
			continue;
		}
		if (ax->state == CO_402_OPERATION_ENABLED && ax->target_valid) {
			const double u = m->cfg.units_per_rad[a];
			const double step = fabs_d(q * u - (double)ax->target);
			if (step > m->cfg.max_abs_velocity_rad_s * cycle_s(m) * u + 1.0)
				rc = PRIMO_ERANGE;
		}
	}
	return rc;
}

int co_master_cycle_outputs(co_master_t *m, const co_outputs_t *out, co_txq_t *tx)
{
	if (m->phase != CO_PHASE_OPERATIONAL)
		return PRIMO_ESTATE;
	const bool fd = m->cfg.profile == CO_PROFILE_FD;
	const int rc = out != NULL ? check_outputs(m, out) : 0;
	if (rc != 0)
		inc(&m->stats.setpoints_refused);
	for (int a = 0; a < m->cfg.n_axes; a++) {
		co_axis_state_t *ax = &m->axis[a];
		if (!ax->have_pos)
			continue; /* nothing known of it: no set-point to give */
		if (tx->n >= CO_TXQ_LEN)
			return PRIMO_ENOSPC;
		if (ax->state != CO_402_OPERATION_ENABLED) {
			ax->target = ax->pos;
			ax->vel_off = 0;
			ax->target_valid = true;
		} else if (out != NULL && rc == 0) {
			const double u = m->cfg.units_per_rad[a];
			ax->target = round_i32(out->q_rad[a] * u);
			ax->vel_off = fd ? round_i32(out->dq_ff_rad_s[a] * u) : 0;
			ax->target_valid = true;
		} else if (!ax->target_valid) {
			ax->target = ax->pos;
			ax->vel_off = 0;
			ax->target_valid = true;
		}
		/* never a target beyond the limits, not even the actual position of a
		 * drive that stands outside them (its 0x607D brings it back slowly) */
		if (ax->target < ax->lim_lo)
			ax->target = ax->lim_lo;
		if (ax->target > ax->lim_hi)
			ax->target = ax->lim_hi;
		ax->controlword = controlword(m, ax);
		co_frame_t *f = tx_slot(m, tx);
		f->id = 0x200u + m->cfg.node[ax->node].id;
		put_u16(&f->data[0], ax->controlword);
		put_u32(&f->data[2], (uint32_t)ax->target);
		if (fd) {
			put_u32(&f->data[6], (uint32_t)ax->vel_off);
			put_u16(&f->data[10], 0u);
			f->len = 12u;
			f->flags = CO_FRAME_FD | CO_FRAME_BRS;
		} else {
			f->len = 6u;
		}
	}
	if (m->io_node >= 0) {
		/* the cell's outputs: on a change, and refreshed every event-timer period */
		const uint8_t want = out != NULL && rc == 0 ? out->dout : m->dout;
		const uint64_t period = 1000u * (uint64_t)CO_IO_EVENT_TIMER_MS;
		if (!m->dout_sent || want != m->dout ||
		    (m->cycle_now_us >= m->dout_us && m->cycle_now_us - m->dout_us >= period)) {
			co_frame_t *f = tx_slot(m, tx);
			if (f == NULL)
				return PRIMO_ENOSPC;
			f->id = 0x200u + m->cfg.node[m->io_node].id;
			f->len = 1u;
			f->data[0] = want;
			m->dout = want;
			m->dout_sent = true;
			m->dout_us = m->cycle_now_us;
			inc(&m->stats.io_rpdos);
		}
	}
	return rc;
}
