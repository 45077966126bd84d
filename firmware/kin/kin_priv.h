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

/* FK of the last joint's frame and, when axes/origins are not NULL, each
 * joint's axis and origin in base coordinates (for the Jacobian). q finite. */
void kin_chain(const kin_model_t *m, const double q[KIN_NJ], kin_frame_t *last,
	       double axes[KIN_NJ][3], double origins[KIN_NJ][3]);

/* the Jacobian and the tool frame at q in one pass (q finite) */
void kin_jacobian_tool(const kin_model_t *m, const double q[KIN_NJ], double jac[6 * KIN_NJ], kin_frame_t *tool);

#endif /* KIN_PRIV_H */
