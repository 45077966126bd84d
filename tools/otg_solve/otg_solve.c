/*
 * otg-solve — command-line front end of the OTG library (firmware/otg).
 *
 *   otg-solve [--sample DT] [--repeat N] < problems.jsonl > results.jsonl
 *
 * One JSON object per input line, one JSON line per problem on stdout, in
 * order (blank lines are skipped without output). See usage_text below and
 * README for the keys. Exit status: 0 when every line was answered (error
 * lines included), 1 on an output failure, 2 on bad options.
 */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "json.h"
#include "problem.h"
#include "otg/otg.h"
#include "primo/err.h"

#define MAX_LINE_BYTES (1u << 20)   /* longer lines get an error line */
#define MAX_TOKENS 65536            /* JSON values per line */
#define MAX_SAMPLES 100000u         /* --sample: per problem */
#define MAX_REPEAT 1000000ul

static const char usage_text[] =
	"usage: otg-solve [--sample DT] [--repeat N] [--help]\n"
	"Reads one JSON object per line on stdin, writes one JSON line per problem.\n"
	"Input keys (arrays of one number per DOF, 1..8 DOFs, all of equal length):\n"
	"  p0 pt vmax amax jmax       required (pt not with \"interface\":\"velocity\")\n"
	"  v0 a0 vt at                default zeros\n"
	"  vmin amin                  optional asymmetric limits (< 0)\n"
	"  selected                   optional array of booleans (default all true)\n"
	"  sync                       \"time\" (default) | \"phase\" | \"time_if_necessary\" | \"none\"\n"
	"  interface                  \"position\" (default) | \"velocity\"\n"
	"  min_duration               number of seconds (default 0)\n"
	"  unknown keys are ignored; null means \"default\" for the optional keys.\n"
	"Output: {\"result\":\"ok\",\"duration\":T,\"dof_durations\":[...],\"dof_ends\":[...],\n"
	"         \"sync_used\":\"time\",\"flags\":[...]}  or\n"
	"        {\"result\":\"error\",\"code\":N,\"error\":\"line L: ...\"}\n"
	"  --sample DT   adds \"t\":[t0,t1,...] (0, DT, 2 DT, ... and the duration) and\n"
	"                \"p\",\"v\",\"a\",\"j\": one array of ndof values per sample\n"
	"                (at most 100000 samples per problem, else an error line, code -2)\n"
	"  --repeat N    adds \"calc_us\": the median time of N calculations (microseconds)\n"
	"Lines longer than 1048576 bytes are answered with an error line; blank lines\n"
	"are skipped. Exit status 0 when every line was answered, 1 on an output\n"
	"failure, 2 on bad options.\n";

typedef struct opts {
	double sample_dt;   /* 0: no sampling */
	unsigned long repeat; /* 0: no timing */
} opts_t;

/* Prints why (if any) and the usage to stderr; returns exit status 2. */
static int usage(const char *why)
{
	if (why != NULL) {
		fprintf(stderr, "otg-solve: %s\n", why);
	}
	fputs(usage_text, stderr);
	return 2;
}

/* ---- output ---- */

typedef struct out {
	FILE *f;
	bool nonfinite;
} out_t;

static void put_num(out_t *o, double x)
{
	if (!isfinite(x)) {
		o->nonfinite = true;
		fputs("null", o->f);
		return;
	}
	fprintf(o->f, "%.17g", x);
}

static void put_array(out_t *o, const double *x, int n)
{
	fputc('[', o->f);
	for (int i = 0; i < n; i++) {
		if (i > 0) {
			fputc(',', o->f);
		}
		put_num(o, x[i]);
	}
	fputc(']', o->f);
}

static const char *sync_name(enum otg_sync s)
{
	switch (s) {
	case OTG_SYNC_TIME: return "time";
	case OTG_SYNC_PHASE: return "phase";
	case OTG_SYNC_TIME_IF_NECESSARY: return "time_if_necessary";
	case OTG_SYNC_NONE: return "none";
	default: return "?";
	}
}

static void print_error(FILE *f, unsigned long lineno, int code, const char *msg)
{
	char buf[400];
	snprintf(buf, sizeof buf, "line %lu: %s", lineno, msg);
	fprintf(f, "{\"result\":\"error\",\"code\":%d,\"error\":", code);
	json_fput_string(buf, f);
	fputs("}\n", f);
}

static double now_us(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

static int cmp_double(const void *a, const void *b)
{
	const double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* Median time of n calculations, in microseconds. */
static double time_calc(const otg_input_t *in, otg_traj_t *tr, unsigned long n, double *scratch)
{
	for (unsigned long i = 0; i < n; i++) {
		const double t0 = now_us();
		(void)otg_calculate(in, tr);
		scratch[i] = now_us() - t0;
	}
	qsort(scratch, n, sizeof scratch[0], cmp_double);
	return n % 2u == 1u ? scratch[n / 2u] : 0.5 * (scratch[n / 2u - 1u] + scratch[n / 2u]);
}

static void print_ok(out_t *o, const otg_input_t *in, const otg_traj_t *tr, int rc, const opts_t *op,
	double calc_us)
{
	FILE *f = o->f;
	const int n = in->ndof;
	fputs("{\"result\":\"ok\",\"duration\":", f);
	put_num(o, tr->duration_s);
	fputs(",\"dof_durations\":", f);
	put_array(o, tr->dof_min_duration_s, n);
	double ends[OTG_MAX_DOF];
	for (int i = 0; i < n; i++) {
		ends[i] = tr->dof[i].end_s;
	}
	fputs(",\"dof_ends\":", f);
	put_array(o, ends, n);
	fputs(",\"sync_used\":", f);
	json_fput_string(sync_name(tr->sync_used), f);
	fputs(",\"flags\":[", f);
	const char *sep = "";
	if (tr->flags & OTG_FLAG_BRAKING) {
		fprintf(f, "%s\"braking\"", sep);
		sep = ",";
	}
	if (tr->flags & OTG_FLAG_PHASE_FALLBACK) {
		fprintf(f, "%s\"phase_fallback\"", sep);
		sep = ",";
	}
	if (tr->flags & OTG_FLAG_FALLBACK) {
		fprintf(f, "%s\"fallback\"", sep);
	}
	fputc(']', f);
	if (rc != 0) {
		fprintf(f, ",\"code\":%d,\"warning\":", rc);
		json_fput_string(primo_strerror(rc), f);
	}
	if (op->repeat > 0u) {
		fputs(",\"calc_us\":", f);
		put_num(o, calc_us);
	}
	if (op->sample_dt > 0.0) {
		const double T = tr->duration_s;
		unsigned long ns = (unsigned long)floor(T / op->sample_dt) + 1u;
		const bool add_end = (double)(ns - 1u) * op->sample_dt < T;
		const unsigned long total = ns + (add_end ? 1u : 0u);
		double *ts = malloc(total * sizeof *ts);
		otg_state_t *st = malloc(total * sizeof *st);
		if (ts == NULL || st == NULL) {
			o->nonfinite = true; /* reported as an error by the caller */
			free(ts);
			free(st);
			return;
		}
		for (unsigned long k = 0; k < ns; k++) {
			ts[k] = (double)k * op->sample_dt;
		}
		if (add_end) {
			ts[ns] = T;
		}
		for (unsigned long k = 0; k < total; k++) {
			otg_traj_at(tr, ts[k], &st[k]);
		}
		fputs(",\"t\":[", f);
		for (unsigned long k = 0; k < total; k++) {
			if (k > 0u) {
				fputc(',', f);
			}
			put_num(o, ts[k]);
		}
		fputc(']', f);
		static const char *const names[] = { "p", "v", "a", "j" };
		for (int q = 0; q < 4; q++) {
			fprintf(f, ",\"%s\":[", names[q]);
			for (unsigned long k = 0; k < total; k++) {
				const double *x = q == 0 ? st[k].p : q == 1 ? st[k].v : q == 2 ? st[k].a : st[k].j;
				if (k > 0u) {
					fputc(',', f);
				}
				put_array(o, x, n);
			}
			fputc(']', f);
		}
		free(ts);
		free(st);
	}
	fputs("}\n", f);
}

/* Answers line number lineno (text[0..len)) on stdout. */
static void solve_line(unsigned long lineno, const char *text, size_t len, const opts_t *op, json_tok_t *tok,
	otg_traj_t *tr, double *scratch)
{
	otg_input_t in;
	char msg[300];
	const int prc = otg_problem_parse(text, len, tok, MAX_TOKENS, &in, msg, sizeof msg);
	if (prc != 0) {
		print_error(stdout, lineno, prc, msg);
		return;
	}
	int dof = -1;
	int rc = otg_input_check(&in, &dof);
	bool checked = rc == 0;
	if (rc == 0) {
		rc = otg_calculate(&in, tr);
	}
	if (rc != 0 && !(rc == PRIMO_EINTERNAL && (tr->flags & OTG_FLAG_FALLBACK))) {
		char m[200];
		if (rc == PRIMO_EINFEASIBLE && checked) {
			snprintf(m, sizeof m, "%s: the motion takes longer than %g s", primo_strerror(rc),
				 OTG_MAX_DURATION_S);
		} else if (rc == PRIMO_ERANGE && dof >= 0) {
			snprintf(m, sizeof m, "dof %d: %s: its limits and state span more than 2^%d in its own units "
				 "(jerk limit 1, the time of its motion 1)", dof, primo_strerror(rc), OTG_RANGE_EXP);
		} else if (rc == PRIMO_ERANGE) {
			snprintf(m, sizeof m, "%s: min_duration is more than 2^%d times the motion's own time",
				 primo_strerror(rc), OTG_RANGE_EXP);
		} else if (dof >= 0) {
			snprintf(m, sizeof m, "dof %d: %s", dof, primo_strerror(rc));
		} else {
			snprintf(m, sizeof m, "%s", primo_strerror(rc));
		}
		print_error(stdout, lineno, rc, m);
		return;
	}
	if (op->sample_dt > 0.0 && tr->duration_s / op->sample_dt > (double)MAX_SAMPLES) {
		char m[200];
		snprintf(m, sizeof m, "--sample: more than %u samples (duration %.17g s)", MAX_SAMPLES,
			tr->duration_s);
		print_error(stdout, lineno, PRIMO_ERANGE, m);
		return;
	}
	double calc_us = 0.0;
	if (op->repeat > 0u) {
		otg_traj_t tmp;
		calc_us = time_calc(&in, &tmp, op->repeat, scratch);
	}
	char *mem = NULL;
	size_t memlen = 0;
	FILE *mf = open_memstream(&mem, &memlen);
	if (mf == NULL) {
		print_error(stdout, lineno, PRIMO_ENOSPC, "out of memory");
		return;
	}
	out_t o = { mf, false };
	print_ok(&o, &in, tr, rc, op, calc_us);
	fclose(mf);
	if (o.nonfinite) {
		print_error(stdout, lineno, PRIMO_EINTERNAL, "non-finite number in the result");
	} else {
		fwrite(mem, 1, memlen, stdout);
	}
	free(mem);
}

/*
 * Reads one line (without the newline) into buf[0..cap). Returns false at
 * the end of input. A longer line is consumed up to its newline and flagged.
 */
static bool read_line(FILE *f, char *buf, size_t cap, size_t *len, bool *too_long)
{
	size_t n = 0;
	bool got = false;
	*too_long = false;
	for (;;) {
		const int ch = getc_unlocked(f);
		if (ch == EOF) {
			break;
		}
		got = true;
		if (ch == '\n') {
			break;
		}
		if (n < cap) {
			buf[n++] = (char)ch;
		} else {
			*too_long = true;
		}
	}
	*len = n;
	return got;
}

static bool parse_double_arg(const char *s, double *out)
{
	char *end = NULL;
	errno = 0;
	const double v = strtod(s, &end);
	if (errno != 0 || end == s || *end != '\0' || !isfinite(v)) {
		return false;
	}
	*out = v;
	return true;
}

int main(int argc, char **argv)
{
	opts_t op = { 0.0, 0u };
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
			fputs(usage_text, stdout);
			return 0;
		}
		if (strcmp(a, "--sample") == 0 || strcmp(a, "--repeat") == 0) {
			if (i + 1 >= argc) {
				fprintf(stderr, "otg-solve: %s needs a value\n", a);
				return usage(NULL);
			}
			const char *val = argv[++i];
			if (strcmp(a, "--sample") == 0) {
				if (!parse_double_arg(val, &op.sample_dt) || !(op.sample_dt > 0.0)) {
					fprintf(stderr, "otg-solve: --sample %s: expected a time step > 0\n", val);
					return usage(NULL);
				}
			} else {
				char *end = NULL;
				errno = 0;
				const unsigned long r = strtoul(val, &end, 10);
				if (val[0] < '0' || val[0] > '9' || errno != 0 || *end != '\0' || r < 1u ||
				    r > MAX_REPEAT) {
					fprintf(stderr, "otg-solve: --repeat %s: expected 1 to %lu\n", val, MAX_REPEAT);
					return usage(NULL);
				}
				op.repeat = r;
			}
			continue;
		}
		fprintf(stderr, "otg-solve: unknown argument \"%s\"\n", a);
		return usage(NULL);
	}
	char *buf = malloc(MAX_LINE_BYTES + 1u);
	json_tok_t *tok = malloc(MAX_TOKENS * sizeof *tok);
	otg_traj_t *tr = malloc(sizeof *tr);
	double *scratch = op.repeat > 0u ? malloc(op.repeat * sizeof(double)) : NULL;
	if (buf == NULL || tok == NULL || tr == NULL || (op.repeat > 0u && scratch == NULL)) {
		fputs("otg-solve: out of memory\n", stderr);
		return 1;
	}
	unsigned long lineno = 0;
	size_t len = 0;
	bool too_long = false;
	while (read_line(stdin, buf, MAX_LINE_BYTES, &len, &too_long)) {
		lineno++;
		buf[len] = '\0';
		if (too_long) {
			char m[120];
			snprintf(m, sizeof m, "line longer than the maximum of %u bytes", MAX_LINE_BYTES);
			print_error(stdout, lineno, PRIMO_EINVAL, m);
		} else {
			size_t k = 0;
			while (k < len && (buf[k] == ' ' || buf[k] == '\t' || buf[k] == '\r')) {
				k++;
			}
			if (k == len) {
				continue; /* blank line: no output */
			}
			solve_line(lineno, buf, len, &op, tok, tr, scratch);
		}
		if (fflush(stdout) != 0) {
			fprintf(stderr, "otg-solve: write error: %s\n", strerror(errno));
			return 1;
		}
	}
	free(buf);
	free(tok);
	free(tr);
	free(scratch);
	if (ferror(stdout) || fclose(stdout) != 0) {
		return 1;
	}
	return 0;
}
