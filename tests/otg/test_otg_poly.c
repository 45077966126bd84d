/*
 * cmocka tests of firmware/otg/otg_poly.c (real roots of polynomials of
 * degree <= 6 in [lo, hi]): hand cases, input errors, bounds, multiple and
 * clustered roots, scales, and seeded randomized tests against polynomials
 * built from known roots and against sign changes on a grid.
 * OTG_POLY_SEED / OTG_POLY_CASES override the randomized tests' seed and
 * size. A failing case is printed with its coefficients in %.17g.
 */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "otg_poly.h"
#include "test_rng.h"

#define NC (OTG_POLY_MAX_DEG + 1)

static uint64_t seed_base(void)
{
	const char *s = getenv("OTG_POLY_SEED");
	return s ? strtoull(s, 0, 0) : 20261214u;
}

static long cases_env(long dflt)
{
	const char *s = getenv("OTG_POLY_CASES");
	return s ? strtol(s, 0, 0) : dflt;
}

static int irand(uint64_t *s, int lo, int hi)
{
	return lo + (int)(rng_next(s) % (uint64_t)(hi - lo + 1));
}

static double abs_sum(const double *c, int deg, double x)
{
	double s = 0.0;
	for (int i = deg; i >= 0; i--)
		s = s * fabs(x) + fabs(c[i]);
	return s;
}

/* rounding-error scale of evaluating p at x */
static double noise(const double *c, int deg, double x)
{
	return (double)(deg > 0 ? deg : 1) * DBL_EPSILON * abs_sum(c, deg, x);
}

static void print_case(const char *what, const double *c, int deg, double lo, double hi, const double *r,
		       int n)
{
	print_message("FAILED: %s\n  deg %d lo %.17g hi %.17g\n  c =", what, deg, lo, hi);
	for (int i = 0; i <= deg; i++)
		print_message(" %.17g", c[i]);
	print_message("\n  roots (%d):", n);
	for (int i = 0; i < n; i++)
		print_message(" %.17g", r[i]);
	print_message("\n");
}

#define CHECK(cond, what, c, deg, lo, hi, r, n)                                                    \
	do {                                                                                       \
		if (!(cond)) {                                                                     \
			print_case(what, c, deg, lo, hi, r, n);                                    \
			fail_msg("%s", what);                                                      \
		}                                                                                  \
	} while (0)

/* The contract every answer meets: count <= deg, ascending and distinct,
 * inside [lo, hi], each a zero of p within a small multiple of rounding. */
static void check_basic(const double *c, int deg, double lo, double hi, const double *r, int n)
{
	CHECK(n >= 0 && n <= deg, "root count out of range", c, deg, lo, hi, r, n);
	for (int i = 0; i < n; i++) {
		CHECK(r[i] >= lo && r[i] <= hi, "root outside [lo, hi]", c, deg, lo, hi, r, n);
		CHECK(i == 0 || r[i] > r[i - 1], "roots not strictly ascending", c, deg, lo, hi, r, n);
		const double f = otg_poly_eval(c, deg, r[i]);
		CHECK(fabs(f) <= 16.0 * noise(c, deg, r[i]), "residual above rounding", c, deg, lo, hi, r, n);
	}
}

/* c = lead * prod (x - re[i]) * prod ((x - cre)^2 + cim^2); returns deg */
static int from_roots(const double *re, int nr, const double *cre, const double *cim, int np, double lead,
		      double *c)
{
	int deg = 0;
	c[0] = lead;
	for (int i = 1; i < NC; i++)
		c[i] = 0.0;
	for (int k = 0; k < nr; k++) {
		for (int i = deg + 1; i >= 1; i--)
			c[i] = c[i - 1] - re[k] * c[i];
		c[0] = -re[k] * c[0];
		deg++;
	}
	for (int k = 0; k < np; k++) {
		const double q1 = -2.0 * cre[k], q0 = cre[k] * cre[k] + cim[k] * cim[k];
		for (int i = deg + 2; i >= 0; i--) {
			double v = q0 * c[i];
			if (i >= 1)
				v += q1 * c[i - 1];
			if (i >= 2)
				v += c[i - 2];
			c[i] = v;
		}
		deg += 2;
	}
	return deg;
}

static int roots_of(const double *c, int deg, double lo, double hi, double *r)
{
	for (int i = 0; i < NC; i++)
		r[i] = NAN;
	const int n = otg_poly_roots(c, deg, lo, hi, r);
	check_basic(c, deg, lo, hi, r, n);
	return n;
}

static void expect_roots(const double *c, int deg, double lo, double hi, const double *want, int nwant,
			 double tol)
{
	double r[NC];
	const int n = roots_of(c, deg, lo, hi, r);
	CHECK(n == nwant, "wrong root count", c, deg, lo, hi, r, n);
	for (int i = 0; i < n; i++)
		CHECK(fabs(r[i] - want[i]) <= tol * fmax(1.0, fabs(want[i])), "root off", c, deg, lo, hi, r, n);
}

static void test_eval(void **state)
{
	(void)state;
	const double c[] = { 1.0, -2.0, 0.5, 3.0 };
	double d;
	assert_true(otg_poly_eval(c, 3, 2.0) == 1.0 - 4.0 + 2.0 + 24.0);
	assert_true(otg_poly_eval_d(c, 3, 2.0, &d) == 23.0);
	assert_true(d == -2.0 + 2.0 + 36.0);
	assert_true(otg_poly_eval(c, 0, 5.0) == 1.0);
	assert_true(otg_poly_eval_d(c, 0, 5.0, &d) == 1.0 && d == 0.0);
	assert_true(isnan(otg_poly_eval(c, -1, 1.0)));
	assert_true(isnan(otg_poly_eval(c, OTG_POLY_MAX_DEG + 1, 1.0)));
	assert_true(isnan(otg_poly_eval_d(c, 7, 1.0, &d)) && isnan(d));
}

static void test_low_degrees(void **state)
{
	(void)state;
	const double lin[] = { -2.0, 1.0 };
	expect_roots(lin, 1, 0.0, 3.0, (const double[]){ 2.0 }, 1, 0.0);
	expect_roots(lin, 1, 2.5, 3.0, 0, 0, 0.0);
	const double q[] = { 2.0, -3.0, 1.0 }; /* (x-1)(x-2) */
	expect_roots(q, 2, -10.0, 10.0, (const double[]){ 1.0, 2.0 }, 2, 4e-16);
	expect_roots(q, 2, 1.5, 10.0, (const double[]){ 2.0 }, 1, 4e-16);
	const double noroot[] = { 1.0, 0.0, 1.0 };
	expect_roots(noroot, 2, -10.0, 10.0, 0, 0, 0.0);
	const double dbl[] = { 1.0, -2.0, 1.0 }; /* (x-1)^2 */
	expect_roots(dbl, 2, -10.0, 10.0, (const double[]){ 1.0 }, 1, 0.0);
	const double tri[] = { -1.0, 3.0, -3.0, 1.0 }; /* (x-1)^3 */
	expect_roots(tri, 3, -10.0, 10.0, (const double[]){ 1.0 }, 1, 0.0);
	const double x6[] = { 0, 0, 0, 0, 0, 0, 1.0 };
	expect_roots(x6, 6, -1.0, 2.0, (const double[]){ 0.0 }, 1, 0.0);
	const double x6m1[] = { -1.0, 0, 0, 0, 0, 0, 1.0 };
	expect_roots(x6m1, 6, -3.0, 3.0, (const double[]){ -1.0, 1.0 }, 2, 1e-15);
	/* (x-1)^2 (x-2) (x+3): double root reported once, simple ones exactly */
	double c[NC];
	const int deg = from_roots((const double[]){ 1.0, 1.0, 2.0, -3.0 }, 4, 0, 0, 0, 1.0, c);
	expect_roots(c, deg, -5.0, 5.0, (const double[]){ -3.0, 1.0, 2.0 }, 3, 1e-15);
	/* Wilkinson-like: 1..6 */
	const int d6 = from_roots((const double[]){ 1, 2, 3, 4, 5, 6 }, 6, 0, 0, 0, 1.0, c);
	expect_roots(c, d6, 0.0, 7.0, (const double[]){ 1, 2, 3, 4, 5, 6 }, 6, 1e-13);
	expect_roots(c, d6, 1.0, 6.0, (const double[]){ 1, 2, 3, 4, 5, 6 }, 6, 1e-13);
}

static void test_invalid_input(void **state)
{
	(void)state;
	double r[NC];
	const double q[] = { 2.0, -3.0, 1.0 };
	double bad[] = { 2.0, -3.0, 1.0 };
	assert_int_equal(otg_poly_roots(q, 2, 3.0, 0.0, r), 0);
	assert_int_equal(otg_poly_roots(q, 2, NAN, 3.0, r), 0);
	assert_int_equal(otg_poly_roots(q, 2, 0.0, INFINITY, r), 0);
	assert_int_equal(otg_poly_roots(q, 2, -INFINITY, 3.0, r), 0);
	assert_int_equal(otg_poly_roots(q, -1, 0.0, 3.0, r), 0);
	assert_int_equal(otg_poly_roots(q, OTG_POLY_MAX_DEG + 1, 0.0, 3.0, r), 0);
	assert_int_equal(otg_poly_roots(0, 2, 0.0, 3.0, r), 0);
	assert_int_equal(otg_poly_roots(q, 2, 0.0, 3.0, 0), 0);
	bad[1] = NAN;
	assert_int_equal(otg_poly_roots(bad, 2, 0.0, 3.0, r), 0);
	bad[1] = INFINITY;
	assert_int_equal(otg_poly_roots(bad, 2, 0.0, 3.0, r), 0);
	bad[1] = -3.0;
	bad[2] = -INFINITY;
	assert_int_equal(otg_poly_roots(bad, 2, 0.0, 3.0, r), 0);
	/* a non-finite coefficient beyond deg is not read */
	bad[2] = NAN;
	assert_int_equal(otg_poly_roots(bad, 1, 0.0, 3.0, r), 1);
	assert_true(r[0] == 2.0 / 3.0);
	assert_int_equal(otg_poly_roots(q, 2, 0.0, 3.0, r), 2);
}

static void test_zero_and_constant(void **state)
{
	(void)state;
	double r[NC];
	const double z[NC] = { 0 };
	for (int d = 0; d <= OTG_POLY_MAX_DEG; d++)
		assert_int_equal(otg_poly_roots(z, d, -1.0, 1.0, r), 0);
	const double k[NC] = { 3.0 };
	for (int d = 0; d <= OTG_POLY_MAX_DEG; d++)
		assert_int_equal(otg_poly_roots(k, d, -1.0, 1.0, r), 0);
	const double neg0[] = { -0.0, -0.0, -0.0 };
	assert_int_equal(otg_poly_roots(neg0, 2, -1.0, 1.0, r), 0);
}

static void test_lo_equals_hi(void **state)
{
	(void)state;
	const double q[] = { 2.0, -3.0, 1.0 };
	expect_roots(q, 2, 1.0, 1.0, (const double[]){ 1.0 }, 1, 0.0);
	expect_roots(q, 2, 2.0, 2.0, (const double[]){ 2.0 }, 1, 0.0);
	expect_roots(q, 2, 1.5, 1.5, 0, 0, 0.0);
	const double x6[] = { 0, 0, 0, 0, 0, 0, 1.0 };
	expect_roots(x6, 6, 0.0, 0.0, (const double[]){ 0.0 }, 1, 0.0);
	expect_roots(x6, 6, 1e-3, 1e-3, 0, 0, 0.0);
}

static void test_leading_tiny_or_zero(void **state)
{
	(void)state;
	/* trailing zero coefficients: degree 6 declared, quadratic in fact */
	const double q6[NC] = { 2.0, -3.0, 1.0, 0.0, 0.0, 0.0, 0.0 };
	expect_roots(q6, 6, -10.0, 10.0, (const double[]){ 1.0, 2.0 }, 2, 4e-16);
	/* negligible on the interval: 1e-300 x^6, 1e-20 x^3 */
	double c[NC] = { 2.0, -3.0, 1.0, 0.0, 0.0, 0.0, 1e-300 };
	expect_roots(c, 6, -10.0, 10.0, (const double[]){ 1.0, 2.0 }, 2, 1e-15);
	const double c3[] = { 2.0, -3.0, 1.0, 1e-20 };
	expect_roots(c3, 3, -10.0, 10.0, (const double[]){ 1.0, 2.0 }, 2, 1e-15);
	/* not negligible where the interval reaches its third root near -1e10 */
	const double c3b[] = { 2.0, -3.0, 1.0, 1e-10 };
	double r[NC];
	const int n = roots_of(c3b, 3, -1e11, 3.0, r);
	CHECK(n == 3 && fabs(r[0] + 1e10) < 1e-3 * 1e10 && fabs(r[1] - 1.0) < 1e-9 &&
		      fabs(r[2] - 2.0) < 1e-9,
	      "third root of a small leading coefficient", c3b, 3, -1e11, 3.0, r, n);
	expect_roots(c3b, 3, 0.0, 3.0, (const double[]){ 1.0, 2.0 }, 2, 1e-9);
	/* only the leading term: b x^6 with tiny b has its root at 0 */
	const double lone[] = { 0, 0, 0, 0, 0, 0, 1e-200 };
	expect_roots(lone, 6, -1.0, 1.0, (const double[]){ 0.0 }, 1, 0.0);
}

static void test_roots_at_bounds(void **state)
{
	(void)state;
	double c[NC];
	const int d = from_roots((const double[]){ -2.0, 0.5, 3.0, 7.0 }, 4, (const double[]){ 1.0 },
				 (const double[]){ 2.0 }, 1, -1.5, c);
	expect_roots(c, d, -2.0, 7.0, (const double[]){ -2.0, 0.5, 3.0, 7.0 }, 4, 1e-14);
	expect_roots(c, d, 0.5, 3.0, (const double[]){ 0.5, 3.0 }, 2, 1e-14);
	expect_roots(c, d, 3.0, 6.0, (const double[]){ 3.0 }, 1, 1e-14);
	/* just outside the interval: by 1e-9 relative, clearly beyond rounding */
	expect_roots(c, d, 0.5 + 1e-9, 3.0 - 1e-9, 0, 0, 0.0);
	expect_roots(c, d, -2.0 - 1e-9, 7.0 + 1e-9, (const double[]){ -2.0, 0.5, 3.0, 7.0 }, 4, 1e-14);
	expect_roots(c, d, -2.0 + 1e-9, 7.0 - 1e-9, (const double[]){ 0.5, 3.0 }, 2, 1e-14);
	/* a double root at a bound */
	const int d2 = from_roots((const double[]){ 1.0, 1.0, 4.0 }, 3, 0, 0, 0, 1.0, c);
	expect_roots(c, d2, 1.0, 3.0, (const double[]){ 1.0 }, 1, 0.0);
	expect_roots(c, d2, -3.0, 1.0, (const double[]){ 1.0 }, 1, 0.0);
}

/* Regression: a local maximum of 1.2e-21 of the scale (not a root) next
 * to a bracket with a sign change; a Halley step taken there heads for
 * the maximum with a tiny step that looks converged. Roots by mpmath. */
static void test_extremum_near_zero(void **state)
{
	(void)state;
	const double c[] = { 2.9909361308841536e-23, -2.7474441632290237e-23, -7.7318365211117836e-22,
			     -7.400642509524991e-21,  4.2196897957302018e-23,  4.8174871123376828e-22,
			     -5.9874180366256723e-20 };
	expect_roots(c, 6, -155.66556879832729, 527.41040745202247,
		     (const double[]){ -0.46651204018122346597, 0.12454216225598823605 }, 2, 1e-13);
}

/* Magnitudes near the ends of the double range (the exact-scaling path by
 * ldexp), denormal coefficients, and roots[] written only up to the count. */
static void test_extreme_magnitudes(void **state)
{
	(void)state;
	const double big[NC] = { -1e300, 1.0 };
	expect_roots(big, 6, 0.0, 1e301, (const double[]){ 1e300 }, 1, 1e-15);
	expect_roots(big, 6, -DBL_MAX, DBL_MAX, (const double[]){ 1e300 }, 1, 1e-15);
	const double tiny[NC] = { -1e-300, 1.0 };
	double r[NC];
	int n = roots_of(tiny, 6, 0.0, 1e-299, r);
	CHECK(n == 1 && fabs(r[0] - 1e-300) <= 1e-15 * 1e-300, "tiny root", tiny, 6, 0.0, 1e-299, r, n);
	const double q[] = { 3e200, -4e100, 1.0 }; /* roots 1e100, 3e100 */
	n = roots_of(q, 2, 0.0, 1e101, r);
	CHECK(n == 2 && fabs(r[0] - 1e100) <= 1e-14 * 1e100 && fabs(r[1] - 3e100) <= 1e-14 * 3e100, "huge roots", q,
	      2, 0.0, 1e101, r, n);
	const double w[] = { 3e-200, -4e-100, 1.0 }; /* roots 1e-100, 3e-100 */
	n = roots_of(w, 2, -1.0, 1.0, r);
	CHECK(n == 2 && fabs(r[0] - 1e-100) <= 1e-14 * 1e-100 && fabs(r[1] - 3e-100) <= 1e-14 * 3e-100,
	      "tiny roots on a wide interval", w, 2, -1.0, 1.0, r, n);
	const double den[] = { -4.9406564584124654e-322, 1.0 }; /* denormal root 100 * 2^-1074 */
	n = roots_of(den, 1, 0.0, 1.0, r);
	CHECK(n == 1 && r[0] == 4.9406564584124654e-322, "denormal root", den, 1, 0.0, 1.0, r, n);
	const double wide[] = { 1e-30, -1e30, 1e-30, 1e30 }; /* roots ~1e-60 and +-1 */
	n = roots_of(wide, 3, -2.0, 2.0, r);
	CHECK(n == 3 && fabs(r[0] + 1.0) <= 1e-15 && fabs(r[1] - 1e-60) <= 1e-15 * 1e-60 && fabs(r[2] - 1.0) <= 1e-15,
	      "coefficients 1e-30..1e30", wide, 3, -2.0, 2.0, r, n);
	/* only the first n entries of roots[] are written */
	double out[NC];
	for (int i = 0; i < NC; i++)
		out[i] = -7.0;
	const double two[] = { 2.0, -3.0, 1.0 };
	assert_int_equal(otg_poly_roots(two, 2, 0.0, 3.0, out), 2);
	for (int i = 2; i < NC; i++)
		assert_true(out[i] == -7.0);
}

/* Known real roots re[] (sorted, separated), the rest complex: every root
 * in [lo, hi] found within its condition-derived tolerance (32 x rounding
 * of p / |p'|), nothing else; and within rel relative where rel > 0.
 * Returns how many roots had a tolerance <= rel_cond relative (so were
 * found that accurately). */
static int check_known(const double *re, int nr, const double *cre, const double *cim, int np, double lead,
		       double lo, double hi, double rel, double rel_cond)
{
	double c[NC], r[NC], want[NC];
	const int deg = from_roots(re, nr, cre, cim, np, lead, c);
	int nw = 0, ncond = 0;
	for (int i = 0; i < nr; i++)
		if (re[i] >= lo && re[i] <= hi)
			want[nw++] = re[i];
	const int n = roots_of(c, deg, lo, hi, r);
	CHECK(n == nw, "wrong root count", c, deg, lo, hi, r, n);
	for (int i = 0; i < n; i++) {
		double dp;
		(void)otg_poly_eval_d(c, deg, want[i], &dp);
		const double tol = 32.0 * noise(c, deg, want[i]) / fabs(dp), err = fabs(r[i] - want[i]);
		CHECK(err <= tol, "root beyond its conditioning", c, deg, lo, hi, r, n);
		CHECK(rel <= 0.0 || err <= rel * fabs(want[i]), "root beyond relative tolerance", c, deg, lo, hi, r,
		      n);
		ncond += tol <= rel_cond * fabs(want[i]);
	}
	return ncond;
}

static void test_scales(void **state)
{
	(void)state;
	const double scale[] = { 1e-6, 1e-3, 1.0, 1e3, 1e6 };
	const double base[] = { -1.7, -0.45, 0.3, 0.9, 1.6, 2.4 };
	for (int s = 0; s < 5; s++) {
		const double k = scale[s];
		double re[NC], cre[3], cim[3];
		for (int deg = 1; deg <= OTG_POLY_MAX_DEG; deg++) {
			for (int np = 0; 2 * np <= deg; np++) {
				const int nr = deg - 2 * np;
				for (int i = 0; i < nr; i++)
					re[i] = base[i] * k;
				for (int i = 0; i < np; i++) {
					cre[i] = (0.5 - 0.8 * i) * k;
					cim[i] = (0.3 + 0.4 * i) * k;
				}
				check_known(re, nr, cre, cim, np, 1.0, -2.0 * k, 2.5 * k, 1e-12, 0.0);
				check_known(re, nr, cre, cim, np, -3e5, -2.0 * k, 2.5 * k, 1e-12, 0.0);
				check_known(re, nr, cre, cim, np, 1e-7 / k, -0.5 * k, 1.0 * k, 1e-12, 0.0);
			}
		}
	}
}

/* Roots 1e-6 relative apart (and three 1e-4 apart) are resolved; 1e-9 apart (below the
 * sqrt(eps) resolution of a double root) give one or two roots, each near
 * the pair. */
static void test_clusters(void **state)
{
	(void)state;
	const double scale[] = { 1e-6, 1.0, 1e6 };
	for (int s = 0; s < 3; s++) {
		const double k = scale[s];
		const double re6[] = { -1.0 * k, 0.7 * k, 0.7 * k * (1.0 + 1e-6), 1.9 * k };
		check_known(re6, 4, (const double[]){ 0.2 * k }, (const double[]){ 0.5 * k }, 1, 1.0, -2.0 * k,
			    2.0 * k, 1e-8, 0.0);
		/* three roots 1e-4 apart: extrema ~1e-12 relative, resolved */
		const double tri4[] = { 0.7 * k, 0.7 * k * (1.0 + 1e-4), 0.7 * k * (1.0 + 2e-4) };
		check_known(tri4, 3, (const double[]){ -0.5 * k }, (const double[]){ 0.3 * k }, 1, 2.0, -2.0 * k,
			    2.0 * k, 1e-6, 0.0);
		double c[NC], r[NC];
		const double m = 0.7 * k;
		const double re9[] = { -1.0 * k, m, m * (1.0 + 1e-9), 1.9 * k };
		const int deg = from_roots(re9, 4, 0, 0, 0, 1.0, c);
		const int n = roots_of(c, deg, -2.0 * k, 2.0 * k, r);
		int near = 0;
		for (int i = 0; i < n; i++)
			near += fabs(r[i] - m) <= 1e-7 * m;
		CHECK(n - near == 2 && near >= 1 && near <= 2, "1e-9 pair", c, deg, -2.0 * k, 2.0 * k, r, n);
		CHECK(fabs(r[0] + k) <= 1e-14 * k && fabs(r[n - 1] - 1.9 * k) <= 1e-14 * k, "1e-9 pair neighbours",
		      c, deg, -2.0 * k, 2.0 * k, r, n);
	}
}

/* A pair 2^-27 (7.5e-9) relative apart with exact coefficients: the
 * values between them (-2^-56 relative) are below plain Horner's rounding
 * but p changes sign twice; both roots must be found, one on each side of
 * the midpoint. */
static void test_close_pair_exact(void **state)
{
	(void)state;
	const double e = ldexp(1.0, -27);
	const double others[][3] = { { 3.0, -2.0, 0.0 }, { -0.5, 5.0, 0.0 } };
	for (int v = 0; v < 2; v++) {
		const double re[] = { 1.0, 1.0 + e, others[v][0], others[v][1] };
		double c[NC], r[NC];
		const int deg = from_roots(re, 4, 0, 0, 0, 1.0, c);
		const double mid = 1.0 + 0.5 * e;
		const int n = roots_of(c, deg, 0.9, 1.1, r);
		CHECK(n == 2 && r[0] <= mid && r[1] >= mid && r[0] >= 1.0 - e && r[1] <= 1.0 + 2.0 * e,
		      "close pair", c, deg, 0.9, 1.1, r, n);
		for (int s = -1; s <= 1; s += 2) {
			/* the same pair scaled by 2^(20 s): also exact */
			const double k = ldexp(1.0, 20 * s);
			const double rs[] = { k, k * (1.0 + e), k * others[v][0], k * others[v][1] };
			const int d2 = from_roots(rs, 4, 0, 0, 0, 1.0, c);
			const int n2 = roots_of(c, d2, 0.9 * k, 1.1 * k, r);
			CHECK(n2 == 2 && r[0] <= mid * k && r[1] >= mid * k, "scaled close pair", c, d2, 0.9 * k,
			      1.1 * k, r, n2);
		}
	}
}

/* Double and triple roots (with others): reported, each once or, where
 * rounding makes p cross zero twice, as up to m roots within eps^(1/m). */
static void test_multiple_roots(void **state)
{
	(void)state;
	const double scale[] = { 1e-6, 1.0, 1e6 };
	for (int s = 0; s < 3; s++) {
		const double k = scale[s];
		for (int mult = 2; mult <= 4; mult++) {
			double re[NC], c[NC], r[NC];
			int nr = 0;
			re[nr++] = -1.3 * k;
			for (int i = 0; i < mult; i++)
				re[nr++] = 0.6 * k;
			re[nr++] = 1.7 * k;
			const int deg = from_roots(re, nr, 0, 0, 0, 1.0, c);
			const int n = roots_of(c, deg, -2.0 * k, 2.0 * k, r);
			const double tol = 8.0 * pow(DBL_EPSILON * 64.0, 1.0 / mult) * k;
			int near = 0;
			for (int i = 0; i < n; i++)
				near += fabs(r[i] - 0.6 * k) <= tol;
			CHECK(near >= 1 && near <= mult && n - near == 2, "multiple root", c, deg, -2.0 * k, 2.0 * k, r,
			      n);
			CHECK(fabs(r[0] + 1.3 * k) <= 1e-13 * k && fabs(r[n - 1] - 1.7 * k) <= 1e-13 * k,
			      "multiple root neighbours", c, deg, -2.0 * k, 2.0 * k, r, n);
		}
	}
	/* exact double root at 0 (x^2 (x-1)(x+2)) and at a bound */
	double c[NC];
	const int d = from_roots((const double[]){ 0.0, 0.0, 1.0, -2.0 }, 4, 0, 0, 0, 1.0, c);
	expect_roots(c, d, -3.0, 3.0, (const double[]){ -2.0, 0.0, 1.0 }, 3, 1e-15);
	expect_roots(c, d, 0.0, 3.0, (const double[]){ 0.0, 1.0 }, 2, 1e-15);
}

/* Random polynomials from known roots: degree 1..6, real roots plus
 * complex pairs, scale 1e-6..1e6, separation >= 1e-3 of the scale (every
 * 4th case 0.1); the interval random with bounds away from the roots.
 * Roots within their conditioning: over half of them (the well-conditioned
 * ones) thereby within 1e-13 relative. */
static void test_random_known_roots(void **state)
{
	(void)state;
	uint64_t s = seed_base();
	const long cases = cases_env(100000);
	long found = 0, checked = 0, sep_cases = 0, rel_checked = 0;
	for (long t = 0; t < cases; t++) {
		const int deg = irand(&s, 1, OTG_POLY_MAX_DEG);
		const int np = irand(&s, 0, deg / 2), nr = deg - 2 * np;
		const double k = pow(10.0, uni(&s, -6.0, 6.0));
		const bool wide = (t & 3) == 0; /* every 4th: separation >= 0.1 of the scale */
		const double minsep = (wide ? 0.1 : 1e-3) * k;
		double re[NC], cre[3], cim[3];
		for (int i = 0; i < nr; i++) {
			for (int tries = 0; tries < 100; tries++) {
				re[i] = uni(&s, -k, k);
				bool ok = true;
				for (int j = 0; j < i; j++)
					ok = ok && fabs(re[i] - re[j]) >= minsep;
				if (ok)
					break;
			}
		}
		for (int i = 1; i < nr; i++) /* insertion sort */
			for (int j = i; j > 0 && re[j] < re[j - 1]; j--) {
				const double x = re[j];
				re[j] = re[j - 1];
				re[j - 1] = x;
			}
		bool sep = true;
		for (int i = 1; i < nr; i++)
			sep = sep && re[i] - re[i - 1] >= minsep;
		if (!sep)
			continue;
		for (int i = 0; i < np; i++) {
			cre[i] = uni(&s, -k, k);
			cim[i] = uni(&s, wide ? 0.2 * k : 0.02 * k, k);
		}
		const double lead = (rng_next(&s) & 1 ? -1.0 : 1.0) * pow(10.0, uni(&s, -8.0, 8.0)) / pow(k, deg);
		double lo = uni(&s, -1.3 * k, 1.3 * k), hi = uni(&s, -1.3 * k, 1.3 * k);
		if (lo > hi) {
			const double x = lo;
			lo = hi;
			hi = x;
		}
		bool clear = true;
		for (int i = 0; i < nr; i++)
			clear = clear && fabs(re[i] - lo) > 1e-6 * k && fabs(re[i] - hi) > 1e-6 * k;
		if (!clear)
			continue;
		rel_checked += check_known(re, nr, cre, cim, np, lead, lo, hi, 0.0, 1e-13);
		checked++;
		sep_cases += wide;
		for (int i = 0; i < nr; i++)
			found += re[i] >= lo && re[i] <= hi;
	}
	print_message("random known roots: %ld cases (%ld well separated), %ld roots, %ld of them "
		      "checked to 1e-13 relative or better\n",
		      checked, sep_cases, found, rel_checked);
	assert_true(checked > cases * 9 / 10);
	assert_true(rel_checked > found / 2);
}

/* Every sign change of p between grid points in [lo, hi] (both values
 * beyond rounding) holds a root; returns the number of changes. */
static long check_grid(const double *c, int deg, double lo, double hi, const double *r, int n)
{
	enum { GRID = 64 };
	long changes = 0;
	double xp = lo, fp = otg_poly_eval(c, deg, lo);
	for (int g = 1; g <= GRID; g++) {
		const double x = g == GRID ? hi : lo + (hi - lo) * (double)g / GRID;
		const double f = otg_poly_eval(c, deg, x);
		if (((fp < 0.0 && f > 0.0) || (fp > 0.0 && f < 0.0)) && fabs(fp) > 4.0 * noise(c, deg, xp) &&
		    fabs(f) > 4.0 * noise(c, deg, x)) {
			int in = 0;
			for (int i = 0; i < n; i++)
				in += r[i] > xp && r[i] < x;
			CHECK(in >= 1, "sign change without a root", c, deg, lo, hi, r, n);
			changes++;
		}
		xp = x;
		fp = f;
	}
	return changes;
}

/* Random coefficients 1e-30..1e30, intervals 1e-3..1e3: every sign change
 * of p between grid points (both values beyond rounding) holds a root. */
static void test_random_sign_changes(void **state)
{
	(void)state;
	uint64_t s = seed_base() ^ 0x5eedull;
	const long cases = cases_env(100000);
	long changes = 0;
	for (long t = 0; t < cases; t++) {
		const int deg = irand(&s, 1, OTG_POLY_MAX_DEG);
		double c[NC], r[NC];
		const double cexp = uni(&s, -30.0, 30.0), spread = uni(&s, 0.0, 6.0);
		for (int i = 0; i <= deg; i++)
			c[i] = (rng_next(&s) & 1 ? -1.0 : 1.0) * pow(10.0, cexp + uni(&s, -spread, spread));
		const double k = pow(10.0, uni(&s, -3.0, 3.0));
		double lo = uni(&s, -k, k), hi = uni(&s, -k, k);
		if (lo > hi) {
			const double x = lo;
			lo = hi;
			hi = x;
		}
		const int n = roots_of(c, deg, lo, hi, r);
		changes += check_grid(c, deg, lo, hi, r, n);
	}
	print_message("random coefficients: %ld cases, %ld sign changes checked\n", cases, changes);
	assert_true(changes > cases / 5);
}


/* Random clusters: roots of multiplicity 1..3, each copy jittered by
 * 1e-12..1e-3 relative, at scales 1e-6..1e6: the contract holds, every
 * grid sign change holds a root, and every returned root lies within a
 * cluster's spread plus the distance (rounding / q)^(1/m) by which the
 * coefficients' rounding can move an m-fold root of p ~ q (x - x0)^m
 * (or turn it into complex pairs, with p within rounding of zero). */
static void test_random_clusters(void **state)
{
	(void)state;
	uint64_t s = seed_base() ^ 0xc1u;
	const long cases = cases_env(100000) / 5;
	long changes = 0;
	for (long t = 0; t < cases; t++) {
		const double k = pow(10.0, uni(&s, -6.0, 6.0));
		double re[NC], c[NC], r[NC], center[NC], jit[NC];
		int nr = 0, ncl = 0, mult[NC], first[NC];
		const int deg = irand(&s, 2, OTG_POLY_MAX_DEG);
		while (nr < deg) {
			mult[ncl] = irand(&s, 1, 3 < deg - nr ? 3 : deg - nr);
			first[ncl] = nr;
			center[ncl] = uni(&s, -k, k);
			jit[ncl] = pow(10.0, uni(&s, -12.0, -3.0)) * k;
			for (int i = 0; i < mult[ncl]; i++)
				re[nr++] = center[ncl] + uni(&s, -jit[ncl], jit[ncl]);
			ncl++;
		}
		const double lead = uni(&s, 0.5, 2.0) / pow(k, deg - 1);
		const int d = from_roots(re, nr, 0, 0, 0, lead, c);
		const double lo = -1.2 * k, hi = 1.2 * k;
		const int n = roots_of(c, d, lo, hi, r);
		changes += check_grid(c, d, lo, hi, r, n);
		for (int i = 0; i < n; i++) {
			bool near = false;
			for (int j = 0; j < ncl; j++) {
				/* p ~ q (x - center)^m near the cluster: its roots move
				 * by up to (rounding / q)^(1/m) */
				double q = fabs(lead);
				for (int o = 0; o < nr; o++)
					if (o < first[j] || o >= first[j] + mult[j])
						q *= fabs(center[j] - re[o]);
				const double move = pow(64.0 * noise(c, d, center[j]) / q, 1.0 / mult[j]);
				near = near || fabs(r[i] - center[j]) <= 2.0 * jit[j] + 2.0 * move;
			}
			CHECK(near, "root far from every cluster", c, d, lo, hi, r, n);
		}
	}
	print_message("random clusters: %ld cases, %ld sign changes checked\n", cases, changes);
	assert_true(changes > cases / 2);
}

/*
 * otg_poly_roots_fast(): degrees 1..4 from known roots (minimum separation
 * 1e-2 of the scale, complex pairs at least 0.05 of the scale off the real
 * axis), scales 1e-6..1e6: every root inside [lo, hi] found to 1e-9 of the
 * scale, every answer a root (|p| within 1e3 of its rounding, or within
 * 1e-9 of the scale of a known root), ascending and distinct; degrees 5
 * and 6 give what otg_poly_roots() gives.
 */
static void test_fast(void **state)
{
	(void)state;
	uint64_t s = seed_base() ^ 0xfa57ull;
	const long cases = cases_env(100000);
	long roots = 0;
	for (long t = 0; t < cases; t++) {
		const int deg = irand(&s, 1, 4);
		const int np = irand(&s, 0, deg / 2), nr = deg - 2 * np;
		const double k = pow(10.0, uni(&s, -6.0, 6.0));
		double re[4], cre[2], cim[2], c[NC], r[OTG_POLY_MAX_DEG];
		bool sep = false;
		for (int tries = 0; tries < 100 && !sep; tries++) {
			for (int i = 0; i < nr; i++)
				re[i] = uni(&s, -k, k);
			sep = true;
			for (int i = 0; i < nr; i++)
				for (int j = 0; j < i; j++)
					sep = sep && fabs(re[i] - re[j]) >= 1e-2 * k;
		}
		if (!sep)
			continue;
		for (int i = 0; i < np; i++) {
			cre[i] = uni(&s, -k, k);
			cim[i] = uni(&s, 0.05 * k, k);
		}
		const double lead = (rng_next(&s) & 1 ? -1.0 : 1.0) * pow(10.0, uni(&s, -8.0, 8.0)) / pow(k, deg);
		from_roots(re, nr, cre, cim, np, lead, c);
		const double lo = uni(&s, -1.3 * k, 0.0), hi = uni(&s, 0.0, 1.3 * k);
		const int n = otg_poly_roots_fast(c, deg, lo, hi, r);
		CHECK(n >= 0 && n <= deg, "fast: root count out of range", c, deg, lo, hi, r, n);
		for (int i = 0; i < n; i++) {
			CHECK(r[i] >= lo && r[i] <= hi, "fast: root outside [lo, hi]", c, deg, lo, hi, r, n);
			CHECK(i == 0 || r[i] > r[i - 1], "fast: roots not ascending", c, deg, lo, hi, r, n);
			bool near = false;
			for (int j = 0; j < nr; j++)
				near = near || fabs(r[i] - re[j]) <= 1e-9 * k;
			CHECK(near || fabs(otg_poly_eval(c, deg, r[i])) <= 1e3 * noise(c, deg, r[i]),
			      "fast: an answer that is no root", c, deg, lo, hi, r, n);
		}
		for (int j = 0; j < nr; j++) {
			if (!(re[j] >= lo + 1e-9 * k && re[j] <= hi - 1e-9 * k))
				continue;
			roots++;
			bool hit = false;
			for (int i = 0; i < n; i++)
				hit = hit || fabs(r[i] - re[j]) <= 1e-9 * k;
			CHECK(hit, "fast: a root missed", c, deg, lo, hi, r, n);
		}
	}
	print_message("fast: %ld cases, %ld roots found\n", cases, roots);
	assert_true(roots > cases / 2);
	/* degrees 5, 6: the bracketing solver */
	const double c6[7] = {720.0, -1764.0, 1624.0, -735.0, 175.0, -21.0, 1.0}; /* roots 1..6 */
	double r1[6], r2[6];
	const int n1 = otg_poly_roots_fast(c6, 6, 0.0, 10.0, r1), n2 = otg_poly_roots(c6, 6, 0.0, 10.0, r2);
	assert_int_equal(n1, 6);
	assert_int_equal(n2, 6);
	for (int i = 0; i < 6; i++)
		assert_true(r1[i] == r2[i]);
	/* bad input */
	const double cn[3] = {1.0, NAN, 1.0};
	assert_int_equal(otg_poly_roots_fast(cn, 2, -1.0, 1.0, r1), 0);
	assert_int_equal(otg_poly_roots_fast(c6, 2, 1.0, -1.0, r1), 0);
	/* a double root (x - 1)^2 (x + 2): found once */
	const double cd[4] = {2.0, -3.0, 0.0, 1.0};
	const int nd = otg_poly_roots_fast(cd, 3, 0.0, 3.0, r1);
	assert_int_equal(nd, 1);
	assert_true(fabs(r1[0] - 1.0) <= 1e-7);
}

/* A quartic with a root in the range and one far beyond it, whose leading
 * coefficient is 1e-13 of the next one times the range (step 1's 3-arc
 * quartic for a state near rest, scaled: Ferrari's closed form lost the
 * root -1.0035 to cancellation and gave -4.12): the fast solver finds the
 * root in the range, or the bracketing one does for it. */
static void test_fast_far_root(void **state)
{
	(void)state;
	const double q[5] = {147.05357430016203, 0.0, 2.2275624999999998e-12, 145.51862695002735, -8.9550000000000005e-06};
	double r[4];
	int n = otg_poly_roots_fast(q, 4, -65536.0, 0.0, r);
	assert_int_equal(n, 1);
	assert_true(fabs(r[0] - -1.00349) <= 1e-4);
	assert_true(fabs(otg_poly_eval(q, 4, r[0])) <= 1e3 * noise(q, 4, r[0]));
	uint64_t s = seed_base() ^ 0xfa4ull;
	const long cases = cases_env(20000);
	for (long t = 0; t < cases; t++) {
		const double k = pow(10.0, uni(&s, -6.0, 6.0));
		const double near = -uni(&s, 0.5, 2.0) * k, far = (rng_next(&s) & 1 ? 1.0 : -1.0) * pow(10.0, uni(&s, 3.0, 9.0)) * k;
		double re[2] = {near, far}, cre[1] = {uni(&s, -k, k)}, cim[1] = {uni(&s, 0.1 * k, k)}, c[NC];
		from_roots(re, 2, cre, cim, 1, pow(10.0, uni(&s, -8.0, 8.0)), c);
		const double lo = -pow(10.0, uni(&s, 1.0, 5.0)) * k;
		if (far > lo && far < 0.0)
			continue;
		n = otg_poly_roots_fast(c, 4, lo, 0.0, r);
		bool hit = false;
		for (int i = 0; i < n; i++)
			hit = hit || fabs(r[i] - near) <= 1e-9 * fabs(lo);
		CHECK(hit, "fast, a far root: the root in the range missed", c, 4, lo, 0.0, r, n);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_eval),
		cmocka_unit_test(test_fast_far_root),
		cmocka_unit_test(test_low_degrees),
		cmocka_unit_test(test_invalid_input),
		cmocka_unit_test(test_zero_and_constant),
		cmocka_unit_test(test_lo_equals_hi),
		cmocka_unit_test(test_leading_tiny_or_zero),
		cmocka_unit_test(test_roots_at_bounds),
		cmocka_unit_test(test_extreme_magnitudes),
		cmocka_unit_test(test_extremum_near_zero),
		cmocka_unit_test(test_scales),
		cmocka_unit_test(test_clusters),
		cmocka_unit_test(test_close_pair_exact),
		cmocka_unit_test(test_multiple_roots),
		cmocka_unit_test(test_random_known_roots),
		cmocka_unit_test(test_random_sign_changes),
		cmocka_unit_test(test_random_clusters),
		cmocka_unit_test(test_fast),
	};
	return cmocka_run_group_tests(tests, 0, 0);
}
