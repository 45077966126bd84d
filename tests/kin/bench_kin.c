/*
 * tests/kin/bench_kin.c — time per call of kin_fk, kin_jacobian, kin_ik and
 * kin_ik_step (run by tests/bench/45-kin.sh; prints figures, asserts nothing).
 *
 *   kin_bench [--inputs N] [--repeat R] [--seed S]
 *       per function one line "fn=F inputs=N repeat=R median_ns=.. min_ns=.."
 *       (ns per call: a pass's time over N random inputs / N; median and
 *       minimum over R passes)
 *   kin_bench --only F --count N [--class all|regular|singular]
 *       calls F N times on random inputs (for callgrind's instruction count);
 *       --class keeps only the joint states whose Jacobian's sigma_min is
 *       >= 0.05 (regular: the common case) or < 0.02 (singular: the SVD's
 *       share, kin_ik's certificate bound);
 *       prints "fn=F calls=N counted_calls=M": M calls of F in all (making
 *       the inputs calls kin_fk too, and the class filter kin_jacobian)
 *
 * Inputs: joint angles uniform within the limits; kin_ik gets the pose of
 * such a q and q_near = q + 0.01 rad noise; kin_ik_step the pose of q + 1 ms
 * of motion at a third of the velocity limits from q_prev = q (dq_max = 1 ms
 * at the limits, sigma_dls 0.005), so near-singular inputs take the DLS path
 * at their natural rate.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kin/kin.h"
#include "../../firmware/kin/kin_priv.h"
#include "test_rng.h"

#define MAX_INPUTS 20000
#define MAX_REPEAT 101

typedef struct input {
	double q[KIN_NJ], q_near[KIN_NJ];
	kin_frame_t pose, next;
} input_t;

static input_t inputs[MAX_INPUTS];
static double sink;
static int class_calls; /* kin_jacobian calls of the class filter */

static double now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
	const double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : (x > y);
}

/* 0 all, 1 regular (sigma_min >= 0.05), 2 singular (< 0.02) */
static bool in_class(const kin_model_t *m, const double *q, int cls)
{
	double jac[6 * KIN_NJ];
	if (cls == 0)
		return true;
	kin_jacobian(m, q, jac);
	class_calls++;
	const double sv = kin_sigma_min_svd(jac);
	return cls == 1 ? sv >= 0.05 : sv < 0.02;
}

static void make_inputs(const kin_model_t *m, uint64_t seed, int n, int cls)
{
	uint64_t s = seed;
	for (int i = 0; i < n; i++) {
		input_t *in = &inputs[i];
		double q1[KIN_NJ];
		do {
			for (int k = 0; k < KIN_NJ; k++)
				in->q[k] = uni(&s, m->joint[k].lower_rad, m->joint[k].upper_rad);
		} while (!in_class(m, in->q, cls));
		for (int k = 0; k < KIN_NJ; k++) {
			in->q_near[k] = in->q[k] + uni(&s, -0.01, 0.01);
			q1[k] = in->q[k] + uni(&s, -1.0, 1.0) * m->joint[k].velocity_rad_s * 0.001 / 3.0;
		}
		kin_fk(m, in->q, &in->pose);
		kin_fk(m, q1, &in->next);
	}
}

static void call(const kin_model_t *m, int fn, const input_t *in, const double *dq_max)
{
	kin_frame_t f;
	double jac[6 * KIN_NJ], q[KIN_NJ];
	kin_ik_info_t info;
	switch (fn) {
	case 0:
		kin_fk(m, in->q, &f);
		sink += f.p[0];
		break;
	case 1:
		kin_jacobian(m, in->q, jac);
		sink += jac[7];
		break;
	case 2:
		kin_ik(m, &in->pose, in->q_near, q, &info);
		sink += q[3];
		break;
	case 4:
		kin_ik(m, &in->pose, in->q_near, q, NULL);
		sink += q[3];
		break;
	case 3:
		kin_ik_step(m, &in->next, in->q, dq_max, 0.005, q, &info);
		sink += q[3];
		break;
	}
}

/* kin_ik_noinfo: kin_ik with info NULL (callgrind collects it as kin_ik) */
#define NFN 5
static const char *const names[NFN] = {"kin_fk", "kin_jacobian", "kin_ik", "kin_ik_step", "kin_ik_noinfo"};

int main(int argc, char **argv)
{
	int n = 2000, repeat = 21, count = 0, only = -1, cls = 0;
	uint64_t seed = 1;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--inputs") && i + 1 < argc)
			n = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--repeat") && i + 1 < argc)
			repeat = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
			seed = strtoull(argv[++i], NULL, 10);
		else if (!strcmp(argv[i], "--class") && i + 1 < argc) {
			const char *c = argv[++i];
			cls = !strcmp(c, "all") ? 0 : !strcmp(c, "regular") ? 1 : !strcmp(c, "singular") ? 2 : -1;
			if (cls < 0) {
				fprintf(stderr, "kin_bench: unknown class %s (all, regular, singular)\n", c);
				return 2;
			}
		} else if (!strcmp(argv[i], "--count") && i + 1 < argc)
			count = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--only") && i + 1 < argc) {
			const char *f = argv[++i];
			for (int k = 0; k < NFN; k++)
				if (!strcmp(f, names[k]))
					only = k;
			if (only < 0) {
				fprintf(stderr, "kin_bench: unknown function %s (kin_fk, kin_jacobian, kin_ik, kin_ik_step, kin_ik_noinfo)\n", f);
				return 2;
			}
		} else {
			fprintf(stderr, "usage: kin_bench [--inputs N] [--repeat R] [--seed S] [--class all|regular|singular] | --only FN --count N\n");
			return 2;
		}
	}
	if (n < 1 || n > MAX_INPUTS || repeat < 1 || repeat > MAX_REPEAT || count < 0) {
		fprintf(stderr, "kin_bench: --inputs 1..%d, --repeat 1..%d, --count >= 0\n", MAX_INPUTS, MAX_REPEAT);
		return 2;
	}
	kin_model_t m;
	if (kin_model_init(&m) != 0) {
		fprintf(stderr, "kin_bench: kin_model_init failed\n");
		return 1;
	}
	double dq_max[KIN_NJ];
	for (int k = 0; k < KIN_NJ; k++)
		dq_max[k] = m.joint[k].velocity_rad_s * 0.001;
	make_inputs(&m, seed, n, cls);
	if (only >= 0) {
		for (int i = 0; i < count; i++)
			call(&m, only, &inputs[i % n], dq_max);
		/* the inputs were made with 2 kin_fk calls each, which callgrind counts too */
		printf("fn=%s calls=%d counted_calls=%d sink=%g\n", names[only], count,
		       count + (only == 0 ? 2 * n : 0) + (only == 1 ? class_calls : 0), sink);
		return 0;
	}
	for (int fn = 0; fn < NFN; fn++) {
		double t[MAX_REPEAT];
		for (int r = 0; r < repeat; r++) {
			const double t0 = now_ns();
			for (int i = 0; i < n; i++)
				call(&m, fn, &inputs[i], dq_max);
			t[r] = (now_ns() - t0) / n;
		}
		qsort(t, (size_t)repeat, sizeof t[0], cmp_double);
		printf("fn=%s inputs=%d repeat=%d median_ns=%.0f min_ns=%.0f\n", names[fn], n, repeat, t[repeat / 2],
		       t[0]);
	}
	return sink == 12345.678 ? 1 : 0;
}
