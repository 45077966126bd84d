/*
 * otg_brake.c — the brake from a start beyond the limits, and the
 * breakpoints of the cruise-velocity axis steps 1 and 2 share.
 *
 * Everything is bounded: fixed sample counts per family and a fixed maximum
 * of root-finding iterations.
 */
#include "otg_dof_impl.h"

/* ---- brake ------------------------------------------------------------ */

static void brake_add(otg_dof_problem_t *pr, double t, double J)
{
	if (!(t > 0.0) || pr->nbrake >= 2)
		return;
	pr->tb[pr->nbrake] = t;
	pr->jb[pr->nbrake] = J;
	pr->nbrake++;
	otg_integ(t, J, &pr->pb, &pr->vb, &pr->ab);
}

/* Velocity brake towards vlim (s = +1: from above vmax, -1: below vmin). */
static void brake_velocity(otg_dof_problem_t *pr, double s)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax;
	const double vlim = s > 0.0 ? l->vmax : l->vmin;
	const double alim = s > 0.0 ? l->amin : l->amax; /* the braking limit */
	/* in the mirrored frame (s*v, s*a) the velocity is too high */
	const double v = s * pr->vb, a = s * pr->ab, vl = s * vlim, al = s * alim;
	const double vo = s * (s > 0.0 ? l->vmin : l->vmax); /* the other limit */
	const double disc = a * a + 2.0 * j * (v - vl);
	double tc = disc >= 0.0 ? (a + sqrt(disc)) / j : 0.0;
	/* stop braking where raising a to 0 would just reach the other limit */
	const double disc2 = 0.5 * a * a + j * (v - vo);
	if (disc2 >= 0.0)
		tc = dmin(tc, (a + sqrt(disc2)) / j);
	const double ta = (a - al) / j;
	if (tc <= ta) {
		brake_add(pr, tc, -s * j);
		return;
	}
	brake_add(pr, ta, -s * j);
	const double v1 = s * pr->vb;
	const double vend = dmax(vl, vo + al * al / (2.0 * j));
	if (v1 > vend)
		brake_add(pr, (v1 - vend) / -al, 0.0);
}

int otg_brk_points(const otg_dof_problem_t *pr, double *x);

/* The fields steps 1 and 2 share, on first use: the time-optimal pulses
 * at velocity limit k (0: vmax, 1: vmin), the vp breakpoints (k = 2). */
void otg_dof_prepare(otg_dof_problem_t *pr, int k)
{
	if (k == 2) {
		if (pr->prep & 4u)
			return;
		pr->prep = (uint8_t)(pr->prep | 4u);
		pr->nbrk = (uint8_t)otg_brk_points(pr, pr->brk);
		return;
	}
	vpeval_t e;
	(void)otg_dof_prepare_vp(pr, k, &e);
}

bool otg_dof_prepare_vp(otg_dof_problem_t *pr, int k, vpeval_t *e)
{
	if (pr->prep & (1u << k))
		return false;
	pr->prep = (uint8_t)(pr->prep | (1u << k));
	pr->lim_ok[k] = otg_eval_vp(pr, k == 0 ? pr->lim.vmax : pr->lim.vmin, e);
	pr->lim_D[k] = pr->lim_ok[k] ? e->D : 0.0;
	pr->lim_Tp[k] = pr->lim_ok[k] ? e->Tp : 0.0;
	return pr->lim_ok[k];
}

void otg_dof_prepare_tol(otg_dof_problem_t *pr)
{
	if (pr->prep & 8u)
		return;
	pr->prep = (uint8_t)(pr->prep | 8u);
	pr->dist_tol = otg_dist_tol_of(pr);
}

static void prepare(otg_dof_problem_t *pr)
{
	pr->prep = 0;
	if (pr->velocity) {
		/* (the velocity interface has no cruise: unused) */
		pr->prep = 7;
		pr->nbrk = 0;
		pr->lim_ok[0] = pr->lim_ok[1] = false;
		pr->lim_D[0] = pr->lim_D[1] = pr->lim_Tp[0] = pr->lim_Tp[1] = 0.0;
	}
}

void otg_dof_brake(otg_dof_problem_t *pr)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax;
	pr->nbrake = 0;
	pr->pb = pr->p0;
	pr->vb = pr->v0;
	pr->ab = pr->a0;
	for (int k = 0; k < 2 && pr->nbrake < 2; k++) {
		const double v = pr->vb, a = pr->ab;
		const double tolv = otg_vel_tol(l);
		if (!pr->velocity) {
			/* where the motion goes when a is brought to 0 decides first */
			const bool over = a > 0.0 && v + a * a / (2.0 * j) > l->vmax + tolv;
			const bool under = a < 0.0 && v - a * a / (2.0 * j) < l->vmin - tolv;
			const bool high = over || (!under && v > l->vmax + tolv);
			const bool low = under || (!over && v < l->vmin - tolv);
			if (high && !(a < l->amin)) {
				brake_velocity(pr, 1.0);
				continue;
			}
			if (low && !(a > l->amax)) {
				brake_velocity(pr, -1.0);
				continue;
			}
		}
		if (a > l->amax) {
			brake_add(pr, (a - l->amax) / j, -j);
			pr->ab = l->amax;
			continue;
		}
		if (a < l->amin) {
			brake_add(pr, (l->amin - a) / j, j);
			pr->ab = l->amin;
			continue;
		}
		break;
	}
	prepare(pr);
}

/* ---- step 1 ----------------------------------------------------------- */

int otg_brk_points(const otg_dof_problem_t *pr, double *x)
{
	const otg_lim_t *l = &pr->lim;
	const double j = l->jmax, a0 = pr->ab, at = pr->at;
	double c[NBRK];
	c[0] = l->vmin;
	c[1] = l->vmax;
	c[2] = pr->vb + a0 * fabs(a0) / (2.0 * j);
	c[3] = pr->vb + (2.0 * l->amax * l->amax - a0 * a0) / (2.0 * j);
	c[4] = pr->vb - (2.0 * l->amin * l->amin - a0 * a0) / (2.0 * j);
	c[5] = pr->vt - at * fabs(at) / (2.0 * j);
	c[6] = pr->vt - (2.0 * l->amax * l->amax - at * at) / (2.0 * j);
	c[7] = pr->vt + (2.0 * l->amin * l->amin - at * at) / (2.0 * j);
	/* sorted and distinct: vmin first, the switches within the limits
	 * by insertion, vmax last (the ends of every other one); a value
	 * equal to one before it is left out (the first of equal ones stays,
	 * as a pass over the sorted values keeping each one above the last
	 * kept would have it) */
	int n = 0;
	x[n++] = c[0];
#pragma GCC unroll 6
	for (int i = 2; i < NBRK; i++) {
		if (!(c[i] >= l->vmin && c[i] <= l->vmax))
			continue;
		int k = n;
		while (k > 0 && x[k - 1] > c[i]) {
			x[k] = x[k - 1];
			k--;
		}
		if (k > 0 && x[k - 1] == c[i]) {
			/* (rare) the values moved up go back */
			for (int m = k; m < n; m++)
				x[m] = x[m + 1];
			continue;
		}
		x[k] = c[i];
		n++;
	}
	if (c[1] > x[n - 1])
		x[n++] = c[1];
	return n;
}

/* Sample points on [vmin, vmax], refined between the breakpoints. */
int otg_sample_points(const otg_dof_problem_t *pr, double *xs)
{
	double b[NBRK];
	const int nb = otg_brk_points(pr, b);
	int n = 0;
	for (int i = 0; i < nb; i++) {
		if (i > 0)
			for (int s = 1; s < NSUB; s++)
				xs[n++] = b[i - 1] + (b[i] - b[i - 1]) * (double)s / (double)NSUB;
		xs[n++] = b[i];
	}
	return n;
}
