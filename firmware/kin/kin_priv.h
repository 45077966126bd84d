/*
 * kin_priv.h — helpers shared by the kin sources (not part of the API).
 */
#ifndef KIN_PRIV_H
#define KIN_PRIV_H

#include "kin/kin.h"

/* 3x3 row-major: c = a b, c = a^T b (c may alias a or b), t = a^T */
void kin_m3_identity(double r[9]);
void kin_m3_mul(const double a[9], const double b[9], double c[9]);
void kin_m3_tmul(const double a[9], const double b[9], double c[9]);
void kin_m3_transpose(const double a[9], double t[9]);
double kin_m3_det(const double r[9]);
/* a in (-pi, pi] */
double kin_wrap_pi(double a);
/* *s = sin(x), *c = cos(x) within an ulp or so (Taylor polynomials on
 * [-pi/4, pi/4] after a three-part Cody-Waite reduction by pi/2); beyond
 * |x| > 1e5, and for non-finite x, from <math.h> */
void kin_sincos(double x, double *s, double *c);
/* atan2(y, x) within an ulp or so (the ratio reduced to within 1/16 of k/8,
 * whose arctangents are tabulated in two parts, then Taylor to u^13); a zero
 * or non-finite argument goes to <math.h> (its signed zeros and infinities) */
double kin_atan2(double y, double x);

/* FK of the last joint's frame and, when axes/origins are not NULL, each
 * joint's axis and origin in base coordinates (for the Jacobian). q finite. */
void kin_chain(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *last,
	       double axes[KIN_NJ][3], double origins[KIN_NJ][3]);

/* kin_fk at q (finite) given c[k] = cos q[k], sn[k] = sin q[k] (used for a
 * model kin_model_setup accepted) */
void kin_fk_sc(const kin_model_t *m, const double q[KIN_NJ], const double c[KIN_NJ], const double sn[KIN_NJ],
	       kin_frame_t *tool);

/* the Jacobian and the tool frame at q in one pass (q finite) */
void kin_jacobian_tool(const kin_model_t *m, const double q[KIN_NJ], double jac[6 * KIN_NJ], kin_frame_t *tool);

/* sigma_min of the Jacobian is exact (the SVD's) below this; at or above
 * it, kin_ik and kin_ik_step report this bound, proven by kin_sigma_at_least */
#define KIN_SIGMA_CERT 0.02

/* true when the smallest singular value of jac (row-major 6 x KIN_NJ, as
 * kin_jacobian) is at least tau (> 0): an LDL^T factorization of
 * jac^T jac - tau^2 (1 + 1e-9) I has only positive pivots */
bool kin_sigma_at_least(const double jac[6 * KIN_NJ], double tau);
/* a lower bound of the smallest singular value of the Jacobian at q from
 * the closed form's measures (|sin q5|, the planar arm's singular value,
 * the wrist centre's distance from axis 1): no Jacobian needed. For a model
 * kin_model_setup accepted; q finite. */
double kin_sigma_lower(const kin_model_t *m, const double q[KIN_NJ]);
/* the smallest singular value of jac by the one-sided Jacobi SVD */
double kin_sigma_min_svd(const double jac[6 * KIN_NJ]);

#endif /* KIN_PRIV_H */
