/* simbus message encoding: see simbus/wire.h. */
#include "simbus/wire.h"

#include <string.h>

void simbus_put_u16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
}

void simbus_put_u32(uint8_t *p, uint32_t v)
{
	for (unsigned i = 0; i < 4u; i++) {
		p[i] = (uint8_t)(v >> (8u * i));
	}
}

void simbus_put_u64(uint8_t *p, uint64_t v)
{
	for (unsigned i = 0; i < 8u; i++) {
		p[i] = (uint8_t)(v >> (8u * i));
	}
}

uint16_t simbus_get_u16(const uint8_t *p)
{
	return (uint16_t)(p[0] | (p[1] << 8));
}

uint32_t simbus_get_u32(const uint8_t *p)
{
	uint32_t v = 0;
	for (unsigned i = 4u; i > 0u; i--) {
		v = (v << 8) | p[i - 1u];
	}
	return v;
}

uint64_t simbus_get_u64(const uint8_t *p)
{
	uint64_t v = 0;
	for (unsigned i = 8u; i > 0u; i--) {
		v = (v << 8) | p[i - 1u];
	}
	return v;
}

int simbus_wire_decode(const uint8_t *buf, size_t n, simbus_msg_t *m, const char **why)
{
	const char *reason = NULL;
	if (buf == NULL || m == NULL || n < SIMBUS_HDR_SIZE) {
		reason = "shorter than the 16-byte header";
	} else {
		m->type = buf[0];
		m->flags = buf[1];
		m->len = buf[2];
		m->id = simbus_get_u32(buf + 4);
		m->ts_ns = simbus_get_u64(buf + 8);
		m->payload = buf + SIMBUS_HDR_SIZE;
		m->payload_len = n - SIMBUS_HDR_SIZE;
		if (m->type == SIMBUS_MSG_STATS || m->type == SIMBUS_MSG_BATCH) {
			reason = NULL; /* the rest of the datagram (BATCH: len = count) */
		} else if (m->len > SIMBUS_MAX_PAYLOAD) {
			reason = "len field above 64";
		} else if (m->payload_len != m->len) {
			reason = "datagram size is not 16 + len";
		}
	}
	if (why != NULL) {
		*why = reason;
	}
	return reason ? PRIMO_EINVAL : 0;
}

int simbus_wire_encode(uint8_t *buf, size_t size, uint8_t type, uint8_t flags, uint32_t id,
                       uint64_t ts_ns, const void *payload, size_t plen)
{
	if (buf == NULL || (plen > 0u && payload == NULL) ||
	    (type != SIMBUS_MSG_STATS && plen > SIMBUS_MAX_PAYLOAD) ||
	    plen > SIMBUS_MAX_STATS_MSG - SIMBUS_HDR_SIZE) {
		return PRIMO_EINVAL;
	}
	if (size < SIMBUS_HDR_SIZE + plen) {
		return PRIMO_ENOSPC;
	}
	buf[0] = type;
	buf[1] = flags;
	buf[2] = (uint8_t)(plen > 255u ? 255u : plen);
	buf[3] = 0;
	simbus_put_u32(buf + 4, id);
	simbus_put_u64(buf + 8, ts_ns);
	if (plen > 0u) {
		memcpy(buf + SIMBUS_HDR_SIZE, payload, plen);
	}
	return (int)(SIMBUS_HDR_SIZE + plen);
}

int simbus_wire_encode_frame(uint8_t *buf, size_t size, uint8_t type, const hal_can_frame_t *f)
{
	if (f == NULL || f->len > HAL_CAN_MAX_DLEN) {
		return PRIMO_EINVAL;
	}
	/* Also RTR frames carry len bytes (ignored), so that size = 16 + len. */
	return simbus_wire_encode(buf, size, type, f->flags, f->id, f->ts_ns, f->data, f->len);
}

int simbus_wire_to_frame(const simbus_msg_t *m, hal_can_frame_t *f)
{
	if (m == NULL || f == NULL || m->payload_len > HAL_CAN_MAX_DLEN) {
		return PRIMO_EINVAL;
	}
	memset(f, 0, sizeof(*f));
	f->id = m->id;
	f->flags = m->flags;
	f->len = m->len;
	f->ts_ns = m->ts_ns;
	memcpy(f->data, m->payload, m->payload_len);
	return 0;
}

int simbus_batch_next(const uint8_t *buf, size_t n, size_t *off, uint32_t *k,
                      const uint8_t **msg, size_t *mlen, const char **why)
{
	const char *reason = NULL;
	int rc = 0;
	if (buf == NULL || off == NULL || k == NULL || n < SIMBUS_HDR_SIZE ||
	    buf[0] != SIMBUS_MSG_BATCH) {
		reason = "not a BATCH";
	} else if (buf[2] == 0u) {
		reason = "BATCH of 0 messages";
	} else {
		if (*off < SIMBUS_HDR_SIZE) {
			*off = SIMBUS_HDR_SIZE;
		}
		const size_t left = n > *off ? n - *off : 0u;
		if (*k >= buf[2]) {
			reason = left == 0u ? NULL : "BATCH longer than its count of messages";
		} else if (left < SIMBUS_HDR_SIZE) {
			reason = "BATCH shorter than its count of messages";
		} else {
			const uint8_t *p = buf + *off;
			const size_t sz = SIMBUS_HDR_SIZE + (size_t)p[2];
			if (p[2] > SIMBUS_MAX_PAYLOAD || sz > left) {
				reason = "message in a BATCH cut short";
			} else if (p[0] == SIMBUS_MSG_BATCH) {
				reason = "BATCH inside a BATCH";
			} else {
				*msg = p;
				*mlen = sz;
				*off += sz;
				(*k)++;
				rc = 1;
			}
		}
	}
	if (why != NULL) {
		*why = reason;
	}
	return reason != NULL ? PRIMO_EINVAL : rc;
}

size_t simbus_batch_begin(uint8_t *buf)
{
	memset(buf, 0, SIMBUS_HDR_SIZE);
	buf[0] = SIMBUS_MSG_BATCH;
	return SIMBUS_HDR_SIZE;
}

int simbus_batch_add(uint8_t *buf, size_t size, size_t *used, const uint8_t *m, size_t mlen)
{
	if (buf[2] == 255u || *used + mlen > size) {
		return PRIMO_ENOSPC;
	}
	memcpy(buf + *used, m, mlen);
	*used += mlen;
	buf[2]++;
	return 0;
}
