/*
 * tests/otg/bench_vs_ruckig.cpp — primo's otg_calculate() and Ruckig's
 * Ruckig<DOF>::calculate() side by side on the same inputs (run by
 * tests/bench/30-otg.sh, which builds Ruckig 0.19.4 from its PyPI source
 * distribution into build/ as a benchmark reference only: it never enters
 * the firmware or anything shipped). Prints figures, asserts nothing.
 *
 *   otg_vs_ruckig --class C --dofs D [--inputs N] [--repeat R] [--seed S]
 *       per input R calls of each, alternating (primo, ruckig, primo, ...),
 *       the median of each; one line "class=C dofs=D inputs=N primo_mean=..
 *       primo_p99=.. primo_max=.. ruckig_mean=.. ruckig_p99=.. ruckig_max=..
 *       primo_fail=.. ruckig_fail=.. primo_shorter=.. primo_longer=..
 *       (durations more than 1e-8 max(1, T) apart; BENCH_SHOW_DIFF=1 prints
 *       them to stderr) worst=<otg-solve line of primo's slowest input>"
 *       With --worst W: then W lines "worst_input rank=.. input=Q
 *       primo_us=.. ruckig_us=.. ratio=.. line=<otg-solve line>", primo's
 *       W slowest inputs, slowest first (Q: the input's index, for --pick)
 *   otg_vs_ruckig --class C --dofs D --count N --impl primo|ruckig [--pick Q]
 *       N calls of one of them on N inputs, no timing: for callgrind
 *       (--toggle-collect=loop_primo or loop_ruckig; instructions per
 *       call = Ir / N); with --pick Q, the N calls all on input Q of the
 *       timed run's sequence (the same seed): one input's instructions
 *
 * Classes (random limits vmax, amax in [0.5, 5], jmax in [0.5, 10] per DOF):
 *   rest      rest to rest
 *   to_rest   moving (v0, a0 within the limits) -> target at rest
 *   moving    moving -> moving target (vt, at != 0, feasible)
 *   beyond    starts beyond the limits (|v0| up to 1.6 vmax, |a0| up to 1.6
 *             amax in half of the DOFs) -> moving target
 *   phase     phase synchronization: p_t - p_0, v_0, a_0 collinear, target
 *             at rest
 *   velocity  velocity interface, moving -> (vt, at)
 *   cycle     the state of a moving -> moving motion at a random whole ms
 *             along primo's trajectory (a closed loop re-plans every 1 ms
 *             from there with the same target)
 *   mp        a Manipulation Primitive's plan: the DOFs it moves go from a
 *             moving state to a target at rest, the others (each but the
 *             first with probability 1/2) are at rest on their targets, as
 *             most DOFs of an MP's task frame are
 * The time is taken with the monotonic clock around each call, pinned to
 * the CPU the process runs on (sched_setaffinity).
 */
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <sched.h>
#include <time.h>

#include <ruckig/ruckig.hpp>

extern "C" {
#include "otg/otg.h"
}

namespace {

struct Rng {
	uint64_t s;
	uint64_t next()
	{
		uint64_t z = (s += 0x9E3779B97F4A7C15ull);
		z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
		z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
		return z ^ (z >> 31);
	}
	double uni(double lo, double hi)
	{
		return lo + (hi - lo) * (double)(next() >> 11) * (1.0 / 9007199254740992.0);
	}
};

enum Klass { REST, TO_REST, MOVING, BEYOND, PHASE, VELOCITY, CYCLE, MP, NKLASS };
const char *const klass_names[NKLASS] = { "rest", "to_rest", "moving", "beyond", "phase", "velocity", "cycle", "mp" };

void limits(Rng &r, otg_input_t *in, int i)
{
	in->vmax[i] = r.uni(0.5, 5.0);
	in->amax[i] = r.uni(0.5, 5.0);
	in->jmax[i] = r.uni(0.5, 10.0);
}

/* v0, a0 within the limits, no unavoidable overshoot */
void moving_start(Rng &r, otg_input_t *in, int i)
{
	const double vh = in->vmax[i], ah = in->amax[i], j = in->jmax[i];
	in->v0[i] = r.uni(-vh, vh);
	const double hi = std::min(ah, std::sqrt(2.0 * j * (vh - in->v0[i])));
	const double lo = std::min(ah, std::sqrt(2.0 * j * (vh + in->v0[i])));
	in->a0[i] = r.uni(-lo, hi);
}

void moving_target(Rng &r, otg_input_t *in, int i)
{
	const double vh = in->vmax[i], ah = in->amax[i], j = in->jmax[i];
	in->vt[i] = r.uni(-vh, vh);
	const double room = std::min(vh - in->vt[i], vh + in->vt[i]);
	const double am = std::min(ah, std::sqrt(2.0 * j * room));
	in->at[i] = r.uni(-am, am);
}

void gen(Rng &r, Klass k, uint8_t ndof, otg_input_t *in)
{
	otg_input_init(in, ndof);
	if (k == PHASE) {
		in->sync = OTG_SYNC_PHASE;
		double u[OTG_MAX_DOF], n2 = 0.0;
		for (int i = 0; i < ndof; i++) {
			u[i] = r.uni(-1.0, 1.0);
			n2 += u[i] * u[i];
		}
		const double d = r.uni(0.5, 6.0), v = r.uni(-1.0, 1.0), a = r.uni(-1.0, 1.0);
		for (int i = 0; i < ndof; i++) {
			in->vmax[i] = in->amax[i] = 5.0;
			in->jmax[i] = 10.0;
			const double ui = u[i] / std::sqrt(n2);
			in->p0[i] = r.uni(-4.0, 4.0);
			in->pt[i] = in->p0[i] + d * ui;
			in->v0[i] = v * ui;
			in->a0[i] = a * ui;
		}
		return;
	}
	if (k == VELOCITY)
		in->iface = OTG_IFACE_VELOCITY;
	for (int i = 0; i < ndof; i++) {
		limits(r, in, i);
		in->p0[i] = r.uni(-4.0, 4.0);
		in->pt[i] = r.uni(-4.0, 4.0);
		if (k == MP && i > 0 && (r.next() & 1u)) {
			in->pt[i] = in->p0[i]; /* held: at rest on its target */
			continue;
		}
		if (k != REST)
			moving_start(r, in, i);
		if (k == MOVING || k == BEYOND || k == VELOCITY || k == CYCLE)
			moving_target(r, in, i);
		if (k == BEYOND && (r.next() & 1u)) {
			const double s = (r.next() & 1u) ? 1.0 : -1.0;
			in->v0[i] = s * in->vmax[i] * r.uni(1.0, 1.6);
			in->a0[i] = in->amax[i] * r.uni(-1.6, 1.6);
		}
	}
	if (k == CYCLE) {
		static otg_traj_t tr;
		if (otg_calculate(in, &tr) != 0)
			return;
		const double t = 0.001 * std::floor(r.uni(0.0, tr.duration_s) / 0.001);
		otg_state_t s;
		otg_traj_at(&tr, t, &s);
		for (int i = 0; i < ndof; i++) {
			in->p0[i] = s.p[i];
			in->v0[i] = s.v[i];
			in->a0[i] = s.a[i];
		}
	}
}

template<size_t D> struct RuckigCase {
	ruckig::Ruckig<D> otg;
	ruckig::InputParameter<D> input;
	ruckig::Trajectory<D> traj;

	void set(const otg_input_t *in)
	{
		for (size_t i = 0; i < D; i++) {
			input.current_position[i] = in->p0[i];
			input.current_velocity[i] = in->v0[i];
			input.current_acceleration[i] = in->a0[i];
			input.target_position[i] = in->pt[i];
			input.target_velocity[i] = in->vt[i];
			input.target_acceleration[i] = in->at[i];
			input.max_velocity[i] = in->vmax[i];
			input.max_acceleration[i] = in->amax[i];
			input.max_jerk[i] = in->jmax[i];
		}
		input.control_interface = in->iface == OTG_IFACE_VELOCITY ? ruckig::ControlInterface::Velocity
									   : ruckig::ControlInterface::Position;
		input.synchronization = in->sync == OTG_SYNC_PHASE ? ruckig::Synchronization::Phase
								   : ruckig::Synchronization::Time;
	}
	bool calc()
	{
		const ruckig::Result res = otg.calculate(input, traj);
		return res == ruckig::Result::Working || res == ruckig::Result::Finished;
	}
};

double now_ns()
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

double pct(std::vector<double> v, double q)
{
	std::sort(v.begin(), v.end());
	const size_t k = (size_t)std::min((double)(v.size() - 1), std::floor(q * (double)(v.size() - 1) + 0.5));
	return v[k];
}

double mean(const std::vector<double> &v)
{
	double s = 0.0;
	for (double x : v)
		s += x;
	return s / (double)v.size();
}

void put_line(std::string &o, const otg_input_t *in)
{
	char b[64];
	auto arr = [&](const char *key, const double *x) {
		o += o.empty() ? "{\"" : ",\"";
		o += key;
		o += "\":[";
		for (int i = 0; i < in->ndof; i++) {
			snprintf(b, sizeof b, "%s%.17g", i ? "," : "", x[i]);
			o += b;
		}
		o += "]";
	};
	arr("p0", in->p0);
	arr("v0", in->v0);
	arr("a0", in->a0);
	arr("pt", in->pt);
	arr("vt", in->vt);
	arr("at", in->at);
	arr("vmax", in->vmax);
	arr("amax", in->amax);
	arr("jmax", in->jmax);
	if (in->sync == OTG_SYNC_PHASE)
		o += ",\"sync\":\"phase\"";
	if (in->iface == OTG_IFACE_VELOCITY)
		o += ",\"interface\":\"velocity\"";
	o += "}";
}

otg_traj_t g_tr;

} // namespace

/* the loops callgrind counts (--toggle-collect) */
extern "C" __attribute__((noinline)) int loop_primo(const otg_input_t *ins, size_t n)
{
	int bad = 0;
	for (size_t k = 0; k < n; k++)
		bad += otg_calculate(&ins[k], &g_tr) != 0;
	return bad;
}

template<size_t D> __attribute__((noinline)) int loop_ruckig_t(RuckigCase<D> *rc, size_t n)
{
	int bad = 0;
	for (size_t k = 0; k < n; k++)
		bad += !rc[k].calc();
	return bad;
}

extern "C" __attribute__((noinline)) int loop_ruckig(void *rc, size_t n, int dofs);

template<size_t D> int run(Klass k, unsigned long inputs, unsigned long repeat, uint64_t seed, unsigned long count,
			   const char *impl, long pick, unsigned long nworst)
{
	Rng r{ seed * 0x100000001B3ull + (uint64_t)k * 7919u + D };
	if (count > 0) {
		std::vector<otg_input_t> ins(count);
		std::vector<RuckigCase<D>> rcs(std::strcmp(impl, "ruckig") == 0 ? count : 0);
		if (pick >= 0) {
			/* input pick of the sequence, count times */
			otg_input_t one;
			for (long q = 0; q <= pick; q++)
				gen(r, k, (uint8_t)D, &one);
			for (unsigned long q = 0; q < count; q++)
				ins[q] = one;
		} else {
			for (unsigned long q = 0; q < count; q++)
				gen(r, k, (uint8_t)D, &ins[q]);
		}
		for (unsigned long q = 0; q < rcs.size(); q++)
			rcs[q].set(&ins[q]);
		const int bad = rcs.empty() ? loop_primo(ins.data(), count) : loop_ruckig(rcs.data(), count, (int)D);
		printf("calls=%lu failed=%d\n", count, bad);
		return 0;
	}
	std::vector<double> tp, trk;
	tp.reserve(inputs);
	trk.reserve(inputs);
	unsigned long pf = 0, rf = 0, shorter = 0, longer = 0;
	double worst = -1.0;
	std::string worst_line;
	struct Slow {
		double p, r;
		unsigned long q;
		std::string line;
	};
	std::vector<Slow> slow; /* the nworst slowest, slowest first */
	RuckigCase<D> rc;
	std::vector<double> sp(repeat), sr(repeat);
	for (unsigned long q = 0; q < inputs; q++) {
		otg_input_t in;
		gen(r, k, (uint8_t)D, &in);
		rc.set(&in);
		bool okp = true, okr = true;
		for (unsigned long k2 = 0; k2 < repeat; k2++) {
			double t0 = now_ns();
			okp = otg_calculate(&in, &g_tr) == 0;
			double t1 = now_ns();
			okr = rc.calc();
			double t2 = now_ns();
			sp[k2] = t1 - t0;
			sr[k2] = t2 - t1;
		}
		pf += !okp;
		rf += !okr;
		if (okp && okr) {
			const double tp0 = g_tr.duration_s, tr0 = rc.traj.get_duration();
			if (std::fabs(tp0 - tr0) > 1e-8 * std::max(1.0, tr0)) {
				if (std::getenv("BENCH_SHOW_DIFF")) {
					std::string l;
					put_line(l, &in);
					fprintf(stderr, "primo %.17g ruckig %.17g: %s\n", tp0, tr0, l.c_str());
				}
				(tp0 < tr0 ? shorter : longer)++;
			}
		}
		std::nth_element(sp.begin(), sp.begin() + (long)(repeat / 2), sp.end());
		std::nth_element(sr.begin(), sr.begin() + (long)(repeat / 2), sr.end());
		const double mp = sp[repeat / 2] * 1e-3, mr = sr[repeat / 2] * 1e-3;
		tp.push_back(mp);
		trk.push_back(mr);
		if (mp > worst) {
			worst = mp;
			worst_line.clear();
			put_line(worst_line, &in);
		}
		if (nworst > 0 && (slow.size() < nworst || mp > slow.back().p)) {
			Slow s{mp, mr, q, std::string()};
			put_line(s.line, &in);
			auto at = std::find_if(slow.begin(), slow.end(), [mp](const Slow &x) { return x.p < mp; });
			slow.insert(at, s);
			if (slow.size() > nworst)
				slow.pop_back();
		}
	}
	printf("class=%s dofs=%zu inputs=%lu primo_mean=%.3f primo_p99=%.3f primo_max=%.3f ruckig_mean=%.3f "
	       "ruckig_p99=%.3f ruckig_max=%.3f primo_fail=%lu ruckig_fail=%lu primo_shorter=%lu primo_longer=%lu worst=%s\n",
	       klass_names[k], D, inputs, mean(tp), pct(tp, 0.99), pct(tp, 1.0), mean(trk), pct(trk, 0.99),
	       pct(trk, 1.0), pf, rf, shorter, longer, worst_line.c_str());
	for (size_t i = 0; i < slow.size(); i++)
		printf("worst_input rank=%zu input=%lu primo_us=%.3f ruckig_us=%.3f ratio=%.2f line=%s\n", i + 1, slow[i].q,
		       slow[i].p, slow[i].r, slow[i].r > 0.0 ? slow[i].p / slow[i].r : 0.0, slow[i].line.c_str());
	return 0;
}

extern "C" __attribute__((noinline)) int loop_ruckig(void *rc, size_t n, int dofs)
{
	switch (dofs) {
	case 1: return loop_ruckig_t<1>((RuckigCase<1> *)rc, n);
	case 3: return loop_ruckig_t<3>((RuckigCase<3> *)rc, n);
	case 6: return loop_ruckig_t<6>((RuckigCase<6> *)rc, n);
	default: return loop_ruckig_t<7>((RuckigCase<7> *)rc, n);
	}
}

int main(int argc, char **argv)
{
	unsigned long dofs = 7, inputs = 2000, repeat = 21, count = 0, seed = 42, nworst = 0;
	long pick = -1;
	const char *impl = "primo";
	int k = -1;
	for (int i = 1; i + 1 < argc; i += 2) {
		const char *a = argv[i], *v = argv[i + 1];
		if (!std::strcmp(a, "--class")) {
			for (int q = 0; q < NKLASS; q++)
				if (!std::strcmp(v, klass_names[q]))
					k = q;
		} else if (!std::strcmp(a, "--impl")) {
			impl = v;
		} else {
			const unsigned long x = std::strtoul(v, nullptr, 10);
			if (!std::strcmp(a, "--dofs"))
				dofs = x;
			else if (!std::strcmp(a, "--inputs"))
				inputs = x;
			else if (!std::strcmp(a, "--repeat"))
				repeat = x;
			else if (!std::strcmp(a, "--count"))
				count = x;
			else if (!std::strcmp(a, "--seed"))
				seed = x;
			else if (!std::strcmp(a, "--worst"))
				nworst = x;
			else if (!std::strcmp(a, "--pick"))
				pick = (long)x;
		}
	}
	if (k < 0 || (dofs != 1 && dofs != 3 && dofs != 6 && dofs != 7) || inputs < 1 || repeat < 1) {
		fprintf(stderr, "usage: otg_vs_ruckig --class rest|to_rest|moving|beyond|phase|velocity|cycle "
				"--dofs 1|3|6|7 [--inputs N] [--repeat R] [--seed S] [--worst W] [--count N --impl primo|ruckig [--pick Q]]\n");
		return 2;
	}
	cpu_set_t set;
	CPU_ZERO(&set);
	CPU_SET(sched_getcpu(), &set);
	(void)sched_setaffinity(0, sizeof set, &set);
	const Klass kk = (Klass)k;
	switch (dofs) {
	case 1: return run<1>(kk, inputs, repeat, seed, count, impl, pick, nworst);
	case 3: return run<3>(kk, inputs, repeat, seed, count, impl, pick, nworst);
	case 6: return run<6>(kk, inputs, repeat, seed, count, impl, pick, nworst);
	default: return run<7>(kk, inputs, repeat, seed, count, impl, pick, nworst);
	}
}
