/*
 * simbus/wire.h — encoding and decoding of simbus messages (proto.h).
 * Pure functions over caller buffers.
 */
#ifndef SIMBUS_WIRE_H
#define SIMBUS_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "hal/can.h"
#include "simbus/proto.h"

/* A decoded message; payload points into the datagram it came from. */
typedef struct simbus_msg {
	uint8_t type;
	uint8_t flags;
	uint8_t len; /* header len field */
	uint32_t id;
	uint64_t ts_ns;
	const uint8_t *payload;
	size_t payload_len; /* len, or the rest of the datagram for STATS */
} simbus_msg_t;

/*
 * Decodes the header of a datagram of n bytes. Checks the size rule of
 * proto.h (16 + len; STATS: rest of the datagram) and len <= 64; not the
 * type. On error *why (if why != NULL) names the reason.
 * @retval 0 or PRIMO_EINVAL
 */
int simbus_wire_decode(const uint8_t *buf, size_t n, simbus_msg_t *m, const char **why);

/*
 * Encodes a message with a payload of plen bytes (<= 64, or any size for
 * STATS up to SIMBUS_MAX_STATS_MSG) into buf.
 * @return bytes written, or PRIMO_ENOSPC / PRIMO_EINVAL
 */
int simbus_wire_encode(uint8_t *buf, size_t size, uint8_t type, uint8_t flags, uint32_t id,
                       uint64_t ts_ns, const void *payload, size_t plen);

/* Encodes a frame as a message of the given type (TX or RX). */
int simbus_wire_encode_frame(uint8_t *buf, size_t size, uint8_t type, const hal_can_frame_t *f);

/* Frame fields of a TX/RX message (no validity check; see
 * simbus_frame_valid()). @retval 0 or PRIMO_EINVAL (payload > 64) */
int simbus_wire_to_frame(const simbus_msg_t *m, hal_can_frame_t *f);

/*
 * BATCH messages (proto.h). simbus_batch_next walks the n bytes of a BATCH
 * datagram: *off starts at 0 and is moved on; each call yields the next
 * inner message (*msg, *mlen = 16 + its len).
 * @retval 1      a message in *msg
 * @retval 0      the end: exactly the count of the header, sizes adding up
 * @retval PRIMO_EINVAL  not a well-formed batch (*why, if why != NULL):
 *                count 0, an inner message cut short, bytes left over or
 *                missing for the count, a BATCH inside a BATCH
 * *k counts the messages yielded (start at 0).
 */
int simbus_batch_next(const uint8_t *buf, size_t n, size_t *off, uint32_t *k,
                      const uint8_t **msg, size_t *mlen, const char **why);

/* Starts a BATCH in buf (size >= 16): the header with count 0. Returns 16. */
size_t simbus_batch_begin(uint8_t *buf);

/* Appends the message m (mlen bytes) to the batch of *used bytes in buf of
 * size bytes. @retval 0, PRIMO_ENOSPC (no room or 255 messages already) */
int simbus_batch_add(uint8_t *buf, size_t size, size_t *used, const uint8_t *m, size_t mlen);

/* Little-endian helpers. */
void simbus_put_u16(uint8_t *p, uint16_t v);
void simbus_put_u32(uint8_t *p, uint32_t v);
void simbus_put_u64(uint8_t *p, uint64_t v);
uint16_t simbus_get_u16(const uint8_t *p);
uint32_t simbus_get_u32(const uint8_t *p);
uint64_t simbus_get_u64(const uint8_t *p);

#endif /* SIMBUS_WIRE_H */
