// primo::plant — the integrated plant: six CiA 402 drives (primo::drive on
// primo::co nodes) moving the ODE arm (primo::arm), an F/T sensor node, a
// distance sensor node, the cell's CiA 401 I/O node (the gripper on do1, the
// conveyor on do2: cell.hpp) and the conveyor's CiA 406 encoder node, all
// behind one "frames in, frames out" interface.
//
//   PlantConfig cfg;                       // defaults: node IDs 1..6, 16, 17, 18, 19
//   Plant plant(cfg, [](const hal_can_frame_t &f) { send(f); });
//   plant.start();                         // boot-up messages (simulated time 0)
//   for (;;) plant.on_frame(received);     // lockstep: a SYNC advances one cycle
//
// Lockstep (the default): simulated time = number of SYNCs x cycle. A SYNC
// first runs the physics of the cycle that ends now (physics_hz / cycle rate
// steps: drive.step at each step, torques into the arm, arm.step) with the
// set-points latched at the previous SYNC, then samples the sensors, then
// hands the SYNC to the nodes: each latches the RPDO data received since the
// last SYNC, the drives take them over (drive.sync(now)) and the synchronous
// TPDOs go out with the state at this SYNC's instant — as a real CSP drive
// samples its inputs and applies its outputs at SYNC. Same frames in, same
// frames out (no clock is read anywhere in here).
//
// Realtime: the caller runs run_cycle() from a wall clock and delivers frames
// with on_frame_at(f, now); a SYNC then only exchanges PDOs.
//
// Gear and rotor: each drive's rotor inertia reflected through the gear
// (Drive::reflected_rotor_inertia_kg_m2(), 1.2 kg m^2 at gear 100) is a rotor
// body integrated here (implicitly) and coupled to the ODE joint through a
// gear stiffness and damping; the drive's encoder measures the rotor, the
// brake holds the rotor (an exact velocity-zero torque up to the brake
// torque). The motor torque at the gear output is limited to the joint's URDF
// effort (the arm also clamps the link torque to it). The stiffness of each joint is chosen from the joint's smallest
// effective inertia (probed in ODE at construction) so that the explicit
// coupling stays well inside the stable range at the physics step.
//
// Not thread-safe. The per-cycle path does not allocate.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "arm/arm.hpp"
#include "canopen/node.hpp"
#include "drive/drive.hpp"
#include "hal/can.h"
#include "main/cell.hpp"

namespace primo::plant {

constexpr int kJoints = 6;

struct PlantConfig {
	std::string urdf_path = "plant/robot/rx60.urdf";
	std::string scene_path = "plant/scene/table.scene";
	uint32_t cycle_us = 1000;          ///< expected SYNC period; the drives' 0x60C2 default
	uint32_t physics_hz = 8000;        ///< physics rate; a multiple of the cycle rate
	bool fd = false;                   ///< CAN FD profile (PDOs up to 64 bytes, FD + BRS)
	uint8_t node_base = 1;             ///< drives node_base .. node_base + 5
	uint8_t ft_id = 0x10;
	uint8_t dist_id = 0x11;
	uint8_t io_id = 18;                ///< CiA 401 I/O node (gripper, conveyor)
	uint8_t enc_id = 19;               ///< CiA 406 linear encoder of the conveyor
	uint16_t heartbeat_ms = 100;       ///< 0x1017 default of every node
	arm::FtConfig ft;                  ///< bias, noise, seed
	arm::DistanceConfig distance;
	std::vector<double> q0;            ///< initial joint angles (rad); empty: zeros
	double friction_scale = 1.0;       ///< ArmConfig::friction_scale (tests)
	drive::DriveConfig drive;          ///< the same for the six drives
};

/// Checks cfg (ranges, node-ID clashes, physics_hz a multiple of the cycle
/// rate); returns "" or a one-line reason.
std::string check_config(const PlantConfig &cfg);

/// Object dictionary of the F/T sensor node (manufacturer area).
namespace ft_obj {
constexpr uint16_t WRENCH = 0x2000;      ///< subs 1..6 INTEGER32: Fx Fy Fz (mN), Tx Ty Tz (mN m); ro, PDO
constexpr uint16_t WRENCH_REAL = 0x2001; ///< subs 1..6 REAL32: the same in N and N m; ro, PDO
constexpr uint16_t STATUS = 0x2002;      ///< UNSIGNED8: bit 0 fault (non-finite reading), bit 1 overload; ro, PDO
constexpr uint16_t RANGE = 0x2003;       ///< subs 1, 2 UNSIGNED32: force range (mN), torque range (mN m); ro
constexpr uint8_t ST_FAULT = 0x01, ST_OVERLOAD = 0x02;
constexpr double kForceRangeN = 2000.0, kTorqueRangeNm = 200.0;
}
/// Object dictionary of the distance sensor node.
namespace dist_obj {
constexpr uint16_t DISTANCE = 0x2100;      ///< INTEGER32 um; ro, PDO
constexpr uint16_t STATUS = 0x2101;        ///< UNSIGNED8: bit 0 fault, bit 1 no target within range; ro, PDO
constexpr uint16_t DISTANCE_REAL = 0x2102; ///< REAL32 m; ro, PDO
constexpr uint16_t RANGE = 0x2103;         ///< subs 1, 2 UNSIGNED32: min, max (um); ro
constexpr uint8_t ST_FAULT = 0x01, ST_NO_TARGET = 0x02;
}
/// Objects of the CiA 401 I/O node (the cell's digital I/O).
namespace io_obj {
constexpr uint16_t READ_INPUT_8 = 0x6000;   ///< sub 1 UNSIGNED8 ro, PDO: din1..din8 = bits 0..7
constexpr uint16_t WRITE_OUTPUT_8 = 0x6200; ///< sub 1 UNSIGNED8 rw, PDO: do1..do8 = bits 0..7
constexpr uint16_t ERROR_MODE_8 = 0x6206;   ///< sub 1 UNSIGNED8 rw: outputs that take their error value (0xFF)
constexpr uint16_t ERROR_VALUE_8 = 0x6207;  ///< sub 1 UNSIGNED8 rw: the error values (0x00)
constexpr uint8_t DIN_GRIPPER_CLOSED = 0x01, DIN_PART_PRESENT = 0x02, DIN_CONVEYOR_END = 0x04,
		  DIN_CONVEYOR_RUNNING = 0x08;
constexpr uint8_t DO_GRIPPER = 0x01, DO_CONVEYOR = 0x02;
constexpr uint32_t kDeviceType = 0x00030191;  ///< CiA 401, digital inputs and outputs
constexpr uint32_t kProductCode = 0x0401;
constexpr uint16_t kInhibit100us = 10;         ///< TPDO1 inhibit time: 1 ms
constexpr uint16_t kEventTimerMs = 100;        ///< TPDO1 event timer (the master's liveness check)
constexpr double kGripperActuationS = 0.050;   ///< close and open each take 50 ms
}
/// Objects of the CiA 406 linear encoder node (the conveyor's travel).
namespace enc_obj {
constexpr uint16_t POSITION = 0x6004;       ///< INTEGER32 ro, PDO: travel in measuring steps (um)
constexpr uint16_t MEASURING_STEP = 0x6005; ///< UNSIGNED32 ro: 1000 nm
constexpr uint16_t SPEED = 0x6030;          ///< sub 1 INTEGER16 ro, PDO: speed in 0.1 mm/s
constexpr uint32_t kDeviceType = 0x00050196;  ///< CiA 406 encoder, linear absolute
constexpr uint32_t kProductCode = 0x0406;
constexpr uint8_t kEverySyncs = 10;            ///< TPDO1 transmission type: every 10th SYNC
}

/// Transmission type of the drives' TPDO of 0x6061 (mode display), 0x603F
/// (error code), 0x60F4 (following error): classic TPDO3, fd TPDO2. Enabled
/// so that masters find 0x6061 in a PDO (canopen's BaseNode402 warns when it
/// does not); slow status, so every 10th SYNC only (1/10 of a frame per
/// drive per cycle on the bus).
constexpr uint8_t kModeTpdoEverySyncs = 10;
/// EMCY error code of a sensor fault (CiA 301: device hardware).
constexpr uint16_t kEmcySensorFault = 0x5000;

struct PlantStats {
	uint64_t frames_in = 0, frames_out = 0;
	uint64_t syncs = 0;
	uint64_t cycles = 0;               ///< physics cycles run
	uint64_t physics_steps = 0;
	uint64_t physics_nonfinite = 0;    ///< non-finite rotor/arm states caught (drive faulted / rolled back)
	uint64_t torque_clamps = 0;        ///< motor and link torques limited to the URDF effort (steps x joints)
	double peak_motor_torque_nm[kJoints] = {};  ///< largest |motor torque| at the gear output, per joint
	uint64_t emcy_sent = 0;            ///< EMCY frames sent by any node (drives, sensors, CANopen stack)
	uint64_t rpdo_length = 0;          ///< wrong-length RPDOs (EMCY 0x8210), all nodes
	uint64_t ignored = 0;              ///< frames ignored by the nodes (malformed / not for them)
	uint64_t sdo_aborts = 0;
	uint64_t io_tpdos = 0;             ///< input changes of the I/O node (event TPDO triggers)
	// time split of the last runs (filled only when profiling is on)
	double physics_s = 0, drives_s = 0, canopen_s = 0;
};

class Plant {
public:
	using SendFn = std::function<void(const hal_can_frame_t &)>;

	/// Reads the URDF and the scene, builds the arm, the drives and the
	/// nodes. Throws std::invalid_argument (bad cfg: check_config's reason)
	/// or primo::arm::ParseError (model or scene file).
	Plant(const PlantConfig &cfg, SendFn send);
	~Plant();
	Plant(const Plant &) = delete;
	Plant &operator=(const Plant &) = delete;

	/// Power-on: every node sends its boot-up message (PRE-OPERATIONAL), the
	/// drives run their first step (NOT READY TO SWITCH ON -> SWITCH ON
	/// DISABLED), so that commands sent after the boot-up are taken.
	void start();

	/// Lockstep input: a SYNC (COB-ID 0x080) runs one physics cycle first,
	/// then every node handles the frame at the simulated time; any other
	/// frame is handled at the present simulated time. Nodes' timers run.
	void on_frame(const hal_can_frame_t &f);
	/// Lockstep before the first SYNC: the nodes' timers (heartbeat, SDO
	/// timeout) run at wall_ns, the wall-clock time since start(), so that a
	/// master that knows nothing of lockstep sees heartbeats; frames are
	/// handled at that time too. The physics and the drives advance only with
	/// SYNC. At the first SYNC the timers restart at simulated time (0), so
	/// that what follows is independent of the wall clock (deterministic).
	void presync_tick(uint64_t wall_ns);
	/// True once a SYNC came (lockstep: time is simulated from then on).
	bool synced() const { return synced_; }
	/// Realtime input: the frame is handled at now_ns (no physics).
	void on_frame_at(const hal_can_frame_t &f, uint64_t now_ns);
	/// Timers (heartbeat, SDO timeout, RPDO deadlines) at now_ns.
	void tick(uint64_t now_ns);
	/// One physics cycle (cycle_us): the drives' and the arm's steps, then the
	/// sensors are sampled and queued EMCYs sent. Lockstep calls it at SYNC.
	void run_cycle();

	/// Simulated time (ns): cycles run x cycle.
	uint64_t now_ns() const { return now_ns_; }
	const PlantConfig &config() const { return cfg_; }
	const PlantStats &stats() const;
	int steps_per_cycle() const { return steps_per_cycle_; }
	/// Time each part of run_cycle()/on_frame() (for the bench; off by default).
	void set_profiling(bool on) { profile_ = on; }

	// inspection (tests, tools)
	drive::Drive &drive(int j) { return *drives_[static_cast<size_t>(j)]; }
	co::Node &drive_node(int j) { return *drive_nodes_[static_cast<size_t>(j)]; }
	co::ObjectDictionary &drive_od(int j) { return *drive_ods_[static_cast<size_t>(j)]; }
	co::Node &ft_node() { return *ft_node_; }
	co::Node &dist_node() { return *dist_node_; }
	co::ObjectDictionary &ft_od() { return *ft_od_; }
	co::ObjectDictionary &dist_od() { return *dist_od_; }
	co::Node &io_node() { return *io_node_; }
	co::Node &enc_node() { return *enc_node_; }
	co::ObjectDictionary &io_od() { return *io_od_; }
	co::ObjectDictionary &enc_od() { return *enc_od_; }
	/// The cell: digital inputs/outputs of node 18 as they stand, the gripper
	/// and the conveyor (its travel is the encoder's, in m).
	uint8_t io_inputs() const { return io_in_; }
	uint8_t io_outputs() const { return io_out_; }
	const Gripper &gripper() const { return gripper_; }
	const Conveyor &conveyor() const { return conveyor_; }
	/// Scene box index of the conveyor's workpiece (-1: the scene has no conveyor).
	int conveyor_piece() const { return piece_; }
	/// Where the conveyor's workpiece is in the simulation (its travel along
	/// the belt from the start, m, from its ODE pose; 0 without a conveyor).
	double piece_travel_m() const;
	/// One line per cell event (gripper closed/open, part present, conveyor
	/// started/running/stopping/stopped/at the end, outputs set to their error
	/// values), with the plant's time; primo-plant --trace-cell prints them.
	using TraceFn = std::function<void(uint64_t t_ns, const char *line)>;
	void on_cell_trace(TraceFn f) { trace_ = std::move(f); }
	arm::Arm &arm() { return *arm_; }
	const arm::Model &model() const { return *model_; }
	const arm::Scene &scene() const { return *scene_; }
	/// Link-side joint angles and rates (rad, rad/s), from the arm.
	void joint_state(double q[kJoints], double qd[kJoints]) const;
	/// Torques the gears pass to the links at the last step (N m).
	const std::array<double, kJoints> &joint_torques() const { return tau_; }
	/// Gear stiffness (N m/rad) chosen for joint j.
	double gear_stiffness(int j) const { return k_[static_cast<size_t>(j)]; }

	// test hooks
	/// The next physics step finds joint j's rotor state NaN (as a broken
	/// integration would): the drive must fault, the plant keep answering.
	void inject_nan(int j) { inject_nan_ = j; }
	/// The F/T (which = 0) or distance (1) sensor reads non-finite values
	/// while on (EMCY kEmcySensorFault; error reset when it ends).
	void inject_sensor_fault(int which, bool on) { sensor_fault_[which & 1] = on; }

	/// Writes the EDS of the drive (node_base), F/T and distance nodes into
	/// dir as primo-drive.eds, primo-ft.eds, primo-dist.eds. Throws
	/// std::runtime_error naming the file that cannot be written.
	void write_eds_files(const std::string &dir) const;

private:
	struct Timer;
	void build_drive(int j);
	void build_ft();
	void build_dist();
	void build_io();
	void build_enc();
	void cell_step();
	void sample_cell();
	void io_error_outputs(const char *why);
	void trace(const char *fmt, ...) __attribute__((format(printf, 2, 3)));
	void choose_gear_stiffness();
	void physics_step();
	void sample_sensors();
	void flush_emcy();
	void deliver(const hal_can_frame_t &f, uint64_t now_ns);
	void send(const hal_can_frame_t &f);

	PlantConfig cfg_;
	SendFn send_;
	int steps_per_cycle_ = 8;
	double dt_ = 1.0 / 8000.0;
	uint64_t cycle_ns_ = 1000000;
	uint64_t now_ns_ = 0;
	bool profile_ = false;
	mutable PlantStats stats_;

	std::unique_ptr<arm::Model> model_;
	std::unique_ptr<arm::Scene> scene_;
	std::unique_ptr<arm::Arm> arm_;

	std::vector<std::unique_ptr<drive::Drive>> drives_;
	std::vector<std::unique_ptr<co::ObjectDictionary>> drive_ods_;
	std::vector<std::unique_ptr<co::Node>> drive_nodes_;
	std::unique_ptr<co::ObjectDictionary> ft_od_, dist_od_;
	std::unique_ptr<co::Node> ft_node_, dist_node_;
	std::unique_ptr<co::ObjectDictionary> io_od_, enc_od_;
	std::unique_ptr<co::Node> io_node_, enc_node_;

	// rotor (joint side) and gear
	std::array<double, kJoints> rot_q_{}, rot_qd_{}, jr_{}, k_{}, c_{}, effort_{};
	std::array<double, kJoints> q_{}, qd_{}, tau_{};
	int inject_nan_ = -1;
	bool synced_ = false;              ///< a SYNC came (lockstep)
	uint64_t presync_ns_ = 0;          ///< wall-clock time of the nodes before it
	std::array<uint16_t, kJoints> conn_emcy_{};   ///< connection-loss EMCY the stack already sent

	// sensor values (bound into the sensor dictionaries)
	int32_t ft_i_[6] = {};
	float ft_f_[6] = {};
	uint8_t ft_status_ = 0;
	uint32_t ft_range_[2] = {};
	int32_t dist_um_ = 0;
	float dist_m_ = 0;
	uint8_t dist_status_ = 0;
	uint32_t dist_range_[2] = {};
	bool sensor_fault_[2] = {false, false};
	bool sensor_fault_reported_[2] = {false, false};

	// the cell (node 18's and 19's objects are bound to these)
	uint8_t io_in_ = 0, io_out_ = 0;
	uint8_t io_err_mode_ = 0xFF, io_err_value_ = 0x00;
	uint8_t io_one_ = 1;               ///< sub 0 of the 8-bit I/O arrays
	int32_t enc_pos_ = 0;
	uint32_t enc_step_nm_ = 1000;
	int16_t enc_speed_ = 0;
	Gripper gripper_;
	Conveyor conveyor_;
	int piece_ = -1;
	Eigen::Vector3d piece_p0_{0, 0, 0}, belt_dir_{1, 0, 0};
	uint64_t step_count_ = 0;          ///< physics steps since construction (the cell's clock)
	uint64_t node_ns_ = 0;             ///< the nodes' time at the last frame/tick
	uint8_t applied_out_ = 0;          ///< outputs the actuators saw at the last step
	bool conveyor_traced_running_ = false;
	TraceFn trace_;
};

}  // namespace primo::plant
