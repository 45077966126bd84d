/*
 * primo-bus — the userspace CAN bus hub of primo. See usage() and
 * fieldbus_sim/include/simbus/proto.h for the wire protocol.
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hub.h"

static hub_t g_hub; /* large (per-client queues): static storage */

static void usage(FILE *out)
{
	fputs(
	    "usage: primo-bus --socket PATH [options]\n"
	    "A userspace CAN bus: local clients join over a Unix SOCK_SEQPACKET socket\n"
	    "(mode 0600, nothing on the network) and share one emulated CAN segment.\n"
	    "\n"
	    "  --socket PATH          socket to create (a stale socket is replaced)\n"
	    "  --bitrate N            nominal bit rate in bit/s (default 1000000)\n"
	    "  --dbitrate N           CAN FD data bit rate with BRS (default 5000000)\n"
	    "  --clock virtual|realtime\n"
	    "                         virtual (default): bus time advances by the exact\n"
	    "                         frame durations and by clients' ADVANCE messages;\n"
	    "                         realtime: bus time is CLOCK_MONOTONIC since start and\n"
	    "                         frames are delivered when their last bit is done\n"
	    "  --seed N               seed of the fault decisions (default 1)\n"
	    "  --drop P               probability 0..1 that a frame is lost for all receivers\n"
	    "  --delay-us N[:J]       deliver frames N us (+ uniform 0..J us) late\n"
	    "  --corrupt P            probability 0..1 that a frame is destroyed: every client\n"
	    "                         gets an error frame (PROT|BUSERROR), the bus time up\n"
	    "                         to the error and the error frame is consumed, and the\n"
	    "                         frame is retransmitted automatically as real CAN does\n"
	    "                         (TEC +8 per error: error passive, then bus-off)\n"
	    "  --babble ID:PERIOD_US[:START_US]\n"
	    "                         a babbling node (in the hub) sends id ID (hex, 8 bytes)\n"
	    "                         every PERIOD_US from START_US of bus time\n"
	    "  --bus-off NAME[@T_MS]  the client named NAME goes bus-off at bus time T ms\n"
	    "                         (default 0): STATE BUS_OFF, its frames are discarded\n"
	    "  --log FILE             candump -L log of every frame (interface \"simbus\"),\n"
	    "                         line-buffered; timestamps: epoch + bus time\n"
	    "  --epoch S              wall-clock time of bus time 0, seconds since 1970\n"
	    "                         (default: the hub's start; 0 for logs in bus time)\n"
	    "  --stall-timeout S      virtual clock: the bus waits for a client whose\n"
	    "                         receive queue is full; one that reads nothing for S\n"
	    "                         seconds (wall clock) is dropped (default 10; 0: never)\n"
	    "  --stats                print the load report at exit (always on SIGUSR1)\n"
	    "  --stats-interval S     print the bus load every S seconds of bus time\n"
	    "  --bridge socketcan:IF  forward frames both ways to a SocketCAN interface\n"
	    "  --quiet                no per-event lines on stderr\n"
	    "  --help                 this text\n"
	    "Exit status: 0 on SIGINT/SIGTERM, 1 when the hub cannot start, 2 for bad usage.\n",
	    out);
}

static int bad(const char *opt, const char *arg, const char *what)
{
	fprintf(stderr, "primo-bus: %s: %s, got '%s'\nTry 'primo-bus --help'.\n", opt, what, arg);
	return 2;
}

static bool parse_u64(const char *s, int base, uint64_t *v)
{
	if (s == NULL || *s == '\0' || *s == '-' || *s == '+') {
		return false;
	}
	char *end = NULL;
	errno = 0;
	const unsigned long long x = strtoull(s, &end, base);
	if (errno != 0 || end == s || *end != '\0') {
		return false;
	}
	*v = x;
	return true;
}

static bool parse_prob(const char *s, double *p)
{
	char *end = NULL;
	errno = 0;
	const double x = strtod(s, &end);
	if (errno != 0 || end == s || *end != '\0' || !isfinite(x) || x < 0.0 || x > 1.0) {
		return false;
	}
	*p = x;
	return true;
}

/* "A:B[:C]" into up to 3 parts (modifies s). Returns the count. */
static int split(char *s, char sep, char **part, int max)
{
	int n = 0;
	part[n++] = s;
	for (char *p = s; *p != '\0' && n < max + 1; p++) {
		if (*p == sep) {
			*p = '\0';
			if (n == max) {
				return max + 1;
			}
			part[n++] = p + 1;
		}
	}
	return n;
}

static int parse_args(int argc, char **argv, hub_cfg_t *cfg)
{
	enum {
		O_SOCKET = 256, O_BITRATE, O_DBITRATE, O_CLOCK, O_SEED, O_DROP, O_DELAY, O_CORRUPT,
		O_BABBLE, O_BUSOFF, O_LOG, O_STATS, O_INTERVAL, O_BRIDGE, O_QUIET, O_HELP, O_EPOCH,
		O_STALL
	};
	static const struct option opts[] = {
	    {"socket", required_argument, NULL, O_SOCKET},
	    {"bitrate", required_argument, NULL, O_BITRATE},
	    {"dbitrate", required_argument, NULL, O_DBITRATE},
	    {"clock", required_argument, NULL, O_CLOCK},
	    {"seed", required_argument, NULL, O_SEED},
	    {"drop", required_argument, NULL, O_DROP},
	    {"delay-us", required_argument, NULL, O_DELAY},
	    {"corrupt", required_argument, NULL, O_CORRUPT},
	    {"babble", required_argument, NULL, O_BABBLE},
	    {"bus-off", required_argument, NULL, O_BUSOFF},
	    {"log", required_argument, NULL, O_LOG},
	    {"stats", no_argument, NULL, O_STATS},
	    {"stats-interval", required_argument, NULL, O_INTERVAL},
	    {"bridge", required_argument, NULL, O_BRIDGE},
	    {"quiet", no_argument, NULL, O_QUIET},
	    {"help", no_argument, NULL, O_HELP},
	    {"epoch", required_argument, NULL, O_EPOCH},
	    {"stall-timeout", required_argument, NULL, O_STALL},
	    {NULL, 0, NULL, 0},
	};
	memset(cfg, 0, sizeof(*cfg));
	cfg->bitrate = 1000000u;
	cfg->dbitrate = 5000000u;
	cfg->seed = 1;
	cfg->stall_timeout_ns = 10u * 1000000000u;
	opterr = 0;
	for (int guard = 0; guard < 4 * argc + 4; guard++) {
		const int o = getopt_long(argc, argv, "", opts, NULL);
		if (o == -1) {
			break;
		}
		const char *a = optarg;
		const char *name = (optind > 0 && optind <= argc) ? argv[optind - 1] : "?";
		uint64_t v = 0;
		char tmp[256];
		char *part[4];
		switch (o) {
		case O_SOCKET:
			cfg->socket_path = a;
			break;
		case O_BITRATE:
		case O_DBITRATE:
			if (!parse_u64(a, 10, &v) || v < 1000u || v > 20000000u) {
				return bad(o == O_BITRATE ? "--bitrate" : "--dbitrate", a,
				           "expected bit/s between 1000 and 20000000");
			}
			if (o == O_BITRATE) {
				cfg->bitrate = (uint32_t)v;
			} else {
				cfg->dbitrate = (uint32_t)v;
			}
			break;
		case O_CLOCK:
			if (strcmp(a, "virtual") == 0) {
				cfg->clock = HUB_CLOCK_VIRTUAL;
			} else if (strcmp(a, "realtime") == 0) {
				cfg->clock = HUB_CLOCK_REALTIME;
			} else {
				return bad("--clock", a, "expected 'virtual' or 'realtime'");
			}
			break;
		case O_SEED:
			if (!parse_u64(a, 0, &cfg->seed)) {
				return bad("--seed", a, "expected an unsigned integer");
			}
			break;
		case O_DROP:
		case O_CORRUPT:
			if (!parse_prob(a, o == O_DROP ? &cfg->drop_p : &cfg->corrupt_p)) {
				return bad(o == O_DROP ? "--drop" : "--corrupt", a,
				           "expected a probability between 0 and 1");
			}
			break;
		case O_DELAY: {
			snprintf(tmp, sizeof(tmp), "%s", a);
			const int n = split(tmp, ':', part, 2);
			uint64_t d = 0, j = 0;
			if (n > 2 || !parse_u64(part[0], 10, &d) || (n == 2 && !parse_u64(part[1], 10, &j)) ||
			    d > 10000000u || j > 10000000u) {
				return bad("--delay-us", a, "expected N[:JITTER] in us (each <= 10000000)");
			}
			cfg->delay_ns = d * 1000u;
			cfg->delay_jitter_ns = j * 1000u;
			break;
		}
		case O_BABBLE: {
			snprintf(tmp, sizeof(tmp), "%s", a);
			const int n = split(tmp, ':', part, 3);
			uint64_t id = 0, per = 0, start = 0;
			if (n < 2 || n > 3 || !parse_u64(part[0], 16, &id) || id > 0x1FFFFFFFu ||
			    !parse_u64(part[1], 10, &per) || per == 0u || per > 3600000000u ||
			    (n == 3 && (!parse_u64(part[2], 10, &start) || start > 3600000000u))) {
				return bad("--babble", a,
				           "expected ID:PERIOD_US[:START_US] (hex id, period > 0)");
			}
			cfg->babble = true;
			cfg->babble_id = (uint32_t)id;
			cfg->babble_eff = id > 0x7FFu;
			cfg->babble_period_ns = per * 1000u;
			cfg->babble_start_ns = start * 1000u;
			break;
		}
		case O_BUSOFF: {
			snprintf(tmp, sizeof(tmp), "%s", a);
			const int n = split(tmp, '@', part, 2);
			uint64_t ms = 0;
			if (n > 2 || part[0][0] == '\0' || strlen(part[0]) > SIMBUS_MAX_NAME ||
			    (n == 2 && (!parse_u64(part[1], 10, &ms) || ms > 3600000000u))) {
				return bad("--bus-off", a, "expected NAME[@T_MS]");
			}
			cfg->bus_off = true;
			snprintf(cfg->bus_off_name, sizeof(cfg->bus_off_name), "%s", part[0]);
			cfg->bus_off_ns = ms * 1000000u;
			break;
		}
		case O_LOG:
			cfg->log_path = a;
			break;
		case O_STATS:
			cfg->stats_at_exit = true;
			break;
		case O_INTERVAL: {
			char *end = NULL;
			const double s = strtod(a, &end);
			if (end == a || *end != '\0' || !isfinite(s) || s < 0.001 || s > 3600.0) {
				return bad("--stats-interval", a, "expected seconds between 0.001 and 3600");
			}
			cfg->stats_interval_ns = (uint64_t)(s * 1e9);
			break;
		}
		case O_BRIDGE:
			if (strncmp(a, "socketcan:", 10) != 0 || a[10] == '\0') {
				return bad("--bridge", a, "expected socketcan:IFNAME");
			}
			cfg->bridge_spec = a;
			break;
		case O_QUIET:
			cfg->quiet = true;
			break;
		case O_EPOCH: {
			char *end = NULL;
			const double s = strtod(a, &end);
			if (end == a || *end != '\0' || !isfinite(s) || s < 0.0 || s > 4e9) {
				return bad("--epoch", a, "expected seconds since 1970 between 0 and 4e9");
			}
			cfg->epoch_set = true;
			cfg->epoch_ns = (uint64_t)llround(s * 1e6) * 1000u; /* us: what logs show */
			break;
		}
		case O_STALL: {
			char *end = NULL;
			const double s = strtod(a, &end);
			if (end == a || *end != '\0' || !isfinite(s) || s < 0.0 || s > 86400.0) {
				return bad("--stall-timeout", a, "expected seconds between 0 and 86400");
			}
			cfg->stall_timeout_ns = (uint64_t)(s * 1e9);
			break;
		}
		case O_HELP:
			usage(stdout);
			exit(0);
		default:
			fprintf(stderr, "primo-bus: %s: %s\nTry 'primo-bus --help'.\n", name,
			        optopt ? "missing argument" : "unknown option");
			return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "primo-bus: unexpected argument '%s'\nTry 'primo-bus --help'.\n",
		        argv[optind]);
		return 2;
	}
	if (cfg->socket_path == NULL || cfg->socket_path[0] == '\0') {
		fprintf(stderr, "primo-bus: --socket PATH is required\nTry 'primo-bus --help'.\n");
		return 2;
	}
	return 0;
}

static void on_stop(int sig)
{
	(void)sig;
	hub_request_stop(&g_hub);
}

static void on_usr1(int sig)
{
	(void)sig;
	hub_request_stats(&g_hub);
}

int main(int argc, char **argv)
{
	hub_cfg_t cfg;
	const int pr = parse_args(argc, argv, &cfg);
	if (pr != 0) {
		return pr;
	}
	/* The signals are blocked except inside the hub's ppoll(). */
	sigset_t block;
	sigemptyset(&block);
	sigaddset(&block, SIGINT);
	sigaddset(&block, SIGTERM);
	sigaddset(&block, SIGUSR1);
	sigprocmask(SIG_BLOCK, &block, NULL);
	struct sigaction sa;
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_stop;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	sa.sa_handler = on_usr1;
	sigaction(SIGUSR1, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
	if (hub_init(&g_hub, &cfg) != 0) {
		return 1;
	}
	if (!cfg.quiet) {
		fprintf(stderr, "primo-bus: listening on %s (%s clock, %" PRIu32 "/%" PRIu32 " bit/s)\n",
		        cfg.socket_path, cfg.clock == HUB_CLOCK_REALTIME ? "realtime" : "virtual",
		        cfg.bitrate, cfg.dbitrate);
	}
	hub_run(&g_hub);
	const uint64_t now = hub_now_ns(&g_hub);
	if (cfg.stats_at_exit) {
		hub_stats_print(&g_hub.stats, now, stderr);
	}
	hub_fini(&g_hub);
	return 0;
}
