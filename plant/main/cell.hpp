// primo::plant — the cell's actuators behind the I/O node (issue 9): the
// gripper/tool on do1 and the conveyor on do2, as plain state machines in
// simulated time (no ODE, no CANopen: the Plant moves the scene's kinematic
// workpiece from Conveyor::travel_m() and feeds the inputs to node 18).
#pragma once

#include <cstdint>

namespace primo::plant {

/// The gripper/tool: do1 = close (tool on). It takes `actuation_steps`
/// physics steps (50 ms) to close and as many to open; a reversal on the way
/// goes back from where it is. closed() — din1 — rises when it is fully
/// closed and falls when it is fully open again: both edges of din1 follow
/// do1's edges by the actuation time.
class Gripper {
public:
	explicit Gripper(unsigned actuation_steps = 400) : n_(actuation_steps ? actuation_steps : 1) {}
	/// One physics step with the command cmd (true = close).
	void step(bool cmd)
	{
		if (cmd && k_ < n_)
			k_++;
		else if (!cmd && k_ > 0)
			k_--;
		if (k_ == n_)
			closed_ = true;
		else if (k_ == 0)
			closed_ = false;
	}
	bool closed() const { return closed_; }
	/// 0 = open .. 1 = closed.
	double position() const { return static_cast<double>(k_) / n_; }
	void reset() { k_ = 0, closed_ = false; }

private:
	unsigned n_;
	unsigned k_ = 0;
	bool closed_ = false;
};

/// The conveyor belt: run(true) accelerates to speed_m_s with a sin^2 ramp
/// of ramp_s (jerk-limited: the acceleration starts and ends at 0),
/// run(false) decelerates the same way; a command during a ramp starts a new
/// ramp from the present speed. The travel (m, from the start position) is
/// integrated in closed form, so it does not drift with the step; at
/// travel_m it stops for good (at_end(), speed 0). Times in s.
class Conveyor {
public:
	Conveyor() = default;
	Conveyor(double travel_m, double speed_m_s, double ramp_s) : len_(travel_m), vset_(speed_m_s), ramp_(ramp_s) {}

	/// The command at time t (s, not before the last call's t).
	void run(bool on, double t);
	/// State at time t (s, not before the last call's t).
	void advance(double t);

	double travel_m() const { return s_; }
	double speed_m_s() const { return v_; }
	/// din3: the workpiece reached the end of the travel.
	bool at_end() const { return end_; }
	/// din4: running at the set speed (do2 on, ramp done, not at the end).
	bool running() const { return on_ && !end_ && v_ == vset_; }
	bool commanded() const { return on_; }
	double set_speed_m_s() const { return vset_; }
	double ramp_s() const { return ramp_; }
	double length_m() const { return len_; }

private:
	void eval(double t, double *s, double *v) const;

	double len_ = 0, vset_ = 0, ramp_ = 0;
	bool on_ = false, end_ = false;
	// the ramp in progress (or the last one): from (t0_, s0_, v0_) to v1_
	double t0_ = 0, s0_ = 0, v0_ = 0, v1_ = 0;
	double s_ = 0, v_ = 0;
};

}  // namespace primo::plant
