// primo-plant — the emulated cell on a CAN channel: six CiA 402 drives, an
// F/T sensor and a distance sensor (primo::plant::Plant) over the HAL.
// Run `primo-plant --help` for the options.
#include <poll.h>

#include <cerrno>
#include <memory>
#include <cinttypes>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <algorithm>
#include <exception>
#include <string>
#include <vector>

#include "hal/can.h"
#include "hal/can_text.h"
#include "main/plant.hpp"

using primo::plant::Plant;
using primo::plant::PlantConfig;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

const char kUsage[] =
	"usage: primo-plant --can CHANNEL [options]\n"
	"       primo-plant --write-eds DIR [options]\n"
	"\n"
	"The emulated cell: CiA 402 drives (node-IDs BASE..BASE+5) moving a 6-DOF arm in\n"
	"ODE, an F/T sensor node and a distance sensor node, on a HAL CAN channel.\n"
	"\n"
	"  --can SPEC          socketcan:IFNAME | simbus:PATH | loopback:N\n"
	"  --mode M            lockstep (default: physics advances one cycle per SYNC)\n"
	"                      | realtime (physics on the wall clock, SYNC exchanges PDOs)\n"
	"  --profile P         classic (default, CAN 2.0A) | fd (CAN FD + BRS PDOs)\n"
	"  --cycle-us N        expected SYNC period, 100..100000 (default 1000; 0x60C2)\n"
	"  --physics-hz N      physics rate, a multiple of the cycle rate (default 8000)\n"
	"  --urdf FILE         robot model (default: robot/rx60.urdf of the plant's data\n"
	"                      directory, " PRIMO_DATA_DIR ")\n"
	"  --scene FILE        scene (default: scene/table.scene there)\n"
	"  --node-base N       first drive node-ID, 1..122 (default 1)\n"
	"  --ft-id N           F/T sensor node-ID (default 16)\n"
	"  --dist-id N         distance sensor node-ID (default 17)\n"
	"  --io-id N           CiA 401 I/O node-ID: gripper do1/din1-2, conveyor do2/din3-4 (default 18)\n"
	"  --enc-id N          CiA 406 linear encoder node-ID of the conveyor (default 19)\n"
	"  --trace-cell        print the cell's events (gripper, part present, conveyor,\n"
	"                      error outputs) with the simulated time on stderr\n"
	"  --ft-noise F[,T]    F/T noise standard deviation, N (and N m; default 0)\n"
	"  --ft-bias B1,..,B6  F/T bias Fx Fy Fz (N) Tx Ty Tz (N m)\n"
	"  --seed N            seed of the sensor noise (default 1)\n"
	"  --q0 q1,..,q6       initial joint angles, rad (default all 0)\n"
	"  --heartbeat-ms N    producer heartbeat 0x1017 of every node, 0..65535 (default 100)\n"
	"  --log FILE          candump -L log of the frames received (rx) and sent (tx),\n"
	"                      line-buffered; timestamps in the channel's time base:\n"
	"                      simbus: the hub's epoch + bus time (as primo-bus --log),\n"
	"                      socketcan: the kernel's wall clock; a frame sent is\n"
	"                      stamped with the time of the frame it answers (lockstep)\n"
	"  --stats             print counters at exit\n"
	"  --quiet             no start-up line\n"
	"  --write-eds DIR     write primo-drive.eds, primo-ft.eds, primo-dist.eds,\n"
	"                      primo-io.eds, primo-enc.eds to DIR and exit\n"
	"  --help              this text\n"
	"\n"
	"Lockstep and heartbeats: until the first SYNC the nodes' timers (heartbeat,\n"
	"SDO timeout) run on the wall clock, so a standard master sees heartbeats;\n"
	"from the first SYNC on, time is simulated (one cycle per SYNC: a 100 ms\n"
	"heartbeat is sent every 100 SYNCs of 1 ms) and the timers restart there.\n"
	"\n"
	"Exit status: 0 ok (SIGINT/SIGTERM), 1 run-time failure (also: the bus closed\n"
	"the channel, e.g. the hub stopped or dropped the plant), 2 bad arguments.\n";

[[noreturn]] void bad(const std::string &msg)
{
	std::fprintf(stderr, "primo-plant: %s (see --help)\n", msg.c_str());
	std::exit(2);
}

long parse_int(const char *opt, const char *s, long lo, long hi)
{
	errno = 0;
	char *end = nullptr;
	const long v = std::strtol(s, &end, 0);
	if (errno || end == s || *end != '\0' || v < lo || v > hi)
		bad(std::string(opt) + ": expected an integer " + std::to_string(lo) + ".." + std::to_string(hi) +
		    ", got '" + s + "'");
	return v;
}

std::vector<double> parse_list(const char *opt, const char *s, size_t n_min, size_t n_max)
{
	std::vector<double> v;
	const char *p = s;
	for (;;) {
		errno = 0;
		char *end = nullptr;
		const double x = std::strtod(p, &end);
		if (errno || end == p || !(x == x) || x > 1e300 || x < -1e300)
			bad(std::string(opt) + ": expected " + std::to_string(n_min) +
			    (n_max != n_min ? ".." + std::to_string(n_max) : std::string()) +
			    " finite numbers separated by commas, got '" + s + "'");
		v.push_back(x);
		if (*end == '\0')
			break;
		if (*end != ',')
			bad(std::string(opt) + ": unexpected '" + std::string(1, *end) + "' in '" + s + "'");
		p = end + 1;
	}
	if (v.size() < n_min || v.size() > n_max)
		bad(std::string(opt) + ": expected " + std::to_string(n_min) +
		    (n_max != n_min ? ".." + std::to_string(n_max) : std::string()) + " numbers, got " +
		    std::to_string(v.size()) + " in '" + s + "'");
	return v;
}

uint64_t mono_ns()
{
	timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return static_cast<uint64_t>(ts.tv_sec) * 1000000000u + static_cast<uint64_t>(ts.tv_nsec);
}

uint64_t wall_ns()
{
	timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return static_cast<uint64_t>(ts.tv_sec) * 1000000000u + static_cast<uint64_t>(ts.tv_nsec);
}

/// The channel and the log. Frames to send wait in a fixed ring and go out
/// without blocking, so that the plant keeps reading while the bus is busy
/// (a SYNC burst: its answers queue here; the hub's back-pressure never
/// waits for a plant that waits for the hub).
struct Io {
	static constexpr size_t kRing = 16384;  ///< frames waiting for the channel
	hal_can_chan_t chan{};
	FILE *log = nullptr;
	uint64_t epoch_ns = 0;     ///< added to the channel's timestamps in the log
	uint64_t chan_ns = 0;      ///< channel time of the last frame received
	uint64_t send_errors = 0;  ///< frames lost: the channel refused them or the ring was full
	bool closed = false;       ///< the channel was closed by the other end
	std::vector<hal_can_frame_t> ring = std::vector<hal_can_frame_t>(kRing);
	size_t head = 0, count = 0;
	char logbuf[1 << 16];  ///< log lines not yet written (log_flush)
	size_t log_used = 0;

	void log_frame(const hal_can_frame_t &f, const char *dir, uint64_t ts)
	{
		if (!log)
			return;
		hal_can_frame_t c = f;
		c.ts_ns = epoch_ns + ts;
		char line[HAL_CAN_TEXT_MAX + 1];
		const int n = hal_can_text_format_log(line, sizeof line - 1, &c, dir);
		if (n > 0) {
			line[n] = '\n';
			if (log_used + static_cast<size_t>(n) + 1 > sizeof logbuf)
				log_flush();
			std::memcpy(logbuf + log_used, line, static_cast<size_t>(n) + 1);
			log_used += static_cast<size_t>(n) + 1;
		}
	}
	/// Writes the lines collected so far, whole, in one write: before frames
	/// are sent and before a wait, so the log has every frame up to a crash.
	void log_flush()
	{
		if (log && log_used > 0) {
			(void)std::fwrite(logbuf, 1, log_used, log);
			(void)std::fflush(log);
		}
		log_used = 0;
	}
	void received(const hal_can_frame_t &f)
	{
		if (f.ts_ns > chan_ns)
			chan_ns = f.ts_ns;
		log_frame(f, "rx", f.ts_ns);
	}
	void send(const hal_can_frame_t &f)
	{
		log_frame(f, "tx", chan_ns);
		if (count == kRing) {
			if (send_errors++ == 0)
				std::fprintf(stderr, "primo-plant: transmit queue full (%zu frames): frames lost\n", kRing);
			return;
		}
		ring[(head + count) % kRing] = f;
		count++;  // sent by the next flush(): what one received frame caused goes out at once
	}
	/// Sends what the channel takes now. Returns false when the channel closed.
	bool flush()
	{
		if (count > 0)
			log_flush();
		for (size_t guard = 0; count > 0 && !closed && guard <= kRing; guard++) {
			const size_t run = std::min(count, kRing - head);  // contiguous in the ring
			size_t sent = 0;
			const int r = hal_can_send_batch(&chan, &ring[head], run, 0, &sent);
			head = (head + sent) % kRing;
			count -= sent;
			if (r == 0)
				continue;
			if (r == PRIMO_EAGAIN || r == PRIMO_ETIMEDOUT)
				return true;
			if (r == PRIMO_ECLOSED) {
				closed = true;
				break;
			}
			send_errors++;  // refused (bus-off, invalid): counted, not retried
			head = (head + 1) % kRing;
			count--;
		}
		return !closed;
	}
	/// Waits up to timeout_ms for the channel to be readable, or writable
	/// while frames wait.
	void wait(int timeout_ms)
	{
		log_flush();
		const int fd = hal_can_get_fd(&chan);
		if (fd < 0) {
			if (count > 0) {
				timespec ts{0, 1000000};
				nanosleep(&ts, nullptr);
			}
			return;
		}
		pollfd p{fd, static_cast<short>(POLLIN | (count > 0 ? POLLOUT : 0)), 0};
		(void)poll(&p, 1, timeout_ms);
	}
};


void print_stats(const Plant &plant, const Io &io, uint64_t late, uint64_t cycles_rt, double worst_late_us)
{
	const auto &s = plant.stats();
	std::fprintf(stderr,
		     "primo-plant: simulated %.3f s: %" PRIu64 " SYNCs, %" PRIu64 " cycles, %" PRIu64
		     " physics steps; frames in %" PRIu64 ", out %" PRIu64 " (send errors %" PRIu64 ")\n",
		     static_cast<double>(plant.now_ns()) * 1e-9, s.syncs, s.cycles, s.physics_steps, s.frames_in,
		     s.frames_out, io.send_errors);
	std::fprintf(stderr,
		     "primo-plant: EMCY %" PRIu64 ", wrong-length RPDOs %" PRIu64 ", ignored frames %" PRIu64
		     ", SDO aborts %" PRIu64 ", non-finite physics %" PRIu64 ", torque clamps %" PRIu64 "\n",
		     s.emcy_sent, s.rpdo_length, s.ignored, s.sdo_aborts, s.physics_nonfinite, s.torque_clamps);
	std::fprintf(stderr,
		     "primo-plant: cell: outputs 0x%02X, inputs 0x%02X (%" PRIu64 " changes), gripper %s, conveyor travel %.6f m"
		     " at %.4f m/s%s\n",
		     plant.io_outputs(), plant.io_inputs(), s.io_tpdos,
		     plant.gripper().closed() ? "closed" : "open",
		     plant.conveyor().travel_m(), plant.conveyor().speed_m_s(),
		     plant.conveyor().at_end() ? " (at the end)" : "");
	if (cycles_rt)
		std::fprintf(stderr, "primo-plant: realtime: %" PRIu64 " cycles, %" PRIu64 " late (> half a cycle), worst lateness %.1f us\n",
			     cycles_rt, late, worst_late_us);
}

}  // namespace

int main(int argc, char **argv)
{
	PlantConfig cfg;
	const char *spec = nullptr, *log_path = nullptr, *eds_dir = nullptr;
	bool realtime = false, stats = false, quiet = false, urdf_given = false, scene_given = false;
	bool trace_cell = false;
	long seed = 1;
	for (int i = 1; i < argc; i++) {
		const std::string a = argv[i];
		auto val = [&]() -> const char * {
			if (i + 1 >= argc)
				bad(a + " needs a value");
			return argv[++i];
		};
		if (a == "--help" || a == "-h") {
			std::fputs(kUsage, stdout);
			return 0;
		} else if (a == "--can") {
			spec = val();
		} else if (a == "--mode") {
			const std::string m = val();
			if (m == "lockstep")
				realtime = false;
			else if (m == "realtime")
				realtime = true;
			else
				bad("--mode: expected lockstep or realtime, got '" + m + "'");
		} else if (a == "--profile") {
			const std::string p = val();
			if (p == "classic")
				cfg.fd = false;
			else if (p == "fd")
				cfg.fd = true;
			else
				bad("--profile: expected classic or fd, got '" + p + "'");
		} else if (a == "--cycle-us") {
			cfg.cycle_us = static_cast<uint32_t>(parse_int("--cycle-us", val(), 100, 100000));
		} else if (a == "--physics-hz") {
			cfg.physics_hz = static_cast<uint32_t>(parse_int("--physics-hz", val(), 1000, 100000));
		} else if (a == "--urdf") {
			cfg.urdf_path = val();
			urdf_given = true;
		} else if (a == "--scene") {
			cfg.scene_path = val();
			scene_given = true;
		} else if (a == "--node-base") {
			cfg.node_base = static_cast<uint8_t>(parse_int("--node-base", val(), 1, 122));
		} else if (a == "--ft-id") {
			cfg.ft_id = static_cast<uint8_t>(parse_int("--ft-id", val(), 1, 127));
		} else if (a == "--dist-id") {
			cfg.dist_id = static_cast<uint8_t>(parse_int("--dist-id", val(), 1, 127));
		} else if (a == "--io-id") {
			cfg.io_id = static_cast<uint8_t>(parse_int("--io-id", val(), 1, 127));
		} else if (a == "--enc-id") {
			cfg.enc_id = static_cast<uint8_t>(parse_int("--enc-id", val(), 1, 127));
		} else if (a == "--trace-cell") {
			trace_cell = true;
		} else if (a == "--ft-noise") {
			const auto v = parse_list("--ft-noise", val(), 1, 2);
			for (double x : v)
				if (x < 0)
					bad("--ft-noise: a standard deviation must be >= 0");
			cfg.ft.noise_force_n = v[0];
			cfg.ft.noise_torque_nm = v.size() > 1 ? v[1] : 0.0;
		} else if (a == "--ft-bias") {
			const auto v = parse_list("--ft-bias", val(), 6, 6);
			for (size_t k = 0; k < 6; k++)
				cfg.ft.bias[k] = v[k];
		} else if (a == "--seed") {
			seed = parse_int("--seed", val(), 0, 0x7FFFFFFF);
		} else if (a == "--q0") {
			cfg.q0 = parse_list("--q0", val(), 6, 6);
		} else if (a == "--heartbeat-ms") {
			cfg.heartbeat_ms = static_cast<uint16_t>(parse_int("--heartbeat-ms", val(), 0, 65535));
		} else if (a == "--log") {
			log_path = val();
		} else if (a == "--stats") {
			stats = true;
		} else if (a == "--quiet") {
			quiet = true;
		} else if (a == "--write-eds") {
			eds_dir = val();
		} else {
			bad("unknown option '" + a + "'");
		}
	}
	cfg.ft.seed = static_cast<uint64_t>(seed);
	cfg.distance.seed = static_cast<uint64_t>(seed) + 1;
	const std::string why = primo::plant::check_config(cfg);
	if (!why.empty())
		bad(why);
	if (!eds_dir && !spec)
		bad("--can CHANNEL is required");
	if (spec) {
		char msg[256] = "";
		if (hal_can_spec_check(spec, msg, sizeof msg) != 0)
			bad(std::string("--can: ") + msg);
	}

	if (!urdf_given)
		cfg.urdf_path = std::string(PRIMO_DATA_DIR) + "/robot/rx60.urdf";
	if (!scene_given)
		cfg.scene_path = std::string(PRIMO_DATA_DIR) + "/scene/table.scene";
	Io io;
	std::unique_ptr<Plant> plant;
	try {
		plant = std::make_unique<Plant>(cfg, [&io](const hal_can_frame_t &f) { io.send(f); });
	} catch (const std::exception &e) {
		std::fprintf(stderr, "primo-plant: %s\n", e.what());
		return 1;
	}
	if (trace_cell)
		plant->on_cell_trace([](uint64_t t_ns, const char *line) {
			std::fprintf(stderr, "primo-plant: t = %.3f s: %s\n", static_cast<double>(t_ns) * 1e-9, line);
		});
	if (eds_dir) {
		try {
			plant->write_eds_files(eds_dir);
		} catch (const std::exception &e) {
			std::fprintf(stderr, "primo-plant: %s\n", e.what());
			return 1;
		}
		if (!quiet)
			std::printf("primo-plant: wrote %s/primo-drive.eds, primo-ft.eds, primo-dist.eds, primo-io.eds, "
				    "primo-enc.eds\n", eds_dir);
		if (!spec)
			return 0;
	}

	hal_can_config_t hc{};
	hc.spec = spec;
	hc.client_name = "primo-plant";
	char msg[256] = "";
	if (hal_can_open_msg(&io.chan, &hc, msg, sizeof msg) != 0) {
		std::fprintf(stderr, "primo-plant: %s\n", msg);
		return 1;
	}
	if (log_path) {
		io.log = std::fopen(log_path, "w");
		if (!io.log) {
			std::fprintf(stderr, "primo-plant: cannot write %s: %s\n", log_path, std::strerror(errno));
			hal_can_close(&io.chan);
			return 1;
		}
		(void)setvbuf(io.log, nullptr, _IONBF, 0);  // whole lines from Io::logbuf
	}
	io.epoch_ns = hal_can_epoch_ns(&io.chan);
	if (std::strncmp(spec, "socketcan:", 10) == 0)
		io.chan_ns = wall_ns();  // kernel timestamps are wall-clock
	else if (std::strncmp(spec, "simbus:", 7) == 0)
		io.chan_ns = io.chan.u.sb.welcome_ns;  // the bus time the plant joined at
	struct sigaction sa{};
	sa.sa_handler = on_signal;
	sigemptyset(&sa.sa_mask);
	sigaction(SIGINT, &sa, nullptr);
	sigaction(SIGTERM, &sa, nullptr);
	std::signal(SIGPIPE, SIG_IGN);

	if (!quiet)
		std::fprintf(stderr,
			     "primo-plant: %s, %s profile, drives %u..%u, F/T %u, distance %u, I/O %u, encoder %u, cycle %u us, "
			     "physics %u Hz, on %s\n",
			     realtime ? "realtime" : "lockstep", cfg.fd ? "fd" : "classic", cfg.node_base,
			     cfg.node_base + 5u, cfg.ft_id, cfg.dist_id, cfg.io_id, cfg.enc_id, cfg.cycle_us, cfg.physics_hz,
			     spec);

	int rc = 0;
	uint64_t late = 0, cycles_rt = 0;
	double worst_late_us = 0;
	const uint64_t start_mono = mono_ns();
	plant->start();
	int recv_rc = 0;
	if (!realtime) {
		while (!g_stop && io.flush()) {
			hal_can_frame_t f;
			const int r = hal_can_recv(&io.chan, &f, 0);
			if (r == 0) {
				if (!plant->synced())
					plant->presync_tick(mono_ns() - start_mono);
				io.received(f);
				plant->on_frame(f);
			} else if (r == PRIMO_ETIMEDOUT || r == PRIMO_EAGAIN) {
				if (!plant->synced())
					plant->presync_tick(mono_ns() - start_mono);
				io.wait(20);
			} else {
				recv_rc = r;
				break;
			}
		}
	} else {
		// Physics on the wall clock: each cycle's physics runs at its absolute
		// deadline (clock_nanosleep TIMER_ABSTIME); between deadlines frames are
		// polled every 200 us and handled at their arrival time.
		const uint64_t t0 = mono_ns();
		const uint64_t cycle_ns = static_cast<uint64_t>(cfg.cycle_us) * 1000u;
		uint64_t deadline = cycle_ns;
		uint64_t rx_mono = t0;  // when the last frame came: the log's clock runs on from it
		while (!g_stop && io.flush()) {
			hal_can_frame_t f;
			int r;
			while ((r = hal_can_recv(&io.chan, &f, 0)) == 0) {
				rx_mono = mono_ns();
				io.received(f);
				plant->on_frame_at(f, rx_mono - t0);
			}
			if (r != PRIMO_EAGAIN && r != PRIMO_ETIMEDOUT) {
				recv_rc = r;
				break;
			}
			const uint64_t now = mono_ns() - t0;
			const uint64_t m = mono_ns();
			io.chan_ns += m - rx_mono;  // frames sent now: stamped at the estimated channel time
			rx_mono = m;
			if (now >= deadline) {
				const double late_us = static_cast<double>(now - deadline) * 1e-3;
				if (now - deadline > cycle_ns / 2) {
					late++;
					if (late_us > worst_late_us)
						worst_late_us = late_us;
				}
				plant->run_cycle();
				plant->tick(now);
				cycles_rt++;
				deadline += cycle_ns;
				if (now > deadline + 10 * cycle_ns)
					deadline = now + cycle_ns;  // far behind: start afresh
				continue;
			}
			const uint64_t wake = t0 + std::min(deadline, now + 200000u);
			io.log_flush();
			timespec ts;
			ts.tv_sec = static_cast<time_t>(wake / 1000000000u);
			ts.tv_nsec = static_cast<long>(wake % 1000000000u);
			while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
			}
		}
	}
	if (recv_rc == PRIMO_ECLOSED || io.closed) {
		const char *cause = hal_can_closed_why(&io.chan);
		std::fprintf(stderr, "primo-plant: the CAN channel %s was closed%s%s; stopping\n", spec,
			     cause[0] ? ": " : "", cause);
		rc = 1;
	} else if (recv_rc != 0) {
		std::fprintf(stderr, "primo-plant: receive failed: %s\n", primo_strerror(recv_rc));
		rc = 1;
	}
	// the answers still queued go out (bounded), then the counters
	for (uint64_t end = mono_ns() + 1000000000u; io.count > 0 && !io.closed && mono_ns() < end;) {
		io.wait(10);
		io.flush();
	}
	if (io.count > 0) {
		io.send_errors += io.count;
		io.count = 0;
	}
	if (stats || g_stop || rc != 0)  // a signal or a failure ends the run with the counters
		print_stats(*plant, io, late, cycles_rt, worst_late_us);
	if (io.log) {
		io.log_flush();
		std::fclose(io.log);
	}
	hal_can_close(&io.chan);
	return rc;
}
