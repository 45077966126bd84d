// primo::plant — the integrated plant (see plant.hpp).
#include "main/plant.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <ode/misc.h>

#include "canopen/eds.hpp"
#include "drive/objects.hpp"

namespace primo::plant {

namespace {

constexpr uint32_t kSyncCobId = 0x080;
constexpr uint32_t kVendorId = 0x000000A5;  // a placeholder vendor of the emulated cell
constexpr uint32_t kRevision = 0x00010000;
constexpr unsigned long kOdeSeed = 1;

co::DataType co_type(drive::ObjType t)
{
	switch (t) {
	case drive::ObjType::u8: return co::DataType::UNSIGNED8;
	case drive::ObjType::i8: return co::DataType::INTEGER8;
	case drive::ObjType::u16: return co::DataType::UNSIGNED16;
	case drive::ObjType::i16: return co::DataType::INTEGER16;
	case drive::ObjType::u32: return co::DataType::UNSIGNED32;
	case drive::ObjType::i32: return co::DataType::INTEGER32;
	}
	return co::DataType::UNSIGNED8;
}

co::Access co_access(drive::Access a)
{
	switch (a) {
	case drive::Access::ro: return co::Access::ro;
	case drive::Access::rw: return co::Access::rw;
	case drive::Access::cnst: return co::Access::const_;
	}
	return co::Access::ro;
}

bool is_signed(drive::ObjType t)
{
	return t == drive::ObjType::i8 || t == drive::ObjType::i16 || t == drive::ObjType::i32;
}

// full value range of a drive object type
void type_range(drive::ObjType t, int64_t *lo, int64_t *hi)
{
	switch (t) {
	case drive::ObjType::u8: *lo = 0; *hi = 0xFF; return;
	case drive::ObjType::i8: *lo = -128; *hi = 127; return;
	case drive::ObjType::u16: *lo = 0; *hi = 0xFFFF; return;
	case drive::ObjType::i16: *lo = -32768; *hi = 32767; return;
	case drive::ObjType::u32: *lo = 0; *hi = 0xFFFFFFFFll; return;
	case drive::ObjType::i32: *lo = INT32_MIN; *hi = INT32_MAX; return;
	}
	*lo = 0;
	*hi = 0;
}

// 0x60C2 period value x 10^index for cycle_us (the first exact encoding from ms down to us)
void interpolation_period(uint32_t cycle_us, uint8_t *value, int8_t *index)
{
	uint64_t ns = static_cast<uint64_t>(cycle_us) * 1000u;
	const uint64_t unit_ns[] = {1000000, 100000, 10000, 1000};
	for (int k = 0; k < 4; k++) {
		if (ns % unit_ns[k] == 0 && ns / unit_ns[k] <= 255) {
			*value = static_cast<uint8_t>(ns / unit_ns[k]);
			*index = static_cast<int8_t>(-3 - k);
			return;
		}
	}
	*value = static_cast<uint8_t>(std::min<uint64_t>(255, cycle_us));
	*index = -6;
}

bool finite6(const double w[6])
{
	for (int i = 0; i < 6; i++)
		if (!std::isfinite(w[i]))
			return false;
	return true;
}

int32_t to_milli(double v, double range, bool *over)
{
	const double lim = range;
	if (v > lim) {
		*over = true;
		v = lim;
	} else if (v < -lim) {
		*over = true;
		v = -lim;
	}
	return static_cast<int32_t>(std::lround(v * 1000.0));
}

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0)
{
	return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

std::string check_config(const PlantConfig &c)
{
	if (c.cycle_us < 100 || c.cycle_us > 100000)
		return "cycle must be 100..100000 us, not " + std::to_string(c.cycle_us);
	if (c.physics_hz < 1000 || c.physics_hz > 100000)
		return "physics rate must be 1000..100000 Hz, not " + std::to_string(c.physics_hz);
	const uint64_t prod = static_cast<uint64_t>(c.physics_hz) * c.cycle_us;
	if (prod % 1000000u != 0)
		return "physics rate " + std::to_string(c.physics_hz) + " Hz is not a multiple of the cycle rate (" +
		       std::to_string(1e6 / c.cycle_us) + " Hz for " + std::to_string(c.cycle_us) + " us)";
	if (c.node_base < 1 || c.node_base + kJoints - 1 > 127)
		return "drive node-IDs " + std::to_string(c.node_base) + ".." + std::to_string(c.node_base + kJoints - 1) +
		       " outside 1..127";
	for (uint8_t id : {c.ft_id, c.dist_id, c.io_id, c.enc_id})
		if (id < 1 || id > 127)
			return "sensor node-ID " + std::to_string(id) + " outside 1..127";
	if (c.ft_id == c.dist_id)
		return "F/T and distance sensor share node-ID " + std::to_string(c.ft_id);
	{
		const uint8_t ids[4] = {c.ft_id, c.dist_id, c.io_id, c.enc_id};
		const char *const what[4] = {"F/T sensor", "distance sensor", "I/O node", "encoder node"};
		for (int a = 0; a < 4; a++)
			for (int b = a + 1; b < 4; b++)
				if (ids[a] == ids[b])
					return std::string(what[a]) + " and " + what[b] + " share node-ID " +
					       std::to_string(ids[a]);
	}
	for (uint8_t id : {c.ft_id, c.dist_id, c.io_id, c.enc_id})
		if (id >= c.node_base && id < c.node_base + kJoints)
			return "sensor node-ID " + std::to_string(id) + " clashes with the drives " +
			       std::to_string(c.node_base) + ".." + std::to_string(c.node_base + kJoints - 1);
	if (!c.q0.empty() && c.q0.size() != kJoints)
		return "q0 needs " + std::to_string(kJoints) + " joint angles, not " + std::to_string(c.q0.size());
	for (double v : c.q0)
		if (!std::isfinite(v))
			return "q0 holds a non-finite angle";
	for (double v : c.ft.bias)
		if (!std::isfinite(v))
			return "F/T bias holds a non-finite value";
	if (!(c.ft.noise_force_n >= 0) || !(c.ft.noise_torque_nm >= 0) || !std::isfinite(c.ft.noise_force_n) ||
	    !std::isfinite(c.ft.noise_torque_nm))
		return "F/T noise must be finite and >= 0";
	if (!(c.friction_scale >= 0) || !std::isfinite(c.friction_scale))
		return "friction scale must be finite and >= 0";
	return "";
}

Plant::Plant(const PlantConfig &cfg, SendFn send) : cfg_(cfg), send_(std::move(send))
{
	const std::string err = check_config(cfg_);
	if (!err.empty())
		throw std::invalid_argument(err);
	steps_per_cycle_ = static_cast<int>(static_cast<uint64_t>(cfg_.physics_hz) * cfg_.cycle_us / 1000000u);
	dt_ = 1.0 / cfg_.physics_hz;
	cycle_ns_ = static_cast<uint64_t>(cfg_.cycle_us) * 1000u;

	model_ = std::make_unique<arm::Model>(arm::parse_urdf_file(cfg_.urdf_path));
	scene_ = std::make_unique<arm::Scene>(arm::parse_scene_file(cfg_.scene_path));
	arm::ArmConfig ac;
	ac.physics_hz = cfg_.physics_hz;
	ac.ft = cfg_.ft;
	ac.distance = cfg_.distance;
	ac.friction_scale = cfg_.friction_scale;
	arm_ = std::make_unique<arm::Arm>(*model_, *scene_, ac);
	if (arm_->dof() != kJoints)
		throw std::invalid_argument(cfg_.urdf_path + ": the plant needs a 6-joint arm, this one has " +
					    std::to_string(arm_->dof()));
	if (!cfg_.q0.empty()) {
		if (arm_->set_joint_state(cfg_.q0.data(), nullptr) != 0)
			throw std::invalid_argument("q0 rejected by the arm");
	}
	arm_->joint_state(q_.data(), qd_.data());

	for (int j = 0; j < kJoints; j++)
		build_drive(j);
	build_ft();
	build_dist();
	build_io();
	build_enc();
	gripper_ = Gripper(static_cast<unsigned>(std::lround(io_obj::kGripperActuationS * cfg_.physics_hz)));
	if (scene_->conveyor.present) {
		const arm::SceneConveyor &cv = scene_->conveyor;
		conveyor_ = Conveyor(cv.travel_m, cv.speed_m_s, cv.ramp_s);
		piece_ = cv.piece;
		piece_p0_ = arm_->box_pose(piece_).translation();
		belt_dir_ = Eigen::Vector3d(cv.dir[0], cv.dir[1], cv.dir[2]);
	}
	for (int j = 0; j < kJoints; j++) {
		jr_[static_cast<size_t>(j)] = drives_[static_cast<size_t>(j)]->reflected_rotor_inertia_kg_m2();
		rot_q_[static_cast<size_t>(j)] = q_[static_cast<size_t>(j)];
		rot_qd_[static_cast<size_t>(j)] = 0.0;
	}
	choose_gear_stiffness();
	for (int j = 0; j < kJoints; j++) {
		const arm::Joint &jt = model_->joints[static_cast<size_t>(arm_->kinematics().joint_of(j))];
		effort_[static_cast<size_t>(j)] = jt.has_limit && jt.effort > 0 ? jt.effort : 1e300;
	}
	// ODE's solver and collision code draw from one process-wide random
	// sequence: start it afresh so that every Plant is deterministic, not
	// only the first one of a process
	dRandSetSeed(kOdeSeed);
}

Plant::~Plant() = default;

void Plant::send(const hal_can_frame_t &f)
{
	stats_.frames_out++;
	// every EMCY any node sends, from the drives, the sensors or the CANopen stack
	if ((f.flags & (HAL_CAN_FLAG_EFF | HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_ERR)) == 0 && f.id > 0x080 &&
	    f.id <= 0x0FF && f.len == 8)
		stats_.emcy_sent++;
	if (send_)
		send_(f);
}

void Plant::build_drive(int j)
{
	const size_t ju = static_cast<size_t>(j);
	drives_.push_back(std::make_unique<drive::Drive>(cfg_.drive));
	drive_ods_.push_back(std::make_unique<co::ObjectDictionary>());
	drive::Drive *drv = drives_[ju].get();
	co::ObjectDictionary &od = *drive_ods_[ju];
	uint8_t per_value = 1;
	int8_t per_index = -3;
	interpolation_period(cfg_.cycle_us, &per_value, &per_index);
	drv->objects().interpolation_period = per_value;
	drv->objects().interpolation_index = per_index;

	uint8_t *base = reinterpret_cast<uint8_t *>(&drv->objects());
	for (size_t i = 0; i < drive::kDriveObjectCount; i++) {
		const drive::ObjectInfo &info = drive::kDriveObjects[i];
		co::Entry &e = od.bind_raw(info.index, info.sub, co_type(info.type), base + info.offset,
					   co_access(info.access), info.name);
		e.pdo(info.pdo_mappable);
		if (info.access == drive::Access::rw) {
			int64_t lo, hi;
			type_range(info.type, &lo, &hi);
			if (info.min > lo || info.max < hi) {
				if (is_signed(info.type))
					e.range_i(info.min, info.max);
				else
					e.range_u(static_cast<uint64_t>(info.min), static_cast<uint64_t>(info.max));
			}
			e.write_hook([drv](co::Entry &en, const uint8_t *d, size_t len) -> uint32_t {
				const drive::ObjError r = drv->write_object_bytes(en.index, en.sub, d, len);
				if (r == drive::ObjError::ok && en.index == 0x6040)
					drv->controlword_written();
				return drive::sdo_abort_code(r);
			});
		}
		if (drive::object_is_record(info.index) && info.sub == 0)
			od.name_object(info.index, drive::object_name(info.index), co::ObjectType::RECORD);
	}

	co::NodeConfig nc;
	nc.node_id = static_cast<uint8_t>(cfg_.node_base + j);
	nc.fd = cfg_.fd;
	nc.device_type = 0x00020192;  // CiA 402, servo drive
	nc.device_name = "primo servo drive";
	nc.sw_version = "1.0";
	nc.vendor_id = kVendorId;
	nc.product_code = 0x402;
	nc.revision = kRevision;
	nc.serial = static_cast<uint32_t>(j + 1);
	nc.heartbeat_ms = cfg_.heartbeat_ms;
	drive_nodes_.push_back(std::make_unique<co::Node>(od, nc, [this](const hal_can_frame_t &f) { send(f); }));
	co::Node &node = *drive_nodes_[ju];

	co::PdoDefault r1, r2, r3, t1, t2, t3;
	r1.trans_type = r2.trans_type = r3.trans_type = 1;
	t1.trans_type = t2.trans_type = t3.trans_type = 1;
	if (!cfg_.fd) {
		r1.map = {0x60400010, 0x607A0020};               // controlword, target position (CSP)
		r2.map = {0x60400010, 0x60FF0020, 0x60600008};   // controlword, target velocity, mode (CSV)
		r3.map = {0x60400010, 0x60710010, 0x60600008};   // controlword, target torque, mode (CST)
		t1.map = {0x60410010, 0x60640020};               // statusword, position actual
		t2.map = {0x606C0020, 0x60770010};               // velocity actual, torque actual
		t3.map = {0x60610008, 0x603F0010, 0x60F40020};   // mode display, error code, following error
		t3.trans_type = kModeTpdoEverySyncs;  // slow status: every 10th SYNC (canopen finds 0x6061)
	} else {
		// one frame each way per axis: set-points with offsets, actual values
		r1.map = {0x60400010, 0x607A0020, 0x60B10020, 0x60B20010};
		r2.map = {0x60400010, 0x60FF0020, 0x60600008};
		r3.map = {0x60400010, 0x60710010, 0x60600008};
		t1.map = {0x60410010, 0x60640020, 0x606C0020, 0x60770010};
		t2.map = {0x60610008, 0x603F0010, 0x60F40020};
		t2.trans_type = kModeTpdoEverySyncs;  // as the classic profile's TPDO3
		t3.map = {0x60740010, 0x60780010};
		t3.valid = false;
	}
	node.set_rpdo_default(0, r1);
	node.set_rpdo_default(1, r2);
	node.set_rpdo_default(2, r3);
	node.set_tpdo_default(0, t1);
	node.set_tpdo_default(1, t2);
	node.set_tpdo_default(2, t3);
	node.on_sync([this, drv](uint8_t, uint64_t now) { drv->sync(static_cast<double>(now) * 1e-9); });
	node.on_event([this, j, drv](const co::NodeEvent &ev) {
		switch (ev.kind) {
		case co::NodeEvent::HEARTBEAT_LOST:
			conn_emcy_[static_cast<size_t>(j)] = drive::kErrHeartbeat;
			drv->connection_lost(drive::ConnectionLoss::heartbeat);
			break;
		case co::NodeEvent::RPDO_LOST:
			conn_emcy_[static_cast<size_t>(j)] = drive::kErrRpdoTimeout;
			drv->connection_lost(drive::ConnectionLoss::rpdo_timeout);
			break;
		case co::NodeEvent::RESET_NODE: {
			// the drive powers up again (same object storage), with the plant's 0x60C2
			*drv = drive::Drive(cfg_.drive);
			drive_ods_[static_cast<size_t>(j)]->restore_defaults(0x2000, 0xFFFF);
			drive::JointState js{rot_q_[static_cast<size_t>(j)], rot_qd_[static_cast<size_t>(j)]};
			(void)drv->step(dt_, js);
			break;
		}
		default:
			break;
		}
	});
}

void Plant::build_ft()
{
	ft_od_ = std::make_unique<co::ObjectDictionary>();
	co::ObjectDictionary &od = *ft_od_;
	static const char *const names[6] = {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
	od.add_u8(ft_obj::WRENCH, 0, 6, co::Access::const_, "Highest sub-index supported");
	od.add_u8(ft_obj::WRENCH_REAL, 0, 6, co::Access::const_, "Highest sub-index supported");
	for (int i = 0; i < 6; i++) {
		const std::string unit = i < 3 ? " (mN)" : " (mN m)";
		od.bind_i32(ft_obj::WRENCH, static_cast<uint8_t>(i + 1), &ft_i_[i], co::Access::ro,
			    std::string(names[i]) + unit).pdo();
	}
	for (int i = 0; i < 6; i++) {
		const std::string unit = i < 3 ? " (N)" : " (N m)";
		od.bind_f32(ft_obj::WRENCH_REAL, static_cast<uint8_t>(i + 1), &ft_f_[i], co::Access::ro,
			    std::string(names[i]) + unit).pdo();
	}
	od.name_object(ft_obj::WRENCH, "Wrench", co::ObjectType::ARRAY);
	od.name_object(ft_obj::WRENCH_REAL, "Wrench real", co::ObjectType::ARRAY);
	od.bind_u8(ft_obj::STATUS, 0, &ft_status_, co::Access::ro, "Sensor status").pdo();
	ft_range_[0] = static_cast<uint32_t>(ft_obj::kForceRangeN * 1000);
	ft_range_[1] = static_cast<uint32_t>(ft_obj::kTorqueRangeNm * 1000);
	od.add_u8(ft_obj::RANGE, 0, 2, co::Access::const_, "Highest sub-index supported");
	od.bind_u32(ft_obj::RANGE, 1, &ft_range_[0], co::Access::ro, "Force range (mN)");
	od.bind_u32(ft_obj::RANGE, 2, &ft_range_[1], co::Access::ro, "Torque range (mN m)");
	od.name_object(ft_obj::RANGE, "Measuring range", co::ObjectType::ARRAY);

	co::NodeConfig nc;
	nc.node_id = cfg_.ft_id;
	nc.fd = cfg_.fd;
	nc.device_type = 0x00000194;  // CiA 404 measuring device
	nc.device_name = "primo F/T sensor";
	nc.n_rpdo = 0;
	nc.sw_version = "1.0";
	nc.vendor_id = kVendorId;
	nc.product_code = 0x404F;
	nc.revision = kRevision;
	nc.heartbeat_ms = cfg_.heartbeat_ms;
	ft_node_ = std::make_unique<co::Node>(od, nc, [this](const hal_can_frame_t &f) { send(f); });
	co::PdoDefault t1, t2, t3, t4;
	t1.trans_type = t2.trans_type = t3.trans_type = t4.trans_type = 1;
	if (!cfg_.fd) {
		t1.map = {0x20000120, 0x20000220};
		t2.map = {0x20000320, 0x20000420};
		t3.map = {0x20000520, 0x20000620};
		t4.map = {0x20020008};
		t4.valid = false;
		ft_node_->set_tpdo_default(0, t1);
		ft_node_->set_tpdo_default(1, t2);
		ft_node_->set_tpdo_default(2, t3);
		ft_node_->set_tpdo_default(3, t4);
	} else {
		t1.map = {0x20000120, 0x20000220, 0x20000320, 0x20000420, 0x20000520, 0x20000620, 0x20020008};
		ft_node_->set_tpdo_default(0, t1);
	}
}

void Plant::build_dist()
{
	dist_od_ = std::make_unique<co::ObjectDictionary>();
	co::ObjectDictionary &od = *dist_od_;
	od.bind_i32(dist_obj::DISTANCE, 0, &dist_um_, co::Access::ro, "Distance (um)").pdo();
	od.bind_u8(dist_obj::STATUS, 0, &dist_status_, co::Access::ro, "Sensor status").pdo();
	od.bind_f32(dist_obj::DISTANCE_REAL, 0, &dist_m_, co::Access::ro, "Distance (m)").pdo();
	dist_range_[0] = static_cast<uint32_t>(std::lround(cfg_.distance.min_m * 1e6));
	dist_range_[1] = static_cast<uint32_t>(std::lround(cfg_.distance.max_m * 1e6));
	od.add_u8(dist_obj::RANGE, 0, 2, co::Access::const_, "Highest sub-index supported");
	od.bind_u32(dist_obj::RANGE, 1, &dist_range_[0], co::Access::ro, "Minimum distance (um)");
	od.bind_u32(dist_obj::RANGE, 2, &dist_range_[1], co::Access::ro, "Maximum distance (um)");
	od.name_object(dist_obj::RANGE, "Measuring range", co::ObjectType::ARRAY);

	co::NodeConfig nc;
	nc.node_id = cfg_.dist_id;
	nc.fd = cfg_.fd;
	nc.device_type = 0x00000194;
	nc.device_name = "primo distance sensor";
	nc.n_rpdo = 0;
	nc.n_tpdo = 1;
	nc.sw_version = "1.0";
	nc.vendor_id = kVendorId;
	nc.product_code = 0x404D;
	nc.revision = kRevision;
	nc.heartbeat_ms = cfg_.heartbeat_ms;
	dist_node_ = std::make_unique<co::Node>(od, nc, [this](const hal_can_frame_t &f) { send(f); });
	co::PdoDefault t1;
	t1.trans_type = 1;
	t1.map = {0x21000020, 0x21010008};
	dist_node_->set_tpdo_default(0, t1);
}

void Plant::build_io()
{
	io_od_ = std::make_unique<co::ObjectDictionary>();
	co::ObjectDictionary &od = *io_od_;
	od.add_u8(io_obj::READ_INPUT_8, 0, 1, co::Access::const_, "Number of input 8-bit");
	od.bind_u8(io_obj::READ_INPUT_8, 1, &io_in_, co::Access::ro, "Read input 8-bit din1..din8").pdo();
	od.name_object(io_obj::READ_INPUT_8, "Read input 8-bit", co::ObjectType::ARRAY);
	od.add_u8(io_obj::WRITE_OUTPUT_8, 0, 1, co::Access::const_, "Number of output 8-bit");
	od.bind_u8(io_obj::WRITE_OUTPUT_8, 1, &io_out_, co::Access::rw, "Write output 8-bit do1..do8").pdo();
	od.name_object(io_obj::WRITE_OUTPUT_8, "Write output 8-bit", co::ObjectType::ARRAY);
	od.add_u8(io_obj::ERROR_MODE_8, 0, 1, co::Access::const_, "Number of error mode output 8-bit");
	od.bind_u8(io_obj::ERROR_MODE_8, 1, &io_err_mode_, co::Access::rw, "Error mode output 8-bit do1..do8");
	od.name_object(io_obj::ERROR_MODE_8, "Error mode output 8-bit", co::ObjectType::ARRAY);
	od.add_u8(io_obj::ERROR_VALUE_8, 0, 1, co::Access::const_, "Number of error value output 8-bit");
	od.bind_u8(io_obj::ERROR_VALUE_8, 1, &io_err_value_, co::Access::rw, "Error value output 8-bit do1..do8");
	od.name_object(io_obj::ERROR_VALUE_8, "Error value output 8-bit", co::ObjectType::ARRAY);

	co::NodeConfig nc;
	nc.node_id = cfg_.io_id;
	nc.fd = cfg_.fd;
	nc.device_type = io_obj::kDeviceType;
	nc.device_name = "primo-io";
	nc.n_rpdo = 1;
	nc.n_tpdo = 1;
	nc.sw_version = "1.0";
	nc.vendor_id = kVendorId;
	nc.product_code = io_obj::kProductCode;
	nc.revision = kRevision;
	nc.heartbeat_ms = cfg_.heartbeat_ms;
	io_node_ = std::make_unique<co::Node>(od, nc, [this](const hal_can_frame_t &f) { send(f); });
	co::PdoDefault t1, r1;
	t1.trans_type = 255;  // event: on a change of the inputs, the event timer, entering OPERATIONAL
	t1.inhibit_100us = io_obj::kInhibit100us;
	t1.event_ms = io_obj::kEventTimerMs;
	t1.map = {0x60000108};
	r1.trans_type = 255;  // applied on reception
	r1.map = {0x62000108};
	io_node_->set_tpdo_default(0, t1);
	io_node_->set_rpdo_default(0, r1);
	io_node_->on_event([this](const co::NodeEvent &ev) {
		if (ev.kind == co::NodeEvent::HEARTBEAT_LOST)
			io_error_outputs("heartbeat of the master lost");
		else if (ev.kind == co::NodeEvent::NMT_STATE && ev.state == co::NmtState::STOPPED)
			io_error_outputs("NMT stop");
		else if (ev.kind == co::NodeEvent::NMT_STATE && ev.state == co::NmtState::INITIALISATION)
			io_error_outputs("NMT reset");
	});
}

void Plant::io_error_outputs(const char *why)
{
	const uint8_t before = io_out_;
	io_out_ = static_cast<uint8_t>((io_out_ & ~io_err_mode_) | (io_err_value_ & io_err_mode_));
	if (io_out_ != before)
		trace("outputs 0x%02X -> 0x%02X (error values: %s)", before, io_out_, why);
}

void Plant::build_enc()
{
	enc_od_ = std::make_unique<co::ObjectDictionary>();
	co::ObjectDictionary &od = *enc_od_;
	od.bind_i32(enc_obj::POSITION, 0, &enc_pos_, co::Access::ro, "Position value").pdo();
	od.bind_u32(enc_obj::MEASURING_STEP, 0, &enc_step_nm_, co::Access::ro, "Linear encoder measuring step");
	od.add_u8(enc_obj::SPEED, 0, 1, co::Access::const_, "Highest sub-index supported");
	od.bind_i16(enc_obj::SPEED, 1, &enc_speed_, co::Access::ro, "Speed value channel 1").pdo();
	od.name_object(enc_obj::SPEED, "Speed value", co::ObjectType::ARRAY);

	co::NodeConfig nc;
	nc.node_id = cfg_.enc_id;
	nc.fd = cfg_.fd;
	nc.device_type = enc_obj::kDeviceType;
	nc.device_name = "primo-enc";
	nc.n_rpdo = 0;
	nc.n_tpdo = 1;
	nc.sw_version = "1.0";
	nc.vendor_id = kVendorId;
	nc.product_code = enc_obj::kProductCode;
	nc.revision = kRevision;
	nc.heartbeat_ms = cfg_.heartbeat_ms;
	enc_node_ = std::make_unique<co::Node>(od, nc, [this](const hal_can_frame_t &f) { send(f); });
	co::PdoDefault t1;
	t1.trans_type = enc_obj::kEverySyncs;  // every 10th SYNC from NMT start, sampled at it
	t1.map = {0x60040020, 0x60300110};
	enc_node_->set_tpdo_default(0, t1);
}

void Plant::trace(const char *fmt, ...)
{
	if (!trace_)
		return;
	char line[160];
	va_list ap;
	va_start(ap, fmt);
	std::vsnprintf(line, sizeof line, fmt, ap);
	va_end(ap);
	trace_(now_ns_, line);
}

double Plant::piece_travel_m() const
{
	if (piece_ < 0)
		return 0.0;
	return (arm_->box_pose(piece_).translation() - piece_p0_).dot(belt_dir_);
}

/// The actuators at the start of a physics step: the outputs as they stand,
/// the conveyor's workpiece placed for the step.
void Plant::cell_step()
{
	const double t = static_cast<double>(step_count_) * dt_;
	const uint8_t out = io_out_;
	if ((out ^ applied_out_) & io_obj::DO_CONVEYOR) {
		const bool on = out & io_obj::DO_CONVEYOR;
		if (piece_ >= 0 && !conveyor_.at_end())
			trace("conveyor %s (do2 = %d)", on ? "starting" : "stopping", on ? 1 : 0);
	}
	applied_out_ = out;
	gripper_.step(out & io_obj::DO_GRIPPER);
	if (piece_ < 0)
		return;
	conveyor_.run(out & io_obj::DO_CONVEYOR, t);
	const double s0 = conveyor_.travel_m();
	conveyor_.advance(t + dt_);
	const double s1 = conveyor_.travel_m();
	(void)arm_->set_kinematic_motion(piece_, piece_p0_ + s0 * belt_dir_, ((s1 - s0) / dt_) * belt_dir_);
}

/// The inputs and the encoder at the end of a cycle (the SYNC's instant);
/// a change of the inputs triggers the I/O node's event TPDO.
void Plant::sample_cell()
{
	uint8_t in = 0;
	if (gripper_.closed()) {
		in |= io_obj::DIN_GRIPPER_CLOSED;
		for (size_t b = 0; b < scene_->boxes.size(); b++)
			if (!scene_->boxes[b].is_static && arm_->touched(static_cast<int>(b)))
				in |= io_obj::DIN_PART_PRESENT;
	}
	if (piece_ >= 0) {
		if (conveyor_.at_end())
			in |= io_obj::DIN_CONVEYOR_END;
		if (conveyor_.running())
			in |= io_obj::DIN_CONVEYOR_RUNNING;
		enc_pos_ = static_cast<int32_t>(std::lround(conveyor_.travel_m() * 1e6));
		enc_speed_ = static_cast<int16_t>(std::clamp<long>(std::lround(conveyor_.speed_m_s() * 1e4), -32768, 32767));
	}
	if (in == io_in_)
		return;
	const uint8_t ch = static_cast<uint8_t>(in ^ io_in_);
	if (ch & io_obj::DIN_GRIPPER_CLOSED)
		trace("gripper %s (din1 = %d)", (in & io_obj::DIN_GRIPPER_CLOSED) ? "closed" : "open",
		      (in & io_obj::DIN_GRIPPER_CLOSED) ? 1 : 0);
	if (ch & io_obj::DIN_PART_PRESENT)
		trace("part %s (din2 = %d)", (in & io_obj::DIN_PART_PRESENT) ? "present" : "gone",
		      (in & io_obj::DIN_PART_PRESENT) ? 1 : 0);
	if (ch & io_obj::DIN_CONVEYOR_END)
		trace("conveyor: workpiece at the end, travel %.6f m (din3 = 1)", conveyor_.travel_m());
	if (ch & io_obj::DIN_CONVEYOR_RUNNING)
		trace("conveyor %s (din4 = %d)", (in & io_obj::DIN_CONVEYOR_RUNNING) ? "running at its set speed" : "not at its set speed",
		      (in & io_obj::DIN_CONVEYOR_RUNNING) ? 1 : 0);
	io_in_ = in;
	stats_.io_tpdos++;
	io_node_->trigger_tpdo(0, synced_ ? now_ns_ : node_ns_);
}

void Plant::choose_gear_stiffness()
{
	// Probe the smallest effective inertia 1 / (M^-1)_jj of every joint: a
	// second arm without gravity, friction, damping or scene, a unit torque
	// impulse from rest, in a few configurations around q0. The gear's
	// stiffness then puts the coupled link's frequency at w h = 0.4 (the
	// explicit coupling is stable up to about 2, and sqrt(6) x 0.4 < 1
	// bounds all six together), with 15 % of critical damping.
	arm::Scene bare;
	bare.gravity = {0, 0, 0};
	bare.robot = scene_->robot;
	arm::ArmConfig ac;
	ac.physics_hz = cfg_.physics_hz;
	ac.friction_scale = 0;
	ac.damping_scale = 0;
	arm::Arm probe(*model_, bare, ac);
	std::array<double, kJoints> m_min;
	m_min.fill(1e300);
	const double offs[][3] = {{0, 0, 0}, {0.8, -1.2, 1.0}, {-0.8, 1.5, -1.0}, {0.4, 0.6, 1.5}, {-0.4, -0.6, -1.5}};
	for (const auto &o : offs) {
		double q[kJoints];
		for (int i = 0; i < kJoints; i++)
			q[i] = q_[static_cast<size_t>(i)];
		q[1] += o[0];
		q[2] += o[1];
		q[4] += o[2];
		for (int i = 0; i < kJoints; i++) {
			const arm::Joint &jt = model_->joints[static_cast<size_t>(probe.kinematics().joint_of(i))];
			if (jt.has_limit)
				q[i] = std::clamp(q[i], jt.lower + 0.05, jt.upper - 0.05);
		}
		for (int j = 0; j < kJoints; j++) {
			double tau[kJoints] = {0, 0, 0, 0, 0, 0};
			tau[j] = 1.0;
			probe.set_joint_state(q, nullptr);
			probe.apply_torques(tau, kJoints);
			probe.step(dt_);
			double qd[kJoints];
			probe.joint_state(nullptr, qd);
			if (qd[j] > 0)
				m_min[static_cast<size_t>(j)] = std::min(m_min[static_cast<size_t>(j)], dt_ / qd[j]);
		}
	}
	const double w = 0.4 / dt_;
	for (size_t j = 0; j < kJoints; j++) {
		const double m = std::isfinite(m_min[j]) && m_min[j] < 1e299 ? m_min[j] : 1e-3;
		k_[j] = m * w * w;
		c_[j] = 2.0 * 0.15 * m * w;
	}
}

void Plant::start()
{
	for (int j = 0; j < kJoints; j++) {
		drive::JointState js{rot_q_[static_cast<size_t>(j)], rot_qd_[static_cast<size_t>(j)]};
		(void)drives_[static_cast<size_t>(j)]->step(dt_, js);
	}
	for (auto &n : drive_nodes_)
		n->start(now_ns_);
	ft_node_->start(now_ns_);
	dist_node_->start(now_ns_);
	io_node_->start(now_ns_);
	enc_node_->start(now_ns_);
	sample_sensors();
	flush_emcy();
}

void Plant::physics_step()
{
	const auto t0 = profile_ ? Clock::now() : Clock::time_point{};
	if (inject_nan_ >= 0 && inject_nan_ < kJoints) {
		rot_q_[static_cast<size_t>(inject_nan_)] = std::nan("");
		rot_qd_[static_cast<size_t>(inject_nan_)] = std::nan("");
		inject_nan_ = -1;
	}
	const double h = dt_;
	cell_step();
	step_count_++;
	for (size_t j = 0; j < kJoints; j++) {
		const drive::JointState js{rot_q_[j], rot_qd_[j]};
		const drive::JointOutput out = drives_[j]->step(h, js);
		if (!std::isfinite(rot_q_[j]) || !std::isfinite(rot_qd_[j])) {
			// the drive has seen it (encoder fault); the rotor rejoins the link
			stats_.physics_nonfinite++;
			rot_q_[j] = q_[j];
			rot_qd_[j] = qd_[j];
		}
		double tm = std::isfinite(out.torque_nm) ? out.torque_nm : 0.0;
		stats_.peak_motor_torque_nm[j] = std::max(stats_.peak_motor_torque_nm[j], std::fabs(tm));
		if (std::fabs(tm) > effort_[j]) {
			// the motor is sized to the joint: at most the URDF effort at the gear output
			tm = std::clamp(tm, -effort_[j], effort_[j]);
			stats_.torque_clamps++;
		}
		// rotor: J w' = J w + h (tm + tb - k (x + h w' - q) - c (w' - qd)), implicit in its own state
		const double jr = jr_[j], k = k_[j], c = c_[j];
		const double den = jr + h * c + h * h * k;
		double rhs = jr * rot_qd_[j] + h * (tm - k * (rot_q_[j] - q_[j]) + c * qd_[j]);
		if (out.brake_torque_nm > 0) {
			// the brake holds the rotor still with up to its torque
			const double tb = std::clamp(-rhs / h, -out.brake_torque_nm, out.brake_torque_nm);
			rhs += h * tb;
		}
		rot_qd_[j] = rhs / den;
		rot_q_[j] += h * rot_qd_[j];
		tau_[j] = k * (rot_q_[j] - q_[j]) + c * (rot_qd_[j] - qd_[j]);
	}
	const auto t1 = profile_ ? Clock::now() : Clock::time_point{};
	const uint64_t clamps0 = arm_->counters().torque_clamps;
	if (arm_->apply_torques(tau_.data(), kJoints) != 0)
		stats_.physics_nonfinite++;
	if (arm_->step(h) != 0)
		stats_.physics_nonfinite++;
	stats_.torque_clamps += arm_->counters().torque_clamps - clamps0;
	arm_->joint_state(q_.data(), qd_.data());
	stats_.physics_steps++;
	if (profile_) {
		stats_.drives_s += std::chrono::duration<double>(t1 - t0).count();
		stats_.physics_s += since(t1);
	}
}

void Plant::sample_sensors()
{
	double w[6];
	arm_->ft_read(w);
	const bool ft_bad = sensor_fault_[0] || !finite6(w);
	uint8_t st = 0;
	if (ft_bad) {
		st |= ft_obj::ST_FAULT;
		for (int i = 0; i < 6; i++) {
			ft_i_[i] = 0;
			ft_f_[i] = 0.0f;
		}
	} else {
		bool over = false;
		for (int i = 0; i < 6; i++) {
			const double range = i < 3 ? ft_obj::kForceRangeN : ft_obj::kTorqueRangeNm;
			ft_i_[i] = to_milli(w[i], range, &over);
			ft_f_[i] = static_cast<float>(std::clamp(w[i], -range, range));
		}
		if (over)
			st |= ft_obj::ST_OVERLOAD;
	}
	ft_status_ = st;

	double d = arm_->distance_read();
	const bool d_bad = sensor_fault_[1] || !std::isfinite(d);
	uint8_t ds = 0;
	if (d_bad) {
		ds |= dist_obj::ST_FAULT;
		dist_um_ = 0;
		dist_m_ = 0.0f;
	} else {
		if (d >= cfg_.distance.max_m)
			ds |= dist_obj::ST_NO_TARGET;
		dist_um_ = static_cast<int32_t>(std::lround(d * 1e6));
		dist_m_ = static_cast<float>(d);
	}
	dist_status_ = ds;

	co::Node *nodes[2] = {ft_node_.get(), dist_node_.get()};
	const bool bad[2] = {ft_bad, d_bad};
	for (int s = 0; s < 2; s++) {
		if (bad[s] && !sensor_fault_reported_[s]) {
			sensor_fault_reported_[s] = true;
			nodes[s]->emcy(kEmcySensorFault, co::err_reg::MANUFACTURER);
		} else if (!bad[s] && sensor_fault_reported_[s]) {
			sensor_fault_reported_[s] = false;
			nodes[s]->error_reset();
		}
	}
}

void Plant::flush_emcy()
{
	for (size_t j = 0; j < kJoints; j++) {
		uint16_t code;
		while (drives_[j]->pop_emcy(&code)) {
			if (code == 0) {
				drive_nodes_[j]->error_reset();
			} else if (code == conn_emcy_[j]) {
				conn_emcy_[j] = 0;  // the CANopen stack sent this EMCY when it saw the loss
			} else {
				drive_nodes_[j]->emcy(code, drives_[j]->error_register());
			}
		}
	}
}

void Plant::run_cycle()
{
	for (int s = 0; s < steps_per_cycle_; s++)
		physics_step();
	now_ns_ += cycle_ns_;
	stats_.cycles++;
	sample_sensors();
	sample_cell();
	flush_emcy();
}

void Plant::deliver(const hal_can_frame_t &f, uint64_t now_ns)
{
	const auto t0 = profile_ ? Clock::now() : Clock::time_point{};
	for (auto &n : drive_nodes_)
		n->on_frame(f, now_ns);
	ft_node_->on_frame(f, now_ns);
	dist_node_->on_frame(f, now_ns);
	io_node_->on_frame(f, now_ns);
	enc_node_->on_frame(f, now_ns);
	tick(now_ns);
	if (profile_)
		stats_.canopen_s += since(t0);
}

void Plant::on_frame(const hal_can_frame_t &f)
{
	stats_.frames_in++;
	const bool sync = f.id == kSyncCobId && (f.flags & (HAL_CAN_FLAG_EFF | HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_ERR)) == 0;
	if (sync) {
		if (!synced_) {
			// from the first SYNC on, time is simulated: the nodes' timers
			// restart at simulated time 0, as if the SYNC came at power-on
			synced_ = true;
			for (auto &n : drive_nodes_)
				n->rebase_time(now_ns_);
			ft_node_->rebase_time(now_ns_);
			dist_node_->rebase_time(now_ns_);
			io_node_->rebase_time(now_ns_);
			enc_node_->rebase_time(now_ns_);
		}
		stats_.syncs++;
		run_cycle();
	}
	deliver(f, synced_ ? now_ns_ : presync_ns_);
}

void Plant::presync_tick(uint64_t wall_ns)
{
	if (synced_ || wall_ns <= presync_ns_)
		return;
	presync_ns_ = wall_ns;
	tick(wall_ns);
}

void Plant::on_frame_at(const hal_can_frame_t &f, uint64_t now_ns)
{
	stats_.frames_in++;
	if (f.id == kSyncCobId && (f.flags & (HAL_CAN_FLAG_EFF | HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_ERR)) == 0)
		stats_.syncs++;
	deliver(f, now_ns);
}

void Plant::tick(uint64_t now_ns)
{
	for (auto &n : drive_nodes_)
		n->tick(now_ns);
	ft_node_->tick(now_ns);
	dist_node_->tick(now_ns);
	io_node_->tick(now_ns);
	enc_node_->tick(now_ns);
	node_ns_ = now_ns;
}

const PlantStats &Plant::stats() const
{
	uint64_t len = 0, ign = 0, ab = 0;
	auto add = [&](const co::Node &n) {
		len += n.stats().rpdo_length;
		ign += n.stats().ignored;
		ab += n.stats().sdo_aborts_sent;
	};
	for (const auto &n : drive_nodes_)
		add(*n);
	add(*ft_node_);
	add(*dist_node_);
	add(*io_node_);
	add(*enc_node_);
	stats_.rpdo_length = len;
	stats_.ignored = ign;
	stats_.sdo_aborts = ab;
	return stats_;
}

void Plant::joint_state(double q[kJoints], double qd[kJoints]) const
{
	arm_->joint_state(q, qd);
}

void Plant::write_eds_files(const std::string &dir) const
{
	struct Item {
		const char *file;
		const co::ObjectDictionary *od;
		const char *desc;
		const char *product;
		uint32_t code;
	};
	const Item items[5] = {
		{"primo-drive.eds", drive_ods_[0].get(), "primo emulated CiA 402 servo drive (CSP, CSV, CST)",
		 "primo servo drive", 0x402},
		{"primo-ft.eds", ft_od_.get(), "primo emulated 6-axis force/torque sensor", "primo F/T sensor", 0x404F},
		{"primo-dist.eds", dist_od_.get(), "primo emulated distance sensor (ray along the tool axis)",
		 "primo distance sensor", 0x404D},
		{"primo-io.eds", io_od_.get(), "primo emulated CiA 401 digital I/O module (gripper/tool, conveyor)",
		 "primo-io", io_obj::kProductCode},
		{"primo-enc.eds", enc_od_.get(), "primo emulated CiA 406 linear absolute encoder (the conveyor)",
		 "primo-enc", enc_obj::kProductCode},
	};
	for (const Item &it : items) {
		co::EdsInfo info;
		info.file_name = it.file;
		info.description = it.desc;
		info.created_by = "primo-plant --write-eds";
		info.vendor_name = "primo";
		info.vendor_number = kVendorId;
		info.product_name = it.product;
		info.product_number = it.code;
		info.revision_number = kRevision;
		info.fd = cfg_.fd;
		const std::string path = dir + "/" + it.file;
		std::ofstream out(path, std::ios::binary | std::ios::trunc);
		if (!out)
			throw std::runtime_error("cannot write " + path);
		try {
			co::write_eds(*it.od, out, info);
			out.close();
			if (!out)
				throw std::runtime_error("write failed");
		} catch (const std::exception &e) {
			throw std::runtime_error("cannot write " + path + ": " + e.what());
		}
	}
}

}  // namespace primo::plant
