// primo::plant — gripper and conveyor (see cell.hpp).
#include "main/cell.hpp"

#include <cmath>

namespace primo::plant {

void Conveyor::eval(double t, double *s, double *v) const
{
	const double tau = t > t0_ ? t - t0_ : 0.0;
	const double dv = v1_ - v0_;
	if (tau < ramp_) {
		// v = v0 + dv sin^2(pi tau / 2T); s = s0 + v0 tau + dv (tau/2 - T sin(pi tau/T) / (2 pi))
		const double x = M_PI * tau / ramp_;
		const double sn = std::sin(0.5 * x);
		*v = v0_ + dv * sn * sn;
		*s = s0_ + v0_ * tau + dv * (0.5 * tau - ramp_ * std::sin(x) / (2.0 * M_PI));
	} else {
		*v = v1_;
		*s = s0_ + v0_ * ramp_ + 0.5 * dv * ramp_ + v1_ * (tau - ramp_);
	}
}

void Conveyor::advance(double t)
{
	if (end_)
		return;
	double s, v;
	eval(t, &s, &v);
	if (s >= len_) {
		s = len_;
		v = 0;
		end_ = true;
	}
	s_ = s;
	v_ = v;
}

void Conveyor::run(bool on, double t)
{
	if (on == on_)
		return;
	advance(t);
	on_ = on;
	if (end_)
		return;
	t0_ = t;
	s0_ = s_;
	v0_ = v_;
	v1_ = on ? vset_ : 0.0;
}

}  // namespace primo::plant
