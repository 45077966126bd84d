/*
 * hal/linux/can_simbus.c — client of the userspace bus hub ("simbus:PATH"),
 * protocol in fieldbus_sim/include/simbus/proto.h.
 *
 * open: connect a SOCK_SEQPACKET socket to PATH, send HELLO (recv_own as
 * SIMBUS_HELLO_RECV_OWN) and wait up to HAL_CAN_SIMBUS_HELLO_TIMEOUT_MS
 * for WELCOME. recv: RX messages become frames (filters applied here, error
 * frames counted and passed through), STATE messages update the status kept
 * for get_status, DROPPED adds to rx_dropped, STATS and unknown hub messages
 * are skipped, BYE (its reason kept for closed_why) or a hang-up closes the
 * session (PRIMO_ECLOSED). flush: FLUSH, then wait for FLUSHED (frames that
 * arrive meanwhile are kept for recv). close: BYE, wait (bounded) for the
 * hub's BYE, which comes once the frames this client queued are on the bus,
 * then close the socket.
 *
 * BATCH messages (asked for in HELLO unless PRIMO_SIMBUS_BATCH=0, used when
 * the hub's WELCOME agrees): a BATCH from the hub is kept in rxb and walked
 * message by message, so recv costs no system call while it has frames left
 * (callers drain recv to PRIMO_EAGAIN before polling the fd); send_batch
 * puts up to SIMBUS_MAX_BATCH_TX frames in one datagram and keeps nothing.
 */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "../can_priv.h"
#include "simbus/proto.h"
#include "simbus/wire.h"
#include "deadline.h"

/* Sends one datagram, waiting for room until deadline_us (< 0: forever;
 * == now: non-blocking). */
static int send_dgram(struct hal_can_simbus *s, const uint8_t *buf, size_t n, int64_t deadline_us,
                      bool nonblock)
{
	for (uint32_t tries = 0; tries < 1000000u; tries++) {
		const ssize_t r = send(s->fd, buf, n, MSG_DONTWAIT | MSG_NOSIGNAL);
		if (r == (ssize_t)n) {
			return 0;
		}
		if (r >= 0) {
			return PRIMO_EIO;
		}
		if (errno == EINTR) {
			continue;
		}
		if (errno == EPIPE || errno == ECONNRESET || errno == ENOTCONN) {
			s->peer_closed = true;
			return PRIMO_ECLOSED;
		}
		if (errno != EAGAIN && errno != EWOULDBLOCK) {
			return PRIMO_EIO;
		}
		if (nonblock) {
			return PRIMO_EAGAIN;
		}
		struct pollfd p = {.fd = s->fd, .events = POLLOUT, .revents = 0};
		const int ms = hal_linux_poll_ms(deadline_us);
		if (ms == 0) {
			return PRIMO_ETIMEDOUT;
		}
		if (poll(&p, 1, ms) < 0 && errno != EINTR) {
			return PRIMO_EIO;
		}
	}
	return PRIMO_ETIMEDOUT;
}

/* Reads one datagram without waiting: 0 and the message in buf (size in n),
 * PRIMO_EAGAIN, PRIMO_ECLOSED or PRIMO_EIO. */
static int read_dgram(struct hal_can_simbus *s, uint8_t *buf, size_t size, size_t *n)
{
	ssize_t r = recv(s->fd, buf, size, MSG_DONTWAIT | MSG_TRUNC);
	if (r < 0 && errno == ECONNRESET) {
		/* the hub closed with our messages unread: the error comes
		 * first, what it sent before (its BYE) is still queued */
		r = recv(s->fd, buf, size, MSG_DONTWAIT | MSG_TRUNC);
		if (r < 0 && errno == EAGAIN) {
			r = 0;
		}
	}
	if (r < 0) {
		if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
			return PRIMO_EAGAIN;
		}
		if (errno == ECONNRESET || errno == ENOTCONN || errno == EPIPE) {
			s->peer_closed = true;
			return PRIMO_ECLOSED;
		}
		return PRIMO_EIO;
	}
	if (r == 0) {
		s->peer_closed = true;
		return PRIMO_ECLOSED;
	}
	*n = (size_t)r;
	return 0;
}

_Static_assert(HAL_CAN_SIMBUS_BATCH == SIMBUS_MAX_BATCH, "the receive buffer holds one BATCH");

/* Reads the socket's next datagram into s->rxb. A BATCH stays there, to be
 * walked (*single = false); another message is in s->rxb, *n bytes.
 * @retval 0, PRIMO_EAGAIN (also: a datagram too large for us, skipped),
 * PRIMO_ECLOSED, PRIMO_EIO */
static int load_dgram(struct hal_can_simbus *s, size_t *n, bool *single)
{
	size_t len = 0;
	*n = 0;
	const int rc = read_dgram(s, s->rxb, sizeof(s->rxb), &len);
	if (rc != 0) {
		return rc;
	}
	*n = len;
	if (len > sizeof(s->rxb)) {
		return PRIMO_EAGAIN; /* larger than any message we take (STATS) */
	}
	*single = !(s->batch && len >= SIMBUS_HDR_SIZE && s->rxb[0] == SIMBUS_MSG_BATCH);
	if (!*single) {
		s->rxb_len = (uint16_t)len;
		s->rxb_off = SIMBUS_HDR_SIZE;
		s->rxb_k = 0;
		s->rxb_n = s->rxb[2];
	}
	*n = len;
	return 0;
}

/* The next hub message without waiting: the rest of the last BATCH first,
 * then the socket's next datagram. peek: only look at a buffered one (never
 * reads the socket). @retval 0 (message in *m, *n), PRIMO_EAGAIN,
 * PRIMO_ECLOSED, PRIMO_EIO */
static int next_msg_x(struct hal_can_simbus *s, const uint8_t **m, size_t *n, bool peek)
{
	for (uint32_t tries = 0; tries < 64u; tries++) {
		if (s->rxb_k < s->rxb_n) {
			size_t off = s->rxb_off;
			uint32_t k = s->rxb_k;
			if (simbus_batch_next(s->rxb, s->rxb_len, &off, &k, m, n, NULL) == 1) {
				if (!peek) {
					s->rxb_off = (uint16_t)off;
					s->rxb_k = k;
				}
				return 0;
			}
			s->rxb_k = s->rxb_n = 0; /* a malformed rest: skipped */
			continue;
		}
		if (peek) {
			return PRIMO_EAGAIN;
		}
		bool single = true;
		const int rc = load_dgram(s, n, &single);
		if (rc == PRIMO_EAGAIN && *n > 0u) {
			continue;
		}
		if (rc != 0) {
			return rc;
		}
		if (single) {
			*m = s->rxb;
			return 0;
		}
	}
	return PRIMO_EAGAIN;
}

static int next_msg(struct hal_can_simbus *s, const uint8_t **m, size_t *n)
{
	return next_msg_x(s, m, n, false);
}

static void add_sat(uint32_t *c, uint32_t n)
{
	*c = *c > UINT32_MAX - n ? UINT32_MAX : *c + n;
}

/* Handles one hub message. @retval 0 (frame in *f), PRIMO_EAGAIN (consumed,
 * no frame for the caller), PRIMO_ECLOSED; FLUSHED: 1 (lost count in f->id) */
static int on_msg(struct hal_can_simbus *s, const uint8_t *buf, size_t n, hal_can_frame_t *f)
{
	if (n < SIMBUS_HDR_SIZE) {
		return PRIMO_EAGAIN;
	}
	const uint8_t type = buf[0], flags = buf[1], len = buf[2];
	const bool sized = len <= SIMBUS_MAX_PAYLOAD && n == SIMBUS_HDR_SIZE + len;
	switch (type) {
	case SIMBUS_MSG_RX:
		if (!sized) {
			return PRIMO_EAGAIN;
		}
		memset(f, 0, sizeof(*f));
		f->flags = flags;
		f->id = simbus_get_u32(buf + 4);
		f->ts_ns = simbus_get_u64(buf + 8);
		f->len = len;
		if ((flags & HAL_CAN_FLAG_RTR) == 0u) {
			memcpy(f->data, buf + SIMBUS_HDR_SIZE, len);
		}
		if (f->flags & HAL_CAN_FLAG_ERR) {
			hal_can_count(&s->st.error_frames);
			return 0;
		}
		return hal_can_filters_accept(s->filters, s->n_filters, f) ? 0 : PRIMO_EAGAIN;
	case SIMBUS_MSG_STATE:
		if (sized && len >= 4u) {
			const uint32_t st = simbus_get_u32(buf + 4);
			s->st.state = st <= (uint32_t)HAL_CAN_STATE_STOPPED ? (enum hal_can_state)st
			                                                     : HAL_CAN_STATE_STOPPED;
			s->st.tx_err = simbus_get_u16(buf + SIMBUS_HDR_SIZE);
			s->st.rx_err = simbus_get_u16(buf + SIMBUS_HDR_SIZE + 2);
		}
		return PRIMO_EAGAIN;
	case SIMBUS_MSG_DROPPED:
		add_sat(&s->st.rx_dropped, simbus_get_u32(buf + 4));
		return PRIMO_EAGAIN;
	case SIMBUS_MSG_FLUSHED:
		f->id = simbus_get_u32(buf + 4);
		return 1;
	case SIMBUS_MSG_BYE:
		s->peer_closed = true;
		s->bye_reason = (int32_t)(simbus_get_u32(buf + 4) & 0x7FFFFFFFu);
		return PRIMO_ECLOSED;
	default:
		return PRIMO_EAGAIN; /* WELCOME again, STATS, or newer types */
	}
}

/* Takes in the control messages (STATE, BYE, ...) at the head of the
 * receive queue, stopping at the first RX, so that send sees a bus-off or
 * a closed hub without consuming frames meant for recv. */
static void take_control_msgs(struct hal_can_simbus *s)
{
	for (uint32_t k = 0; k < 64u && !s->peer_closed; k++) {
		const uint8_t *m = NULL;
		size_t n = 0;
		if (s->rxb_k >= s->rxb_n) {
			/* nothing buffered: look at the socket's next datagram */
			uint8_t t = 0;
			const ssize_t r = recv(s->fd, &t, 1, MSG_DONTWAIT | MSG_PEEK);
			if (r != 1 || t == SIMBUS_MSG_RX) {
				return;
			}
			bool single = true;
			if (load_dgram(s, &n, &single) != 0) {
				return;
			}
			if (single) {
				hal_can_frame_t f;
				(void)on_msg(s, s->rxb, n, &f);
				continue;
			}
		}
		/* a BATCH in the buffer: its leading control messages */
		if (next_msg_x(s, &m, &n, true) != 0 || m[0] == SIMBUS_MSG_RX) {
			return;
		}
		(void)next_msg(s, &m, &n);
		hal_can_frame_t f;
		(void)on_msg(s, m, n, &f);
	}
}

/* The frames a flush kept, FIFO. */
static void pend_push(struct hal_can_simbus *s, const hal_can_frame_t *f)
{
	if (s->pend_n >= HAL_CAN_SIMBUS_PEND) {
		add_sat(&s->st.rx_dropped, 1u);
		return;
	}
	s->pend[(s->pend_head + s->pend_n) % HAL_CAN_SIMBUS_PEND] = *f;
	s->pend_n++;
}

static int sb_flush(hal_can_chan_t *ch, int32_t timeout_us)
{
	struct hal_can_simbus *s = &ch->u.sb;
	if (s->peer_closed) {
		return PRIMO_ECLOSED;
	}
	const int64_t deadline = hal_linux_deadline_us(timeout_us);
	uint8_t buf[SIMBUS_MAX_MSG];
	const int n = simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_FLUSH, 0, 0, 0, NULL, 0);
	int rc = send_dgram(s, buf, (size_t)n, deadline, false);
	if (rc != 0) {
		return rc;
	}
	for (uint32_t k = 0; k < UINT32_MAX; k++) { /* ends by deadline or FLUSHED */
		size_t m = 0;
		const uint8_t *msg = NULL;
		rc = next_msg(s, &msg, &m);
		if (rc == 0) {
			hal_can_frame_t f;
			rc = on_msg(s, msg, m, &f);
			if (rc == 1) {
				return f.id == 0u ? 0 : PRIMO_EIO;
			}
			if (rc == 0) {
				pend_push(s, &f);
			} else if (rc == PRIMO_ECLOSED) {
				return rc;
			}
			continue;
		}
		if (rc != PRIMO_EAGAIN) {
			return rc;
		}
		const int ms = hal_linux_poll_ms(deadline);
		if (ms == 0) {
			return PRIMO_ETIMEDOUT;
		}
		struct pollfd p = {.fd = s->fd, .events = POLLIN, .revents = 0};
		if (poll(&p, 1, ms) < 0 && errno != EINTR) {
			return PRIMO_EIO;
		}
	}
	return PRIMO_ETIMEDOUT;
}

static uint64_t sb_epoch_ns(const hal_can_chan_t *ch)
{
	return ch->u.sb.epoch_ns;
}

static const char *sb_closed_why(const hal_can_chan_t *ch)
{
	const struct hal_can_simbus *s = &ch->u.sb;
	if (!s->peer_closed) {
		return "";
	}
	switch (s->bye_reason) {
	case SIMBUS_BYE_FULL:
		return "the bus hub is full (every client slot in use)";
	case SIMBUS_BYE_NO_HELLO:
		return "the bus hub dropped this client (no HELLO in time)";
	case SIMBUS_BYE_STALLED:
		return "the bus hub dropped this client: it read nothing while the bus waited for it";
	case SIMBUS_BYE_SHUTDOWN:
		return "the bus hub stopped";
	case SIMBUS_BYE_ORDERLY:
		return "the bus hub ended the session";
	default:
		return "the connection to the bus hub was lost (the hub died or dropped this client; see its log)";
	}
}

static int sb_send(hal_can_chan_t *ch, const hal_can_frame_t *f, int32_t timeout_us)
{
	struct hal_can_simbus *s = &ch->u.sb;
	take_control_msgs(s);
	if (s->peer_closed) {
		return PRIMO_ECLOSED;
	}
	if (s->st.state == HAL_CAN_STATE_BUS_OFF) {
		return PRIMO_EBUSOFF;
	}
	uint8_t buf[SIMBUS_MAX_MSG];
	const uint8_t zero[8] = {0};
	/* RTR frames carry len zero bytes too, so that size = 16 + len. */
	const void *pl = (f->flags & HAL_CAN_FLAG_RTR) ? (const void *)zero : (const void *)f->data;
	const int n = simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_TX, f->flags, f->id, 0, pl, f->len);
	if (n < 0) {
		return n;
	}
	const int64_t deadline = hal_linux_deadline_us(timeout_us);
	return send_dgram(s, buf, (size_t)n, deadline, timeout_us == 0);
}

/* The frames (valid: checked by hal_can_send_batch) in datagrams of at most
 * SIMBUS_MAX_BATCH_TX: one send per datagram (a lone frame as a TX). */
static int sb_send_batch(hal_can_chan_t *ch, const hal_can_frame_t *f, size_t n, int32_t timeout_us,
                         size_t *sent)
{
	struct hal_can_simbus *s = &ch->u.sb;
	*sent = 0;
	if (!s->batch) {
		for (size_t i = 0; i < n; i++) {
			const int rc = sb_send(ch, &f[i], timeout_us);
			if (rc != 0) {
				return rc;
			}
			(*sent)++;
		}
		return 0;
	}
	take_control_msgs(s);
	if (s->peer_closed) {
		return PRIMO_ECLOSED;
	}
	if (s->st.state == HAL_CAN_STATE_BUS_OFF) {
		return PRIMO_EBUSOFF;
	}
	const int64_t deadline = hal_linux_deadline_us(timeout_us);
	uint8_t buf[SIMBUS_HDR_SIZE + SIMBUS_MAX_BATCH_TX * SIMBUS_MAX_MSG];
	const uint8_t zero[8] = {0};
	for (uint32_t round = 0; round < UINT32_MAX && *sent < n; round++) {
		size_t used = simbus_batch_begin(buf);
		size_t k = 0;
		for (; k < SIMBUS_MAX_BATCH_TX && *sent + k < n; k++) {
			const hal_can_frame_t *g = &f[*sent + k];
			const void *pl = (g->flags & HAL_CAN_FLAG_RTR) ? (const void *)zero : (const void *)g->data;
			uint8_t m[SIMBUS_MAX_MSG];
			const int mlen = simbus_wire_encode(m, sizeof(m), SIMBUS_MSG_TX, g->flags, g->id, 0, pl, g->len);
			if (mlen < 0 || simbus_batch_add(buf, sizeof(buf), &used, m, (size_t)mlen) != 0) {
				return mlen < 0 ? mlen : PRIMO_EIO;
			}
		}
		const uint8_t *p = k == 1u ? buf + SIMBUS_HDR_SIZE : buf;
		const size_t len = k == 1u ? used - SIMBUS_HDR_SIZE : used;
		const int rc = send_dgram(s, p, len, deadline, timeout_us == 0);
		if (rc != 0) {
			return rc;
		}
		*sent += k;
	}
	return 0;
}

static int sb_recv(hal_can_chan_t *ch, hal_can_frame_t *f, int32_t timeout_us)
{
	struct hal_can_simbus *s = &ch->u.sb;
	if (s->peer_closed) {
		return PRIMO_ECLOSED;
	}
	if (s->pend_n > 0u) {
		*f = s->pend[s->pend_head];
		s->pend_head = (uint8_t)((s->pend_head + 1u) % HAL_CAN_SIMBUS_PEND);
		s->pend_n--;
		return 0;
	}
	const int64_t deadline = hal_linux_deadline_us(timeout_us);
	for (uint32_t k = 0; k < UINT32_MAX; k++) { /* ends by deadline or data */
		size_t n = 0;
		const uint8_t *msg = NULL;
		int rc = next_msg(s, &msg, &n);
		if (rc == 0) {
			rc = on_msg(s, msg, n, f);
			if (rc == 0 || rc == PRIMO_ECLOSED) {
				return rc;
			}
			continue; /* consumed a non-frame message: look again */
		}
		if (rc != PRIMO_EAGAIN) {
			return rc;
		}
		if (timeout_us == 0) {
			return PRIMO_EAGAIN;
		}
		const int ms = hal_linux_poll_ms(deadline);
		if (ms == 0) {
			return PRIMO_ETIMEDOUT;
		}
		struct pollfd p = {.fd = s->fd, .events = POLLIN, .revents = 0};
		if (poll(&p, 1, ms) < 0 && errno != EINTR) {
			return PRIMO_EIO;
		}
	}
	return PRIMO_ETIMEDOUT;
}

static int sb_set_filters(hal_can_chan_t *ch, const hal_can_filter_t *flt, size_t n)
{
	struct hal_can_simbus *s = &ch->u.sb;
	hal_can_filters_store(s->filters, &s->n_filters, flt, n);
	return 0;
}

static int sb_get_status(hal_can_chan_t *ch, hal_can_status_t *st)
{
	*st = ch->u.sb.st;
	return 0;
}

static int sb_get_fd(const hal_can_chan_t *ch)
{
	return ch->u.sb.fd;
}

static void sb_close(hal_can_chan_t *ch)
{
	struct hal_can_simbus *s = &ch->u.sb;
	if (s->fd < 0) {
		return;
	}
	if (!s->peer_closed) {
		uint8_t buf[SIMBUS_MAX_MSG];
		const int n = simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_BYE, 0, 0, 0, NULL, 0);
		const int64_t deadline =
		    hal_linux_mono_us() + 1000 * (int64_t)HAL_CAN_SIMBUS_BYE_TIMEOUT_MS;
		/* The hub answers BYE once this client's queued frames are on the
		 * bus; until then (bounded) whatever else arrives is discarded. */
		if (send_dgram(s, buf, (size_t)n, deadline, false) == 0) {
			for (uint32_t k = 0; k < 1000000u; k++) {
				size_t m = 0;
				const uint8_t *msg = NULL;
				const int rc = next_msg(s, &msg, &m);
				if (rc == PRIMO_ECLOSED || rc == PRIMO_EIO ||
				    (rc == 0 && m >= SIMBUS_HDR_SIZE && msg[0] == SIMBUS_MSG_BYE)) {
					break;
				}
				if (rc == 0) {
					continue;
				}
				const int ms = hal_linux_poll_ms(deadline);
				if (ms == 0) {
					break;
				}
				struct pollfd p = {.fd = s->fd, .events = POLLIN, .revents = 0};
				(void)poll(&p, 1, ms);
			}
		}
	}
	(void)close(s->fd);
	s->fd = -1;
}

static const struct hal_can_ops sb_ops = {
	.name = "simbus",
	.send = sb_send,
	.send_batch = sb_send_batch,
	.recv = sb_recv,
	.close = sb_close,
	.set_filters = sb_set_filters,
	.get_status = sb_get_status,
	.get_fd = sb_get_fd,
	.flush = sb_flush,
	.closed_why = sb_closed_why,
	.epoch_ns = sb_epoch_ns,
};

static int fail(struct hal_can_simbus *s, char *msg, size_t msg_size, const char *path,
                const char *what, int e)
{
	if (e != 0) {
		hal_can_set_msg(msg, msg_size, "simbus:%s: %s: %s", path, what, strerror(e));
	} else {
		hal_can_set_msg(msg, msg_size, "simbus:%s: %s", path, what);
	}
	if (s->fd >= 0) {
		(void)close(s->fd);
		s->fd = -1;
	}
	return PRIMO_EIO;
}

/* Waits for WELCOME; STATE messages before it are kept. */
static int await_welcome(struct hal_can_simbus *s, char *msg, size_t msg_size, const char *path)
{
	const int64_t deadline = hal_linux_mono_us() + 1000 * (int64_t)HAL_CAN_SIMBUS_HELLO_TIMEOUT_MS;
	uint8_t buf[SIMBUS_MAX_MSG];
	for (uint32_t k = 0; k < 10000u; k++) {
		size_t n = 0;
		const int rc = read_dgram(s, buf, sizeof(buf), &n);
		if (rc == PRIMO_ECLOSED) {
			return fail(s, msg, msg_size, path, "the hub closed the connection during HELLO", 0);
		}
		if (rc == PRIMO_EIO) {
			return fail(s, msg, msg_size, path, "reading WELCOME", errno);
		}
		if (rc == 0 && n >= SIMBUS_HDR_SIZE && buf[0] == SIMBUS_MSG_WELCOME) {
			if ((buf[2] != 16u && buf[2] != SIMBUS_WELCOME_LEN) || n != SIMBUS_HDR_SIZE + buf[2]) {
				return fail(s, msg, msg_size, path, "malformed WELCOME from the hub", 0);
			}
			s->batch = (buf[1] & SIMBUS_WELCOME_BATCH) != 0u;
			s->client_index = simbus_get_u32(buf + 4);
			s->bitrate = simbus_get_u32(buf + SIMBUS_HDR_SIZE);
			s->dbitrate = simbus_get_u32(buf + SIMBUS_HDR_SIZE + 4);
			s->welcome_ns = simbus_get_u64(buf + SIMBUS_HDR_SIZE + 8);
			s->epoch_ns = buf[2] >= 24u ? simbus_get_u64(buf + SIMBUS_HDR_SIZE + 16) : 0u;
			return 0;
		}
		if (rc == 0) {
			hal_can_frame_t f;
			if (on_msg(s, buf, n, &f) == PRIMO_ECLOSED) {
				return fail(s, msg, msg_size, path,
				            s->bye_reason == SIMBUS_BYE_FULL
				                ? "hub full: every client slot is in use (64 clients)"
				                : "the hub said BYE during HELLO",
				            0);
			}
			continue;
		}
		const int ms = hal_linux_poll_ms(deadline);
		if (ms == 0) {
			return fail(s, msg, msg_size, path, "no WELCOME from the hub (timeout)", 0);
		}
		struct pollfd p = {.fd = s->fd, .events = POLLIN, .revents = 0};
		(void)poll(&p, 1, ms);
	}
	return fail(s, msg, msg_size, path, "no WELCOME from the hub", 0);
}

/* PRIMO_SIMBUS_BATCH=0 in the environment: no BATCH messages (one datagram
 * per message, as a client before them), for comparisons and tests. */
static bool no_batch(void)
{
	const char *v = getenv("PRIMO_SIMBUS_BATCH");
	return v != NULL && strcmp(v, "0") == 0;
}

int hal_can_simbus_open(hal_can_chan_t *ch, const char *path, const hal_can_config_t *cfg,
                        char *msg, size_t msg_size)
{
	struct hal_can_simbus *s = &ch->u.sb;
	memset(s, 0, sizeof(*s));
	s->fd = -1;
	s->bye_reason = -1;
	struct sockaddr_un addr;
	memset(&addr, 0, sizeof(addr));
	addr.sun_family = AF_UNIX;
	if (strlen(path) >= sizeof(addr.sun_path)) {
		hal_can_set_msg(msg, msg_size, "socket path too long");
		return PRIMO_EINVAL;
	}
	memcpy(addr.sun_path, path, strlen(path) + 1u);
	s->fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
	if (s->fd < 0) {
		return fail(s, msg, msg_size, path, "socket", errno);
	}
	if (connect(s->fd, (const struct sockaddr *)&addr, sizeof(addr)) != 0) {
		const int e = errno;
		const char *what = (e == ENOENT || e == ECONNREFUSED) ? "no bus hub (primo-bus) at this path"
		                                                      : "connect";
		return fail(s, msg, msg_size, path, what, e);
	}
	const char *name = cfg->client_name != NULL ? cfg->client_name : "primo";
	size_t nlen = strlen(name);
	if (nlen > SIMBUS_MAX_NAME) {
		nlen = SIMBUS_MAX_NAME;
	}
	uint8_t buf[SIMBUS_HDR_SIZE + SIMBUS_MAX_NAME];
	const uint8_t hflags = (uint8_t)((cfg->recv_own ? SIMBUS_HELLO_RECV_OWN : 0u) |
	                                 (no_batch() ? 0u : SIMBUS_HELLO_BATCH));
	const int n = simbus_wire_encode(buf, sizeof(buf), SIMBUS_MSG_HELLO, hflags, SIMBUS_VERSION, 0,
	                                 name, nlen);
	const int64_t deadline = hal_linux_mono_us() + 1000 * (int64_t)HAL_CAN_SIMBUS_HELLO_TIMEOUT_MS;
	const int hr = send_dgram(s, buf, (size_t)n, deadline, false);
	if (hr != 0 && hr != PRIMO_ECLOSED) {
		return fail(s, msg, msg_size, path, "sending HELLO failed", 0);
	}
	/* PRIMO_ECLOSED: the hub closed at once; its BYE says why */
	s->st.state = HAL_CAN_STATE_ERROR_ACTIVE;
	const int rc = await_welcome(s, msg, msg_size, path);
	if (rc != 0) {
		return rc;
	}
	ch->ops = &sb_ops;
	return 0;
}
