/*
 * hub_stats.h — bus-load accounting of the primo-bus hub (private).
 * Busy time per window and in total, frames and bits per identifier, and
 * the hub's fault and robustness counters. Caller-owned, fixed size.
 */
#ifndef FBS_HUB_STATS_H
#define FBS_HUB_STATS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define HUB_STATS_MAX_IDS 512u /* distinct identifiers tracked; more go to "other" */

typedef struct hub_id_stat {
	uint32_t key; /* id | 0x80000000 for extended; 0xFFFFFFFF = free */
	uint64_t frames;
	uint64_t bits;
} hub_id_stat_t;

typedef struct hub_counters {
	uint64_t malformed;        /* malformed datagrams (client dropped) */
	uint64_t clients_dropped;  /* clients dropped for malformed input / overflow / errors */
	uint64_t clients_lost;     /* clients that closed without BYE */
	uint64_t queue_overflows;  /* clients dropped for not reading (virtual: stalled) */
	uint64_t rx_missed;        /* realtime: frames clients missed (queue full; counted, DROPPED) */
	uint64_t stalls;           /* virtual: times the bus waited for a reader */
	uint64_t batches_in;       /* BATCH datagrams read from clients */
	uint64_t batches_out;      /* BATCH datagrams sent to clients */
	uint64_t id_collisions;    /* same identifier, different data, at once: error frames */
	uint64_t id_merged;        /* same frame from two nodes at once: one frame on the wire */
	uint64_t id_conflicts;     /* a standard identifier sent by two connected nodes */
	uint64_t no_hello;         /* connections dropped for sending no HELLO in time */
	uint64_t refused_full;     /* connections refused: every slot in use */
	uint64_t drops;            /* --drop: frames lost for all receivers */
	uint64_t corruptions;      /* --corrupt: frames destroyed (error frames) */
	uint64_t delayed;          /* --delay-us: frames delivered late */
	uint64_t babble_frames;    /* --babble: frames of the babbling node */
	uint64_t bus_off_events;   /* clients that went bus-off */
	uint64_t tx_discarded;     /* frames of bus-off clients not transmitted */
	uint64_t bridge_rx;        /* frames from the SocketCAN bridge */
	uint64_t bridge_tx;        /* frames sent to the SocketCAN bridge */
	uint64_t bridge_errors;    /* frames the bridge could not send */
} hub_counters_t;

typedef struct hub_stats {
	uint64_t window_ns;        /* load window (1 s or --stats-interval) */
	uint64_t window_start_ns;
	uint64_t window_busy_ns;
	uint64_t window_frames;
	double last_window_load;   /* 0..1 */
	double peak_window_load;
	uint64_t windows_done;
	uint64_t busy_ns;          /* total bus time occupied (frames and errors) */
	uint64_t frames;           /* frames completed on the bus */
	uint64_t bits;
	uint64_t error_frames;
	uint64_t other_frames;     /* frames of ids beyond HUB_STATS_MAX_IDS */
	uint64_t other_bits;
	uint32_t n_ids;
	hub_id_stat_t ids[HUB_STATS_MAX_IDS];
	hub_counters_t c;
	FILE *lines;               /* per-window load lines go here (NULL: none) */
} hub_stats_t;

/* Starts accounting with load windows of window_ns (> 0); one line per
 * closed window goes to lines when lines != NULL. */
void hub_stats_init(hub_stats_t *st, uint64_t window_ns, FILE *lines);

/* Accounts a frame of the given identifier that occupied the bus for
 * busy_ns and bits, completed at bus time end_ns. */
void hub_stats_frame(hub_stats_t *st, uint32_t id, bool eff, uint32_t bits, uint64_t busy_ns,
                     uint64_t end_ns);

/* Accounts bus time lost to an error (corrupted frame + error frame). */
void hub_stats_error(hub_stats_t *st, uint64_t busy_ns, uint64_t end_ns);

/* Closes the load windows that ended before now_ns (printing their lines). */
void hub_stats_tick(hub_stats_t *st, uint64_t now_ns);

/* The report as one JSON object. @return length, or PRIMO_ENOSPC */
int hub_stats_json(const hub_stats_t *st, uint64_t now_ns, uint32_t bitrate, uint32_t dbitrate,
                   char *buf, size_t size);

/* The human-readable load report. */
void hub_stats_print(const hub_stats_t *st, uint64_t now_ns, FILE *out);

#endif /* FBS_HUB_STATS_H */
