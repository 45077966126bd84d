/*
 * tests/target/otg_vec_host.c — the host's side of the OTG target vectors
 * (build/tests/target/otg_vectors):
 *
 *   otg_vectors gen [--seed S] --cases N IN.bin   inputs from the generator
 *        of build/tests/test_otg_random (its gen(seed, case), included from
 *        tests/otg/test_otg_random.c; default seed the same as there)
 *   otg_vectors run IN.bin OUT.bin                the host's results
 *   otg_vectors cmp [--tol R] IN.bin HOST.bin TARGET.bin  compares two
 *        result files of the inputs IN.bin
 *   otg_vectors ticks OUT.bin INSNS TICKS         instructions per call by
 *        DOF count from the target's timer counts, with the calibration
 *        INSNS instructions = TICKS ticks
 *
 * cmp: a case is identical when its records agree byte for byte (the ticks
 * field aside: every segment of every DOF, hashed bit for bit, the
 * durations and the sampled states). Otherwise it differs structurally
 * (return code, flags, sync mode, segment counts) or numerically; numeric
 * differences are relative: durations to themselves, a sampled p, v or a to
 * the DOF's magnitude of that quantity as the property test scales it
 * (mag_v = max(vmax, |vmin|, |v0|, |vt|), mag_a likewise, mag_p = max(|p0|,
 * |pt|) + mag_v T).
 * Exit status 0 when no case differs structurally and every numeric
 * difference is <= R (default 0: bit-identical), 1 otherwise, 2 on bad use.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the property test's generator, gen(seed, case_index, &case) */
int otg_random_test_main(void);
#define main otg_random_test_main
#include "test_otg_random.c"
#undef main

#include "otg_vec.h"

static int usage(void)
{
	fprintf(stderr, "usage: otg_vectors gen [--seed S] --cases N IN.bin\n"
			"       otg_vectors run IN.bin OUT.bin\n"
			"       otg_vectors cmp [--tol R] IN.bin HOST.bin TARGET.bin\n"
			"       otg_vectors ticks OUT.bin INSNS TICKS\n");
	return 2;
}

static int parse_ul(const char *s, unsigned long *v)
{
	char *end = NULL;
	*v = strtoul(s, &end, 0);
	return (end != s && *end == '\0') ? 0 : -1;
}

static int cmd_gen(int argc, char **argv)
{
	unsigned long seed = DEFAULT_SEED, cases = 0;
	const char *path = NULL;
	for (int i = 0; i < argc; i++) {
		if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
			if (parse_ul(argv[++i], &seed) != 0) {
				return usage();
			}
		} else if (strcmp(argv[i], "--cases") == 0 && i + 1 < argc) {
			if (parse_ul(argv[++i], &cases) != 0) {
				return usage();
			}
		} else if (path == NULL) {
			path = argv[i];
		} else {
			return usage();
		}
	}
	if (path == NULL || cases == 0) {
		return usage();
	}
	FILE *f = fopen(path, "wb");
	if (f == NULL) {
		perror(path);
		return 1;
	}
	static gen_case_t g;
	uint8_t rec[OTG_VEC_IN_SIZE];
	for (unsigned long k = 0; k < cases; k++) {
		gen(seed, k, &g);
		otg_vec_encode_input(&g.in, rec);
		if (fwrite(rec, 1, sizeof rec, f) != sizeof rec) {
			perror(path);
			return 1;
		}
	}
	if (fclose(f) != 0) {
		perror(path);
		return 1;
	}
	printf("otg_vectors: %lu cases of seed %lu\n", cases, seed);
	return 0;
}

static int cmd_run(const char *in_path, const char *out_path)
{
	FILE *fin = fopen(in_path, "rb"), *fout = fopen(out_path, "wb");
	if (fin == NULL || fout == NULL) {
		perror(fin == NULL ? in_path : out_path);
		return 1;
	}
	static otg_traj_t traj;
	uint8_t irec[OTG_VEC_IN_SIZE], orec[OTG_VEC_OUT_SIZE];
	unsigned long n = 0;
	size_t got;
	while ((got = fread(irec, 1, sizeof irec, fin)) == sizeof irec) {
		otg_input_t in;
		if (otg_vec_decode_input(irec, &in) != 0) {
			fprintf(stderr, "%s: bad record %lu\n", in_path, n);
			return 1;
		}
		otg_vec_result_t res;
		otg_vec_make_result(&in, otg_calculate(&in, &traj), &traj, 0, &res);
		otg_vec_encode_result(&res, orec);
		if (fwrite(orec, 1, sizeof orec, fout) != sizeof orec) {
			perror(out_path);
			return 1;
		}
		n++;
	}
	if (got != 0) {
		fprintf(stderr, "%s: truncated after %lu records\n", in_path, n);
		return 1;
	}
	fclose(fin);
	if (fclose(fout) != 0) {
		perror(out_path);
		return 1;
	}
	return 0;
}

static double rel(double x, double y, double scale)
{
	if (x == y) {
		return 0.0;
	}
	if (!isfinite(x) || !isfinite(y)) {
		return INFINITY;
	}
	const double m = fmax(scale, fmax(fabs(x), fabs(y)));
	return fabs(x - y) / m;
}

/* the largest difference of a sampled quantity of DOF i, relative to mag */
static double sample_diff(double a[OTG_VEC_SAMPLES][OTG_VEC_DOF], double b[OTG_VEC_SAMPLES][OTG_VEC_DOF], int i,
			  double mag)
{
	double d = 0.0;
	for (int k = 0; k < OTG_VEC_SAMPLES; k++) {
		d = fmax(d, rel(a[k][i], b[k][i], mag));
	}
	return d;
}

/* The magnitudes of DOF i's v, a and p (as the property test scales them). */
static void magnitudes(const otg_input_t *in, int i, double duration, double *mp, double *mv, double *ma)
{
	const double vl = in->has_vmin ? in->vmin[i] : -in->vmax[i];
	const double al = in->has_amin ? in->amin[i] : -in->amax[i];
	*mv = fmax(fmax(in->vmax[i], fabs(vl)), fmax(fabs(in->v0[i]), fabs(in->vt[i])));
	*ma = fmax(fmax(in->amax[i], fabs(al)), fmax(fabs(in->a0[i]), fabs(in->at[i])));
	*mp = fmax(fabs(in->p0[i]), fabs(in->pt[i])) + *mv * duration;
}

static int cmd_cmp(int argc, char **argv)
{
	double tol = 0.0;
	const char *pin = NULL, *pa = NULL, *pb = NULL;
	for (int i = 0; i < argc; i++) {
		if (strcmp(argv[i], "--tol") == 0 && i + 1 < argc) {
			char *end = NULL;
			tol = strtod(argv[++i], &end);
			if (*end != '\0' || !(tol >= 0.0)) {
				return usage();
			}
		} else if (pin == NULL) {
			pin = argv[i];
		} else if (pa == NULL) {
			pa = argv[i];
		} else if (pb == NULL) {
			pb = argv[i];
		} else {
			return usage();
		}
	}
	if (pb == NULL) {
		return usage();
	}
	FILE *fin = fopen(pin, "rb"), *fa = fopen(pa, "rb"), *fb = fopen(pb, "rb");
	if (fin == NULL || fa == NULL || fb == NULL) {
		perror(fin == NULL ? pin : fa == NULL ? pa : pb);
		return 1;
	}
	uint8_t ri[OTG_VEC_IN_SIZE], ra[OTG_VEC_OUT_SIZE], rb[OTG_VEC_OUT_SIZE];
	unsigned long n = 0, same = 0, structural = 0, numeric = 0, beyond = 0, printed = 0;
	double max_dur = 0.0, max_state = 0.0;
	for (;;) {
		const size_t ga = fread(ra, 1, sizeof ra, fa), gb = fread(rb, 1, sizeof rb, fb);
		if (ga == 0 && gb == 0) {
			break;
		}
		otg_input_t in;
		if (ga != sizeof ra || gb != sizeof rb || fread(ri, 1, sizeof ri, fin) != sizeof ri ||
		    otg_vec_decode_input(ri, &in) != 0) {
			fprintf(stderr, "cmp: %s, %s and %s differ in length after %lu records\n", pin, pa, pb, n);
			return 1;
		}
		memset(ra + OTG_VEC_TICKS_OFFSET, 0, 4);
		memset(rb + OTG_VEC_TICKS_OFFSET, 0, 4);
		if (memcmp(ra, rb, sizeof ra) == 0) {
			same++;
			n++;
			continue;
		}
		otg_vec_result_t a, b;
		otg_vec_decode_result(ra, &a);
		otg_vec_decode_result(rb, &b);
		bool st = a.rc != b.rc || a.flags != b.flags || a.sync_used != b.sync_used || a.ndof != b.ndof ||
			  memcmp(a.nseg, b.nseg, sizeof a.nseg) != 0;
		double dd = rel(a.duration_s, b.duration_s, 0.0), ds = 0.0;
		for (int i = 0; i < a.ndof && i < OTG_VEC_DOF; i++) {
			dd = fmax(dd, rel(a.dof_min_s[i], b.dof_min_s[i], 0.0));
			dd = fmax(dd, rel(a.end_s[i], b.end_s[i], a.duration_s));
			double mp, mv, ma;
			magnitudes(&in, i, a.duration_s, &mp, &mv, &ma);
			ds = fmax(ds, sample_diff(a.p, b.p, i, mp));
			ds = fmax(ds, sample_diff(a.v, b.v, i, mv));
			ds = fmax(ds, sample_diff(a.a, b.a, i, ma));
		}
		structural += st ? 1u : 0u;
		numeric += st ? 0u : 1u;
		max_dur = fmax(max_dur, dd);
		max_state = fmax(max_state, ds);
		const bool bad = st || dd > tol || ds > tol;
		beyond += bad ? 1u : 0u;
		if (bad && printed++ < 5u) {
			printf("case %lu: %s; rc %d/%d flags %u/%u; duration %.17g / %.17g (rel %.3g); states rel %.3g\n", n,
			       st ? "structural difference" : "beyond the tolerance", a.rc, b.rc, a.flags, b.flags,
			       a.duration_s, b.duration_s, dd, ds);
		}
		n++;
	}
	printf("cmp: %lu cases: %lu bit-identical, %lu differ in rounding only, %lu structurally; "
	       "max relative difference: durations %.3g, states %.3g; tolerance %.3g: %lu beyond\n",
	       n, same, numeric, structural, max_dur, max_state, tol, beyond);
	return beyond == 0 && n > 0 ? 0 : 1;
}

static int cmd_ticks(const char *path, const char *insns_s, const char *ticks_s)
{
	unsigned long insns, ticks;
	if (parse_ul(insns_s, &insns) != 0 || parse_ul(ticks_s, &ticks) != 0 || ticks == 0) {
		return usage();
	}
	const double ipt = (double)insns / (double)ticks;
	FILE *f = fopen(path, "rb");
	if (f == NULL) {
		perror(path);
		return 1;
	}
	double sum[OTG_VEC_DOF + 1] = { 0 }, max[OTG_VEC_DOF + 1] = { 0 };
	unsigned long cnt[OTG_VEC_DOF + 1] = { 0 };
	uint8_t rec[OTG_VEC_OUT_SIZE];
	while (fread(rec, 1, sizeof rec, f) == sizeof rec) {
		otg_vec_result_t r;
		otg_vec_decode_result(rec, &r);
		if (r.ndof < 1 || r.ndof > OTG_VEC_DOF) {
			continue;
		}
		const double x = (double)r.ticks * ipt;
		sum[r.ndof] += x;
		max[r.ndof] = fmax(max[r.ndof], x);
		cnt[r.ndof]++;
	}
	fclose(f);
	printf("%-5s %7s %12s %12s\n", "dofs", "cases", "mean instr", "max instr");
	for (int d = 1; d <= OTG_VEC_DOF; d++) {
		if (cnt[d] > 0) {
			printf("%-5d %7lu %12.0f %12.0f\n", d, cnt[d], sum[d] / (double)cnt[d], max[d]);
		}
	}
	return 0;
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		return usage();
	}
	if (strcmp(argv[1], "gen") == 0) {
		return cmd_gen(argc - 2, argv + 2);
	}
	if (strcmp(argv[1], "run") == 0 && argc == 4) {
		return cmd_run(argv[2], argv[3]);
	}
	if (strcmp(argv[1], "cmp") == 0) {
		return cmd_cmp(argc - 2, argv + 2);
	}
	if (strcmp(argv[1], "ticks") == 0 && argc == 5) {
		return cmd_ticks(argv[2], argv[3], argv[4]);
	}
	return usage();
}
