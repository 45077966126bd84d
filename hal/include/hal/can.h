/*
 * hal/can.h — the CAN transport of primo.
 *
 * One interface, several backends chosen at run time by a channel string:
 *   "socketcan:IFNAME"  Linux SocketCAN raw socket (vcan0, can0), classic + FD
 *   "simbus:PATH"       a client of the userspace bus hub (fieldbus_sim/)
 *   "loopback:N"        in-memory bus N (0 <= N < HAL_CAN_LOOPBACK_BUSES)
 *                       of this process, for unit tests
 *
 * Storage is caller-owned: a hal_can_chan_t is a plain struct, opened with
 * hal_can_open() and released with hal_can_close(). Every function returns
 * 0 or a negative primo_err code (primo/err.h).
 *
 * Received frames: data frames that pass the receive filters, and error
 * frames (HAL_CAN_FLAG_ERR set, id = HAL_CAN_ERR_* class bits, 8 payload
 * bytes in the SocketCAN error-frame layout), which bypass the filters.
 * A channel does not receive its own frames unless cfg.recv_own is set.
 */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "primo/err.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_CAN_MAX_DLEN 64u      /* CAN FD payload */
#define HAL_CAN_MAX_FILTERS 16u   /* receive filters per channel */
#define HAL_CAN_LOOPBACK_BUSES 4u /* in-memory buses per process */
#define HAL_CAN_LOOPBACK_NODES 8u /* channels per in-memory bus */
#define HAL_CAN_LOOPBACK_QLEN 256u /* frames queued per loopback channel */
#define HAL_CAN_SPEC_MAX 108u     /* longest channel string (sun_path) */

/* Frame flags (also the simbus wire flags). */
#define HAL_CAN_FLAG_EFF 0x01u /* 29-bit extended identifier */
#define HAL_CAN_FLAG_RTR 0x02u /* remote request (classic only) */
#define HAL_CAN_FLAG_FD 0x04u  /* CAN FD frame */
#define HAL_CAN_FLAG_BRS 0x08u /* FD bit-rate switch */
#define HAL_CAN_FLAG_ESI 0x10u /* FD error state indicator */
#define HAL_CAN_FLAG_ERR 0x20u /* error frame (received only) */
#define HAL_CAN_FLAG_WIRE_MASK 0x1Fu /* flags a sender may set */

/* Error-frame classes (values of id when HAL_CAN_FLAG_ERR is set). */
#define HAL_CAN_ERR_TX_TIMEOUT 0x001u
#define HAL_CAN_ERR_LOSTARB 0x002u
#define HAL_CAN_ERR_CRTL 0x004u   /* controller state change, data[1] */
#define HAL_CAN_ERR_PROT 0x008u   /* protocol violation (corrupted frame) */
#define HAL_CAN_ERR_TRX 0x010u
#define HAL_CAN_ERR_ACK 0x020u
#define HAL_CAN_ERR_BUSOFF 0x040u
#define HAL_CAN_ERR_BUSERROR 0x080u
#define HAL_CAN_ERR_RESTARTED 0x100u

typedef struct hal_can_frame {
	uint32_t id;    /* 11-bit, or 29-bit with HAL_CAN_FLAG_EFF */
	uint8_t flags;  /* HAL_CAN_FLAG_* */
	uint8_t len;    /* bytes: 0..8 classic; 0..8,12,16,20,24,32,48,64 FD */
	uint8_t data[HAL_CAN_MAX_DLEN];
	uint64_t ts_ns; /* receive time: bus clock (simbus, loopback) or kernel
	                   CLOCK_REALTIME timestamp (socketcan); 0 on send */
} hal_can_frame_t;

/* Accept a frame when (frame.id & mask) == (id & mask) and its EFF flag
 * equals eff. With no filters set, everything is accepted. */
typedef struct hal_can_filter {
	uint32_t id;
	uint32_t mask;
	bool eff;
} hal_can_filter_t;

enum hal_can_state {
	HAL_CAN_STATE_ERROR_ACTIVE = 0,
	HAL_CAN_STATE_ERROR_WARNING = 1,
	HAL_CAN_STATE_ERROR_PASSIVE = 2,
	HAL_CAN_STATE_BUS_OFF = 3,
	HAL_CAN_STATE_STOPPED = 4
};

typedef struct hal_can_status {
	enum hal_can_state state;
	uint16_t tx_err;       /* transmit error counter (TEC) */
	uint16_t rx_err;       /* receive error counter (REC) */
	uint32_t error_frames; /* error frames received (saturating) */
	uint32_t rx_dropped;   /* frames lost to a full receive queue (saturating) */
} hal_can_status_t;

typedef struct hal_can_config {
	const char *spec;        /* channel string, see above */
	const char *client_name; /* simbus: name shown by the hub; NULL = "primo" */
	bool recv_own;           /* also receive this channel's own frames */
} hal_can_config_t;

struct hal_can_chan;

/* Backend operations. send, recv and close are mandatory; a NULL optional
 * op makes the wrapper return PRIMO_ENOTSUP. timeout_us: 0 = non-blocking,
 * < 0 = wait forever, > 0 = wait at most that long. */
struct hal_can_ops {
	const char *name;
	int (*send)(struct hal_can_chan *ch, const hal_can_frame_t *f, int32_t timeout_us);
	int (*recv)(struct hal_can_chan *ch, hal_can_frame_t *f, int32_t timeout_us);
	/* optional: n valid frames at once; *sent = how many were accepted */
	int (*send_batch)(struct hal_can_chan *ch, const hal_can_frame_t *f, size_t n,
	                  int32_t timeout_us, size_t *sent);
	void (*close)(struct hal_can_chan *ch);
	int (*set_filters)(struct hal_can_chan *ch, const hal_can_filter_t *flt, size_t n);
	int (*get_status)(struct hal_can_chan *ch, hal_can_status_t *st);
	int (*get_fd)(const struct hal_can_chan *ch); /* pollable fd, for event loops */
	int (*flush)(struct hal_can_chan *ch, int32_t timeout_us);
	const char *(*closed_why)(const struct hal_can_chan *ch);
	uint64_t (*epoch_ns)(const struct hal_can_chan *ch);
};

#include "hal/can_backends.h" /* backend state structs (caller-owned storage) */

typedef struct hal_can_chan {
	const struct hal_can_ops *ops; /* NULL when closed */
	union {
		struct hal_can_socketcan sc;
		struct hal_can_simbus sb;
		struct hal_can_loopback lb;
	} u;
} hal_can_chan_t;

/*
 * Opens the channel named by cfg->spec.
 * @retval 0             opened
 * @retval PRIMO_EINVAL  malformed spec (reason from hal_can_spec_check())
 * @retval PRIMO_EIO     the interface, socket or hub cannot be reached
 * @retval PRIMO_ENOSPC  loopback bus has no free node slot
 */
int hal_can_open(hal_can_chan_t *ch, const hal_can_config_t *cfg);

/* Like hal_can_open(); on failure also writes a one-line reason into msg
 * (if msg != NULL), e.g. "socketcan: no CAN interface vcan0: ...". */
int hal_can_open_msg(hal_can_chan_t *ch, const hal_can_config_t *cfg, char *msg, size_t msg_size);

/* Checks a channel string without opening it. On error writes a one-line
 * reason into msg (if msg != NULL). @retval 0 or PRIMO_EINVAL */
int hal_can_spec_check(const char *spec, char *msg, size_t msg_size);

/* @retval 0, PRIMO_EINVAL (invalid frame), PRIMO_EAGAIN / PRIMO_ETIMEDOUT
 * (no room), PRIMO_EBUSOFF, PRIMO_ECLOSED, PRIMO_EIO */
int hal_can_send(hal_can_chan_t *ch, const hal_can_frame_t *f, int32_t timeout_us);

/*
 * Sends the n frames f[0..n) in order, as n hal_can_send() calls would, at
 * fewer system calls where the backend can (simbus: one datagram per 32
 * frames). Stops at the first frame it cannot send: *sent (not NULL) =
 * the frames accepted before it, each of them delivered or reported lost
 * like any sent frame (nothing is held back: on return they have left this
 * process). timeout_us applies to each datagram.
 * @retval 0             all n accepted (*sent == n)
 * @retval PRIMO_EINVAL  f[*sent] is not a valid frame (or f/sent NULL)
 * @retval else          as hal_can_send() for f[*sent]
 */
int hal_can_send_batch(hal_can_chan_t *ch, const hal_can_frame_t *f, size_t n, int32_t timeout_us,
                       size_t *sent);

/* @retval 0 (frame in *f), PRIMO_EAGAIN (non-blocking, none),
 * PRIMO_ETIMEDOUT, PRIMO_ECLOSED, PRIMO_EIO */
int hal_can_recv(hal_can_chan_t *ch, hal_can_frame_t *f, int32_t timeout_us);

/* Replaces the receive filters; n = 0 accepts all. @retval 0,
 * PRIMO_EINVAL (n > HAL_CAN_MAX_FILTERS), PRIMO_ENOTSUP, PRIMO_EIO */
int hal_can_set_filters(hal_can_chan_t *ch, const hal_can_filter_t *flt, size_t n);

/* @retval 0, PRIMO_ENOTSUP, PRIMO_EIO */
int hal_can_get_status(hal_can_chan_t *ch, hal_can_status_t *st);

/* Pollable file descriptor of the channel, or PRIMO_ENOTSUP. Call
 * hal_can_recv() until PRIMO_EAGAIN before waiting on it: frames already
 * read from it (simbus: the rest of a batch, those kept by flush) wait in
 * the channel, not in the fd. */
int hal_can_get_fd(const hal_can_chan_t *ch);

/*
 * Waits until every frame that hal_can_send() accepted has left the
 * channel: transmitted on the bus, or known to be lost. Frames received
 * meanwhile are kept for hal_can_recv() (a few; beyond that they count as
 * rx_dropped).
 * @retval 0             all transmitted
 * @retval PRIMO_EIO     some were not transmitted (bus-off)
 * @retval PRIMO_ETIMEDOUT, PRIMO_ECLOSED, PRIMO_ENOTSUP
 */
int hal_can_flush(hal_can_chan_t *ch, int32_t timeout_us);

/* After PRIMO_ECLOSED: why the other end closed the channel, one line
 * (e.g. "the bus hub stopped"); "" when it did not or nobody knows. */
const char *hal_can_closed_why(const hal_can_chan_t *ch);

/* Wall-clock time (ns since 1970) of timestamp 0 of the received frames:
 * add it to ts_ns for a real date. simbus: the hub's epoch (its start, or
 * primo-bus --epoch); 0 for socketcan (kernel timestamps are wall-clock
 * already) and loopback. */
uint64_t hal_can_epoch_ns(const hal_can_chan_t *ch);

/* Closes the channel; safe to call on a closed channel. A simbus channel
 * first lets the hub transmit what it queued (waits for the hub's BYE, at
 * most HAL_CAN_SIMBUS_BYE_TIMEOUT_MS). */
void hal_can_close(hal_can_chan_t *ch);

/* True when f is a well-formed frame to send (id range, len, flags). */
bool hal_can_frame_valid(const hal_can_frame_t *f);

/* Valid FD length rounding: smallest FD length >= len (len <= 64). */
uint8_t hal_can_fd_len_round(uint8_t len);

/* DLC code (0..15) for a payload length. */
uint8_t hal_can_len_to_dlc(uint8_t len);
uint8_t hal_can_dlc_to_len(uint8_t dlc, bool fd);

#ifdef __cplusplus
}
#endif

#endif /* HAL_CAN_H */
