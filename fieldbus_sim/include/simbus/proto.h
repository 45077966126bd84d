/*
 * simbus wire protocol, version 1 — shared by the hub (primo-bus), the HAL
 * simbus backend and the Python python-can plugin (tools/primo_tools).
 *
 * Transport: a Unix-domain SOCK_SEQPACKET socket at PATH (mode 0600); one
 * datagram is one message. All integers are little-endian.
 *
 *   offset size field
 *   0      1    type    SIMBUS_MSG_*
 *   1      1    flags   HAL_CAN_FLAG_* for frames; per type otherwise
 *   2      1    len     number of payload bytes that follow (0..64)
 *   3      1    reserved, 0
 *   4      4    id      CAN identifier (frames) or per type
 *   8      8    ts_ns   bus clock in ns (hub->client); 0 from clients
 *   16     len  payload
 *
 * A datagram whose size is not 16 + len (except SIMBUS_MSG_STATS, whose
 * payload is the rest of the datagram), whose type is unknown to the hub,
 * or which carries an invalid frame (classic len > 8, FD len not one of the
 * FD lengths, standard id > 0x7FF, extended id > 0x1FFFFFFF, flags bits
 * outside HAL_CAN_FLAG_WIRE_MASK) is malformed: the hub counts it, reports
 * it on stderr, and drops the client.
 *
 * Session:
 *   client -> HELLO   id = SIMBUS_VERSION, flags = SIMBUS_HELLO_*,
 *                     payload = client name (UTF-8, no NUL, <= 64 bytes)
 *   hub    -> WELCOME id = client index, payload = 24 bytes:
 *                     u32 bitrate, u32 dbitrate, u64 bus time (ns),
 *                     u64 epoch: wall-clock time (ns since 1970, UTC) of
 *                     bus time 0 (--epoch; the hub's start by default).
 *                     Logs and python-can show epoch + bus time.
 *   client -> TX      a frame to send (queued, then arbitrated by id).
 *                     Remote frames (RTR): len = the requested length, and
 *                     the datagram still carries len bytes (zeros, ignored)
 *                     so that its size is 16 + len.
 *   hub    -> RX      a frame completed on the bus, ts_ns = bus time at the
 *                     end of its last bit. Error frames are RX messages with
 *                     HAL_CAN_FLAG_ERR set, id = HAL_CAN_ERR_* class bits,
 *                     payload 8 bytes (SocketCAN error-frame layout).
 *   hub    -> STATE   this client's controller state changed: id = enum
 *                     hal_can_state, payload 4 bytes: u16 tec, u16 rec
 *                     (primo-bus: TEC +8 per corrupted frame sent, -1 per
 *                     good one; a bus-off client neither sends nor receives
 *                     frames until it reconnects)
 *   client -> ADVANCE virtual clock only: the bus is idle until ts_ns
 *                     (the payload carries that time as u64; ts field 0).
 *                     A time beyond SIMBUS_MAX_BUS_NS is malformed; a time
 *                     in the past does nothing (bus time is monotonic).
 *   client -> FLUSH   hub -> FLUSHED once every frame this client queued
 *                     before the FLUSH has left the hub: id = the number of
 *                     them that were not transmitted (bus-off)
 *   hub    -> DROPPED realtime clock: id = frames this client missed since
 *                     the last DROPPED because it did not read them in time
 *                     (its queue of SIMBUS_OUTQ frames was full), sent when
 *                     the queue has room again. A SocketCAN socket drops
 *                     and counts the same way; the client is not dropped.
 *   client -> STATS_REQ; hub -> STATS with a JSON object as payload
 *                     (bus load, frames and bits per identifier)
 *   client -> BYE     orderly close: the hub transmits the frames this
 *                     client queued, then answers BYE (id SIMBUS_BYE_ORDERLY,
 *                     payload u32: how many of them were not transmitted)
 *                     and closes the connection
 *   hub    -> BYE     the hub ends the session: id = SIMBUS_BYE_* reason
 *
 * Batches (negotiated: a client sets SIMBUS_HELLO_BATCH in HELLO, a hub that
 * supports them answers WELCOME with flags = SIMBUS_WELCOME_BATCH; without
 * both, every message is a datagram of its own, as above):
 *   BATCH             header: type SIMBUS_MSG_BATCH, flags 0, len = number
 *                     of messages n (1..255), id 0, ts_ns 0; then the n
 *                     messages back to back, each one complete as it would
 *                     be sent alone (16 + len bytes). The datagram is
 *                     16 + the sum of their sizes, at most SIMBUS_MAX_BATCH.
 *   client -> BATCH   only TX messages, at most SIMBUS_MAX_BATCH_TX of them;
 *                     anything else inside (or a size that does not add up)
 *                     is malformed. The hub reads a batch client only while
 *                     its transmit queue has room for a whole batch.
 *   hub    -> BATCH   any hub messages (RX, STATE, FLUSHED, DROPPED), in
 *                     the order they would have been sent one by one: what
 *                     one round of the hub made visible to this client.
 *                     WELCOME, STATS and BYE are never batched.
 *
 * Flow control (the receive side of every client):
 *   virtual clock: back-pressure. The bus waits (in bus time nothing
 *     happens) while any client's queue is full, so a reader that keeps up
 *     never loses a frame. A client that reads nothing for --stall-timeout
 *     seconds of wall-clock time is dropped with BYE SIMBUS_BYE_STALLED.
 *   realtime clock: the bus does not wait. A client whose queue is full
 *     misses frames, counted and reported to it with DROPPED.
 */
#ifndef SIMBUS_PROTO_H
#define SIMBUS_PROTO_H

#include <stdint.h>

#define SIMBUS_VERSION 1u
#define SIMBUS_HDR_SIZE 16u
#define SIMBUS_MAX_PAYLOAD 64u
#define SIMBUS_MAX_MSG (SIMBUS_HDR_SIZE + SIMBUS_MAX_PAYLOAD)
#define SIMBUS_MAX_STATS_MSG 65536u
#define SIMBUS_MAX_NAME 64u

enum simbus_msg_type {
	SIMBUS_MSG_HELLO = 0x01,
	SIMBUS_MSG_TX = 0x02,
	SIMBUS_MSG_ADVANCE = 0x03,
	SIMBUS_MSG_STATS_REQ = 0x04,
	SIMBUS_MSG_FLUSH = 0x05,
	SIMBUS_MSG_BATCH = 0x06, /* both directions, when negotiated */
	SIMBUS_MSG_BYE = 0x0F,
	SIMBUS_MSG_WELCOME = 0x81,
	SIMBUS_MSG_RX = 0x82,
	SIMBUS_MSG_STATE = 0x85,
	SIMBUS_MSG_STATS = 0x86,
	SIMBUS_MSG_FLUSHED = 0x87,
	SIMBUS_MSG_DROPPED = 0x88
};

/* BYE reasons (id of a BYE from the hub) */
enum simbus_bye_reason {
	SIMBUS_BYE_ORDERLY = 0,  /* answer to the client's BYE */
	SIMBUS_BYE_FULL = 1,     /* every client slot is in use */
	SIMBUS_BYE_NO_HELLO = 2, /* no HELLO within SIMBUS_HELLO_TIMEOUT_MS */
	SIMBUS_BYE_STALLED = 3,  /* the client did not read (virtual clock) */
	SIMBUS_BYE_SHUTDOWN = 4  /* the hub is stopping */
};

#define SIMBUS_WELCOME_LEN 24u
#define SIMBUS_HELLO_TIMEOUT_MS 2000u      /* a connection must say HELLO within this */
#define SIMBUS_MAX_BUS_NS (1ull << 62)     /* bus time never exceeds this (146 years) */

/* HELLO flags */
#define SIMBUS_HELLO_RECV_OWN 0x01u /* echo this client's own frames as RX */
#define SIMBUS_HELLO_BATCH 0x02u    /* the client reads and sends BATCH messages */

/* WELCOME flags */
#define SIMBUS_WELCOME_BATCH 0x02u /* the hub sends and reads BATCH messages */

#define SIMBUS_MAX_BATCH 8192u   /* largest BATCH datagram, header included */
#define SIMBUS_MAX_BATCH_TX 32u  /* TX messages in one client BATCH */

#endif /* SIMBUS_PROTO_H */
