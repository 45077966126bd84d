/*
 * hal/can_backends.h — state of each CAN backend, the members of the union
 * in hal_can_chan_t. Fixed-size, no heap: the caller owns the storage.
 * Included by hal/can.h; not meant to be included on its own.
 */
#ifndef HAL_CAN_BACKENDS_H
#define HAL_CAN_BACKENDS_H

#include <stdbool.h>
#include <stdint.h>

#define HAL_CAN_IFNAME_MAX 16u              /* IFNAMSIZ, NUL included */
#define HAL_CAN_SIMBUS_HELLO_TIMEOUT_MS 3000 /* WELCOME must come within this */
#define HAL_CAN_SIMBUS_BYE_TIMEOUT_MS 5000   /* close: longest wait for the hub's BYE */
#define HAL_CAN_SIMBUS_PEND 32u /* frames received while flush waits, kept for recv */
#define HAL_CAN_SIMBUS_BATCH 8192u /* one BATCH datagram from the hub (SIMBUS_MAX_BATCH) */

/* Linux SocketCAN raw socket ("socketcan:IFNAME"). Bus state and error
 * counters come from the error frames the kernel delivers. */
struct hal_can_socketcan {
	int fd;                          /* raw CAN socket, non-blocking */
	bool fd_frames;                  /* CAN_RAW_FD_FRAMES enabled (MTU 72) */
	char ifname[HAL_CAN_IFNAME_MAX]; /* interface name */
	hal_can_status_t st;             /* last state seen in error frames */
};

/* Client of the userspace bus hub ("simbus:PATH"). The hub has no filter
 * message, so the receive filters are applied here. STATE messages are
 * read by recv (and open): get_status reports the last one seen. */
struct hal_can_simbus {
	int fd;                /* SOCK_SEQPACKET connection to the hub */
	uint32_t client_index; /* from WELCOME */
	uint32_t bitrate;      /* from WELCOME, bit/s */
	uint32_t dbitrate;     /* from WELCOME, FD data phase bit/s */
	uint64_t epoch_ns;     /* from WELCOME: wall-clock time of bus time 0 */
	uint64_t welcome_ns;   /* from WELCOME: the bus time when this client joined */
	hal_can_status_t st;   /* last STATE message, error frame count */
	bool peer_closed;      /* the hub sent BYE or hung up */
	int32_t bye_reason;    /* the hub's BYE reason (SIMBUS_BYE_*), -1: none */
	uint8_t pend_head;     /* frames kept by flush for recv, FIFO */
	uint8_t pend_n;
	hal_can_frame_t pend[HAL_CAN_SIMBUS_PEND];
	uint8_t n_filters;
	hal_can_filter_t filters[HAL_CAN_MAX_FILTERS];
	bool batch;            /* negotiated: the hub sends and reads BATCH messages */
	uint16_t rxb_len;      /* the last datagram read (a BATCH), its size */
	uint16_t rxb_off;      /* where its next message begins */
	uint32_t rxb_k;        /* messages of it taken so far */
	uint32_t rxb_n;        /* messages in it; rxb_k == rxb_n: nothing buffered */
	uint8_t rxb[HAL_CAN_SIMBUS_BATCH];
};

/* In-memory bus ("loopback:N"). The rings live in the bus instances of
 * hal/can_loopback.c; the channel holds its slot there. */
struct hal_can_loopback {
	uint8_t bus;  /* 0 .. HAL_CAN_LOOPBACK_BUSES-1 */
	uint8_t node; /* slot on that bus, 0 .. HAL_CAN_LOOPBACK_NODES-1 */
};

#endif /* HAL_CAN_BACKENDS_H */
