/*
 * hub.h — the primo-bus hub (private): clients on a Unix SOCK_SEQPACKET
 * socket, one emulated CAN segment with exact frame timing, arbitration,
 * fault injection, load accounting, candump log and SocketCAN bridge.
 *
 * One thread, poll()-driven. Caller-owned hub_t (large: keep it static),
 * hub_init(), then hub_run() until hub_request_stop().
 */
#ifndef FBS_HUB_H
#define FBS_HUB_H

#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "hal/can.h"
#include "hub_stats.h"
#include "simbus/proto.h"

#define HUB_MAX_CLIENTS 64u   /* socket clients */
#define HUB_NODE_BRIDGE HUB_MAX_CLIENTS        /* internal node: SocketCAN bridge */
#define HUB_NODE_BABBLE (HUB_MAX_CLIENTS + 1u) /* internal node: babbling node */
#define HUB_NODES (HUB_MAX_CLIENTS + 2u)
#define HUB_TXQ_LEN 64u      /* frames per node waiting for the bus */
#define HUB_OUTQ_LEN 512u    /* messages per client waiting for its socket */
#define HUB_DELAYQ_LEN 1024u /* realtime --delay-us: frames in flight */
#define HUB_READ_BURST 64u   /* datagrams read from one client per round */

_Static_assert(HUB_TXQ_LEN <= HUB_OUTQ_LEN, "a client must be able to hold its own echoes");

enum hub_clock { HUB_CLOCK_VIRTUAL = 0, HUB_CLOCK_REALTIME = 1 };

typedef struct hub_cfg {
	const char *socket_path;
	uint32_t bitrate;  /* bit/s, nominal */
	uint32_t dbitrate; /* bit/s, FD data phase */
	enum hub_clock clock;
	uint64_t seed;
	double drop_p;    /* 0..1 */
	double corrupt_p; /* 0..1 */
	uint64_t delay_ns;
	uint64_t delay_jitter_ns;
	bool babble;
	uint32_t babble_id;
	bool babble_eff;
	uint64_t babble_period_ns;
	uint64_t babble_start_ns;
	bool bus_off;
	char bus_off_name[SIMBUS_MAX_NAME + 1u];
	uint64_t bus_off_ns;
	const char *log_path;     /* NULL: no log */
	const char *bridge_spec;  /* "socketcan:IFNAME" or NULL */
	bool stats_at_exit;
	uint64_t stats_interval_ns; /* 0: no periodic lines */
	bool quiet;               /* no per-event lines on stderr */
	bool epoch_set;           /* --epoch given */
	uint64_t epoch_ns;        /* wall-clock time of bus time 0 (ns since 1970) */
	uint64_t stall_timeout_ns; /* virtual clock: drop a client that reads nothing this
	                              long while the bus waits for it; 0: wait forever */
} hub_cfg_t;

/* FREE -> CONNECTED (accepted) -> ACTIVE (HELLO) -> CLOSING (BYE or EOF:
 * its queued frames still go out) -> FREE */
enum hub_client_state { HUB_FREE = 0, HUB_CONNECTED, HUB_ACTIVE, HUB_CLOSING };

typedef struct hub_node {
	int fd; /* socket clients; -1 for internal nodes */
	uint32_t gen; /* incremented each time the slot is reused */
	enum hub_client_state st;
	char name[SIMBUS_MAX_NAME + 1u];
	bool recv_own;
	bool batch; /* negotiated in HELLO: BATCH messages both ways */
	bool bus_off;
	enum hal_can_state cstate;
	uint16_t tec;
	uint16_t rec;
	bool stats_pending;
	bool bye_reply;        /* CLOSING after a BYE: answer BYE when drained */
	bool flush_pending;    /* FLUSH asked: answer FLUSHED when the txq is empty */
	bool adv_wait;         /* its ADVANCE waits for the bus: read nothing more */
	uint64_t hello_deadline_ns; /* CONNECTED: monotonic time HELLO must come by */
	uint64_t stall_since_ns;    /* monotonic time its full queue began to hold the bus */
	uint32_t tx_lost;      /* frames accepted but not transmitted (since FLUSHED) */
	uint32_t tx_lost_total;
	uint32_t rx_missed;    /* realtime: frames it missed since the last DROPPED */
	/* frames waiting for the bus, FIFO */
	hal_can_frame_t txq[HUB_TXQ_LEN];
	uint64_t tx_arrival_ns[HUB_TXQ_LEN];
	uint32_t tx_head;
	uint32_t tx_count;
	/* messages waiting for the socket, FIFO */
	uint8_t outq[HUB_OUTQ_LEN][SIMBUS_MAX_MSG];
	uint8_t out_len[HUB_OUTQ_LEN];
	uint32_t out_head;
	uint32_t out_count;
} hub_node_t;

typedef struct hub_delayed {
	hal_can_frame_t f;
	uint32_t src;
	uint64_t due_ns;
} hub_delayed_t;

typedef struct hub {
	hub_cfg_t cfg;
	int listen_fd;
	FILE *log;
	hub_node_t node[HUB_NODES];
	hub_stats_t stats;
	uint64_t bus_ns;       /* virtual: bus time; realtime: end of the last frame */
	uint64_t mono_start_ns;
	uint64_t rng;
	/* realtime: the frame on the bus */
	bool inflight;
	uint32_t inflight_src;
	uint32_t inflight_gen;
	hal_can_frame_t inflight_f;
	bool inflight_corrupt;
	bool inflight_collision;  /* same identifier, different data from another node */
	uint32_t inflight_n_also; /* other nodes sending the same frame at once */
	uint32_t inflight_also[HUB_NODES];
	uint32_t inflight_also_gen[HUB_NODES];
	uint64_t inflight_start_ns;
	uint64_t inflight_end_ns;
	uint32_t inflight_bits;
	/* babbling node */
	uint64_t babble_next_ns;
	uint32_t babble_seq;
	bool bus_off_done;
	/* realtime delayed delivery: FIFO, due times non-decreasing */
	hub_delayed_t delayq[HUB_DELAYQ_LEN];
	uint32_t delay_head;
	uint32_t delay_count;
	uint64_t last_rx_ns; /* receivers' timestamps never go back */
	/* virtual clock back-pressure */
	bool stalled;          /* a receiver's queue is full: the bus waits */
	bool adv_pending;      /* an ADVANCE waits for the bus */
	uint64_t adv_ns;
	/* one sender per standard identifier */
	uint8_t id_owner[2048];     /* node + 1, 0: none yet */
	uint32_t id_owner_gen[2048];
	uint8_t id_reported[2048 / 8];
	/* bridge */
	bool bridge_open;
	hal_can_chan_t bridge;
	/* log lines of this round, written whole at its end */
	char logbuf[1u << 16];
	uint32_t log_used;
	/* scratch */
	uint8_t batch_buf[SIMBUS_MAX_BATCH];     /* a BATCH being sent */
	uint8_t batch_in[SIMBUS_MAX_BATCH + 1u]; /* a datagram read from a client */
	struct pollfd pfd[HUB_MAX_CLIENTS + 2u];
	uint32_t pfd_node[HUB_MAX_CLIENTS + 2u];
	char json[SIMBUS_MAX_STATS_MSG - SIMBUS_HDR_SIZE];
	uint8_t stats_msg[SIMBUS_MAX_STATS_MSG];
	volatile sig_atomic_t stop;
	volatile sig_atomic_t want_stats;
} hub_t;

/*
 * Creates the listening socket (mode 0600; a stale socket is replaced, any
 * other file at the path is an error), opens the log and the bridge.
 * On failure prints the reason to stderr.
 * @retval 0, PRIMO_EINVAL (path unusable), PRIMO_EIO (socket, log, bridge)
 */
int hub_init(hub_t *h, const hub_cfg_t *cfg);

/* Runs until hub_request_stop(). @retval 0 */
int hub_run(hub_t *h);

/* Async-signal-safe: ask hub_run() to return / to print the stats. */
void hub_request_stop(hub_t *h);
void hub_request_stats(hub_t *h);

/* Wall-clock time of the start (ns since 1970), or --epoch. */
uint64_t hub_epoch_ns(const hub_t *h);

/* Current bus time in ns. */
uint64_t hub_now_ns(const hub_t *h);

/* Closes the clients, the log, the bridge; unlinks the socket. */
void hub_fini(hub_t *h);

#endif /* FBS_HUB_H */
