/*
 * The MP file parser under fuzzing: one input is parsed; a net that loads
 * is checked for its invariants and run for 64 cycles with signals taken
 * from the input's bytes (NaN among them). A broken invariant aborts.
 *
 * Built two ways (tests/mp/... firmware/mp.mk):
 *  - with clang -fsanitize=fuzzer,address,undefined: the libFuzzer target
 *    (`make fuzz` when clang is installed);
 *  - with gcc -fsanitize=address,undefined and -DMP_FUZZ_DRIVER: a plain
 *    driver that replays the corpus and then runs seeded mutations of it
 *    (build/tests/test_mp_fuzz in `make test`; `make fuzz` without clang).
 *    Arguments: files or folders to replay (default: tests/mp/corpus and
 *    tests/mp/examples); MP_FUZZ_CASES (mutations, default 3000) and
 *    MP_FUZZ_SEED. A failing input is written to ./mp-fuzz-crash.mp.
 */
#include "mp/mp.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
const char *__asan_default_options(void);

/* no heap in the firmware: leak checks only cost time (and need ptrace) */
const char *__asan_default_options(void)
{
	return "detect_leaks=0:abort_on_error=1";
}

static mp_net_t net;
static mp_state_t st;
static mp_parse_err_t err;

#define CHECK(c)                                                                            \
	do {                                                                                \
		if (!(c)) {                                                                 \
			fprintf(stderr, "fuzz_mp: %s:%d: invariant broken: %s\n", __FILE__, \
				__LINE__, #c);                                              \
			abort();                                                            \
		}                                                                           \
	} while (0)

static double byte_signal(uint8_t b)
{
	if (b == 0xff)
		return (double)NAN;
	return ((double)b - 100.0) * 0.01;
}

static void check_loaded(const uint8_t *data, size_t size)
{
	CHECK(net.n_prims >= 1 && net.n_prims <= MP_MAX_PRIMS);
	CHECK(net.start >= 0 && net.start < net.n_prims);
	CHECK(net.n_nodes <= MP_MAX_NODES && net.n_filters <= MP_MAX_FILTERS);
	CHECK(net.n_trans <= MP_MAX_TRANS && net.n_sp <= MP_MAX_SETPOINTS && net.n_ring <= MP_AVG_POOL);
	for (uint16_t i = 0; i < net.n_trans; i++) {
		const mp_transition_t *t = &net.trans[i];
		CHECK(t->next == MP_NEXT_SUCCESS || t->next == MP_NEXT_ERROR ||
		      (t->next >= 0 && t->next < net.n_prims));
		CHECK(t->prog_len > 0 && t->prog + t->prog_len <= net.n_nodes);
	}
	for (uint16_t i = 0; i < net.n_prims; i++) {
		const mp_prim_t *m = &net.prim[i];
		CHECK(m->n_trans > 0 && m->trans + m->n_trans <= net.n_trans);
		for (int d = 0; d < MP_DOFS; d++) {
			const mp_dof_t *dof = &m->dof[d];
			CHECK(dof->n >= 1 && dof->n <= MP_MAX_LEVELS && dof->first + dof->n <= net.n_sp);
			const mp_setpoint_t *sp = &net.sp[dof->first + dof->n - 1];
			CHECK(sp->ctrl == MP_CTRL_POSE);
			for (uint8_t l = 0; l < dof->n; l++) {
				const mp_setpoint_t *s = &net.sp[dof->first + l];
				CHECK(isfinite(s->target) && s->v_max >= 0 && s->a_max >= 0 && s->j_max >= 0);
				CHECK(s->ctrl == MP_CTRL_POSE || s->ctrl == MP_CTRL_VELOCITY || s->gain > 0);
			}
		}
	}
	mp_state_init(&net, &st);
	mp_signals_t sig;
	memset(&sig, 0, sizeof sig);
	size_t k = 0;
	for (int c = 0; c < 64; c++) {
		for (int i = 0; i < 6; i++) {
			sig.ft[i] = size ? byte_signal(data[k++ % size]) * 100.0 : 0.0;
			sig.pose[i] = size ? byte_signal(data[k++ % size]) : 0.0;
			sig.q_rad[i] = size ? byte_signal(data[k++ % size]) : 0.0;
		}
		for (int i = 0; i < 3; i++)
			sig.vel[i] = size ? byte_signal(data[k++ % size]) : 0.0;
		sig.dist_m = size ? byte_signal(data[k++ % size]) : 0.0;
		sig.din = size ? data[k++ % size] : 0;
		sig.din_valid = size ? data[k++ % size] : 0;
		sig.reached = size ? (data[k++ % size] & 1) : 0;
		mp_fired_t f;
		int16_t before = st.active;
		int rc = mp_eval_step(&net, &st, &sig, 0.001, &f);
		if (before < 0) {
			CHECK(rc == PRIMO_ESTATE && f.trans == -1);
			break;
		}
		CHECK(rc == 0);
		CHECK(f.trans == -1 || (f.trans >= net.prim[before].trans &&
					f.trans < net.prim[before].trans + net.prim[before].n_trans));
		CHECK(f.trans == -1 ? st.active == before : st.active == f.next);
		CHECK(isfinite(st.t_s) && st.t_s >= 0);
		if (c == 32) {
			const double r[9] = { 0, 1, 0, -1, 0, 0, 0, 0, 1 };
			mp_filters_transform(&net, &st, r);
		}
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	int rc = mp_parse((const char *)data, size, &net, &err);
	if (rc == 0) {
		check_loaded(data, size);
		return 0;
	}
	CHECK(rc == PRIMO_EINVAL || rc == PRIMO_ERANGE || rc == PRIMO_ENOSPC);
	CHECK(net.n_prims == 0 && net.n_trans == 0 && net.n_nodes == 0 && net.n_filters == 0);
	CHECK(err.line >= 1 && err.msg[0] != '\0');
	CHECK(memchr(err.msg, '\0', sizeof err.msg) != NULL);
	/* the line exists in the input */
	size_t lines = 1;
	for (size_t i = 0; i < size; i++)
		lines += data[i] == '\n';
	CHECK(err.line <= lines);
	return 0;
}

#ifdef MP_FUZZ_DRIVER
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#define FUZZ_MAX_INPUT 16384
#define FUZZ_MAX_CORPUS 256

static uint8_t corpus[FUZZ_MAX_CORPUS][FUZZ_MAX_INPUT];
static size_t corpus_len[FUZZ_MAX_CORPUS];
static int n_corpus;
static uint8_t cur[FUZZ_MAX_INPUT];
static size_t cur_len;
static uint64_t rng;

static uint32_t rnd(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return (uint32_t)(rng >> 11);
}

static const uint8_t *volatile run_data;
static volatile size_t run_len;

/* an abort (a broken invariant, ASan, UBSan): keep the input that did it */
static void on_abort(int sig)
{
	static const char msg[] = "fuzz_mp: the failing input is in mp-fuzz-crash.mp\n";
	int fd = open("mp-fuzz-crash.mp", O_WRONLY | O_CREAT | O_TRUNC, 0644);
	if (fd >= 0 && run_data) {
		ssize_t w = write(fd, (const void *)run_data, run_len);
		(void)w;
		close(fd);
	}
	ssize_t w = write(2, msg, sizeof msg - 1);
	(void)w;
	signal(sig, SIG_DFL);
	raise(sig);
}

static void run_one(const uint8_t *d, size_t n)
{
	run_data = d;
	run_len = n;
	LLVMFuzzerTestOneInput(d, n);
}

static void add_file(const char *path)
{
	if (n_corpus >= FUZZ_MAX_CORPUS)
		return;
	FILE *f = fopen(path, "rb");
	if (!f) {
		fprintf(stderr, "fuzz_mp: cannot read %s\n", path);
		exit(2);
	}
	corpus_len[n_corpus] = fread(corpus[n_corpus], 1, FUZZ_MAX_INPUT, f);
	fclose(f);
	n_corpus++;
}

static void add_path(const char *path)
{
	DIR *d = opendir(path);
	if (!d) {
		add_file(path);
		return;
	}
	struct dirent *e;
	while ((e = readdir(d)) != NULL) {
		if (e->d_name[0] == '.')
			continue;
		char p[1024];
		snprintf(p, sizeof p, "%s/%s", path, e->d_name);
		add_file(p);
	}
	closedir(d);
}

static const char *const DICT[] = {
	"mp ", "start ", "when ", " -> ", "success", "error", "frame ", "rf=", "anc=", "ffc=", " at ",
	"HF", "WF", "BF", "EF", "none", "x ", "y ", "z ", "rx ", "q1 ", "q6 ", "pose ", "hold",
	"velocity ", "force ", "distance ", " else ", "v=", "a=", "j=", "gain=", "set ", "do1=1",
	"lowpass(", "avg(", "debounce(", "abs(", ", ", ")", "(", " and ", " or ", "not ", " > ",
	" <= ", " == ", " != ", "Fz", "F", "dist", "t", "reached", "din1", "vx", "-", "1e308",
	"0.001", "1000", "joint", "\n", "#", "\t", "1e-320", ".", "9999999999999999999999"
};

static void mutate(void)
{
	int src = (int)(rnd() % (uint32_t)n_corpus);
	memcpy(cur, corpus[src], corpus_len[src]);
	cur_len = corpus_len[src];
	int edits = 1 + (int)(rnd() % 3u);
	for (int e = 0; e < edits; e++) {
		size_t at = cur_len ? rnd() % cur_len : 0;
		switch (rnd() % 6u) {
		case 0: /* a byte */
			if (cur_len)
				cur[at] = (uint8_t)rnd();
			break;
		case 1: /* delete a span */
			if (cur_len) {
				size_t n = 1 + rnd() % 16u;
				if (at + n > cur_len)
					n = cur_len - at;
				memmove(cur + at, cur + at + n, cur_len - at - n);
				cur_len -= n;
			}
			break;
		case 2: { /* a word of the format */
			const char *w = DICT[rnd() % (sizeof DICT / sizeof DICT[0])];
			size_t n = strlen(w);
			if (cur_len + n <= FUZZ_MAX_INPUT) {
				memmove(cur + at + n, cur + at, cur_len - at);
				memcpy(cur + at, w, n);
				cur_len += n;
			}
			break;
		}
		case 3: { /* a span of another input */
			int o = (int)(rnd() % (uint32_t)n_corpus);
			if (!corpus_len[o])
				break;
			size_t from = rnd() % corpus_len[o], n = 1 + rnd() % 64u;
			if (from + n > corpus_len[o])
				n = corpus_len[o] - from;
			if (cur_len + n <= FUZZ_MAX_INPUT) {
				memmove(cur + at + n, cur + at, cur_len - at);
				memcpy(cur + at, corpus[o] + from, n);
				cur_len += n;
			}
			break;
		}
		case 4: /* cut */
			cur_len = at;
			break;
		default: /* a digit */
			if (cur_len)
				cur[at] = (uint8_t)('0' + rnd() % 10u);
			break;
		}
	}
}

int main(int argc, char **argv)
{
	signal(SIGABRT, on_abort);
	signal(SIGSEGV, on_abort);
	if (argc > 1) {
		for (int i = 1; i < argc; i++)
			add_path(argv[i]);
	} else {
		add_path(PRIMO_SOURCE_DIR "/tests/mp/corpus");
		add_path(PRIMO_SOURCE_DIR "/tests/mp/examples");
	}
	if (n_corpus == 0) {
		fprintf(stderr, "fuzz_mp: an empty corpus\n");
		return 2;
	}
	const char *s = getenv("MP_FUZZ_SEED");
	const char *c = getenv("MP_FUZZ_CASES");
	rng = s ? strtoull(s, NULL, 0) : 20261216u;
	if (!rng)
		rng = 1;
	long cases = c ? strtol(c, NULL, 0) : 3000;
	for (int i = 0; i < n_corpus; i++)
		run_one(corpus[i], corpus_len[i]);
	long loaded = 0;
	for (long i = 0; i < cases; i++) {
		mutate();
		run_one(cur, cur_len);
		loaded += net.n_prims > 0;
	}
	printf("fuzz_mp: %d corpus inputs replayed, %ld mutations (seed %llu), %ld of them loaded\n", n_corpus,
	       cases, (unsigned long long)(s ? strtoull(s, NULL, 0) : 20261216u), loaded);
	return 0;
}
#endif
