/*
 * tests/target/libm_same.c — acos, cos, sin and cbrt from the four basic
 * operations and sqrt alone (each correctly rounded by IEEE 754), linked in
 * place of the C library's with -Wl,--wrap=acos,--wrap=cos,--wrap=sin,
 * --wrap=sincos,--wrap=cbrt (GCC turns sin and cos of one argument into
 * sincos where the C library has it). Every target computes them bit for bit alike, so that the OTG
 * vectors built with them show whether anything other than the C libraries'
 * transcendental functions makes the targets' results differ from the
 * host's: with them, the test demands bit-identical results.
 *
 * The kinematics vectors (tests/target/fw_vec.h) also take atan2 and hypot
 * from here (-Wl,--wrap=atan2,--wrap=hypot added: FW_LIBM_SAME_WRAP).
 *
 * Accuracy: a few units in the last place over the arguments the OTG and
 * the kinematics use (|x| up to a few times 2 pi for cos and sin); not a
 * general libm.
 */
#include <math.h>

double __wrap_acos(double x);
double __wrap_cos(double x);
double __wrap_sin(double x);
double __wrap_cbrt(double x);
void __wrap_sincos(double x, double *s, double *c);
double __wrap_atan2(double y, double x);
double __wrap_hypot(double x, double y);

#define LS_PI 3.141592653589793116
#define LS_PI_LO 1.2246467991473532072e-16
#define LS_PI_2 1.570796326794896558
#define LS_PI_2_LO 6.123233995736766036e-17

/* asin on [0, 0.5]: x + x^3/6 + 3x^5/40 + ... (terms below 2^-60 of x dropped) */
static double asin_small(double x)
{
	const double x2 = x * x;
	double term = x, sum = 0.0;
	for (int n = 0; n < 40; n++) {
		const double k = (double)(2 * n + 1);
		sum += term / k;
		term = term * x2 * k / (k + 1.0); /* (2n+1)!! / (2n+2)!! */
	}
	return sum;
}

double __wrap_acos(double x)
{
	if (!(x >= -1.0 && x <= 1.0)) {
		return (x - x) / (x - x); /* NaN */
	}
	if (x >= -0.5 && x <= 0.5) {
		return (LS_PI_2 - asin_small(x < 0 ? -x : x) * (x < 0 ? -1.0 : 1.0)) + LS_PI_2_LO;
	}
	const double s = 2.0 * asin_small(sqrt((1.0 - (x < 0 ? -x : x)) * 0.5));
	return x > 0 ? s : (LS_PI - s) + LS_PI_LO;
}

/* sin and cos of r in [-pi/4, pi/4] by their series */
static double sin_small(double r)
{
	const double r2 = r * r;
	double term = r, sum = 0.0;
	for (int n = 1; n < 14; n++) {
		sum += term;
		term = -term * r2 / ((double)(2 * n) * (double)(2 * n + 1));
	}
	return sum;
}

static double cos_small(double r)
{
	const double r2 = r * r;
	double term = 1.0, sum = 0.0;
	for (int n = 1; n < 14; n++) {
		sum += term;
		term = -term * r2 / ((double)(2 * n - 1) * (double)(2 * n));
	}
	return sum;
}

/* x = q pi/2 + r, |r| <= pi/4 (two-part pi/2: fine for the OTG's |x|) */
static double reduce(double x, int *q)
{
	const double k = floor(x / LS_PI_2 + 0.5);
	*q = (int)fmod(k, 4.0);
	if (*q < 0) {
		*q += 4;
	}
	return (x - k * LS_PI_2) - k * LS_PI_2_LO;
}

double __wrap_sin(double x)
{
	if (!isfinite(x)) {
		return x - x;
	}
	int q;
	const double r = reduce(x, &q);
	switch (q) {
	case 0: return sin_small(r);
	case 1: return cos_small(r);
	case 2: return -sin_small(r);
	default: return -cos_small(r);
	}
}

double __wrap_cos(double x)
{
	if (!isfinite(x)) {
		return x - x;
	}
	int q;
	const double r = reduce(x, &q);
	switch (q) {
	case 0: return cos_small(r);
	case 1: return -sin_small(r);
	case 2: return -cos_small(r);
	default: return sin_small(r);
	}
}

void __wrap_sincos(double x, double *s, double *c)
{
	*s = __wrap_sin(x);
	*c = __wrap_cos(x);
}

double __wrap_cbrt(double x)
{
	if (x == 0.0 || !isfinite(x)) {
		return x;
	}
	int e;
	double m = frexp(x < 0 ? -x : x, &e); /* |x| = m 2^e, m in [0.5, 1) */
	while (e % 3 != 0) {
		m *= 0.5;
		e++;
	}
	/* m in [1/8, 1): Newton from a guess above the root converges down */
	double y = 1.0;
	for (int i = 0; i < 60; i++) {
		const double next = y - (y * y * y - m) / (3.0 * y * y);
		if (next >= y) {
			break;
		}
		y = next;
	}
	const double r = ldexp(y, e / 3);
	return x < 0 ? -r : r;
}

/* atan on [0, 1]: two halvings of the angle (tan(a/2) = t / (1 + sqrt(1 + t^2)))
 * bring t below tan(pi/16) < 0.2, then the series t - t^3/3 + t^5/5 - ...
 * (terms below 2^-100 of t dropped) */
static double atan_01(double t)
{
	for (int i = 0; i < 2; i++) {
		t = t / (1.0 + sqrt(1.0 + t * t));
	}
	const double t2 = t * t;
	double term = t, sum = 0.0;
	for (int n = 0; n < 24; n++) {
		sum += term / (double)(2 * n + 1);
		term = -term * t2;
	}
	return 4.0 * sum;
}

double __wrap_atan2(double y, double x)
{
	if (isnan(x) || isnan(y)) {
		return x + y;
	}
	const double ax = fabs(x), ay = fabs(y);
	double a;
	if (ax == 0.0 && ay == 0.0) {
		a = signbit(x) ? LS_PI : 0.0;
	} else if (isinf(ax) || isinf(ay)) {
		a = isinf(ax) && isinf(ay) ? LS_PI_2 * 0.5 : (isinf(ay) ? LS_PI_2 : 0.0);
		if (signbit(x)) {
			a = isinf(ax) && isinf(ay) ? 1.5 * LS_PI_2 : (isinf(ay) ? LS_PI_2 : LS_PI);
		}
	} else {
		a = ay <= ax ? atan_01(ay / ax) : (LS_PI_2 - atan_01(ax / ay)) + LS_PI_2_LO;
		if (signbit(x)) {
			a = (LS_PI - a) + LS_PI_LO;
		}
	}
	return signbit(y) ? -a : a;
}

double __wrap_hypot(double x, double y)
{
	double a = fabs(x), b = fabs(y);
	if (isinf(a) || isinf(b)) {
		return INFINITY;
	}
	if (isnan(a) || isnan(b)) {
		return a + b;
	}
	if (a < b) {
		const double t = a;
		a = b;
		b = t;
	}
	if (a == 0.0) {
		return 0.0;
	}
	const double r = b / a;
	return a * sqrt(1.0 + r * r);
}
