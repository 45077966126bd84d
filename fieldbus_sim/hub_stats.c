/* Bus-load accounting: see hub_stats.h. */
#include "hub_stats.h"

#include <inttypes.h>
#include <stdarg.h>
#include <string.h>

#include "primo/err.h"

#define KEY_FREE 0xFFFFFFFFu
#define KEY_EFF 0x80000000u

void hub_stats_init(hub_stats_t *st, uint64_t window_ns, FILE *lines)
{
	memset(st, 0, sizeof(*st));
	st->lines = lines;
	st->window_ns = window_ns ? window_ns : 1000000000u;
	for (uint32_t i = 0; i < HUB_STATS_MAX_IDS; i++) {
		st->ids[i].key = KEY_FREE;
	}
}

static hub_id_stat_t *find_id(hub_stats_t *st, uint32_t key)
{
	uint32_t h = (key * 2654435761u) % HUB_STATS_MAX_IDS;
	for (uint32_t probe = 0; probe < HUB_STATS_MAX_IDS; probe++) {
		hub_id_stat_t *e = &st->ids[h];
		if (e->key == key) {
			return e;
		}
		if (e->key == KEY_FREE) {
			e->key = key;
			st->n_ids++;
			return e;
		}
		h = (h + 1u) % HUB_STATS_MAX_IDS;
	}
	return NULL;
}

static void account(hub_stats_t *st, uint64_t busy_ns, uint64_t end_ns)
{
	hub_stats_tick(st, end_ns);
	st->busy_ns += busy_ns;
	st->window_busy_ns += busy_ns;
}

void hub_stats_frame(hub_stats_t *st, uint32_t id, bool eff, uint32_t bits, uint64_t busy_ns,
                     uint64_t end_ns)
{
	account(st, busy_ns, end_ns);
	st->frames++;
	st->window_frames++;
	st->bits += bits;
	hub_id_stat_t *e = find_id(st, eff ? (id | KEY_EFF) : id);
	if (e != NULL) {
		e->frames++;
		e->bits += bits;
	} else {
		st->other_frames++;
		st->other_bits += bits;
	}
}

void hub_stats_error(hub_stats_t *st, uint64_t busy_ns, uint64_t end_ns)
{
	account(st, busy_ns, end_ns);
	st->error_frames++;
}

static double ratio(uint64_t num, uint64_t den)
{
	return den ? (double)num / (double)den : 0.0;
}

void hub_stats_tick(hub_stats_t *st, uint64_t now_ns)
{
	if (now_ns < st->window_start_ns + st->window_ns) {
		return;
	}
	/* Close the window that was filling, then skip the empty ones. */
	double load = ratio(st->window_busy_ns, st->window_ns);
	load = load > 1.0 ? 1.0 : load;
	st->last_window_load = load;
	if (load > st->peak_window_load) {
		st->peak_window_load = load;
	}
	st->windows_done++;
	if (st->lines != NULL) {
		fprintf(st->lines, "primo-bus: t=%.3f s load=%.1f%% frames=%" PRIu64 "\n",
		        (double)(st->window_start_ns + st->window_ns) / 1e9, 100.0 * load,
		        st->window_frames);
	}
	const uint64_t skipped = (now_ns - st->window_start_ns) / st->window_ns;
	st->window_start_ns += skipped * st->window_ns;
	if (skipped > 1u) {
		st->last_window_load = 0.0;
		st->windows_done += skipped - 1u;
	}
	st->window_busy_ns = 0;
	st->window_frames = 0;
}

/* Bounded appender for the JSON text. */
typedef struct out_buf {
	char *p;
	size_t size;
	size_t n;
	bool full;
} out_buf_t;

__attribute__((format(printf, 2, 3))) static void put(out_buf_t *o, const char *fmt, ...)
{
	if (o->full) {
		return;
	}
	va_list ap;
	va_start(ap, fmt);
	const int k = vsnprintf(o->p + o->n, o->size - o->n, fmt, ap);
	va_end(ap);
	if (k < 0 || (size_t)k >= o->size - o->n) {
		o->full = true;
		return;
	}
	o->n += (size_t)k;
}

static void put_counters(out_buf_t *o, const hub_counters_t *c)
{
	put(o,
	    "\"malformed\":%" PRIu64 ",\"clients_dropped\":%" PRIu64 ",\"clients_lost\":%" PRIu64
	    ",\"queue_overflows\":%" PRIu64 ",\"rx_missed\":%" PRIu64 ",\"stalls\":%" PRIu64
	    ",\"id_collisions\":%" PRIu64 ",\"id_merged\":%" PRIu64 ",\"id_conflicts\":%" PRIu64
	    ",\"no_hello\":%" PRIu64 ",\"refused_full\":%" PRIu64
	    ",\"batches\":{\"in\":%" PRIu64 ",\"out\":%" PRIu64 "},\"faults\":{\"dropped\":%" PRIu64
	    ",\"corrupted\":%" PRIu64 ",\"delayed\":%" PRIu64 ",\"babble\":%" PRIu64
	    ",\"bus_off\":%" PRIu64 ",\"tx_discarded\":%" PRIu64 "},\"bridge\":{\"rx\":%" PRIu64
	    ",\"tx\":%" PRIu64 ",\"errors\":%" PRIu64 "}",
	    c->malformed, c->clients_dropped, c->clients_lost, c->queue_overflows, c->rx_missed,
	    c->stalls, c->id_collisions, c->id_merged, c->id_conflicts, c->no_hello, c->refused_full,
	    c->batches_in, c->batches_out, c->drops, c->corruptions, c->delayed, c->babble_frames,
	    c->bus_off_events, c->tx_discarded,
	    c->bridge_rx, c->bridge_tx, c->bridge_errors);
}

int hub_stats_json(const hub_stats_t *st, uint64_t now_ns, uint32_t bitrate, uint32_t dbitrate,
                   char *buf, size_t size)
{
	out_buf_t o = {buf, size, 0, size == 0u};
	put(&o,
	    "{\"bus_time_ns\":%" PRIu64 ",\"bitrate\":%u,\"dbitrate\":%u,\"frames\":%" PRIu64
	    ",\"bits\":%" PRIu64 ",\"error_frames\":%" PRIu64 ",\"busy_ns\":%" PRIu64
	    ",\"load_total_pct\":%.3f,\"window_s\":%.3f,\"load_last_window_pct\":%.3f,"
	    "\"load_peak_window_pct\":%.3f,",
	    now_ns, bitrate, dbitrate, st->frames, st->bits, st->error_frames, st->busy_ns,
	    100.0 * ratio(st->busy_ns, now_ns), (double)st->window_ns / 1e9,
	    100.0 * st->last_window_load, 100.0 * st->peak_window_load);
	put_counters(&o, &st->c);
	put(&o, ",\"other_ids\":{\"frames\":%" PRIu64 ",\"bits\":%" PRIu64 "},\"ids\":[",
	    st->other_frames, st->other_bits);
	bool first = true;
	for (uint32_t i = 0; i < HUB_STATS_MAX_IDS; i++) {
		const hub_id_stat_t *e = &st->ids[i];
		if (e->key == KEY_FREE) {
			continue;
		}
		const bool eff = (e->key & KEY_EFF) != 0u;
		put(&o, "%s{\"id\":%u,\"eff\":%s,\"frames\":%" PRIu64 ",\"bits\":%" PRIu64 "}",
		    first ? "" : ",", e->key & ~KEY_EFF, eff ? "true" : "false", e->frames, e->bits);
		first = false;
	}
	put(&o, "]}");
	return o.full ? PRIMO_ENOSPC : (int)o.n;
}

void hub_stats_print(const hub_stats_t *st, uint64_t now_ns, FILE *out)
{
	const hub_counters_t *c = &st->c;
	fprintf(out,
	        "primo-bus stats: bus time %.6f s, %" PRIu64 " frames, %" PRIu64
	        " bits, %" PRIu64 " error frames\n"
	        "  load: total %.2f%%, last %.3f s window %.2f%%, peak window %.2f%%\n"
	        "  malformed %" PRIu64 ", clients dropped %" PRIu64 ", lost %" PRIu64
	        ", queue overflows %" PRIu64 "\n"
	        "  flow: stalls %" PRIu64 ", frames missed by slow readers %" PRIu64
	        "; no HELLO %" PRIu64 ", refused (full) %" PRIu64 "\n"
	        "  identifiers: collisions %" PRIu64 ", merged %" PRIu64 ", two senders %" PRIu64 "\n"
	        "  faults: dropped %" PRIu64 ", corrupted %" PRIu64 ", delayed %" PRIu64
	        ", babble %" PRIu64 ", bus-off %" PRIu64 " (frames discarded %" PRIu64 ")\n",
	        (double)now_ns / 1e9, st->frames, st->bits, st->error_frames,
	        100.0 * ratio(st->busy_ns, now_ns), (double)st->window_ns / 1e9,
	        100.0 * st->last_window_load, 100.0 * st->peak_window_load, c->malformed,
	        c->clients_dropped, c->clients_lost, c->queue_overflows, c->stalls, c->rx_missed,
	        c->no_hello, c->refused_full, c->id_collisions, c->id_merged, c->id_conflicts,
	        c->drops, c->corruptions,
	        c->delayed, c->babble_frames, c->bus_off_events, c->tx_discarded);
	if (c->bridge_rx || c->bridge_tx || c->bridge_errors) {
		fprintf(out, "  bridge: rx %" PRIu64 ", tx %" PRIu64 ", errors %" PRIu64 "\n",
		        c->bridge_rx, c->bridge_tx, c->bridge_errors);
	}
	if (c->batches_in || c->batches_out) {
		fprintf(out, "  batches: from clients %" PRIu64 ", to clients %" PRIu64 "\n",
		        c->batches_in, c->batches_out);
	}
	fprintf(out, "  %-10s %12s %14s\n", "id", "frames", "bits");
	/* ascending keys (standard ids, then extended) by repeated minimum */
	uint64_t prev = 0;
	for (uint32_t n = 0; n < st->n_ids; n++) {
		const hub_id_stat_t *best = NULL;
		for (uint32_t i = 0; i < HUB_STATS_MAX_IDS; i++) {
			const hub_id_stat_t *e = &st->ids[i];
			if (e->key != KEY_FREE && (n == 0u || e->key > prev) &&
			    (best == NULL || e->key < best->key)) {
				best = e;
			}
		}
		if (best == NULL) {
			break;
		}
		prev = best->key;
		const bool eff = (best->key & KEY_EFF) != 0u;
		char idtxt[16];
		snprintf(idtxt, sizeof(idtxt), eff ? "%08X" : "%03X", best->key & ~KEY_EFF);
		fprintf(out, "  %-10s %12" PRIu64 " %14" PRIu64 "\n", idtxt, best->frames, best->bits);
	}
	if (st->other_frames) {
		fprintf(out, "  %-10s %12" PRIu64 " %14" PRIu64 "\n", "other", st->other_frames,
		        st->other_bits);
	}
}
