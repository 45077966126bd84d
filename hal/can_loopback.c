/*
 * hal/can_loopback.c — in-memory CAN buses ("loopback:N") for unit tests.
 *
 * The HAL_CAN_LOOPBACK_BUSES bus instances below are the platform's
 * board-level instances (static, fixed-size). Each bus has up to
 * HAL_CAN_LOOPBACK_NODES open channels, each with a ring of
 * HAL_CAN_LOOPBACK_QLEN frames. A frame sent is queued, filters permitting,
 * to every other open channel of the bus, and to the sender itself when it
 * set recv_own; a full ring drops the frame and counts it in rx_dropped.
 *
 * Time: each bus has a clock that starts at 0 and advances, per frame sent,
 * by the frame's nominal length at 1 Mbit/s (1 us per bit, no stuff bits,
 * FD data phase counted at the same rate; see frame_bits()); the frame is
 * stamped with the clock after the advance, so timestamps are deterministic,
 * non-zero and increasing.
 *
 * Blocking: the bus is single-threaded and in-memory, so nothing can arrive
 * while a receiver waits. recv with a timeout and nothing queued returns
 * PRIMO_ETIMEDOUT at once, without sleeping (and a wait-forever recv too).
 * Not thread-safe.
 */
#include <string.h>

#include "can_priv.h"

struct lb_node {
	bool used;
	bool recv_own;
	uint16_t head;  /* index of the oldest queued frame */
	uint16_t count; /* frames queued */
	uint8_t n_filters;
	hal_can_filter_t filters[HAL_CAN_MAX_FILTERS];
	hal_can_status_t st;
	hal_can_frame_t ring[HAL_CAN_LOOPBACK_QLEN];
};

struct lb_bus {
	uint64_t clock_ns;
	struct lb_node nodes[HAL_CAN_LOOPBACK_NODES];
};

_Static_assert(HAL_CAN_LOOPBACK_QLEN <= 0xFFFFu, "ring index is 16-bit");
_Static_assert(HAL_CAN_LOOPBACK_NODES <= 0xFFu && HAL_CAN_LOOPBACK_BUSES <= 0xFFu,
               "slot indices are 8-bit");

static struct lb_bus lb_buses[HAL_CAN_LOOPBACK_BUSES];

/* Nominal bits of a frame without stuff bits: SOF, arbitration, control,
 * data, CRC, delimiters, ACK, EOF and intermission. */
static uint32_t frame_bits(const hal_can_frame_t *f)
{
	const bool eff = (f->flags & HAL_CAN_FLAG_EFF) != 0u;
	const bool rtr = (f->flags & HAL_CAN_FLAG_RTR) != 0u;
	const uint32_t data = rtr ? 0u : 8u * f->len;
	if (f->flags & HAL_CAN_FLAG_FD) {
		const uint32_t crc = f->len > 16u ? 21u : 17u;
		return (eff ? 50u : 31u) + data + crc + 4u /* stuff count */ + 12u;
	}
	return (eff ? 64u : 44u) + data + 3u;
}

static struct lb_node *node_of(hal_can_chan_t *ch)
{
	return &lb_buses[ch->u.lb.bus].nodes[ch->u.lb.node];
}

static void enqueue(struct lb_node *n, const hal_can_frame_t *f)
{
	if (!hal_can_filters_accept(n->filters, n->n_filters, f)) {
		return;
	}
	if (n->count >= HAL_CAN_LOOPBACK_QLEN) {
		hal_can_count(&n->st.rx_dropped);
		return;
	}
	const uint32_t tail = ((uint32_t)n->head + n->count) % HAL_CAN_LOOPBACK_QLEN;
	n->ring[tail] = *f;
	n->count++;
}

static int lb_send(hal_can_chan_t *ch, const hal_can_frame_t *f, int32_t timeout_us)
{
	(void)timeout_us;
	struct lb_bus *bus = &lb_buses[ch->u.lb.bus];
	bus->clock_ns += 1000u * (uint64_t)frame_bits(f);
	hal_can_frame_t out = *f;
	out.ts_ns = bus->clock_ns;
	if (out.flags & HAL_CAN_FLAG_RTR) {
		memset(out.data, 0, sizeof(out.data));
	}
	for (uint8_t i = 0; i < HAL_CAN_LOOPBACK_NODES; i++) {
		struct lb_node *n = &bus->nodes[i];
		if (n->used && (i != ch->u.lb.node || n->recv_own)) {
			enqueue(n, &out);
		}
	}
	return 0;
}

static int lb_recv(hal_can_chan_t *ch, hal_can_frame_t *f, int32_t timeout_us)
{
	struct lb_node *n = node_of(ch);
	if (n->count == 0u) {
		return timeout_us == 0 ? PRIMO_EAGAIN : PRIMO_ETIMEDOUT;
	}
	*f = n->ring[n->head];
	n->head = (uint16_t)((n->head + 1u) % HAL_CAN_LOOPBACK_QLEN);
	n->count--;
	return 0;
}

static int lb_set_filters(hal_can_chan_t *ch, const hal_can_filter_t *flt, size_t n)
{
	struct lb_node *nd = node_of(ch);
	hal_can_filters_store(nd->filters, &nd->n_filters, flt, n);
	return 0;
}

static int lb_get_status(hal_can_chan_t *ch, hal_can_status_t *st)
{
	*st = node_of(ch)->st;
	return 0;
}

static void lb_close(hal_can_chan_t *ch)
{
	struct lb_node *n = node_of(ch);
	n->used = false;
	n->count = 0;
	n->head = 0;
}

/* Sends are delivered at once: nothing is ever waiting. */
static int lb_flush(hal_can_chan_t *ch, int32_t timeout_us)
{
	(void)ch;
	(void)timeout_us;
	return 0;
}

static const struct hal_can_ops lb_ops = {
	.name = "loopback",
	.send = lb_send,
	.recv = lb_recv,
	.close = lb_close,
	.set_filters = lb_set_filters,
	.get_status = lb_get_status,
	.get_fd = NULL,
	.flush = lb_flush,
};

int hal_can_loopback_open(hal_can_chan_t *ch, unsigned bus, const hal_can_config_t *cfg,
                          char *msg, size_t msg_size)
{
	struct lb_bus *b = &lb_buses[bus];
	for (uint8_t i = 0; i < HAL_CAN_LOOPBACK_NODES; i++) {
		struct lb_node *n = &b->nodes[i];
		if (n->used) {
			continue;
		}
		n->used = true;
		n->recv_own = cfg->recv_own;
		n->head = 0;
		n->count = 0;
		n->n_filters = 0;
		memset(&n->st, 0, sizeof(n->st));
		n->st.state = HAL_CAN_STATE_ERROR_ACTIVE;
		ch->u.lb.bus = (uint8_t)bus;
		ch->u.lb.node = i;
		ch->ops = &lb_ops;
		return 0;
	}
	hal_can_set_msg(msg, msg_size, "loopback:%u: all %u channels of the bus are open", bus,
	                HAL_CAN_LOOPBACK_NODES);
	return PRIMO_ENOSPC;
}
