/*
 * kin_frame.c — homogeneous transforms and orientations: frame product and
 * inverse, Rodrigues, the rotation vector (the OTG's rotational DOFs) and
 * URDF roll-pitch-yaw.
 */
#include <math.h>

#include "kin/kin.h"
#include "kin_priv.h"

#define KIN_PI 3.14159265358979323846

void kin_frame_identity(kin_frame_t *t)
{
	for (int i = 0; i < 3; i++)
		t->p[i] = 0.0;
	kin_m3_identity(t->r);
}

void kin_frame_mul(const kin_frame_t *a, const kin_frame_t *b, kin_frame_t *out)
{
	kin_frame_t o;
	kin_m3_mul(a->r, b->r, o.r);
	kin_rot_apply(a->r, b->p, o.p);
	for (int i = 0; i < 3; i++)
		o.p[i] += a->p[i];
	*out = o;
}

void kin_frame_inv(const kin_frame_t *t, kin_frame_t *out)
{
	kin_frame_t o;
	kin_m3_transpose(t->r, o.r);
	kin_rot_apply(o.r, t->p, o.p);
	for (int i = 0; i < 3; i++)
		o.p[i] = -o.p[i];
	*out = o;
}

void kin_frame_apply(const kin_frame_t *t, const double x[3], double y[3])
{
	double v[3];
	kin_rot_apply(t->r, x, v);
	for (int i = 0; i < 3; i++)
		y[i] = v[i] + t->p[i];
}

void kin_rot_apply(const double r[9], const double x[3], double y[3])
{
	const double x0 = x[0], x1 = x[1], x2 = x[2];
	for (int i = 0; i < 3; i++)
		y[i] = r[3 * i] * x0 + r[3 * i + 1] * x1 + r[3 * i + 2] * x2;
}

void kin_rot_axis_angle(const double axis[3], double angle, double r[9])
{
	const double c = cos(angle), s = sin(angle);
	/* 1 - cos as 2 sin^2(angle/2): no cancellation at small angles */
	const double h = sin(0.5 * angle), t = 2.0 * h * h;
	const double x = axis[0], y = axis[1], z = axis[2];
	r[0] = t * x * x + c;
	r[1] = t * x * y - s * z;
	r[2] = t * x * z + s * y;
	r[3] = t * x * y + s * z;
	r[4] = t * y * y + c;
	r[5] = t * y * z - s * x;
	r[6] = t * x * z - s * y;
	r[7] = t * y * z + s * x;
	r[8] = t * z * z + c;
}

void kin_rotvec_to_rot(const double v[3], double r[9])
{
	const double th2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
	const double th = sqrt(th2);
	double a, b; /* R = I + a [v]x + b [v]x^2 */
	if (th < 1e-4) {
		a = 1.0 - th2 / 6.0 * (1.0 - th2 / 20.0);
		b = 0.5 - th2 / 24.0 * (1.0 - th2 / 30.0);
	} else {
		const double h = sin(0.5 * th) / th;
		a = sin(th) / th;
		b = 2.0 * h * h;
	}
	const double x = v[0], y = v[1], z = v[2];
	r[0] = 1.0 - b * (y * y + z * z);
	r[1] = b * x * y - a * z;
	r[2] = b * x * z + a * y;
	r[3] = b * x * y + a * z;
	r[4] = 1.0 - b * (x * x + z * z);
	r[5] = b * y * z - a * x;
	r[6] = b * x * z - a * y;
	r[7] = b * y * z + a * x;
	r[8] = 1.0 - b * (x * x + y * y);
}

void kin_rot_to_rotvec(const double r[9], double v[3])
{
	/* w = sin(angle) axis, c = cos(angle): the angle from atan2 is exact to
	 * rounding at every angle (acos of the trace is not, near 0 and pi) */
	const double w[3] = {0.5 * (r[7] - r[5]), 0.5 * (r[2] - r[6]), 0.5 * (r[3] - r[1])};
	const double c = 0.5 * (r[0] + r[4] + r[8] - 1.0);
	const double s = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
	const double th = atan2(s, c);
	if (c > 0.0) {
		/* angle < pi/2: the axis from the skew part, angle / sin(angle) */
		const double k = th < 1e-4 ? 1.0 + th * th / 6.0 * (1.0 + 7.0 * th * th / 60.0) : th / s;
		for (int i = 0; i < 3; i++)
			v[i] = k * w[i];
		return;
	}
	/* angle >= pi/2: the axis from the symmetric part, B = (R + R^T)/2 - c I
	 * = (1 - c) a a^T, read from its largest diagonal entry's column; its
	 * sign from w (at exactly pi w = 0: the one with that entry positive) */
	const double oc = 1.0 - c;
	int m = 0;
	for (int i = 1; i < 3; i++)
		if (r[4 * i] > r[4 * m])
			m = i;
	double a[3];
	for (int i = 0; i < 3; i++)
		a[i] = 0.5 * (r[3 * i + m] + r[3 * m + i]);
	a[m] = r[4 * m] - c;
	const double am = sqrt(a[m] > 0.0 ? a[m] * oc : 0.0);
	double n = 0.0;
	for (int i = 0; i < 3; i++) {
		a[i] = am > 0.0 ? a[i] / am : (i == m ? 1.0 : 0.0);
		n += a[i] * a[i];
	}
	n = sqrt(n);
	const double sg = (a[0] * w[0] + a[1] * w[1] + a[2] * w[2]) < 0.0 ? -1.0 : 1.0;
	for (int i = 0; i < 3; i++)
		v[i] = sg * th * a[i] / n;
}

void kin_rpy_to_rot(double roll, double pitch, double yaw, double r[9])
{
	const double cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
	const double cy = cos(yaw), sy = sin(yaw);
	r[0] = cy * cp;
	r[1] = cy * sp * sr - sy * cr;
	r[2] = cy * sp * cr + sy * sr;
	r[3] = sy * cp;
	r[4] = sy * sp * sr + cy * cr;
	r[5] = sy * sp * cr - cy * sr;
	r[6] = -sp;
	r[7] = cp * sr;
	r[8] = cp * cr;
}

void kin_rot_to_rpy(const double r[9], double *roll, double *pitch, double *yaw)
{
	const double cp = sqrt(r[0] * r[0] + r[3] * r[3]);
	*pitch = atan2(-r[6], cp);
	if (cp < 1e-12) {
		*roll = 0.0;
		*yaw = atan2(-r[1], r[4]);
	} else {
		*roll = atan2(r[7], r[8]);
		*yaw = atan2(r[3], r[0]);
	}
}

bool kin_rot_valid(const double r[9], double tol)
{
	for (int i = 0; i < 9; i++)
		if (!isfinite(r[i]))
			return false;
	if (!(tol >= 0.0))
		return false;
	for (int i = 0; i < 3; i++) {
		for (int j = 0; j <= i; j++) { /* r r^T is symmetric */
			const double d = r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] +
					 r[3 * i + 2] * r[3 * j + 2] - (i == j ? 1.0 : 0.0);
			if (!(fabs(d) <= tol))
				return false;
		}
	}
	return fabs(kin_m3_det(r) - 1.0) <= tol;
}

double kin_wrap_pi(double a)
{
	if (a > -KIN_PI && a <= KIN_PI)
		return a;
	const double w = a - 2.0 * KIN_PI * floor((a + KIN_PI) / (2.0 * KIN_PI));
	return w <= -KIN_PI ? w + 2.0 * KIN_PI : (w > KIN_PI ? w - 2.0 * KIN_PI : w);
}

void kin_m3_identity(double r[9])
{
	for (int i = 0; i < 9; i++)
		r[i] = (i % 4 == 0) ? 1.0 : 0.0;
}

void kin_m3_mul(const double a[9], const double b[9], double c[9])
{
	const double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3], b4 = b[4], b5 = b[5];
	const double b6 = b[6], b7 = b[7], b8 = b[8];
	for (int i = 0; i < 3; i++) {
		const double x = a[3 * i], y = a[3 * i + 1], z = a[3 * i + 2];
		c[3 * i] = x * b0 + y * b3 + z * b6;
		c[3 * i + 1] = x * b1 + y * b4 + z * b7;
		c[3 * i + 2] = x * b2 + y * b5 + z * b8;
	}
}

void kin_m3_tmul(const double a[9], const double b[9], double c[9])
{
	double o[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			o[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
	for (int i = 0; i < 9; i++)
		c[i] = o[i];
}

void kin_m3_transpose(const double a[9], double t[9])
{
	double o[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			o[3 * j + i] = a[3 * i + j];
	for (int i = 0; i < 9; i++)
		t[i] = o[i];
}

double kin_m3_det(const double r[9])
{
	return r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
	       r[2] * (r[3] * r[7] - r[4] * r[6]);
}

/* pi/2 in three parts of 33 bits each (k * part exact for |k| < 2^20) and
 * 2/pi */
#define KIN_PIO2_1 1.57079632673412561417e+00
#define KIN_PIO2_2 6.07710050630396597660e-11
#define KIN_PIO2_3 2.02226624871116645580e-21
#define KIN_PIO2_3T 8.47842766036889956997e-32
#define KIN_2_PI 6.36619772367581382433e-01

/* sin and cos of r in [-pi/4, pi/4] (plus rounding): Taylor to x^15 and x^16
 * (the next terms are below 5e-17 and 3e-18), Horner in r^2 */
static void sincos_kernel(double r, double *s, double *c)
{
	const double z = r * r;
	const double ps = -1.0 / 6.0 +
			  z * (1.0 / 120.0 +
			       z * (-1.0 / 5040.0 +
				    z * (1.0 / 362880.0 +
					 z * (-1.0 / 39916800.0 +
					      z * (1.0 / 6227020800.0 +
						   z * (-1.0 / 1307674368000.0))))));
	const double pc = 1.0 / 24.0 +
			  z * (-1.0 / 720.0 +
			       z * (1.0 / 40320.0 +
				    z * (-1.0 / 3628800.0 +
					 z * (1.0 / 479001600.0 +
					      z * (-1.0 / 87178291200.0 +
						   z * (1.0 / 20922789888000.0))))));
	*s = r + r * z * ps;
	*c = 1.0 - 0.5 * z + z * z * pc;
}

void kin_sincos(double x, double *s, double *c)
{
	if (!(fabs(x) <= 1e5)) {
		*s = sin(x);
		*c = cos(x);
		return;
	}
	double sr, cr;
	if (fabs(x) <= 0.78539816339744830962) {
		sincos_kernel(x, s, c);
		if (x == 0.0)
			*s = x; /* sin(-0) = -0 */
		return;
	}
	const double fk = x * KIN_2_PI;
	const long k = (long)(fk < 0.0 ? fk - 0.5 : fk + 0.5);
	const double kd = (double)k;
	/* r = x - k pi/2 as hi + lo: k times each part is exact and so is the
	 * first subtraction (x is near k pi/2); lo carries what rounding hi lost */
	const double w = (x - kd * KIN_PIO2_1) - kd * KIN_PIO2_2;
	const double hi = w - kd * KIN_PIO2_3, lo = (w - hi) - kd * KIN_PIO2_3 - kd * KIN_PIO2_3T;
	sincos_kernel(hi, &sr, &cr);
	/* first order in lo (|lo| < 1e-20 relative): sin(hi + lo) = sin + lo cos */
	const double s0 = sr;
	sr += lo * cr;
	cr -= lo * s0;
	switch (k & 3) {
	case 0:
		*s = sr, *c = cr;
		break;
	case 1:
		*s = cr, *c = -sr;
		break;
	case 2:
		*s = -sr, *c = -cr;
		break;
	default:
		*s = -cr, *c = sr;
		break;
	}
}

/* atan(k / 8), k = 0..8, as hi + lo (lo: the rest, below an ulp of hi) */
static const double kin_atan_hi[9] = {0.0,
				      0.12435499454676144,
				      0.24497866312686414,
				      0.35877067027057225,
				      0.4636476090008061,
				      0.5585993153435624,
				      0.6435011087932844,
				      0.7188299996216245,
				      0.7853981633974483};
static const double kin_atan_lo[9] = {0.0,
				      -3.1253241424539383e-18,
				      1.0698755618734451e-17,
				      -2.4623815582638635e-17,
				      2.2698777452961687e-17,
				      -5.4556305485916264e-18,
				      1.5834785051444286e-17,
				      -2.1478388444456983e-17,
				      3.061616997868383e-17};
#define KIN_PIO2_HI 1.5707963267948966
#define KIN_PIO2_LO 6.123233995736766e-17
#define KIN_PI_HI 3.141592653589793
#define KIN_PI_LO 1.2246467991473532e-16

double kin_atan2(double y, double x)
{
	const double ax = fabs(x), ay = fabs(y);
	if (!(ax > 0.0 && ay > 0.0) || !(ax <= 1e300 && ay <= 1e300))
		return atan2(y, x);
	const bool swap = ay > ax;
	const double t = swap ? ax / ay : ay / ax; /* in [0, 1] */
	const int k = (int)(t * 8.0 + 0.5);
	const double ck = (double)k * 0.125;
	/* atan t = atan(k/8) + atan u, |u| <= 1/16 */
	const double u = k == 0 ? t : (t - ck) / (1.0 + t * ck);
	const double z = u * u;
	const double pu = u - u * z * (1.0 / 3.0 -
				       z * (1.0 / 5.0 -
					    z * (1.0 / 7.0 - z * (1.0 / 9.0 - z * (1.0 / 11.0 - z * (1.0 / 13.0))))));
	double a = kin_atan_hi[k] + (kin_atan_lo[k] + pu);
	if (swap)
		a = (KIN_PIO2_HI - a) + KIN_PIO2_LO;
	if (x < 0.0)
		a = (KIN_PI_HI - a) + KIN_PI_LO;
	return y < 0.0 ? -a : a;
}
