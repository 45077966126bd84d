/*
 * otg_poly.c — bounded real-root finder for polynomials of degree <= 6
 * (see otg_poly.h). C99, no heap, no state, every loop bounded.
 */
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "otg_poly.h"

#define NC (OTG_POLY_MAX_DEG + 1)

/* Iteration cap per bracket. Halley from the quadratic-model guess takes
 * ~3-4 evaluations; bisection (geometric across magnitudes) far fewer than
 * the cap; it bounds the loop. */
#define POLY_MAXIT 128

/* |p(x)| <= POLY_TOUCH_K * deg * eps * sum |c_i| |x|^i counts as zero:
 * the Horner rounding bound is about deg * eps * sum |c_i| |x|^i. */
#define POLY_TOUCH_K 2.0

/* Relative accuracy of the roots of p'' ... (the critical points of p',
 * p'', ...): the value of a level at its critical point x_c + e is off by
 * ~e^2 of its scale, below rounding. The roots of p' are found to full
 * precision: they are the touching roots of p, and a close root pair of p
 * 1e-8 apart must lie on either side of them. */
#define POLY_TOL_CRIT 1e-12

double otg_poly_eval(const double *c, int deg, double x)
{
	if (c == 0 || deg < 0 || deg > OTG_POLY_MAX_DEG)
		return NAN;
	double p = c[deg];
	for (int i = deg - 1; i >= 0; i--)
		p = p * x + c[i];
	return p;
}

double otg_poly_eval_d(const double *c, int deg, double x, double *dp)
{
	if (c == 0 || deg < 0 || deg > OTG_POLY_MAX_DEG) {
		if (dp)
			*dp = NAN;
		return NAN;
	}
	double p = c[deg], d = 0.0;
	for (int i = deg - 1; i >= 0; i--) {
		d = d * x + p;
		p = p * x + c[i];
	}
	if (dp)
		*dp = d;
	return p;
}

/* sum |b_i| ax^i for ax >= 0: the scale of the rounding error of p(x) */
static double abs_sum(const double *b, int n, double ax)
{
	double s = fabs(b[n]);
	for (int i = n - 1; i >= 0; i--)
		s = s * ax + fabs(b[i]);
	return s;
}

static double horner(const double *b, int n, double x)
{
	double p = b[n];
	for (int i = n - 1; i >= 0; i--)
		p = p * x + b[i];
	return p;
}

/* p, p' and p''/2 at x, and sum |b_i| |x|^i (the rounding scale of p) */
static double horner_d2(const double *b, int n, double x, double *dp, double *hp, double *sp)
{
	const double ax = fabs(x);
	double p = b[n], d = 0.0, h = 0.0, s = fabs(b[n]);
	for (int i = n - 1; i >= 0; i--) {
		h = h * x + d;
		d = d * x + p;
		p = p * x + b[i];
		s = s * ax + fabs(b[i]);
	}
	*dp = d;
	*hp = h;
	*sp = s;
	return p;
}

/* The binary exponent e of a finite x != 0 with 2^(e-1) <= |x| < 2^e (as
 * frexp), from the bits for normal numbers. */
static int exponent_of(double x)
{
	union {
		double d;
		uint64_t u;
	} v;
	v.d = x;
	const int be = (int)((v.u >> 52) & 0x7ffu);
	if (be == 0) {
		int e;
		(void)frexp(x, &e);
		return e;
	}
	return be - 1022;
}

/* 2^e for -1022 <= e <= 1023 (normal range), from the bits */
static double pow2(int e)
{
	union {
		double d;
		uint64_t u;
	} v;
	v.u = (uint64_t)(e + 1023) << 52;
	return v.d;
}

/* Error-free transformations (no fma needed: ISO C mode keeps a * b + c
 * uncontracted): a + b = s + e and a * b = p + e exactly. */
static void two_sum(double a, double b, double *s, double *e)
{
	const double t = a + b, z = t - a;
	*s = t;
	*e = (a - (t - z)) + (b - z);
}

static void split(double a, double *hi, double *lo)
{
	const double t = 134217729.0 * a; /* 2^27 + 1 */
	*hi = t - (t - a);
	*lo = a - *hi;
}

static void two_prod(double a, double b, double *p, double *e)
{
	double ah, al, bh, bl;
	split(a, &ah, &al);
	split(b, &bh, &bl);
	*p = a * b;
	*e = al * bl - (((*p - ah * bh) - al * bh) - ah * bl);
}

/* p(x) as if evaluated in twice the working precision (compensated Horner):
 * decides the sign of p at a critical point where plain Horner is within
 * its rounding error of zero (close root pairs). |b_i|, |x| are small here. */
static double horner_comp(const double *b, int n, double x)
{
	double s = b[n], cc = 0.0;
	for (int i = n - 1; i >= 0; i--) {
		double p, pe, se;
		two_prod(s, x, &p, &pe);
		two_sum(p, b[i], &s, &se);
		cc = cc * x + (pe + se);
	}
	return s + cc;
}

static bool near_zero(const double *b, int n, double x, double f)
{
	return fabs(f) <= POLY_TOUCH_K * (double)n * DBL_EPSILON * abs_sum(b, n, fabs(x));
}

/* One bracket [a, c] of a monotone level with a sign change: fa = b(a),
 * fc = b(c) non-zero of opposite signs, x the current iterate. */
typedef struct poly_bracket {
	double a, fa, c, fc, x, step_old, root, d;
	int slow; /* consecutive steps shrinking by less than 4 */
	bool a_neg, fast_old, done;
} poly_bracket_t;

static void bracket_init(poly_bracket_t *br, double a, double fa, double c, double fc, double guess)
{
	br->a = a;
	br->fa = fa;
	br->c = c;
	br->fc = fc;
	br->a_neg = fa < 0.0;
	double x = guess;
	if (!(x > a && x < c))
		x = a - fa * ((c - a) / (fc - fa));
	if (!(x > a && x < c))
		x = 0.5 * (a + c);
	br->x = x;
	br->step_old = c - a;
	br->fast_old = false;
	br->slow = 0;
	br->done = false;
	br->d = 0.0;
}

static void bracket_finish(poly_bracket_t *br, double root)
{
	br->root = root;
	br->done = true;
}

/* One iteration at br->x: a Halley step (Newton where |f f''/2| > f'^2/2),
 * kept if inside the shrinking bracket, at least halving the step and not
 * slow three times running; else, unless |b(x)| is within rounding already
 * (steps stalled on noise), bisection (geometric across magnitudes). Done
 * when the step (with predict: or the error predicted from the last two
 * steps' cubic convergence) is below tol_rel * |x|; br->d is then b' at
 * the last iterate. */
static void bracket_step(const double *b, int n, poly_bracket_t *br, double tol_rel, bool predict)
{
	double d, h, sc;
	const double x = br->x;
	const double f = horner_d2(b, n, x, &d, &h, &sc);
	br->d = d;
	if (f == 0.0) {
		bracket_finish(br, x);
		return;
	}
	if ((f < 0.0) == br->a_neg) {
		br->a = x;
		br->fa = f;
	} else {
		br->c = x;
		br->fc = f;
	}
	/* Halley only where the quadratic model is dominated by its slope:
	 * near an extremum Halley steps toward the extremum, tiny and
	 * looking converged */
	const bool halley = fabs(f * h) <= 0.5 * d * d;
	const double dx = halley ? f * d / (d * d - f * h) : f / d;
	double xn = x - dx, step = fabs(dx);
	br->slow = step > 0.25 * br->step_old ? br->slow + 1 : 0;
	const bool fast = xn >= br->a && xn <= br->c && step <= 0.5 * br->step_old && br->slow < 3;
	if (fast) {
		const double tol = tol_rel * fabs(xn) + DBL_MIN;
		/* for the loose tolerance of the deeper levels only: in the
		 * asymptotic regime (the last two steps small and shrinking
		 * fast), e_next ~ step^4 / step_old^3. (Near a cluster the
		 * convergence can look cubic and be linear: not for p, p'.) */
		const double so = br->step_old;
		if (step <= tol || (predict && br->fast_old && halley && step <= 1e-2 * so && so <= 1e-2 * fabs(xn) &&
				    step * step * step * step <= 0.5 * tol * so * so * so)) {
			bracket_finish(br, xn);
			return;
		}
	} else if (fabs(f) <= POLY_TOUCH_K * (double)n * DBL_EPSILON * sc) {
		/* steps stalled on rounding noise: x is as good as it gets */
		bracket_finish(br, x);
		return;
	} else {
		/* bisection; geometric where the bracket spans magnitudes on
		 * one side of 0 (a root tiny next to the bracket's size) */
		const double a = br->a, c = br->c;
		if (a > 0.0 && c > 4.0 * a)
			xn = sqrt(a) * sqrt(c);
		else if (c < 0.0 && a < 4.0 * c)
			xn = -(sqrt(-a) * sqrt(-c));
		else
			xn = 0.5 * (a + c);
		step = 0.5 * (c - a);
		br->slow = 0;
		if (!(xn > a && xn < c)) {
			bracket_finish(br, fabs(br->fa) <= fabs(br->fc) ? br->a : br->c);
			return;
		}
	}
	br->step_old = step;
	br->fast_old = fast;
	br->x = xn;
}

/* Appends v (and its derivative value dv) to out[] (ascending) unless it
 * repeats the last root or out[] already holds cap roots. */
static int push_root(double *out, double *out_d, int r, int cap, double v, double dv)
{
	if (r < cap && (r == 0 || v > out[r - 1])) {
		out[r] = v;
		out_d[r] = dv;
		r++;
	}
	return r;
}

/* Roots of b (degree n >= 1) in [lo, hi], given the roots crit[0..ncrit-1]
 * (ascending) of its derivative and b'' there (crit_d2): b is monotone
 * between consecutive breakpoints lo, crit..., hi. The brackets with a sign
 * change are iterated in lockstep (independent evaluations overlap in the
 * pipeline). out_d[] receives b' at each root (0 for touching roots). */
static int level_roots(const double *b, int n, double lo, double hi, const double *crit, const double *crit_d2,
		       int ncrit, double tol_rel, double *out, double *out_d)
{
	double bound = 0.0; /* near_zero is false beyond this (|x| <= 1) */
	for (int i = 0; i <= n; i++)
		bound += fabs(b[i]);
	bound *= POLY_TOUCH_K * (double)n * DBL_EPSILON;
	double x[NC + 1], x2[NC + 1], f[NC + 1];
	bool small[NC + 1], chg[NC];
	int m = 0;
	x[m] = lo;
	x2[m++] = 0.0;
	for (int i = 0; i < ncrit && i < NC - 1; i++)
		if (crit[i] > x[m - 1] && crit[i] < hi) {
			x[m] = crit[i];
			x2[m++] = crit_d2[i];
		}
	if (hi > lo) {
		x[m] = hi;
		x2[m++] = 0.0;
	}
	for (int i = 0; i < m; i++) {
		f[i] = horner(b, n, x[i]);
		small[i] = fabs(f[i]) <= bound && near_zero(b, n, x[i], f[i]);
		if (small[i]) {
			f[i] = horner_comp(b, n, x[i]);
			small[i] = near_zero(b, n, x[i], f[i]);
		}
	}
	poly_bracket_t br[NC];
	int nb = 0;
	for (int i = 0; i + 1 < m; i++) {
		chg[i] = (f[i] < 0.0 && f[i + 1] > 0.0) || (f[i] > 0.0 && f[i + 1] < 0.0);
		if (!chg[i])
			continue;
		/* interior breakpoints are critical points: the first guess is
		 * the root of the quadratic model f + b'' (x - x_c)^2 / 2 at the
		 * one nearer to zero */
		const bool crit_l = i > 0 && x2[i] != 0.0, crit_r = i + 2 < m && x2[i + 1] != 0.0;
		double g = NAN;
		if (crit_l && (!crit_r || fabs(f[i]) <= fabs(f[i + 1])))
			g = x[i] + sqrt(fabs(2.0 * f[i] / x2[i]));
		else if (crit_r)
			g = x[i + 1] - sqrt(fabs(2.0 * f[i + 1] / x2[i + 1]));
		bracket_init(&br[nb++], x[i], f[i], x[i + 1], f[i + 1], g);
	}
	const bool predict = tol_rel > 4.0 * DBL_EPSILON;
	int active = nb;
	for (int it = 0; it < POLY_MAXIT && active > 0; it++)
		for (int k = 0; k < nb; k++)
			if (!br[k].done) {
				bracket_step(b, n, &br[k], tol_rel, predict);
				active -= br[k].done;
			}
	for (int k = 0; k < nb; k++)
		if (!br[k].done)
			bracket_finish(&br[k], fabs(br[k].fa) <= fabs(br[k].fc) ? br[k].a : br[k].c);
	int r = 0, k = 0;
	for (int i = 0; i < m; i++) {
		const bool chg_l = i > 0 && chg[i - 1], chg_r = i + 1 < m && chg[i];
		if (f[i] == 0.0 || (small[i] && !chg_l && !chg_r))
			r = push_root(out, out_d, r, n, x[i], 0.0);
		if (chg_r) {
			r = push_root(out, out_d, r, n, br[k].root, br[k].d);
			k++;
		}
	}
	return r;
}

/* Roots of the quadratic b (b[2] != 0) in [lo, hi] in closed form (the
 * cancellation-free pair q / a, c / q); with no real root, the vertex if b
 * touches zero there. Used for the critical points of the cubic level. */
static int quad_roots(const double *b, double lo, double hi, double *out, double *out_d)
{
	const double qa = b[2], qb = b[1], qc = b[0];
	const double disc = qb * qb - 4.0 * qa * qc;
	int r = 0;
	if (disc < 0.0) {
		const double v = -qb / (2.0 * qa);
		if (v >= lo && v <= hi && near_zero(b, 2, v, horner(b, 2, v))) {
			out[r] = v;
			out_d[r++] = 0.0;
		}
		return r;
	}
	const double sq = sqrt(disc);
	const double q = -0.5 * (qb >= 0.0 ? qb + sq : qb - sq);
	double r1 = q / qa, r2 = q != 0.0 ? qc / q : r1;
	if (r1 > r2) {
		const double t = r1;
		r1 = r2;
		r2 = t;
	}
	if (r1 >= lo && r1 <= hi) {
		out[r] = r1;
		out_d[r++] = 2.0 * qa * r1 + qb;
	}
	if (r2 >= lo && r2 <= hi && (r == 0 || r2 > out[r - 1])) {
		out[r] = r2;
		out_d[r++] = 2.0 * qa * r2 + qb;
	}
	return r;
}

int otg_poly_roots(const double *c, int deg, double lo, double hi, double *roots)
{
	if (c == 0 || roots == 0 || deg < 0 || deg > OTG_POLY_MAX_DEG)
		return 0;
	if (!isfinite(lo) || !isfinite(hi) || !(lo <= hi))
		return 0;
	for (int i = 0; i <= deg; i++)
		if (!isfinite(c[i]))
			return 0;

	/* x = 2^k t with |t| <= 1 on the interval; b_i = c_i 2^(k i - e), the
	 * largest |b_i| in [0.5, 1): exact scalings, no overflow. */
	const double mag = fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi);
	const int k = mag > 0.0 ? exponent_of(mag) : 0;
	int emax = 0;
	bool any = false;
	for (int i = 0; i <= deg; i++) {
		if (c[i] == 0.0)
			continue;
		const int e = exponent_of(c[i]) + k * i;
		if (!any || e > emax)
			emax = e;
		any = true;
	}
	if (!any)
		return 0;
	double d[NC][NC] = {{0.0}};
	const int e_first = -emax, e_last = k * deg - emax;
	const bool in_range = k >= -1022 && k <= 1022 && e_first >= -1022 && e_first <= 1023 && e_last >= -1022 &&
			      e_last <= 1023;
	if (in_range) {
		/* powers of two as factors, every product exact */
		const double pk = pow2(k);
		double sc = pow2(-emax);
		for (int i = 0; i <= deg; i++) {
			d[0][i] = c[i] * sc;
			sc *= pk;
		}
	} else {
		for (int i = 0; i <= deg; i++)
			d[0][i] = c[i] != 0.0 ? ldexp(c[i], k * i - emax) : 0.0;
	}

	/* drop leading terms below the rounding error everywhere on [-1, 1] */
	int n = deg;
	for (; n > 0; n--) {
		double s = 0.0;
		for (int i = 0; i < n; i++)
			s += fabs(d[0][i]);
		if (fabs(d[0][n]) > DBL_EPSILON * s)
			break;
	}
	if (n == 0)
		return 0;
	for (int j = 1; j <= n; j++)
		for (int i = 0; i <= n - j; i++)
			d[j][i] = d[j - 1][i + 1] * (double)(i + 1);

	const double tlo = in_range ? lo * pow2(-k) : ldexp(lo, -k);
	const double thi = in_range ? hi * pow2(-k) : ldexp(hi, -k);
	double crit[NC], crit_d[NC], tmp[NC], tmp_d[NC];
	int nc = 0;
	if (n == 2) {
		const double v = -d[1][0] / d[1][1];
		if (v > tlo && v < thi) {
			crit[nc] = v;
			crit_d[nc++] = d[1][1];
		}
	} else if (n >= 3) {
		nc = quad_roots(d[n - 2], tlo, thi, crit, crit_d);
		for (int j = n - 3; j >= 1; j--) {
			/* p' at full precision: its roots may be touching roots of p */
			const double tol = j == 1 ? 2.0 * DBL_EPSILON : POLY_TOL_CRIT;
			nc = level_roots(d[j], n - j, tlo, thi, crit, crit_d, nc, tol, tmp, tmp_d);
			for (int i = 0; i < nc; i++) {
				crit[i] = tmp[i];
				crit_d[i] = tmp_d[i];
			}
		}
	}
	const int r = level_roots(d[0], n, tlo, thi, crit, crit_d, nc, 2.0 * DBL_EPSILON, tmp, tmp_d);
	for (int i = 0; i < r; i++) {
		const double x = tmp[i] == tlo ? lo : tmp[i] == thi ? hi : in_range ? tmp[i] * pow2(k) : ldexp(tmp[i], k);
		roots[i] = x < lo ? lo : x > hi ? hi : x;
	}
	return r;
}

/* ---- closed forms: otg_poly_roots_fast() -------------------------------- */

#define FAST_NEWTON 4
/* a complex pair this close to the real axis (discriminant relative to its
 * terms) is taken as a (near-)double real root */
#define FAST_NEAR_DOUBLE 1e-7

static inline double fast_eval_d(const double *b, int n, double x, double *dp)
{
	double p = b[n], d = 0.0;
	for (int i = n - 1; i >= 0; i--) {
		d = d * x + p;
		p = p * x + b[i];
	}
	*dp = d;
	return p;
}

/* Newton steps on p from x, kept while |p| decreases. Inline, so that
 * fast_polish() of each degree has its Horner loops unrolled. */
static inline double fast_polish_n(const double *c, int deg, double x)
{
	double d;
	double f = fast_eval_d(c, deg, x, &d);
	for (int it = 0; it < FAST_NEWTON; it++) {
		if (f == 0.0 || !(d != 0.0))
			break;
		const double step = f / d, xn = x - step;
		double dn;
		const double fn = fast_eval_d(c, deg, xn, &dn);
		if (!(fabs(fn) < fabs(f)))
			break;
		x = xn;
		f = fn;
		d = dn;
		/* a step at rounding level: the next one would be below it
		 * (quadratic convergence), not worth its evaluation */
		if (fabs(step) <= 1e-12 * fabs(x))
			break;
	}
	return x;
}

static double fast_polish3(const double *c, double x)
{
	return fast_polish_n(c, 3, x);
}

static double fast_polish4(const double *c, double x)
{
	return fast_polish_n(c, 4, x);
}

static double fast_polish(const double *c, int deg, double x)
{
	if (deg == 4)
		return fast_polish4(c, x);
	if (deg == 3)
		return fast_polish3(c, x);
	return fast_polish_n(c, deg, x);
}

/* Roots of y^2 + B y + C (a near-double one once): 0..2 */
static inline int fast_quad(double B, double C, double *y)
{
	const double disc = B * B - 4.0 * C;
	if (disc < 0.0) {
		if (disc < -FAST_NEAR_DOUBLE * (B * B + 4.0 * fabs(C)))
			return 0;
		y[0] = -0.5 * B;
		return 1;
	}
	const double s = sqrt(disc);
	const double q = -0.5 * (B + (B >= 0.0 ? s : -s));
	if (q == 0.0) {
		y[0] = 0.0;
		return 1;
	}
	y[0] = q;
	y[1] = C / q;
	return 2;
}

/* Real roots of the monic cubic x^3 + A x^2 + B x + C: one, or three (by
 * the trigonometric form); with one, a near-double pair adds its
 * candidate. Unsorted. */
static int fast_cubic(double A, double B, double C, double *x)
{
	const double A3 = A / 3.0;
	const double P = B - A * A3;
	const double Q = C - A3 * (B - 2.0 * A3 * A3);
	const double t1 = 0.25 * Q * Q, t2 = P * P * P / 27.0;
	const double D = t1 + t2;
	if (D > 0.0) {
		const double u = cbrt(-0.5 * Q - (Q >= 0.0 ? sqrt(D) : -sqrt(D)));
		x[0] = (u != 0.0 ? u - P / (3.0 * u) : 0.0) - A3;
		if (D > FAST_NEAR_DOUBLE * (t1 + fabs(t2)))
			return 1;
		/* D = 0: roots 2 w and -w (double), w = cbrt(-Q / 2) */
		x[1] = -cbrt(-0.5 * Q) - A3;
		return 2;
	}
	if (!(P < 0.0)) {
		x[0] = -A3; /* triple root */
		return 1;
	}
	const double m = 2.0 * sqrt(-P / 3.0);
	double arg = 3.0 * Q / (P * m);
	arg = arg > 1.0 ? 1.0 : (arg < -1.0 ? -1.0 : arg);
	const double th = acos(arg) / 3.0;
	const double c0 = cos(th), s0 = sin(th);
	x[0] = m * c0 - A3;
	x[1] = m * (-0.5 * c0 - 0.8660254037844386 * s0) - A3;
	x[2] = m * (-0.5 * c0 + 0.8660254037844386 * s0) - A3;
	return 3;
}

/* The largest real root of the monic cubic x^3 + A x^2 + B x + C (what
 * Ferrari's resolvent needs): fast_cubic() without the other roots. */
static double fast_cubic_max(double A, double B, double C)
{
	const double A3 = A * (1.0 / 3.0);
	const double P = B - A * A3;
	const double Q = C - A3 * (B - 2.0 * A3 * A3);
	const double t1 = 0.25 * Q * Q, t2 = P * P * P * (1.0 / 27.0);
	const double D = t1 + t2;
	if (D > 0.0) {
		const double u = cbrt(-0.5 * Q - (Q >= 0.0 ? sqrt(D) : -sqrt(D)));
		const double x = (u != 0.0 ? u - P / (3.0 * u) : 0.0) - A3;
		if (D > FAST_NEAR_DOUBLE * (t1 + fabs(t2)))
			return x;
		const double xd = -cbrt(-0.5 * Q) - A3; /* the near-double one */
		return xd > x ? xd : x;
	}
	if (!(P < 0.0))
		return -A3;
	const double m = 2.0 * sqrt(P * (-1.0 / 3.0));
	double arg = 3.0 * Q / (P * m);
	arg = arg > 1.0 ? 1.0 : (arg < -1.0 ? -1.0 : arg);
	return m * cos(acos(arg) * (1.0 / 3.0)) - A3; /* cos(th) >= cos(th +- 2 pi / 3) */
}

/* Real roots of the monic quartic y^4 + a y^3 + b y^2 + c y + d by
 * Ferrari's resolvent. Unsorted, up to 4. */
static int fast_quartic(double a, double b, double c, double d, double *x)
{
	const double a2 = a * a;
	const double p = b - 0.375 * a2;
	const double q = c - 0.5 * a * b + 0.125 * a2 * a;
	const double r = d - 0.25 * a * c + 0.0625 * a2 * b - 0.01171875 * a2 * a2;
	const double sh = -0.25 * a;
	double y[4];
	int n = 0;
	const double qs = fabs(c) + 0.5 * fabs(a * b) + 0.125 * fabs(a2 * a);
	if (fabs(q) <= 1e-14 * qs) {
		/* biquadratic: z^2 + p z + r, y = +-sqrt(z) */
		double z[2];
		const int nz = fast_quad(p, r, z);
		for (int k = 0; k < nz; k++) {
			if (z[k] < 0.0) {
				if (z[k] < -FAST_NEAR_DOUBLE * (fabs(p) + sqrt(fabs(r))))
					continue;
				y[n++] = 0.0;
				continue;
			}
			const double s = sqrt(z[k]);
			y[n++] = s;
			if (s > 0.0)
				y[n++] = -s;
		}
	} else {
		/* resolvent m^3 + p m^2 + (p^2/4 - r) m - q^2/8: its largest
		 * root is > 0 (the cubic is -q^2/8 < 0 at m = 0) */
		const double B = 0.25 * p * p - r, C = -0.125 * q * q;
		double m = fast_cubic_max(p, B, C);
		/* polished: its error goes into both quadratics (without, real
		 * root pairs near a double root are lost) */
		const double cc[4] = {C, B, p, 1.0};
		m = fast_polish3(cc, m);
		if (!(m > 0.0))
			m = 1e-300;
		const double s = sqrt(2.0 * m), h = q / (2.0 * s);
		n += fast_quad(s, 0.5 * p + m - h, y + n);
		n += fast_quad(-s, 0.5 * p + m + h, y + n);
	}
	for (int k = 0; k < n; k++)
		x[k] = y[k] + sh;
	return n;
}

/* fast_polish4() again while it moves x, up to 6 rounds of its steps
 * (from a root of an approximation: its error may start at a few per
 * cent) */
static double fast_polish_more(const double *c, double x)
{
	for (int k = 0; k < 6; k++) {
		const double xn = fast_polish4(c, x);
		if (xn == x)
			break;
		x = xn;
	}
	return x;
}

/* c4 x^4 + ... + c0 with a root 100 times beyond the cubic's roots: |c3 /
 * c4| above 100 times its Fujiwara bound max(|c2 / c3|, |c1 / c3|^1/2,
 * |c0 / c3|^1/3), compared in powers (no root taken) */
static bool far_root(const double *c)
{
	const double f = fabs(c[3]) / fabs(c[4]), b2 = fabs(c[2] / c[3]), b1 = fabs(c[1] / c[3]),
		     b0 = fabs(c[0] / c[3]);
	return f > 1e2 * b2 && f * f > 1e4 * b1 && f * f * f > 1e6 * b0;
}

int otg_poly_roots_fast(const double *c, int deg, double lo, double hi, double *roots)
{
	if (c == 0 || roots == 0 || deg < 0 || deg > OTG_POLY_MAX_DEG || !(lo <= hi))
		return 0;
	/* sum |c_k| X^k: not finite when a coefficient or a bound is not */
	const double X = fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi);
	const double S = abs_sum(c, deg, X);
	if (!isfinite(S) || !isfinite(X))
		return 0;
	/* negligible leading terms on [lo, hi] */
	while (deg > 0) {
		double t = fabs(c[deg]);
		for (int k = 0; k < deg; k++)
			t *= X;
		if (t > 4.0 * DBL_EPSILON * S)
			break;
		deg--;
	}
	/* a leading term this small on [lo, hi] is a root far outside it
	 * (1.2e7 for X = 87): the closed forms, from the monic form, lose the
	 * roots inside to its rounding (a step-1 quartic with a root at
	 * 1.2e7 missed the one at -17.3, seed 1903673129 #1178, 5.6e-6;
	 * seed 3047665365 #637: 3.9e-5, a root at 1.8e5 for X = 7.2 hid
	 * the one at -0.763) */
	if (deg > 4 || (deg == 4 && fabs(c[4]) * X * X * X * X < 1e-4 * S))
		return otg_poly_roots(c, deg, lo, hi, roots);
	double x[4];
	int n = 0;
	if (deg == 0) {
		return 0;
	} else if (deg == 1) {
		x[n++] = -c[0] / c[1];
	} else if (deg == 2) {
		double y[2];
		const double inv = 1.0 / c[2];
		n = fast_quad(c[1] * inv, c[0] * inv, y);
		for (int k = 0; k < n; k++)
			x[k] = y[k];
	} else if (deg == 3) {
		const double inv = 1.0 / c[3];
		n = fast_cubic(c[2] * inv, c[1] * inv, c[0] * inv, x);
	} else if (far_root(c)) {
		/* one root 100 times beyond the others (|c3 / c4| against the
		 * cubic's bound), where Ferrari's shift by c3 / 4 c4 cancels
		 * them away: they are the cubic's without the quartic term,
		 * 3 % off at most, which Newton on the quartic corrects (the
		 * far one is -c3 / c4 within as much) */
		const double inv = 1.0 / c[3];
		n = fast_cubic(c[2] * inv, c[1] * inv, c[0] * inv, x);
		for (int k = 0; k < n; k++)
			x[k] = fast_polish_more(c, x[k]);
		x[n++] = -c[3] / c[4];
	} else {
		const double inv = 1.0 / c[4];
		n = fast_quartic(c[3] * inv, c[2] * inv, c[1] * inv, c[0] * inv, x);
	}
	int m = 0;
	const double slack = 1e-6 * (hi - lo) + 1e-9 * X;
	for (int k = 0; k < n; k++) {
		/* only the candidates near [lo, hi] are worth the polish */
		if (!(x[k] >= lo - slack && x[k] <= hi + slack))
			continue;
		double v = deg > 1 ? fast_polish(c, deg, x[k]) : x[k];
		if (!(v >= lo && v <= hi))
			continue;
		/* insertion, ascending; a root found twice (a near-double
		 * pair: Newton converges on it only linearly) once, the one
		 * with the smaller |p| */
		int i = m;
		while (i > 0 && roots[i - 1] > v)
			i--;
		const double tol = 1e-8 * (fabs(v) + (hi - lo));
		int dup = -1;
		if (i > 0 && v - roots[i - 1] <= tol)
			dup = i - 1;
		else if (i < m && roots[i] - v <= tol)
			dup = i;
		if (dup >= 0) {
			if (fabs(otg_poly_eval(c, deg, v)) < fabs(otg_poly_eval(c, deg, roots[dup])))
				roots[dup] = v;
			continue;
		}
		for (int s = m; s > i; s--)
			roots[s] = roots[s - 1];
		roots[i] = v;
		m++;
	}
	return m;
}
