/*
 * soak_master — a minimal lockstep CiA 402 master for the cell soak
 * (tests/suites/37-soak.sh): NMT start, then per cycle RPDO1 (controlword +
 * target position) to each drive and a SYNC, and it waits for the cycle's
 * answers: TPDO1 of every drive and the distance sensor's TPDO1 (the last
 * node). The drives go SHUTDOWN -> SWITCH ON -> ENABLE OPERATION and hold the
 * position they report. At cycle --burst-at it sends --burst SYNCs back to
 * back (a misbehaving master) and then collects every answer.
 *
 * Checks: every drive answers every SYNC with its TPDO1, in order, none
 * missing; every drive reaches OPERATION ENABLED and stays there; no error
 * frame, no EMCY. Exit 0 when all hold, 1 otherwise (the reason on stderr).
 *
 * usage: soak_master --can SPEC --cycles N [--burst-at K --burst B]
 *                    [--kill-after N]  (print "cycle N" on stdout at N, then go on)
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hal/can.h"

#define DRIVES 6u
#define DIST_TPDO1 0x191u /* distance sensor node 17: the last TPDO of a cycle */
#define ANSWER_TIMEOUT_US 10000000

static uint32_t g_tpdo1[DRIVES]; /* TPDO1 count per drive */
static int32_t g_pos[DRIVES];
static uint16_t g_sw[DRIVES];
static uint32_t g_dist;
static uint32_t g_emcy;
static uint32_t g_err;

static int fail(const char *what, uint64_t cycle)
{
	fprintf(stderr, "soak_master: cycle %" PRIu64 ": %s\n", cycle, what);
	return 1;
}

static void take(const hal_can_frame_t *f)
{
	if (f->flags & HAL_CAN_FLAG_ERR) {
		g_err++;
		return;
	}
	if (f->id >= 0x181u && f->id < 0x181u + DRIVES && f->len == 6u) {
		const uint32_t j = f->id - 0x181u;
		g_tpdo1[j]++;
		g_sw[j] = (uint16_t)(f->data[0] | f->data[1] << 8);
		g_pos[j] = (int32_t)((uint32_t)f->data[2] | (uint32_t)f->data[3] << 8 |
		                     (uint32_t)f->data[4] << 16 | (uint32_t)f->data[5] << 24);
	} else if (f->id == DIST_TPDO1) {
		g_dist++;
	} else if (f->id > 0x80u && f->id <= 0xFFu) {
		g_emcy++;
	}
}

static int64_t mono_us(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Receives until the distance TPDO of SYNC number `want` came (at most
 * ANSWER_TIMEOUT_US of wall clock, whatever else arrives). */
static int collect(hal_can_chan_t *ch, uint32_t want)
{
	const int64_t end = mono_us() + ANSWER_TIMEOUT_US;
	while (g_dist < want) {
		if (mono_us() > end) {
			fprintf(stderr, "soak_master: no answer within %d s\n", ANSWER_TIMEOUT_US / 1000000);
			return PRIMO_ETIMEDOUT;
		}
		hal_can_frame_t f;
		const int rc = hal_can_recv(ch, &f, ANSWER_TIMEOUT_US);
		if (rc != 0) {
			fprintf(stderr, "soak_master: receive: %s %s\n", primo_strerror(rc), hal_can_closed_why(ch));
			return rc;
		}
		take(&f);
	}
	return 0;
}

static int send_or_fail(hal_can_chan_t *ch, const hal_can_frame_t *f)
{
	const int rc = hal_can_send(ch, f, ANSWER_TIMEOUT_US);
	if (rc != 0) {
		fprintf(stderr, "soak_master: send: %s\n", primo_strerror(rc));
	}
	return rc;
}

static int cycle(hal_can_chan_t *ch, uint64_t k, uint32_t nsync)
{
	const uint16_t cw = k < 3u ? 0x06u : k < 6u ? 0x07u : 0x0Fu;
	for (uint32_t j = 0; j < DRIVES; j++) {
		hal_can_frame_t f;
		memset(&f, 0, sizeof(f));
		f.id = 0x201u + j;
		f.len = 6;
		f.data[0] = (uint8_t)cw;
		f.data[1] = (uint8_t)(cw >> 8);
		for (uint32_t b = 0; b < 4u; b++) {
			f.data[2u + b] = (uint8_t)((uint32_t)g_pos[j] >> (8u * b));
		}
		if (send_or_fail(ch, &f) != 0) {
			return 1;
		}
	}
	hal_can_frame_t s;
	memset(&s, 0, sizeof(s));
	s.id = 0x080;
	for (uint32_t n = 0; n < nsync; n++) {
		if (send_or_fail(ch, &s) != 0) {
			return 1;
		}
	}
	return 0;
}

int main(int argc, char **argv)
{
	const char *spec = NULL;
	uint64_t cycles = 0, burst_at = 0, burst = 0, mark = 0;
	for (int i = 1; i + 1 < argc; i += 2) {
		const uint64_t v = strtoull(argv[i + 1], NULL, 10);
		if (strcmp(argv[i], "--can") == 0) {
			spec = argv[i + 1];
		} else if (strcmp(argv[i], "--cycles") == 0) {
			cycles = v;
		} else if (strcmp(argv[i], "--burst-at") == 0) {
			burst_at = v;
		} else if (strcmp(argv[i], "--burst") == 0) {
			burst = v;
		} else if (strcmp(argv[i], "--mark") == 0) {
			mark = v;
		} else {
			fprintf(stderr, "soak_master: unknown option %s\n", argv[i]);
			return 2;
		}
	}
	if (spec == NULL || cycles == 0u) {
		fprintf(stderr, "usage: soak_master --can SPEC --cycles N [--burst-at K --burst B] [--mark N]\n");
		return 2;
	}
	hal_can_chan_t ch;
	const hal_can_config_t cfg = {.spec = spec, .client_name = "soak-master", .recv_own = false};
	char msg[256] = "";
	if (hal_can_open_msg(&ch, &cfg, msg, sizeof(msg)) != 0) {
		fprintf(stderr, "soak_master: %s\n", msg);
		return 1;
	}
	/* the plant is there: the last node's boot-up or heartbeat */
	for (const int64_t end = mono_us() + 30000000; ;) {
		hal_can_frame_t f;
		const int r = hal_can_recv(&ch, &f, 1000000);
		if (r == 0 && f.id == 0x711u) {
			break;
		}
		if ((r != 0 && r != PRIMO_ETIMEDOUT) || mono_us() > end) {
			fprintf(stderr, "soak_master: no boot-up or heartbeat of node 17 (%s)\n", primo_strerror(r));
			hal_can_close(&ch);
			return 1;
		}
	}
	hal_can_frame_t nmt;
	memset(&nmt, 0, sizeof(nmt));
	nmt.len = 2;
	nmt.data[0] = 0x01; /* start all */
	int rc = send_or_fail(&ch, &nmt);
	uint32_t syncs = 0;
	uint64_t enabled_at = 0;
	for (uint64_t k = 0; rc == 0 && k < cycles; k++) {
		const uint32_t n = (burst > 0u && k == burst_at) ? (uint32_t)burst : 1u;
		rc = cycle(&ch, k, n);
		syncs += n;
		if (rc == 0) {
			rc = collect(&ch, syncs);
		}
		if (rc != 0) {
			rc = fail("no answer", k);
			break;
		}
		for (uint32_t j = 0; j < DRIVES; j++) {
			if (g_tpdo1[j] != syncs) {
				fprintf(stderr, "soak_master: drive %u: %u TPDO1 for %u SYNCs\n", j + 1u, g_tpdo1[j],
				        syncs);
				rc = fail("a TPDO1 is missing", k);
				break;
			}
			const bool op = (g_sw[j] & 0x6Fu) == 0x27u;
			if (enabled_at != 0u && !op) {
				rc = fail("a drive left OPERATION ENABLED", k);
				break;
			}
		}
		if (enabled_at == 0u && k > 6u) {
			bool all = true;
			for (uint32_t j = 0; j < DRIVES; j++) {
				all = all && (g_sw[j] & 0x6Fu) == 0x27u;
			}
			if (all) {
				enabled_at = k;
			} else if (k > 100u) {
				rc = fail("the drives did not reach OPERATION ENABLED", k);
			}
		}
		if (mark != 0u && k + 1u == mark) {
			printf("cycle %" PRIu64 "\n", k + 1u);
			fflush(stdout);
		}
	}
	if (rc == 0 && (g_err != 0u || g_emcy != 0u)) {
		fprintf(stderr, "soak_master: %u error frames, %u EMCY\n", g_err, g_emcy);
		rc = 1;
	}
	if (rc == 0) {
		printf("soak_master: %" PRIu64 " cycles, %u SYNCs (a burst of %" PRIu64 "), %u TPDO1 per drive, "
		       "enabled at cycle %" PRIu64 "\n",
		       cycles, syncs, burst, g_tpdo1[0], enabled_at);
	}
	hal_can_close(&ch);
	return rc;
}
