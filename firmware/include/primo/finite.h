/*
 * primo/finite.h — is every element of a vector finite (no NaN, no
 * infinity)? Shared by the control cycle's checks (firmware/app, firmware/ctrl).
 */
#ifndef PRIMO_FINITE_H
#define PRIMO_FINITE_H

#include <math.h>
#include <stdbool.h>

static inline bool primo_finite_n(const double *v, int n)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(v[i]))
			return false;
	return true;
}

#endif /* PRIMO_FINITE_H */
