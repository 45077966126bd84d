/* Minimal simbus client: see raw_client.h. */
#include "raw_client.h"

#include <errno.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

int raw_connect(raw_client_t *c, const char *path)
{
	struct sockaddr_un sa;
	memset(&sa, 0, sizeof(sa));
	sa.sun_family = AF_UNIX;
	c->fd = -1;
	if (strlen(path) >= sizeof(sa.sun_path)) {
		return PRIMO_EINVAL;
	}
	memcpy(sa.sun_path, path, strlen(path) + 1u);
	const int fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
	if (fd < 0) {
		return PRIMO_EIO;
	}
	if (connect(fd, (const struct sockaddr *)&sa, sizeof(sa)) != 0) {
		close(fd);
		return PRIMO_EIO;
	}
	c->fd = fd;
	return 0;
}

int raw_send_bytes(raw_client_t *c, const void *buf, size_t n)
{
	const ssize_t k = send(c->fd, buf, n, MSG_NOSIGNAL);
	return k == (ssize_t)n ? 0 : PRIMO_EIO;
}

int raw_send_msg(raw_client_t *c, uint8_t type, uint8_t flags, uint32_t id, const void *pl,
                 size_t plen)
{
	uint8_t msg[SIMBUS_MAX_MSG];
	const int n = simbus_wire_encode(msg, sizeof(msg), type, flags, id, 0, pl, plen);
	return n < 0 ? n : raw_send_bytes(c, msg, (size_t)n);
}

int raw_send_frame(raw_client_t *c, const hal_can_frame_t *f)
{
	uint8_t msg[SIMBUS_MAX_MSG];
	hal_can_frame_t g = *f;
	g.ts_ns = 0;
	const int n = simbus_wire_encode_frame(msg, sizeof(msg), SIMBUS_MSG_TX, &g);
	return n < 0 ? n : raw_send_bytes(c, msg, (size_t)n);
}

int raw_advance(raw_client_t *c, uint64_t t_ns)
{
	uint8_t pl[8];
	simbus_put_u64(pl, t_ns);
	return raw_send_msg(c, SIMBUS_MSG_ADVANCE, 0, 0, pl, sizeof(pl));
}

int raw_recv(raw_client_t *c, simbus_msg_t *m, int timeout_ms)
{
	struct pollfd p = {c->fd, POLLIN, 0};
	const int r = poll(&p, 1, timeout_ms);
	if (r == 0) {
		return PRIMO_ETIMEDOUT;
	}
	if (r < 0) {
		return PRIMO_EIO;
	}
	const ssize_t n = recv(c->fd, c->buf, sizeof(c->buf), 0);
	if (n == 0) {
		return PRIMO_ECLOSED;
	}
	if (n < 0) {
		return errno == ECONNRESET ? PRIMO_ECLOSED : PRIMO_EIO;
	}
	return simbus_wire_decode(c->buf, (size_t)n, m, NULL);
}

int raw_recv_frame(raw_client_t *c, hal_can_frame_t *f, int timeout_ms)
{
	for (int k = 0; k < 1000; k++) {
		simbus_msg_t m;
		const int r = raw_recv(c, &m, timeout_ms);
		if (r != 0) {
			return r;
		}
		if (m.type == SIMBUS_MSG_RX) {
			return simbus_wire_to_frame(&m, f);
		}
	}
	return PRIMO_ETIMEDOUT;
}

int raw_join(raw_client_t *c, const char *path, const char *name, uint8_t hello_flags,
             int timeout_ms)
{
	int r = raw_connect(c, path);
	if (r != 0) {
		return r;
	}
	r = raw_send_msg(c, SIMBUS_MSG_HELLO, hello_flags, SIMBUS_VERSION, name, strlen(name));
	if (r != 0) {
		return r;
	}
	simbus_msg_t m;
	r = raw_recv(c, &m, timeout_ms);
	if (r != 0) {
		return r;
	}
	if (m.type != SIMBUS_MSG_WELCOME || m.payload_len < 16u) {
		return PRIMO_EINVAL;
	}
	c->index = m.id;
	c->bitrate = simbus_get_u32(m.payload);
	c->dbitrate = simbus_get_u32(m.payload + 4);
	c->bus_ns = simbus_get_u64(m.payload + 8);
	return 0;
}

bool raw_wait_closed(raw_client_t *c, int timeout_ms)
{
	for (int k = 0; k < 100000; k++) {
		simbus_msg_t m;
		const int r = raw_recv(c, &m, timeout_ms);
		if (r == PRIMO_ECLOSED) {
			return true;
		}
		if (r == PRIMO_ETIMEDOUT || r == PRIMO_EIO) {
			return false;
		}
	}
	return false;
}

void raw_close(raw_client_t *c)
{
	if (c->fd >= 0) {
		close(c->fd);
		c->fd = -1;
	}
}
