/*
 * primo-can — send, dump and inspect CAN frames over any HAL channel.
 *
 *   primo-can send   --can SPEC [--gap-us N] FRAME...
 *   primo-can dump   --can SPEC [--count N] [--timeout-ms T] [--filter ID:MASK[:e]]...
 *   primo-can status --can SPEC [--wait-ms T]
 *
 * FRAME is cansend syntax; dump prints candump -L lines (one flush per line).
 * Exit status: 0 success, 1 run-time failure (cannot open, send failed,
 * dump --count not reached within --timeout-ms), 2 bad arguments.
 */
#include <ctype.h>
#include <errno.h>
#include <signal.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hal/can.h"
#include "hal/can_text.h"
#include "primo/err.h"

#define SEND_TIMEOUT_US 5000000 /* per frame */
#define FLUSH_TIMEOUT_US 10000000 /* all frames on the bus */

static const char usage_text[] =
	"usage: primo-can send   --can SPEC [--gap-us N] FRAME...\n"
	"       primo-can dump   --can SPEC [--count N] [--timeout-ms T] [--filter ID:MASK[:e]]...\n"
	"       primo-can status --can SPEC [--wait-ms T]\n"
	"SPEC:  socketcan:IFNAME | simbus:PATH | loopback:N\n"
	"FRAME: cansend syntax, e.g. 123#1122, 1F334455#AA, 123#R, 123##1DEADBEEF\n"
	"dump prints candump -L lines; --timeout-ms bounds the whole dump (exit 1 when\n"
	"--count frames did not arrive in time, 0 when no --count was given);\n"
	"--filter ID:MASK (hex, standard id) or ID:MASK:e (extended id), repeatable.\n"
	"status reads the channel for --wait-ms (default 0) before it reports.\n";

static int usage(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Prints the reason and the usage to stderr; returns exit status 2. */
static int usage(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("primo-can: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	fputs(usage_text, stderr);
	return 2;
}

/* Parses a decimal number in [0, max]. */
static bool parse_u64(const char *s, uint64_t max, uint64_t *out)
{
	if (s == NULL || s[0] < '0' || s[0] > '9') {
		return false;
	}
	errno = 0;
	char *end = NULL;
	const unsigned long long v = strtoull(s, &end, 10);
	if (errno != 0 || end == s || *end != '\0' || v > max) {
		return false;
	}
	*out = v;
	return true;
}

static bool parse_hex32(const char *s, size_t n, uint32_t *out)
{
	if (n == 0u || n > 8u) {
		return false;
	}
	uint32_t v = 0;
	for (size_t i = 0; i < n; i++) {
		const char c = s[i];
		uint32_t d;
		if (c >= '0' && c <= '9') {
			d = (uint32_t)(c - '0');
		} else if (c >= 'a' && c <= 'f') {
			d = (uint32_t)(c - 'a' + 10);
		} else if (c >= 'A' && c <= 'F') {
			d = (uint32_t)(c - 'A' + 10);
		} else {
			return false;
		}
		v = (v << 4) | d;
	}
	*out = v;
	return true;
}

/* ID:MASK or ID:MASK:e, hex. */
static bool parse_filter(const char *s, hal_can_filter_t *f)
{
	const char *c1 = strchr(s, ':');
	if (c1 == NULL) {
		return false;
	}
	const char *c2 = strchr(c1 + 1, ':');
	const size_t mlen = c2 != NULL ? (size_t)(c2 - c1 - 1) : strlen(c1 + 1);
	if (!parse_hex32(s, (size_t)(c1 - s), &f->id) || !parse_hex32(c1 + 1, mlen, &f->mask)) {
		return false;
	}
	f->eff = false;
	if (c2 != NULL) {
		if (strcmp(c2 + 1, "e") != 0 && strcmp(c2 + 1, "E") != 0) {
			return false;
		}
		f->eff = true;
	}
	const uint32_t max = f->eff ? 0x1FFFFFFFu : 0x7FFu;
	return f->id <= max && f->mask <= max;
}

static int open_chan(hal_can_chan_t *ch, const char *spec)
{
	char msg[256];
	const hal_can_config_t cfg = {.spec = spec, .client_name = "primo-can", .recv_own = false};
	const int rc = hal_can_open_msg(ch, &cfg, msg, sizeof(msg));
	if (rc != 0) {
		fprintf(stderr, "primo-can: cannot open %s: %s (%s)\n", spec[0] != 0 && strstr(msg, spec) == msg ? "the channel" : spec,
		        msg[0] != '\0' ? msg : "failed", primo_strerror(rc));
	}
	return rc;
}

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

/* SIGINT/SIGTERM end a dump in order (the hub gets BYE), within 0.2 s. */
static void catch_signals(void)
{
	struct sigaction sa;
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;
	(void)sigemptyset(&sa.sa_mask);
	(void)sigaction(SIGINT, &sa, NULL);
	(void)sigaction(SIGTERM, &sa, NULL);
}

static int64_t mono_ms(void)
{
	struct timespec ts;
	(void)clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static const char *iface_of(const char *spec, char *buf, size_t size)
{
	if (strncmp(spec, "socketcan:", 10) == 0) {
		return spec + 10;
	}
	if (strncmp(spec, "loopback:", 9) == 0) {
		(void)snprintf(buf, size, "loopback%s", spec + 9);
		return buf;
	}
	return "simbus";
}

static bool all_hex(const char *s, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		if (!isxdigit((unsigned char)s[i])) {
			return false;
		}
	}
	return true;
}

/* Why s is not a frame in cansend syntax (for the error message). */
static const char *frame_error(const char *s, char *buf, size_t size)
{
	const char *hash = strchr(s, '#');
	if (hash == NULL) {
		return "no '#' between identifier and data";
	}
	const size_t idn = (size_t)(hash - s);
	if (!all_hex(s, idn) || (idn != 3u && idn != 8u)) {
		return "the identifier must be 3 hex digits (standard) or 8 (extended)";
	}
	if (idn == 3u && strtoul(s, NULL, 16) > 0x7FFu) {
		return "a standard identifier is at most 7FF";
	}
	if (idn == 8u && strtoul(s, NULL, 16) > 0x1FFFFFFFu) {
		return "an extended identifier is at most 1FFFFFFF";
	}
	const bool fd = hash[1] == '#';
	const char *d = hash + (fd ? 3 : 1);
	if (fd && (hash[2] == '\0' || !all_hex(hash + 2, 1))) {
		return "CAN FD needs the flags nibble after '##' (0..F)";
	}
	if (!fd && (d[0] == 'R' || d[0] == 'r')) {
		return "a remote frame is ID#R or ID#R0..ID#R8";
	}
	size_t digits = 0;
	for (const char *p = d; *p != '\0'; p++) {
		if (*p == '.') {
			continue;
		}
		if (!isxdigit((unsigned char)*p)) {
			(void)snprintf(buf, size, "'%c' is not a hex digit", *p);
			return buf;
		}
		digits++;
	}
	if (digits % 2u != 0u) {
		return "an odd number of hex digits (two per byte)";
	}
	const size_t bytes = digits / 2u;
	if (!fd && bytes > 8u) {
		(void)snprintf(buf, size, "%zu data bytes in a classic frame (at most 8; CAN FD: ID##F...)",
		               bytes);
		return buf;
	}
	if (fd && bytes > 64u) {
		(void)snprintf(buf, size, "%zu data bytes (CAN FD carries at most 64)", bytes);
		return buf;
	}
	return "not cansend syntax";
}

static int cmd_send(const char *spec, uint64_t gap_us, char **frames, int n)
{
	hal_can_frame_t fr[1];
	for (int i = 0; i < n; i++) { /* check everything before sending anything */
		if (hal_can_text_parse_frame(frames[i], &fr[0]) != 0) {
			char why[96];
			return usage("invalid frame \"%s\": %s (cansend syntax, e.g. 123#1122)", frames[i],
			             frame_error(frames[i], why, sizeof(why)));
		}
	}
	hal_can_chan_t ch;
	if (open_chan(&ch, spec) != 0) {
		return 1;
	}
	int status = 0;
	for (int i = 0; i < n; i++) {
		(void)hal_can_text_parse_frame(frames[i], &fr[0]);
		if (i > 0 && gap_us > 0u) {
			const struct timespec gap = {.tv_sec = (time_t)(gap_us / 1000000u),
			                             .tv_nsec = (long)(gap_us % 1000000u) * 1000L};
			(void)nanosleep(&gap, NULL);
		}
		const int rc = hal_can_send(&ch, &fr[0], SEND_TIMEOUT_US);
		if (rc != 0) {
			fprintf(stderr, "primo-can: sending %s failed: %s%s%s\n", frames[i], primo_strerror(rc),
			        rc == PRIMO_ECLOSED ? ": " : "", rc == PRIMO_ECLOSED ? hal_can_closed_why(&ch) : "");
			status = 1;
			break;
		}
	}
	if (status == 0) {
		/* every frame accepted must be on the bus before we say so */
		const int rc = hal_can_flush(&ch, FLUSH_TIMEOUT_US);
		if (rc == PRIMO_EIO) {
			fprintf(stderr, "primo-can: not every frame was transmitted (bus-off)\n");
			status = 1;
		} else if (rc != 0 && rc != PRIMO_ENOTSUP) {
			fprintf(stderr, "primo-can: the frames were not confirmed on the bus: %s%s%s\n",
			        primo_strerror(rc), rc == PRIMO_ECLOSED ? ": " : "",
			        rc == PRIMO_ECLOSED ? hal_can_closed_why(&ch) : "");
			status = 1;
		}
	}
	hal_can_close(&ch);
	return status;
}

static int cmd_dump(const char *spec, uint64_t count, int64_t timeout_ms,
                    const hal_can_filter_t *flt, size_t nflt)
{
	hal_can_chan_t ch;
	if (open_chan(&ch, spec) != 0) {
		return 1;
	}
	if (nflt > 0u) {
		const int rc = hal_can_set_filters(&ch, flt, nflt);
		if (rc != 0) {
			fprintf(stderr, "primo-can: setting filters failed: %s\n", primo_strerror(rc));
			hal_can_close(&ch);
			return 1;
		}
	}
	char ifbuf[24];
	const char *iface = iface_of(spec, ifbuf, sizeof(ifbuf));
	const int64_t deadline = timeout_ms >= 0 ? mono_ms() + timeout_ms : -1;
	uint64_t got = 0;
	int status = 0;
	const uint64_t epoch = hal_can_epoch_ns(&ch);
	catch_signals();
	while ((count == 0u || got < count) && !stop_requested) {
		int32_t wait_us = 200000;
		if (deadline >= 0) {
			const int64_t left = deadline - mono_ms();
			if (left <= 0) {
				if (count > 0u) {
					fprintf(stderr, "primo-can: timeout: %" PRIu64 " of %" PRIu64 " frames\n", got,
					        count);
					status = 1;
				}
				break;
			}
			wait_us = left > 200 ? 200000 : (int32_t)(left * 1000);
		}
		hal_can_frame_t f;
		const int rc = hal_can_recv(&ch, &f, wait_us);
		if (rc == PRIMO_ETIMEDOUT || rc == PRIMO_EAGAIN) {
			continue;
		}
		if (rc != 0) {
			fprintf(stderr, "primo-can: receive failed: %s%s%s\n", primo_strerror(rc),
			        rc == PRIMO_ECLOSED ? ": " : "", rc == PRIMO_ECLOSED ? hal_can_closed_why(&ch) : "");
			status = 1;
			break;
		}
		f.ts_ns += epoch; /* a real date (simbus: the hub's epoch + bus time) */
		char line[HAL_CAN_TEXT_MAX + 64];
		if (hal_can_text_format_log(line, sizeof(line), &f, iface) < 0) {
			fprintf(stderr, "primo-can: cannot format a received frame (id 0x%" PRIX32 ")\n", f.id);
			continue;
		}
		printf("%s\n", line);
		fflush(stdout);
		got++;
	}
	hal_can_close(&ch);
	return status;
}

static const char *state_name(enum hal_can_state s)
{
	switch (s) {
	case HAL_CAN_STATE_ERROR_ACTIVE:
		return "error-active";
	case HAL_CAN_STATE_ERROR_WARNING:
		return "error-warning";
	case HAL_CAN_STATE_ERROR_PASSIVE:
		return "error-passive";
	case HAL_CAN_STATE_BUS_OFF:
		return "bus-off";
	case HAL_CAN_STATE_STOPPED:
	default:
		return "stopped";
	}
}

static int cmd_status(const char *spec, int64_t wait_ms)
{
	hal_can_chan_t ch;
	if (open_chan(&ch, spec) != 0) {
		return 1;
	}
	/* Take in what is queued or comes within wait_ms (state messages, error
	 * frames); the frames themselves are discarded. */
	const int64_t deadline = mono_ms() + wait_ms;
	hal_can_frame_t f;
	for (int i = 0; i < 1000000; i++) {
		const int64_t left = deadline - mono_ms();
		const int rc = hal_can_recv(&ch, &f, left > 0 ? (int32_t)(left * 1000) : 0);
		if (rc != 0) {
			break; /* PRIMO_EAGAIN / PRIMO_ETIMEDOUT: the time is up */
		}
	}
	hal_can_status_t st;
	const int rc = hal_can_get_status(&ch, &st);
	const char *backend = ch.ops->name;
	hal_can_close(&ch);
	if (rc != 0) {
		fprintf(stderr, "primo-can: status failed: %s\n", primo_strerror(rc));
		return 1;
	}
	printf("backend=%s state=%s tec=%u rec=%u error_frames=%" PRIu32 " rx_dropped=%" PRIu32 "\n",
	       backend, state_name(st.state), (unsigned)st.tx_err, (unsigned)st.rx_err, st.error_frames,
	       st.rx_dropped);
	return 0;
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		return usage("missing command (send, dump or status)");
	}
	const char *cmd = argv[1];
	if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "help") == 0) {
		fputs(usage_text, stdout);
		return 0;
	}
	const bool is_send = strcmp(cmd, "send") == 0, is_dump = strcmp(cmd, "dump") == 0,
	           is_status = strcmp(cmd, "status") == 0;
	if (!is_send && !is_dump && !is_status) {
		return usage("unknown command \"%s\" (expected send, dump or status)", cmd);
	}
	const char *spec = NULL;
	uint64_t gap_us = 0, count = 0, tmo = 0, wait = 0;
	int64_t timeout_ms = -1;
	hal_can_filter_t flt[HAL_CAN_MAX_FILTERS];
	size_t nflt = 0;
	int first_frame = argc;
	for (int i = 2; i < argc; i++) {
		const char *a = argv[i];
		const char *v = i + 1 < argc ? argv[i + 1] : NULL;
		if (strcmp(a, "--") == 0) {
			first_frame = i + 1;
			break;
		}
		if (a[0] != '-' || a[1] == '\0') {
			first_frame = i;
			break;
		}
		if (strcmp(a, "--can") != 0 && strcmp(a, "--gap-us") != 0 && strcmp(a, "--count") != 0 &&
		    strcmp(a, "--timeout-ms") != 0 && strcmp(a, "--filter") != 0 &&
		    strcmp(a, "--wait-ms") != 0) {
			return usage("unknown option \"%s\"", a);
		}
		if (v == NULL) {
			return usage("option %s needs a value", a);
		}
		i++;
		if (strcmp(a, "--can") == 0) {
			spec = v;
		} else if (strcmp(a, "--gap-us") == 0 && is_send) {
			if (!parse_u64(v, 60000000u, &gap_us)) {
				return usage("--gap-us: \"%s\" is not a number of microseconds (0..60000000)", v);
			}
		} else if (strcmp(a, "--count") == 0 && is_dump) {
			if (!parse_u64(v, UINT32_MAX, &count) || count == 0u) {
				return usage("--count: \"%s\" is not a positive number", v);
			}
		} else if (strcmp(a, "--timeout-ms") == 0 && is_dump) {
			if (!parse_u64(v, 86400000u, &tmo)) {
				return usage("--timeout-ms: \"%s\" is not a number of milliseconds", v);
			}
			timeout_ms = (int64_t)tmo;
		} else if (strcmp(a, "--wait-ms") == 0 && is_status) {
			if (!parse_u64(v, 3600000u, &wait)) {
				return usage("--wait-ms: \"%s\" is not a number of milliseconds", v);
			}
		} else if (strcmp(a, "--filter") == 0 && is_dump) {
			if (nflt >= HAL_CAN_MAX_FILTERS) {
				return usage("too many --filter options (at most %u)", HAL_CAN_MAX_FILTERS);
			}
			if (!parse_filter(v, &flt[nflt])) {
				return usage("--filter: \"%s\" is not ID:MASK or ID:MASK:e (hex)", v);
			}
			nflt++;
		} else {
			return usage("option %s does not apply to this command", a);
		}
	}
	if (spec == NULL) {
		return usage("missing --can SPEC");
	}
	char msg[256];
	if (hal_can_spec_check(spec, msg, sizeof(msg)) != 0) {
		return usage("--can: %s", msg);
	}
	const int nrest = argc - first_frame;
	if (is_send) {
		if (nrest <= 0) {
			return usage("send: no FRAME given");
		}
		return cmd_send(spec, gap_us, argv + first_frame, nrest);
	}
	if (nrest > 0) {
		return usage("unexpected argument \"%s\"", argv[first_frame]);
	}
	return is_dump ? cmd_dump(spec, count, timeout_ms, flt, nflt) : cmd_status(spec, (int64_t)wait);
}
