/* The primo-bus hub: see hub.h. */
#include "hub.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdarg.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "hal/can_text.h"
#include "simbus/bittime.h"
#include "simbus/wire.h"

#define NS_PER_S 1000000000u
#define HUB_LOG_IFACE "simbus"
#define HUB_MAX_STEPS 100000u /* frames per round / per ADVANCE, bounds every loop */
#define HUB_OUTQ_MARGIN 4u    /* messages one frame can cause per client (RX, STATE, error) */

/* SocketCAN error-frame payload bytes (linux/can/error.h). */
#define ERR_CRTL_RX_WARNING 0x04u
#define ERR_CRTL_TX_WARNING 0x08u
#define ERR_CRTL_RX_PASSIVE 0x10u
#define ERR_CRTL_TX_PASSIVE 0x20u
#define ERR_PROT_STUFF 0x04u

__attribute__((format(printf, 2, 3))) static void report(const hub_t *h, const char *fmt, ...)
{
	if (h->cfg.quiet) {
		return;
	}
	va_list ap;
	va_start(ap, fmt);
	fputs("primo-bus: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
}

static uint64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * NS_PER_S + (uint64_t)ts.tv_nsec;
}

static uint64_t wall_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (uint64_t)ts.tv_sec * NS_PER_S + (uint64_t)ts.tv_nsec;
}

uint64_t hub_epoch_ns(const hub_t *h)
{
	return h->cfg.epoch_ns;
}

uint64_t hub_now_ns(const hub_t *h)
{
	if (h->cfg.clock == HUB_CLOCK_REALTIME) {
		return mono_ns() - h->mono_start_ns;
	}
	return h->bus_ns;
}

/* splitmix64: reproducible fault decisions from --seed. */
static uint64_t rng_next(hub_t *h)
{
	uint64_t z = (h->rng += 0x9E3779B97F4A7C15u);
	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
	return z ^ (z >> 31);
}

static double rng_unit(hub_t *h)
{
	return (double)(rng_next(h) >> 11) * (1.0 / 9007199254740992.0);
}

static bool chance(hub_t *h, double p)
{
	return p > 0.0 && (p >= 1.0 || rng_unit(h) < p);
}


static const char *node_name(const hub_t *h, uint32_t i)
{
	return h->node[i].name[0] ? h->node[i].name : "(no HELLO yet)";
}

/* ---- client output ---- */

static void drop_client(hub_t *h, uint32_t i, const char *why, bool counted);

/* Queues one message for client i; the queues go out at the end of the
 * hub's round (flush_round), after the log: every frame a client has seen
 * is in the log. Returns false when it could not be queued. */
static bool client_send(hub_t *h, uint32_t i, const uint8_t *msg, size_t n)
{
	hub_node_t *c = &h->node[i];
	if (c->fd < 0 || c->st == HUB_FREE || c->st == HUB_CLOSING) {
		return false;
	}
	if (n > SIMBUS_MAX_MSG) {
		return false; /* cannot happen: every message is built here */
	}
	if (c->out_count >= HUB_OUTQ_LEN) {
		/* Realtime: the client misses it, as a full SocketCAN receive
		 * queue drops frames; counted and told with DROPPED. (With the
		 * virtual clock the bus waits before a queue can fill.) */
		if (c->rx_missed == 0u) {
			report(h, "client %u '%s': receive queue full, frames missed (it does not keep up)",
			       i, node_name(h, i));
		}
		if (c->rx_missed < UINT32_MAX) {
			c->rx_missed++;
		}
		h->stats.c.rx_missed++;
		return false;
	}
	const uint32_t slot = (c->out_head + c->out_count) % HUB_OUTQ_LEN;
	memcpy(c->outq[slot], msg, n);
	c->out_len[slot] = (uint8_t)n;
	c->out_count++;
	return true;
}

static void send_stats(hub_t *h, uint32_t i)
{
	const uint64_t now = hub_now_ns(h);
	int n = hub_stats_json(&h->stats, now, h->cfg.bitrate, h->cfg.dbitrate, h->json,
	                       sizeof(h->json));
	if (n < 0) {
		n = snprintf(h->json, sizeof(h->json), "{\"error\":\"stats too large\"}");
	}
	const int m = simbus_wire_encode(h->stats_msg, sizeof(h->stats_msg), SIMBUS_MSG_STATS, 0,
	                                 0, now, h->json, (size_t)n);
	hub_node_t *c = &h->node[i];
	c->stats_pending = false;
	if (m < 0) {
		return;
	}
	const ssize_t k = send(c->fd, h->stats_msg, (size_t)m, MSG_DONTWAIT | MSG_NOSIGNAL);
	if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
		c->stats_pending = true; /* retried when the socket drains */
	} else if (k != m) {
		h->stats.c.clients_lost++;
		drop_client(h, i, k < 0 ? strerror(errno) : "short send", false);
	}
}

/* A message that may travel in a BATCH (proto.h). */
static bool batchable(uint8_t type)
{
	return type == SIMBUS_MSG_RX || type == SIMBUS_MSG_STATE || type == SIMBUS_MSG_FLUSHED ||
	       type == SIMBUS_MSG_DROPPED;
}

/* Packs the head of client i's queue: the batchable messages from the head
 * (at most SIMBUS_MAX_BATCH bytes) into h->batch_buf; returns how many and
 * the datagram in *p, *n. One message, or one not batchable: sent alone. */
static uint32_t pack_out(hub_t *h, hub_node_t *c, const uint8_t **p, size_t *n)
{
	const uint8_t *m0 = c->outq[c->out_head];
	if (!c->batch || c->out_count < 2u || !batchable(m0[0]) ||
	    !batchable(c->outq[(c->out_head + 1u) % HUB_OUTQ_LEN][0])) {
		*p = m0;
		*n = c->out_len[c->out_head];
		return 1;
	}
	size_t used = simbus_batch_begin(h->batch_buf);
	uint32_t k = 0;
	for (; k < c->out_count; k++) {
		const uint32_t slot = (c->out_head + k) % HUB_OUTQ_LEN;
		if (!batchable(c->outq[slot][0]) ||
		    simbus_batch_add(h->batch_buf, sizeof(h->batch_buf), &used, c->outq[slot],
		                     c->out_len[slot]) != 0) {
			break;
		}
	}
	*p = h->batch_buf;
	*n = used;
	h->stats.c.batches_out++;
	return k;
}

static void flush_out(hub_t *h, uint32_t i)
{
	hub_node_t *c = &h->node[i];
	for (uint32_t k = 0; k < HUB_OUTQ_LEN && c->out_count > 0u; k++) {
		const uint8_t *p = NULL;
		size_t len = 0;
		const uint32_t nmsg = pack_out(h, c, &p, &len);
		const ssize_t r = send(c->fd, p, len, MSG_DONTWAIT | MSG_NOSIGNAL);
		if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
			if (nmsg > 1u) {
				h->stats.c.batches_out--;
			}
			return;
		}
		if (r != (ssize_t)len) {
			h->stats.c.clients_lost++;
			drop_client(h, i, r < 0 ? strerror(errno) : "short send", false);
			return;
		}
		c->out_head = (c->out_head + nmsg) % HUB_OUTQ_LEN;
		c->out_count -= nmsg;
		c->stall_since_ns = 0;
		if (c->rx_missed > 0u && c->out_count < HUB_OUTQ_LEN / 2u) {
			uint8_t msg[SIMBUS_MAX_MSG];
			const int m = simbus_wire_encode(msg, sizeof(msg), SIMBUS_MSG_DROPPED, 0,
			                                 c->rx_missed, hub_now_ns(h), NULL, 0);
			c->rx_missed = 0;
			if (m > 0) {
				(void)client_send(h, i, msg, (size_t)m);
			}
		}
	}
	if (c->out_count == 0u && c->stats_pending) {
		send_stats(h, i);
	}
}

/* Best-effort BYE with a reason (and payload) straight to the socket. */
static void send_bye(hub_t *h, uint32_t i, uint32_t reason, const void *pl, size_t plen)
{
	hub_node_t *c = &h->node[i];
	uint8_t msg[SIMBUS_MAX_MSG];
	const int m = simbus_wire_encode(msg, sizeof(msg), SIMBUS_MSG_BYE, 0, reason, hub_now_ns(h),
	                                 pl, plen);
	if (c->fd >= 0 && m > 0) {
		(void)send(c->fd, msg, (size_t)m, MSG_DONTWAIT | MSG_NOSIGNAL);
	}
}

static void drop_client(hub_t *h, uint32_t i, const char *why, bool counted)
{
	hub_node_t *c = &h->node[i];
	if (c->st == HUB_FREE) {
		return;
	}
	if (why != NULL) {
		report(h, "client %u '%s': %s; dropped", i, node_name(h, i), why);
	}
	if (counted) {
		h->stats.c.clients_dropped++;
	}
	if (c->fd >= 0) {
		close(c->fd);
	}
	const uint32_t gen = c->gen + 1u;
	memset(c, 0, sizeof(*c));
	c->fd = -1;
	c->gen = gen;
	c->st = HUB_FREE;
}

/* ---- frames to clients ---- */

/* Writes the log lines of this round (whole lines, one write). */
static void log_flush(hub_t *h)
{
	if (h->log != NULL && h->log_used > 0u) {
		(void)fwrite(h->logbuf, 1, h->log_used, h->log);
		(void)fflush(h->log);
	}
	h->log_used = 0;
}

static void log_frame(hub_t *h, const hal_can_frame_t *f)
{
	if (h->log == NULL) {
		return;
	}
	char line[HAL_CAN_TEXT_MAX + 1u];
	hal_can_frame_t g = *f;
	g.ts_ns += h->cfg.epoch_ns;
	const int n = hal_can_text_format_log(line, sizeof(line) - 1u, &g, HUB_LOG_IFACE);
	if (n > 0) {
		/* Lines collect in logbuf and are written whole at the end of the
		 * round, before the clients are sent its frames (flush_round): a
		 * SIGKILL keeps every frame a client has seen. */
		line[n] = '\n';
		if (h->log_used + (size_t)n + 1u > sizeof(h->logbuf)) {
			log_flush(h);
		}
		memcpy(h->logbuf + h->log_used, line, (size_t)n + 1u);
		h->log_used += (uint32_t)n + 1u;
	}
}

static void send_frame_to(hub_t *h, uint32_t i, const hal_can_frame_t *f)
{
	uint8_t msg[SIMBUS_MAX_MSG];
	if (f->ts_ns < h->last_rx_ns) {
		hal_can_frame_t g = *f; /* never before a frame already delivered */
		g.ts_ns = h->last_rx_ns;
		const int k = simbus_wire_encode_frame(msg, sizeof(msg), SIMBUS_MSG_RX, &g);
		if (k > 0) {
			(void)client_send(h, i, msg, (size_t)k);
		}
		return;
	}
	h->last_rx_ns = f->ts_ns;
	const int n = simbus_wire_encode_frame(msg, sizeof(msg), SIMBUS_MSG_RX, f);
	if (n > 0) {
		(void)client_send(h, i, msg, (size_t)n);
	}
}

static bool is_receiver(const hub_t *h, uint32_t i)
{
	return i < HUB_MAX_CLIENTS && h->node[i].st == HUB_ACTIVE && !h->node[i].bus_off;
}

static void error_frame(hal_can_frame_t *e, uint32_t cls, uint64_t ts)
{
	memset(e, 0, sizeof(*e));
	e->id = cls;
	e->flags = HAL_CAN_FLAG_ERR;
	e->len = 8;
	e->ts_ns = ts;
}

static void send_state(hub_t *h, uint32_t i)
{
	hub_node_t *c = &h->node[i];
	uint8_t pl[4];
	uint8_t msg[SIMBUS_MAX_MSG];
	simbus_put_u16(pl, c->tec);
	simbus_put_u16(pl + 2, c->rec);
	const int n = simbus_wire_encode(msg, sizeof(msg), SIMBUS_MSG_STATE, 0, (uint32_t)c->cstate,
	                                 hub_now_ns(h), pl, sizeof(pl));
	if (n > 0) {
		(void)client_send(h, i, msg, (size_t)n);
	}
}

static void flush_txq(hub_t *h, uint32_t i)
{
	hub_node_t *c = &h->node[i];
	h->stats.c.tx_discarded += c->tx_count;
	c->tx_lost += c->tx_count;
	c->tx_lost_total += c->tx_count;
	c->tx_count = 0;
}

/* Enters bus-off: no more transmission or reception for this client. */
static void enter_bus_off(hub_t *h, uint32_t i, uint64_t ts, const char *why)
{
	hub_node_t *c = &h->node[i];
	if (c->bus_off || c->st != HUB_ACTIVE) {
		return;
	}
	c->bus_off = true;
	c->cstate = HAL_CAN_STATE_BUS_OFF;
	if (c->tec < 256u) {
		c->tec = 256u;
	}
	h->stats.c.bus_off_events++;
	flush_txq(h, i);
	report(h, "client %u '%s': bus-off (%s)", i, node_name(h, i), why);
	send_state(h, i);
	hal_can_frame_t e;
	error_frame(&e, HAL_CAN_ERR_BUSOFF, ts);
	send_frame_to(h, i, &e);
}

/* Error counters -> controller state (ISO 11898-1 fault confinement). */
static void update_state(hub_t *h, uint32_t i, uint64_t ts)
{
	hub_node_t *c = &h->node[i];
	if (i >= HUB_MAX_CLIENTS || c->st != HUB_ACTIVE || c->bus_off) {
		return;
	}
	if (c->tec > 255u) {
		enter_bus_off(h, i, ts, "transmit error counter above 255");
		return;
	}
	const uint16_t m = c->tec > c->rec ? c->tec : c->rec;
	const enum hal_can_state s = m >= 128u  ? HAL_CAN_STATE_ERROR_PASSIVE
	                             : m >= 96u ? HAL_CAN_STATE_ERROR_WARNING
	                                        : HAL_CAN_STATE_ERROR_ACTIVE;
	if (s == c->cstate) {
		return;
	}
	const bool worse = s > c->cstate;
	c->cstate = s;
	send_state(h, i);
	if (worse) {
		hal_can_frame_t e;
		error_frame(&e, HAL_CAN_ERR_CRTL, ts);
		const bool tx = c->tec >= c->rec;
		e.data[1] = (uint8_t)(s == HAL_CAN_STATE_ERROR_PASSIVE
		                          ? (tx ? ERR_CRTL_TX_PASSIVE : ERR_CRTL_RX_PASSIVE)
		                          : (tx ? ERR_CRTL_TX_WARNING : ERR_CRTL_RX_WARNING));
		e.data[6] = (uint8_t)(c->tec > 255u ? 255u : c->tec);
		e.data[7] = (uint8_t)(c->rec > 255u ? 255u : c->rec);
		send_frame_to(h, i, &e);
	}
}

/* ---- the bus ---- */

static uint64_t arb_key(const hal_can_frame_t *f)
{
	const uint64_t rtr = (f->flags & HAL_CAN_FLAG_RTR) ? 1u : 0u;
	const uint64_t fd = (f->flags & HAL_CAN_FLAG_FD) ? 1u : 0u;
	if (f->flags & HAL_CAN_FLAG_EFF) {
		return ((uint64_t)(f->id >> 18) << 53) | (1ull << 52) | (1ull << 51) |
		       ((uint64_t)(f->id & 0x3FFFFu) << 33) | (rtr << 32) | (fd << 31);
	}
	return ((uint64_t)f->id << 53) | (rtr << 52) | (fd << 50);
}

static hal_can_frame_t *tx_head(hub_t *h, uint32_t i)
{
	return &h->node[i].txq[h->node[i].tx_head];
}

static void tx_pop(hub_t *h, uint32_t i)
{
	hub_node_t *c = &h->node[i];
	c->tx_head = (c->tx_head + 1u) % HUB_TXQ_LEN;
	c->tx_count--;
}

static bool tx_push(hub_t *h, uint32_t i, const hal_can_frame_t *f, uint64_t arrival)
{
	hub_node_t *c = &h->node[i];
	if (c->tx_count >= HUB_TXQ_LEN) {
		return false;
	}
	const uint32_t slot = (c->tx_head + c->tx_count) % HUB_TXQ_LEN;
	c->txq[slot] = *f;
	c->txq[slot].ts_ns = 0;
	c->tx_arrival_ns[slot] = arrival;
	c->tx_count++;
	return true;
}

/* Winner of arbitration among the heads of the nodes' queues: lowest
 * wire key, then lowest node index. -1 when nothing is pending. */
static int arbitrate(hub_t *h)
{
	int best = -1;
	uint64_t best_key = 0;
	for (uint32_t i = 0; i < HUB_NODES; i++) {
		if (h->node[i].tx_count == 0u || h->node[i].bus_off) {
			continue;
		}
		const uint64_t k = arb_key(tx_head(h, i));
		if (best < 0 || k < best_key) {
			best = (int)i;
			best_key = k;
		}
	}
	return best;
}

static bool same_frame(const hal_can_frame_t *a, const hal_can_frame_t *b)
{
	return a->id == b->id && a->flags == b->flags && a->len == b->len &&
	       ((a->flags & HAL_CAN_FLAG_RTR) != 0u || memcmp(a->data, b->data, a->len) == 0);
}

/* Other nodes whose head frame starts at the same time with the same
 * identifier (arbitration cannot tell them apart): with the same content
 * they send one frame together; with other data their bits clash (bit
 * error, an error frame, both retransmit), as on a real bus. */
static void find_same_id(hub_t *h, uint32_t src, uint64_t start)
{
	const hal_can_frame_t *f = tx_head(h, src);
	const uint64_t key = arb_key(f);
	h->inflight_n_also = 0;
	h->inflight_collision = false;
	for (uint32_t i = 0; i < HUB_NODES; i++) {
		hub_node_t *c = &h->node[i];
		if (i == src || c->tx_count == 0u || c->bus_off || arb_key(tx_head(h, i)) != key ||
		    c->tx_arrival_ns[c->tx_head] > start) {
			continue;
		}
		h->inflight_also[h->inflight_n_also] = i;
		h->inflight_also_gen[h->inflight_n_also] = c->gen;
		h->inflight_n_also++;
		if (!same_frame(f, tx_head(h, i))) {
			h->inflight_collision = true;
		}
	}
}

/* Puts the head frame of node src on the bus from bus time start. */
static void begin_tx(hub_t *h, uint32_t src, uint64_t start)
{
	simbus_bittime_t bt;
	const hal_can_frame_t *f = tx_head(h, src);
	h->inflight = true;
	h->inflight_src = src;
	h->inflight_gen = h->node[src].gen;
	h->inflight_f = *f;
	h->inflight_start_ns = start;
	if (simbus_bittime_frame(f, &bt) != 0) {
		memset(&bt, 0, sizeof(bt)); /* cannot happen: frames are checked on entry */
	}
	h->inflight_bits = simbus_bittime_total(&bt);
	find_same_id(h, src, start);
	h->inflight_corrupt = chance(h, h->cfg.corrupt_p) || h->inflight_collision;
	if (h->inflight_corrupt) {
		/* Destroyed at a random bit before the ACK delimiter, followed by
		 * an error flag, error delimiter and intermission. */
		const uint32_t upto = h->inflight_bits > SIMBUS_BT_TAIL_BITS
		                          ? h->inflight_bits - SIMBUS_BT_TAIL_BITS + 2u
		                          : 1u;
		const uint32_t at = 1u + (uint32_t)(rng_next(h) % upto);
		h->inflight_bits = at + SIMBUS_BT_ERROR_FRAME_BITS;
		bt.nominal_bits = h->inflight_bits;
		bt.data_bits = 0;
	}
	h->inflight_end_ns = start + simbus_bittime_ns(&bt, h->cfg.bitrate, h->cfg.dbitrate);
}

/* True when node i was one of the transmitters of the frame in flight. */
static bool was_transmitter(const hub_t *h, uint32_t i, uint32_t src)
{
	if (i == src) {
		return true;
	}
	for (uint32_t k = 0; k < h->inflight_n_also; k++) {
		if (h->inflight_also[k] == i && h->node[i].gen == h->inflight_also_gen[k]) {
			return true;
		}
	}
	return false;
}

static void deliver_error_all(hub_t *h, uint32_t src, uint64_t ts)
{
	hal_can_frame_t e;
	error_frame(&e, HAL_CAN_ERR_PROT | HAL_CAN_ERR_BUSERROR, ts); /* as SocketCAN reports bus errors */
	e.data[2] = ERR_PROT_STUFF;
	log_frame(h, &e);
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		if (!is_receiver(h, i)) {
			continue;
		}
		if (was_transmitter(h, i, src)) {
			h->node[i].tec = (uint16_t)(h->node[i].tec + 8u);
		} else if (h->node[i].rec < 255u) {
			h->node[i].rec++;
		}
		e.data[6] = (uint8_t)(h->node[i].tec > 255u ? 255u : h->node[i].tec);
		e.data[7] = (uint8_t)h->node[i].rec;
		send_frame_to(h, i, &e);
		update_state(h, i, ts);
	}
}

static void deliver_frame(hub_t *h, uint32_t src, const hal_can_frame_t *f)
{
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		if (!is_receiver(h, i) || (i == src && !h->node[i].recv_own)) {
			continue;
		}
		send_frame_to(h, i, f);
	}
}

/* One sender per standard identifier: a second connected node sending an
 * identifier another connected node sends is counted and reported once. */
static void note_sender(hub_t *h, uint32_t src, const hal_can_frame_t *f)
{
	if (src >= HUB_MAX_CLIENTS || (f->flags & HAL_CAN_FLAG_EFF) != 0u || f->id > 0x7FFu) {
		return;
	}
	const uint32_t id = f->id;
	const uint32_t o = h->id_owner[id];
	if (o != 0u && o - 1u != src && h->node[o - 1u].gen == h->id_owner_gen[id] &&
	    h->node[o - 1u].st == HUB_ACTIVE) {
		h->stats.c.id_conflicts++;
		if ((h->id_reported[id / 8u] & (1u << (id % 8u))) == 0u) {
			h->id_reported[id / 8u] = (uint8_t)(h->id_reported[id / 8u] | (1u << (id % 8u)));
			report(h, "identifier 0x%03X is sent by both '%s' and '%s' (two nodes with the same ID?)",
			       (unsigned)id, node_name(h, o - 1u), node_name(h, src));
		}
	}
	h->id_owner[id] = (uint8_t)(src + 1u);
	h->id_owner_gen[id] = h->node[src].gen;
}

static void queue_delayed(hub_t *h, uint32_t src, const hal_can_frame_t *f, uint64_t due)
{
	if (h->delay_count >= HUB_DELAYQ_LEN) {
		deliver_frame(h, src, f); /* full: deliver now rather than lose it */
		return;
	}
	if (h->delay_count > 0u) {
		const uint32_t last = (h->delay_head + h->delay_count - 1u) % HUB_DELAYQ_LEN;
		if (due < h->delayq[last].due_ns) {
			due = h->delayq[last].due_ns; /* frames keep their order on the bus */
		}
	}
	hub_delayed_t *d = &h->delayq[(h->delay_head + h->delay_count) % HUB_DELAYQ_LEN];
	d->f = *f;
	d->f.ts_ns = due;
	d->src = src;
	d->due_ns = due;
	h->delay_count++;
}

static void deliver_due(hub_t *h, uint64_t now)
{
	for (uint32_t k = 0; k < HUB_DELAYQ_LEN && h->delay_count > 0u; k++) {
		hub_delayed_t *d = &h->delayq[h->delay_head];
		if (d->due_ns > now) {
			return;
		}
		h->delay_head = (h->delay_head + 1u) % HUB_DELAYQ_LEN;
		h->delay_count--;
		deliver_frame(h, d->src, &d->f);
	}
}

/* Completes the frame on the bus at h->inflight_end_ns. */
static void complete_tx(hub_t *h)
{
	const uint32_t src = h->inflight_src;
	const uint64_t end = h->inflight_end_ns;
	hub_node_t *s = &h->node[src];
	const bool alive = s->gen == h->inflight_gen && s->tx_count > 0u && !s->bus_off;
	h->inflight = false;
	h->bus_ns = end;
	if (h->inflight_corrupt || !alive) {
		/* Corrupted, or the transmitter vanished mid-frame: an error frame
		 * for everyone; a live transmitter retries automatically. */
		if (h->inflight_collision) {
			h->stats.c.id_collisions++;
			if (!h->cfg.quiet && h->stats.c.id_collisions == 1u) {
				report(h, "identifier 0x%X sent with different data by '%s' and '%s' at once: "
				          "bit errors (two nodes with the same ID?)",
				       (unsigned)h->inflight_f.id, node_name(h, src),
				       node_name(h, h->inflight_also[0]));
			}
		} else if (h->inflight_corrupt) {
			h->stats.c.corruptions++;
		}
		hub_stats_error(&h->stats, end - h->inflight_start_ns, end);
		deliver_error_all(h, alive ? src : HUB_NODES, end);
		return;
	}
	hal_can_frame_t f = h->inflight_f;
	f.ts_ns = end;
	tx_pop(h, src);
	for (uint32_t k = 0; k < h->inflight_n_also; k++) {
		const uint32_t o = h->inflight_also[k];
		if (h->node[o].gen == h->inflight_also_gen[k] && h->node[o].tx_count > 0u) {
			tx_pop(h, o); /* the same frame, sent together */
			h->stats.c.id_merged++;
		}
	}
	note_sender(h, src, &f);
	hub_stats_frame(&h->stats, f.id, (f.flags & HAL_CAN_FLAG_EFF) != 0u, h->inflight_bits,
	                end - h->inflight_start_ns, end);
	if (src == HUB_NODE_BABBLE) {
		h->stats.c.babble_frames++;
	}
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		if (is_receiver(h, i)) {
			hub_node_t *c = &h->node[i];
			const bool tx = was_transmitter(h, i, src);
			if (tx && c->tec > 0u) {
				c->tec--;
			} else if (!tx && c->rec > 0u) {
				c->rec = (uint16_t)(c->rec > 127u ? 119u : c->rec - 1u);
			}
			update_state(h, i, end);
		}
	}
	if (chance(h, h->cfg.drop_p)) {
		h->stats.c.drops++;
		return;
	}
	log_frame(h, &f);
	if (h->bridge_open && src != HUB_NODE_BRIDGE) {
		hal_can_frame_t out = f;
		out.ts_ns = 0;
		if (hal_can_send(&h->bridge, &out, 0) == 0) {
			h->stats.c.bridge_tx++;
		} else {
			h->stats.c.bridge_errors++;
		}
	}
	if (h->cfg.delay_ns > 0u || h->cfg.delay_jitter_ns > 0u) {
		const uint64_t jitter =
		    h->cfg.delay_jitter_ns ? rng_next(h) % (h->cfg.delay_jitter_ns + 1u) : 0u;
		h->stats.c.delayed++;
		f.ts_ns = end + h->cfg.delay_ns + jitter;
		if (h->cfg.clock == HUB_CLOCK_REALTIME) {
			queue_delayed(h, src, &f, f.ts_ns);
			return;
		}
	}
	deliver_frame(h, src, &f);
}

static void babble_inject(hub_t *h, uint64_t now)
{
	if (!h->cfg.babble || h->babble_next_ns > now || h->node[HUB_NODE_BABBLE].tx_count > 0u) {
		return;
	}
	hal_can_frame_t f;
	memset(&f, 0, sizeof(f));
	f.id = h->cfg.babble_id;
	f.flags = h->cfg.babble_eff ? HAL_CAN_FLAG_EFF : 0u;
	f.len = 8;
	simbus_put_u32(f.data, h->babble_seq++);
	(void)tx_push(h, HUB_NODE_BABBLE, &f, h->babble_next_ns);
	h->babble_next_ns += h->cfg.babble_period_ns;
}

static void bus_off_check(hub_t *h, uint64_t now)
{
	if (!h->cfg.bus_off || h->bus_off_done || now < h->cfg.bus_off_ns) {
		return;
	}
	h->bus_off_done = true;
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		if (h->node[i].st == HUB_ACTIVE && strcmp(h->node[i].name, h->cfg.bus_off_name) == 0) {
			enter_bus_off(h, i, now, "--bus-off");
		}
	}
}

static void tick(hub_t *h, uint64_t now)
{
	hub_stats_tick(&h->stats, now);
}

/* Virtual clock back-pressure: a frame may go on the bus only when every
 * receiver has room for what it causes (the frame, a state change, an
 * error frame). Clients holding the bus are timed from the first wait. */
static bool receivers_have_room(hub_t *h)
{
	bool room = true;
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		hub_node_t *c = &h->node[i];
		if (is_receiver(h, i) && c->out_count + HUB_OUTQ_MARGIN > HUB_OUTQ_LEN) {
			room = false;
			if (c->stall_since_ns == 0u) {
				c->stall_since_ns = mono_ns();
			}
		}
	}
	return room;
}

/* Virtual clock: transmits every pending frame, one at a time, each round
 * re-arbitrating among the queue heads. Returns false when it stopped
 * because a receiver's queue is full (the bus waits for it). */
static bool run_bus_virtual(hub_t *h)
{
	for (uint32_t step = 0; step < HUB_MAX_STEPS; step++) {
		bus_off_check(h, h->bus_ns);
		babble_inject(h, h->bus_ns);
		const int w = arbitrate(h);
		if (w < 0) {
			break;
		}
		if (!receivers_have_room(h)) {
			if (!h->stalled) {
				h->stalled = true;
				h->stats.c.stalls++;
			}
			return false;
		}
		const uint64_t arrival = h->node[w].tx_arrival_ns[h->node[w].tx_head];
		begin_tx(h, (uint32_t)w, arrival > h->bus_ns ? arrival : h->bus_ns);
		complete_tx(h);
		tick(h, h->bus_ns);
	}
	h->stalled = false;
	return true;
}

/* Virtual clock ADVANCE: the bus is idle until t (babbling node excepted).
 * Returns false when the bus had to wait for a reader first (call again). */
static bool advance_virtual(hub_t *h, uint64_t t)
{
	if (!run_bus_virtual(h)) {
		return false;
	}
	for (uint32_t step = 0; step < HUB_MAX_STEPS && h->cfg.babble && h->babble_next_ns <= t;
	     step++) {
		if (h->babble_next_ns > h->bus_ns) {
			h->bus_ns = h->babble_next_ns;
		}
		if (!run_bus_virtual(h)) {
			return false;
		}
	}
	if (t > h->bus_ns) {
		h->bus_ns = t;
	}
	bus_off_check(h, h->bus_ns);
	tick(h, h->bus_ns);
	return true;
}

/* Completes a waiting ADVANCE once the bus can run; then its clients are
 * read again. */
static void advance_pending(hub_t *h)
{
	if (!h->adv_pending || !advance_virtual(h, h->adv_ns)) {
		return;
	}
	h->adv_pending = false;
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		h->node[i].adv_wait = false;
	}
}

/* Realtime clock: frames occupy the bus in wall-clock time. */
static void run_bus_realtime(hub_t *h)
{
	const uint64_t now = hub_now_ns(h);
	bus_off_check(h, now);
	deliver_due(h, now);
	for (uint32_t step = 0; step < HUB_MAX_STEPS; step++) {
		if (h->inflight) {
			if (h->inflight_end_ns > now) {
				break;
			}
			complete_tx(h);
			continue;
		}
		babble_inject(h, now);
		const int w = arbitrate(h);
		if (w < 0) {
			break;
		}
		const uint64_t arrival = h->node[w].tx_arrival_ns[h->node[w].tx_head];
		begin_tx(h, (uint32_t)w, arrival > h->bus_ns ? arrival : h->bus_ns);
	}
	tick(h, now);
}

/* ---- client input ---- */

/* A client that said BYE or hung up: it receives nothing more, its queued
 * frames still go on the bus (both clocks); once they are out, a BYE
 * answer (for a BYE) and the slot is freed (reap_closing). */
static void begin_close(hub_t *h, uint32_t i, bool bye)
{
	hub_node_t *c = &h->node[i];
	c->st = HUB_CLOSING;
	c->bye_reply = bye;
	c->out_count = 0;
	c->stats_pending = false;
	c->flush_pending = false;
	if (!bye && c->fd >= 0) {
		close(c->fd);
		c->fd = -1;
	}
}

/* Frees the closing clients whose frames are all out; answers FLUSH. */
static void reap_closing(hub_t *h)
{
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		hub_node_t *c = &h->node[i];
		if (c->st == HUB_ACTIVE && c->flush_pending && c->tx_count == 0u) {
			uint8_t msg[SIMBUS_MAX_MSG];
			const int m = simbus_wire_encode(msg, sizeof(msg), SIMBUS_MSG_FLUSHED, 0, c->tx_lost,
			                                 hub_now_ns(h), NULL, 0);
			c->flush_pending = false;
			c->tx_lost = 0;
			if (m > 0) {
				(void)client_send(h, i, msg, (size_t)m);
			}
		}
		if (c->st != HUB_CLOSING || c->tx_count > 0u) {
			continue;
		}
		if (c->bye_reply) {
			uint8_t pl[4];
			simbus_put_u32(pl, c->tx_lost_total);
			send_bye(h, i, SIMBUS_BYE_ORDERLY, pl, sizeof(pl));
		}
		drop_client(h, i, NULL, false);
	}
}

/* Connections without HELLO in time, and (virtual clock) clients that hold
 * the bus for longer than --stall-timeout without reading. */
static void check_timeouts(hub_t *h)
{
	const uint64_t now = mono_ns();
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		hub_node_t *c = &h->node[i];
		if (c->st == HUB_CONNECTED && now >= c->hello_deadline_ns) {
			h->stats.c.no_hello++;
			send_bye(h, i, SIMBUS_BYE_NO_HELLO, NULL, 0);
			drop_client(h, i, "no HELLO within 2 s", true);
		} else if (c->st == HUB_ACTIVE && h->stalled && h->cfg.stall_timeout_ns > 0u &&
		           c->stall_since_ns != 0u && now - c->stall_since_ns >= h->cfg.stall_timeout_ns) {
			char why[128];
			snprintf(why, sizeof(why),
			         "read nothing for %.1f s while the bus waited for it (receive queue full)",
			         (double)h->cfg.stall_timeout_ns / 1e9);
			h->stats.c.queue_overflows++;
			send_bye(h, i, SIMBUS_BYE_STALLED, NULL, 0);
			drop_client(h, i, why, true);
		}
	}
}

/* Monotonic time of the next timeout check, or UINT64_MAX. */
static uint64_t next_timeout(const hub_t *h)
{
	uint64_t dl = UINT64_MAX;
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		const hub_node_t *c = &h->node[i];
		if (c->st == HUB_CONNECTED && c->hello_deadline_ns < dl) {
			dl = c->hello_deadline_ns;
		} else if (c->st == HUB_ACTIVE && h->stalled && h->cfg.stall_timeout_ns > 0u &&
		           c->stall_since_ns != 0u && c->stall_since_ns + h->cfg.stall_timeout_ns < dl) {
			dl = c->stall_since_ns + h->cfg.stall_timeout_ns;
		}
	}
	return dl;
}

static void malformed(hub_t *h, uint32_t i, const char *why)
{
	char msg[160];
	snprintf(msg, sizeof(msg), "malformed message (%s)", why);
	h->stats.c.malformed++;
	drop_client(h, i, msg, true);
}

static void on_hello(hub_t *h, uint32_t i, const simbus_msg_t *m)
{
	hub_node_t *c = &h->node[i];
	if (c->st != HUB_CONNECTED) {
		malformed(h, i, "second HELLO");
		return;
	}
	if (m->id != SIMBUS_VERSION) {
		malformed(h, i, "HELLO with an unsupported protocol version");
		return;
	}
	if (m->payload_len > SIMBUS_MAX_NAME) {
		malformed(h, i, "client name longer than 64 bytes");
		return;
	}
	for (size_t k = 0; k < m->payload_len; k++) {
		const uint8_t b = m->payload[k];
		c->name[k] = (char)((b < 0x20u || b == 0x7Fu) ? '?' : b);
	}
	c->name[m->payload_len] = '\0';
	if (c->name[0] == '\0') {
		snprintf(c->name, sizeof(c->name), "client%u", i);
	}
	c->recv_own = (m->flags & SIMBUS_HELLO_RECV_OWN) != 0u;
	c->batch = (m->flags & SIMBUS_HELLO_BATCH) != 0u;
	c->st = HUB_ACTIVE;
	uint8_t pl[SIMBUS_WELCOME_LEN];
	uint8_t msg[SIMBUS_MAX_MSG];
	const uint64_t now = hub_now_ns(h);
	simbus_put_u32(pl, h->cfg.bitrate);
	simbus_put_u32(pl + 4, h->cfg.dbitrate);
	simbus_put_u64(pl + 8, now);
	simbus_put_u64(pl + 16, h->cfg.epoch_ns);
	const int n = simbus_wire_encode(msg, sizeof(msg), SIMBUS_MSG_WELCOME,
	                               c->batch ? SIMBUS_WELCOME_BATCH : 0u, i, now, pl, sizeof(pl));
	if (n > 0 && client_send(h, i, msg, (size_t)n)) {
		if (h->cfg.bus_off && h->bus_off_done && strcmp(c->name, h->cfg.bus_off_name) == 0) {
			enter_bus_off(h, i, now, "--bus-off");
		}
	}
}

/* Handles one datagram of client i; returns false when it was dropped. */
static bool on_datagram(hub_t *h, uint32_t i, const uint8_t *buf, size_t n)
{
	simbus_msg_t m;
	const char *why = NULL;
	if (simbus_wire_decode(buf, n, &m, &why) != 0) {
		malformed(h, i, why);
		return false;
	}
	hub_node_t *c = &h->node[i];
	if (m.type != SIMBUS_MSG_HELLO && m.type != SIMBUS_MSG_BYE && c->st != HUB_ACTIVE) {
		malformed(h, i, "message before HELLO");
		return false;
	}
	switch (m.type) {
	case SIMBUS_MSG_HELLO:
		on_hello(h, i, &m);
		break;
	case SIMBUS_MSG_TX: {
		hal_can_frame_t f;
		if (simbus_wire_to_frame(&m, &f) != 0 || !simbus_frame_valid(&f)) {
			malformed(h, i, "invalid frame");
			return false;
		}
		if (c->bus_off) {
			h->stats.c.tx_discarded++;
		} else {
			(void)tx_push(h, i, &f, hub_now_ns(h)); /* room checked before reading */
		}
		break;
	}
	case SIMBUS_MSG_ADVANCE: {
		if (m.payload_len != 8u) {
			malformed(h, i, "ADVANCE without its 8-byte time");
			return false;
		}
		const uint64_t t = simbus_get_u64(m.payload);
		if (t > SIMBUS_MAX_BUS_NS) {
			malformed(h, i, "ADVANCE beyond the bus clock's range (2^62 ns)");
			return false;
		}
		if (h->cfg.clock != HUB_CLOCK_VIRTUAL) {
			break;
		}
		if (h->adv_pending || !advance_virtual(h, t)) {
			/* the bus waits for a reader: this client's next messages
			 * are read once the ADVANCE is done */
			if (!h->adv_pending || t > h->adv_ns) {
				h->adv_ns = t;
			}
			h->adv_pending = true;
			c->adv_wait = true;
		}
		break;
	}
	case SIMBUS_MSG_FLUSH:
		c->flush_pending = true;
		reap_closing(h);
		break;
	case SIMBUS_MSG_STATS_REQ:
		if (c->out_count > 0u) {
			c->stats_pending = true;
		} else {
			send_stats(h, i);
		}
		break;
	case SIMBUS_MSG_BYE:
		if (c->st == HUB_CONNECTED) {
			drop_client(h, i, NULL, false);
		} else {
			begin_close(h, i, true);
		}
		return false;
	default: {
		char t[40];
		snprintf(t, sizeof(t), "unknown type 0x%02X", m.type);
		malformed(h, i, t);
		return false;
	}
	}
	return h->node[i].st != HUB_FREE;
}

/* A client's BATCH: only TX messages, at most SIMBUS_MAX_BATCH_TX, checked
 * whole before any of them is queued. Returns false when it was dropped. */
static bool on_batch(hub_t *h, uint32_t i, const uint8_t *buf, size_t n)
{
	const char *why = NULL;
	size_t off = 0;
	uint32_t k = 0;
	const uint8_t *m = NULL;
	size_t mlen = 0;
	int r;
	if (!h->node[i].batch || h->node[i].st != HUB_ACTIVE) {
		malformed(h, i, "BATCH not negotiated in HELLO");
		return false;
	}
	if (n >= SIMBUS_HDR_SIZE && buf[2] > SIMBUS_MAX_BATCH_TX) {
		malformed(h, i, "BATCH of more than 32 frames");
		return false;
	}
	while ((r = simbus_batch_next(buf, n, &off, &k, &m, &mlen, &why)) == 1) {
		if (m[0] != SIMBUS_MSG_TX) {
			malformed(h, i, "a BATCH from a client carries only TX messages");
			return false;
		}
	}
	if (r != 0) {
		malformed(h, i, why);
		return false;
	}
	h->stats.c.batches_in++;
	off = 0;
	k = 0;
	while (simbus_batch_next(buf, n, &off, &k, &m, &mlen, NULL) == 1) {
		if (!on_datagram(h, i, m, mlen)) {
			return false;
		}
	}
	return h->node[i].st != HUB_FREE;
}

/* Room in the transmit queue for one more datagram of client i. */
static bool tx_room(const hub_node_t *c)
{
	return c->tx_count + (c->batch ? SIMBUS_MAX_BATCH_TX : 1u) <= HUB_TXQ_LEN;
}

static void read_client(hub_t *h, uint32_t i)
{
	uint8_t *buf = h->batch_in;
	for (uint32_t k = 0; k < HUB_READ_BURST; k++) {
		hub_node_t *c = &h->node[i];
		if (c->st == HUB_FREE || c->st == HUB_CLOSING || c->adv_wait || !tx_room(c)) {
			return; /* full: leave the rest in the socket (back-pressure) */
		}
		const ssize_t n = recv(c->fd, buf, sizeof(h->batch_in), MSG_DONTWAIT | MSG_TRUNC);
		if (n < 0) {
			if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
				return;
			}
			h->stats.c.clients_lost++;
			drop_client(h, i, strerror(errno), false);
			return;
		}
		if (n == 0) {
			if (c->st == HUB_CONNECTED) {
				drop_client(h, i, NULL, false); /* a probe: never said HELLO */
				return;
			}
			h->stats.c.clients_lost++;
			report(h, "client %u '%s': closed without BYE", i, node_name(h, i));
			begin_close(h, i, false);
			return;
		}
		if ((size_t)n > (buf[0] == SIMBUS_MSG_BATCH ? SIMBUS_MAX_BATCH : SIMBUS_MAX_MSG)) {
			char why[64];
			snprintf(why, sizeof(why), "datagram of %zd bytes", n);
			malformed(h, i, why);
			return;
		}
		if (buf[0] == SIMBUS_MSG_BATCH) {
			if (!on_batch(h, i, buf, (size_t)n)) {
				return;
			}
		} else if (!on_datagram(h, i, buf, (size_t)n)) {
			return;
		}
	}
}

static void accept_clients(hub_t *h)
{
	for (uint32_t k = 0; k < HUB_MAX_CLIENTS; k++) {
		const int fd = accept4(h->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
		if (fd < 0) {
			return;
		}
		uint32_t slot = HUB_MAX_CLIENTS;
		for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
			if (h->node[i].st == HUB_FREE) {
				slot = i;
				break;
			}
		}
		if (slot == HUB_MAX_CLIENTS) {
			report(h, "refusing a client: all %u slots in use", HUB_MAX_CLIENTS);
			h->stats.c.clients_dropped++;
			h->stats.c.refused_full++;
			uint8_t msg[SIMBUS_MAX_MSG];
			const int m = simbus_wire_encode(msg, sizeof(msg), SIMBUS_MSG_BYE, 0, SIMBUS_BYE_FULL,
			                                 hub_now_ns(h), NULL, 0);
			if (m > 0) {
				(void)send(fd, msg, (size_t)m, MSG_DONTWAIT | MSG_NOSIGNAL);
			}
			close(fd);
			continue;
		}
		hub_node_t *c = &h->node[slot];
		const uint32_t gen = c->gen + 1u;
		memset(c, 0, sizeof(*c));
		c->gen = gen;
		c->fd = fd;
		c->st = HUB_CONNECTED;
		c->hello_deadline_ns = mono_ns() + (uint64_t)SIMBUS_HELLO_TIMEOUT_MS * 1000000u;
	}
}

static void read_bridge(hub_t *h)
{
	for (uint32_t k = 0; k < HUB_READ_BURST; k++) {
		if (h->node[HUB_NODE_BRIDGE].tx_count >= HUB_TXQ_LEN) {
			return;
		}
		hal_can_frame_t f;
		const int r = hal_can_recv(&h->bridge, &f, 0);
		if (r == PRIMO_EAGAIN || r == PRIMO_ETIMEDOUT) {
			return;
		}
		if (r != 0) {
			report(h, "bridge %s: receive failed (%s); bridge closed", h->cfg.bridge_spec,
			       primo_strerror(r));
			hal_can_close(&h->bridge);
			h->bridge_open = false;
			return;
		}
		if ((f.flags & HAL_CAN_FLAG_ERR) || !simbus_frame_valid(&f)) {
			continue;
		}
		h->stats.c.bridge_rx++;
		(void)tx_push(h, HUB_NODE_BRIDGE, &f, hub_now_ns(h));
	}
}

/* ---- set-up and main loop ---- */

static int make_listen_socket(hub_t *h, const char *path)
{
	struct sockaddr_un sa;
	memset(&sa, 0, sizeof(sa));
	sa.sun_family = AF_UNIX;
	if (strlen(path) >= sizeof(sa.sun_path)) {
		fprintf(stderr, "primo-bus: socket path too long (max %zu bytes): %s\n",
		        sizeof(sa.sun_path) - 1u, path);
		return PRIMO_EINVAL;
	}
	memcpy(sa.sun_path, path, strlen(path) + 1u);
	struct stat st;
	if (lstat(path, &st) == 0) {
		if (!S_ISSOCK(st.st_mode)) {
			fprintf(stderr, "primo-bus: %s exists and is not a socket; refusing to replace it\n",
			        path);
			return PRIMO_EINVAL;
		}
		const int probe = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
		if (probe >= 0 && connect(probe, (const struct sockaddr *)&sa, sizeof(sa)) == 0) {
			close(probe);
			fprintf(stderr, "primo-bus: a hub is already listening on %s\n", path);
			return PRIMO_EINVAL;
		}
		if (probe >= 0) {
			close(probe);
		}
		unlink(path); /* stale socket of a hub that died */
	}
	const int fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd < 0) {
		fprintf(stderr, "primo-bus: socket: %s\n", strerror(errno));
		return PRIMO_EIO;
	}
	const mode_t old = umask(0177);
	const int b = bind(fd, (const struct sockaddr *)&sa, sizeof(sa));
	umask(old);
	if (b != 0 || chmod(path, 0600) != 0 || listen(fd, (int)HUB_MAX_CLIENTS) != 0) {
		fprintf(stderr, "primo-bus: cannot listen on %s: %s\n", path, strerror(errno));
		close(fd);
		return PRIMO_EIO;
	}
	h->listen_fd = fd;
	return 0;
}

int hub_init(hub_t *h, const hub_cfg_t *cfg)
{
	memset(h, 0, sizeof(*h));
	h->cfg = *cfg;
	h->listen_fd = -1;
	for (uint32_t i = 0; i < HUB_NODES; i++) {
		h->node[i].fd = -1;
	}
	h->node[HUB_NODE_BRIDGE].st = HUB_ACTIVE;
	snprintf(h->node[HUB_NODE_BRIDGE].name, sizeof(h->node[0].name), "bridge");
	h->node[HUB_NODE_BABBLE].st = HUB_ACTIVE;
	snprintf(h->node[HUB_NODE_BABBLE].name, sizeof(h->node[0].name), "babble");
	h->rng = cfg->seed;
	h->babble_next_ns = cfg->babble_start_ns;
	hub_stats_init(&h->stats, cfg->stats_interval_ns ? cfg->stats_interval_ns : NS_PER_S,
	               cfg->stats_interval_ns ? stderr : NULL);
	int r = make_listen_socket(h, cfg->socket_path);
	if (r != 0) {
		return r;
	}
	if (cfg->log_path != NULL) {
		h->log = fopen(cfg->log_path, "w");
		if (h->log == NULL) {
			fprintf(stderr, "primo-bus: cannot write the log %s: %s\n", cfg->log_path,
			        strerror(errno));
			hub_fini(h);
			return PRIMO_EIO;
		}
		(void)setvbuf(h->log, NULL, _IONBF, 0); /* whole lines from logbuf, once a round */
	}
	if (cfg->bridge_spec != NULL) {
		const hal_can_config_t cc = {cfg->bridge_spec, "primo-bus", false};
		r = hal_can_open(&h->bridge, &cc);
		if (r != 0) {
			fprintf(stderr, "primo-bus: cannot open the bridge %s: %s\n", cfg->bridge_spec,
			        primo_strerror(r));
			hub_fini(h);
			return PRIMO_EIO;
		}
		h->bridge_open = true;
	}
	h->mono_start_ns = mono_ns();
	if (!cfg->epoch_set) {
		h->cfg.epoch_ns = wall_ns();
	}
	return 0;
}

static void next_deadline(uint64_t *dl, uint64_t t)
{
	if (t < *dl) {
		*dl = t;
	}
}

/* Whether some client's socket is full (it has POLLOUT to wait for). */
static bool out_waiting(const hub_t *h)
{
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		if (h->node[i].st != HUB_FREE && h->node[i].out_count > 0u) {
			return true;
		}
	}
	return false;
}

/* The end of a round: the log first, then what the round made visible to
 * each client, one datagram each (a BATCH for the clients that asked for
 * them). Virtual clock: a bus that waited for the queues runs on now that
 * they are out, until it is done or a socket is full (poll waits for it). */
static void flush_round(hub_t *h)
{
	for (uint32_t step = 0; step < HUB_MAX_STEPS; step++) {
		log_flush(h);
		for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
			hub_node_t *c = &h->node[i];
			if (c->st != HUB_FREE && c->fd >= 0 && c->out_count > 0u) {
				flush_out(h, i);
			}
		}
		if (h->cfg.clock != HUB_CLOCK_VIRTUAL || !h->stalled || out_waiting(h)) {
			return;
		}
		if (run_bus_virtual(h)) {
			advance_pending(h);
		}
		reap_closing(h);
	}
}

int hub_run(hub_t *h)
{
	struct pollfd *pfd = h->pfd;
	uint32_t *who = h->pfd_node;
	sigset_t unblocked;
	sigemptyset(&unblocked);
	while (!h->stop) {
		nfds_t n = 0;
		pfd[n].fd = h->listen_fd;
		pfd[n].events = POLLIN;
		who[n++] = HUB_NODES;
		for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
			hub_node_t *c = &h->node[i];
			if (c->st == HUB_FREE || c->st == HUB_CLOSING) {
				continue;
			}
			pfd[n].fd = c->fd;
			pfd[n].events = (short)((tx_room(c) && !c->adv_wait ? POLLIN : 0) |
			                        (c->out_count > 0u || c->stats_pending ? POLLOUT : 0));
			who[n++] = i;
		}
		if (h->bridge_open) {
			pfd[n].fd = hal_can_get_fd(&h->bridge);
			pfd[n].events = POLLIN;
			who[n++] = HUB_NODE_BRIDGE;
		}
		struct timespec tmo;
		const struct timespec *ptmo = NULL;
		const uint64_t tdl = next_timeout(h);
		if (tdl != UINT64_MAX) {
			const uint64_t m = mono_ns();
			const uint64_t wait = tdl > m ? tdl - m : 0u;
			tmo.tv_sec = (time_t)(wait / NS_PER_S);
			tmo.tv_nsec = (long)(wait % NS_PER_S);
			ptmo = &tmo;
		}
		if (h->cfg.clock == HUB_CLOCK_REALTIME) {
			const uint64_t now = hub_now_ns(h);
			uint64_t dl = now + NS_PER_S;
			if (h->inflight) {
				next_deadline(&dl, h->inflight_end_ns);
			} else if (arbitrate(h) >= 0) {
				dl = now;
			}
			if (h->cfg.babble) {
				next_deadline(&dl, h->babble_next_ns);
			}
			if (h->cfg.bus_off && !h->bus_off_done) {
				next_deadline(&dl, h->cfg.bus_off_ns);
			}
			if (h->delay_count > 0u) {
				next_deadline(&dl, h->delayq[h->delay_head].due_ns);
			}
			next_deadline(&dl, h->stats.window_start_ns + h->stats.window_ns);
			uint64_t wait = dl > now ? dl - now : 0u;
			if (ptmo != NULL && (uint64_t)tmo.tv_sec * NS_PER_S + (uint64_t)tmo.tv_nsec < wait) {
				wait = (uint64_t)tmo.tv_sec * NS_PER_S + (uint64_t)tmo.tv_nsec;
			}
			tmo.tv_sec = (time_t)(wait / NS_PER_S);
			tmo.tv_nsec = (long)(wait % NS_PER_S);
			ptmo = &tmo;
		}
		const int r = ppoll(pfd, n, ptmo, &unblocked);
		if (h->want_stats) {
			h->want_stats = 0;
			hub_stats_print(&h->stats, hub_now_ns(h), stderr);
		}
		if (r < 0) {
			if (errno == EINTR) {
				continue;
			}
			report(h, "poll: %s", strerror(errno));
			continue;
		}
		for (nfds_t k = 0; k < n; k++) {
			const uint32_t i = who[k];
			if (pfd[k].revents == 0) {
				continue;
			}
			if (i == HUB_NODES) {
				accept_clients(h);
			} else if (i == HUB_NODE_BRIDGE) {
				read_bridge(h);
			} else if (h->node[i].st != HUB_FREE && h->node[i].fd == pfd[k].fd) {
				if (pfd[k].revents & POLLOUT) {
					flush_out(h, i);
				}
				if (h->node[i].st != HUB_FREE &&
				    (pfd[k].revents & (POLLIN | POLLHUP | POLLERR))) {
					read_client(h, i);
				}
			}
		}
		check_timeouts(h);
		if (h->cfg.clock == HUB_CLOCK_REALTIME) {
			run_bus_realtime(h);
		} else if (run_bus_virtual(h)) {
			advance_pending(h);
		}
		reap_closing(h);
		flush_round(h);
	}
	return 0;
}

void hub_request_stop(hub_t *h)
{
	h->stop = 1;
}

void hub_request_stats(hub_t *h)
{
	h->want_stats = 1;
}

void hub_fini(hub_t *h)
{
	for (uint32_t i = 0; i < HUB_MAX_CLIENTS; i++) {
		if (h->node[i].st != HUB_FREE) {
			if (h->node[i].st != HUB_CLOSING) {
				send_bye(h, i, SIMBUS_BYE_SHUTDOWN, NULL, 0);
			}
			drop_client(h, i, NULL, false);
		}
	}
	if (h->bridge_open) {
		hal_can_close(&h->bridge);
		h->bridge_open = false;
	}
	if (h->log != NULL) {
		log_flush(h);
		fclose(h->log);
		h->log = NULL;
	}
	if (h->listen_fd >= 0) {
		close(h->listen_fd);
		h->listen_fd = -1;
		unlink(h->cfg.socket_path);
	}
}
