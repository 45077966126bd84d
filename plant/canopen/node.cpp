/* canopen/node.cpp — NMT, heartbeat, SDO server, SYNC, PDOs and EMCY of a CiA 301 slave. */
#include "canopen/node.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace primo::co {

namespace {

constexpr uint64_t NS_PER_MS = 1000000ull;
constexpr uint32_t COB_INVALID = 0x80000000u;
constexpr uint32_t COB_NO_RTR = 0x40000000u;
constexpr uint32_t COB_EXT = 0x20000000u;

uint16_t rd16(const uint8_t *p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }
uint32_t rd32(const uint8_t *p)
{
	return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
	       static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}
void wr32(uint8_t *p, uint32_t v)
{
	for (unsigned i = 0; i < 4; i++)
		p[i] = static_cast<uint8_t>(v >> (8 * i));
}

/* CAN-IDs CiA 301 reserves for NMT, SYNC/EMCY, SDO, heartbeat and LSS. */
bool restricted_id(uint32_t id)
{
	return id <= 0x07Fu || (id >= 0x101u && id <= 0x180u) || (id >= 0x581u && id <= 0x5FFu) ||
	       (id >= 0x601u && id <= 0x67Fu) || (id >= 0x6E0u && id <= 0x6FFu) || id >= 0x701u;
}

} // namespace

const char *nmt_state_name(NmtState s)
{
	switch (s) {
	case NmtState::INITIALISATION: return "INITIALISATION";
	case NmtState::STOPPED: return "STOPPED";
	case NmtState::OPERATIONAL: return "OPERATIONAL";
	case NmtState::PRE_OPERATIONAL: return "PRE-OPERATIONAL";
	}
	return "?";
}

uint8_t Node::fd_len(size_t n)
{
	static const uint8_t lens[] = {12, 16, 20, 24, 32, 48, 64};
	if (n <= 8)
		return static_cast<uint8_t>(n);
	for (uint8_t l : lens)
		if (n <= l)
			return l;
	return 64;
}

Node::Node(ObjectDictionary &od, const NodeConfig &cfg, SendFn send)
	: od_(od), cfg_(cfg), send_(std::move(send))
{
	if (cfg.node_id < 1 || cfg.node_id > 127)
		throw std::invalid_argument("CANopen node-ID must be 1..127");
	if (cfg.n_rpdo > MAX_PDO || cfg.n_tpdo > MAX_PDO)
		throw std::invalid_argument("at most 4 RPDOs and 4 TPDOs");
	if (!send_)
		throw std::invalid_argument("Node needs a send callback");
	register_objects();
}

void Node::emit(NodeEvent::Kind k, uint8_t id, uint8_t pdo)
{
	if (event_)
		event_(NodeEvent{k, state_, id, pdo});
}

void Node::send(const hal_can_frame_t &f)
{
	if (stats_.frames_out != UINT32_MAX)
		stats_.frames_out++;
	send_(f);
}

static void bump(uint32_t &c)
{
	if (c != UINT32_MAX)
		c++;
}

void Node::register_objects()
{
	const uint8_t id = cfg_.node_id;
	device_type_ = cfg_.device_type;
	od_.bind_u32(0x1000, 0, &device_type_, Access::ro, "Device type");
	od_.bind_u8(0x1001, 0, &err_reg_, Access::ro, "Error register").pdo();

	od_.name_object(0x1003, "Pre-defined error field", ObjectType::ARRAY);
	od_.bind_u8(0x1003, 0, &hist_count_, Access::rw, "Number of errors")
		.write_hook([](Entry &, const uint8_t *d, size_t) {
			return d[0] == 0 ? 0u : abort_code::RANGE;
		})
		.after([this](Entry &) { std::fill(std::begin(hist_), std::end(hist_), 0u); });
	for (unsigned i = 0; i < ERROR_HISTORY; i++) {
		char nm[32];
		std::snprintf(nm, sizeof nm, "Standard error field %u", i + 1u);
		od_.bind_u32(0x1003, static_cast<uint8_t>(i + 1u), &hist_[i], Access::ro, nm);
	}

	sync_cob_ = 0x80;
	od_.bind_u32(0x1005, 0, &sync_cob_, Access::rw, "COB-ID SYNC")
		.write_hook([](Entry &, const uint8_t *d, size_t) {
			uint32_t v = rd32(d);
			/* consumer only: no generator bit, 11-bit identifiers */
			if (v & (COB_NO_RTR | COB_EXT) || (v & 0x1FFFF800u))
				return abort_code::RANGE;
			return 0u;
		});
	od_.add_string(0x1008, 0, cfg_.device_name, Access::const_, "Manufacturer device name");
	if (!cfg_.hw_version.empty())
		od_.add_string(0x1009, 0, cfg_.hw_version, Access::const_, "Manufacturer hardware version");
	if (!cfg_.sw_version.empty())
		od_.add_string(0x100A, 0, cfg_.sw_version, Access::const_, "Manufacturer software version");

	emcy_cob_ = 0x80u + id;
	od_.bind_u32(0x1014, 0, &emcy_cob_, Access::rw, "COB-ID EMCY")
		.relative_to_nodeid(0x80)
		.write_hook([this](Entry &, const uint8_t *d, size_t) {
			uint32_t v = rd32(d);
			if ((v & (COB_NO_RTR | COB_EXT)) || (v & 0x1FFFF800u))
				return abort_code::RANGE;
			if (!(v & COB_INVALID) && !(emcy_cob_ & COB_INVALID) &&
			    (v & 0x7FFu) != (emcy_cob_ & 0x7FFu))
				return abort_code::RANGE;
			return 0u;
		});

	od_.name_object(0x1016, "Consumer heartbeat time", ObjectType::ARRAY);
	od_.bind_u8(0x1016, 0, &hb_count_, Access::ro, "Number of entries");
	for (unsigned i = 0; i < HB_CONSUMERS; i++) {
		char nm[32];
		std::snprintf(nm, sizeof nm, "Consumer heartbeat time %u", i + 1u);
		od_.bind_u32(0x1016, static_cast<uint8_t>(i + 1u), &hb_[i].param, Access::rw, nm)
			.write_hook([this, i](Entry &, const uint8_t *d, size_t) {
				uint32_t v = rd32(d);
				if (v & 0xFF000000u)
					return abort_code::RANGE;
				uint32_t nid = (v >> 16) & 0xFFu;
				if ((v & 0xFFFFu) == 0 || nid == 0 || nid > 127)
					return 0u;
				for (unsigned j = 0; j < HB_CONSUMERS; j++)
					if (j != i && ((hb_[j].param >> 16) & 0xFFu) == nid &&
					    (hb_[j].param & 0xFFFFu) != 0)
						return abort_code::PARAM_INCOMPATIBLE;
				return 0u;
			})
			.after([this, i](Entry &) {
				hb_[i].armed = false;
				hb_[i].lost = false;
			});
	}

	hb_ms_ = cfg_.heartbeat_ms;
	od_.bind_u16(0x1017, 0, &hb_ms_, Access::rw, "Producer heartbeat time")
		.after([this](Entry &) { hb_next_ = now_ + hb_ms_ * NS_PER_MS; });

	od_.name_object(0x1018, "Identity object", ObjectType::RECORD);
	vendor_ = cfg_.vendor_id;
	product_ = cfg_.product_code;
	revision_ = cfg_.revision;
	serial_ = cfg_.serial;
	od_.bind_u8(0x1018, 0, &id_count_, Access::ro, "Highest sub-index supported");
	od_.bind_u32(0x1018, 1, &vendor_, Access::ro, "Vendor-ID");
	od_.bind_u32(0x1018, 2, &product_, Access::ro, "Product code");
	od_.bind_u32(0x1018, 3, &revision_, Access::ro, "Revision number");
	od_.bind_u32(0x1018, 4, &serial_, Access::ro, "Serial number");

	od_.name_object(0x1200, "SDO server parameter", ObjectType::RECORD);
	sdo_rx_ = 0x600u + id;
	sdo_tx_ = 0x580u + id;
	od_.bind_u8(0x1200, 0, &sdo_count_, Access::ro, "Highest sub-index supported");
	od_.bind_u32(0x1200, 1, &sdo_rx_, Access::ro, "COB-ID client to server").relative_to_nodeid(0x600);
	od_.bind_u32(0x1200, 2, &sdo_tx_, Access::ro, "COB-ID server to client").relative_to_nodeid(0x580);

	for (unsigned n = 0; n < cfg_.n_rpdo; n++)
		register_pdo(rpdo_p_[n], false, n);
	for (unsigned n = 0; n < cfg_.n_tpdo; n++)
		register_pdo(tpdo_p_[n], true, n);
}

uint32_t Node::check_cob_id(uint32_t v) const
{
	if ((v & COB_EXT) || (v & 0x1FFFF800u))
		return abort_code::RANGE;
	if (!(v & COB_INVALID) && restricted_id(v & 0x7FFu))
		return abort_code::RANGE;
	return 0;
}

uint32_t Node::check_map_entry(const Pdo &p, uint32_t v, MapItem *out) const
{
	out->e = nullptr;
	out->bytes = 0;
	if (v == 0)
		return 0;
	uint16_t idx = static_cast<uint16_t>(v >> 16);
	uint8_t sub = static_cast<uint8_t>(v >> 8);
	unsigned bits = v & 0xFFu;
	if (bits == 0 || bits % 8u)
		return abort_code::NOT_MAPPABLE;
	if (idx >= 0x0002 && idx <= 0x0007) { /* dummy mapping: RPDO only */
		static const unsigned dbits[] = {8, 16, 32, 8, 16, 32};
		if (p.tx || sub != 0 || bits != dbits[idx - 2])
			return abort_code::NOT_MAPPABLE;
		out->bytes = static_cast<uint8_t>(bits / 8u);
		return 0;
	}
	const Entry *e = od_.find(idx, sub);
	if (!e)
		return od_.has_index(idx) ? abort_code::NO_SUBINDEX : abort_code::NO_OBJECT;
	if (!e->pdo_mappable || !type_size(e->type) || e->bits() != bits)
		return abort_code::NOT_MAPPABLE;
	if (p.tx ? !e->readable() : !e->writable())
		return abort_code::NOT_MAPPABLE;
	out->e = const_cast<Entry *>(e);
	out->bytes = static_cast<uint8_t>(bits / 8u);
	return 0;
}

uint32_t Node::build_map(Pdo &p, unsigned count)
{
	unsigned max_entries = cfg_.fd ? MAX_MAP_FD : MAX_MAP_CLASSIC;
	unsigned max_bytes = cfg_.fd ? 64u : 8u;
	if (count > max_entries)
		return abort_code::RANGE;
	MapItem items[MAX_MAP_FD];
	unsigned total = 0;
	for (unsigned i = 0; i < count; i++) {
		if (p.map[i] == 0)
			return abort_code::NOT_MAPPABLE;
		uint32_t rc = check_map_entry(p, p.map[i], &items[i]);
		if (rc)
			return rc;
		total += items[i].bytes;
		if (total > max_bytes)
			return abort_code::PDO_LENGTH;
	}
	std::copy(items, items + count, p.items);
	p.nitems = count;
	p.len = total;
	return 0;
}

void Node::register_pdo(Pdo &p, bool tx, unsigned n)
{
	p.tx = tx;
	p.num = n;
	const uint16_t com = static_cast<uint16_t>((tx ? 0x1800u : 0x1400u) + n);
	const uint16_t map = static_cast<uint16_t>((tx ? 0x1A00u : 0x1600u) + n);
	const uint32_t base = (tx ? 0x180u : 0x200u) + 0x100u * n;
	p.def.cob_id = base + cfg_.node_id;
	p.def.valid = false;
	p.def.trans_type = 255;
	apply_default(p);

	char nm[48];
	std::snprintf(nm, sizeof nm, "%s communication parameter %u", tx ? "TPDO" : "RPDO", n + 1u);
	od_.name_object(com, nm, ObjectType::RECORD);
	od_.bind_u8(com, 0, &p.com_count, Access::ro, "Highest sub-index supported");
	Entry &cob = od_.bind_u32(com, 1, &p.cob_id, Access::rw, tx ? "COB-ID used by TPDO" : "COB-ID used by RPDO");
	if (n < 4)
		cob.relative_to_nodeid(base | COB_INVALID);
	cob.write_hook([this, &p](Entry &, const uint8_t *d, size_t) {
		uint32_t v = rd32(d);
		uint32_t rc = check_cob_id(v);
		if (rc)
			return rc;
		if (!(v & COB_INVALID) && !(p.cob_id & COB_INVALID) && (v & 0x7FFu) != (p.cob_id & 0x7FFu))
			return abort_code::RANGE; /* CAN-ID of a valid PDO cannot change */
		return 0u;
	});
	cob.after([this, &p](Entry &) {
		p.pending = false;
		p.sync_count = 0;
		p.deadline_armed = false;
		p.lost = false;
		if (p.tx && (p.trans >= 254) && p.event_ms)
			p.deadline = now_ + p.event_ms * NS_PER_MS;
	});
	od_.bind_u8(com, 2, &p.trans, Access::rw, "Transmission type")
		.write_hook([](Entry &, const uint8_t *d, size_t) {
			return (d[0] <= 240 || d[0] >= 254) ? 0u : abort_code::RANGE;
		})
		.after([&p](Entry &) {
			p.pending = false;
			p.sync_count = 0;
		});
	if (tx)
		od_.bind_u16(com, 3, &p.inhibit, Access::rw, "Inhibit time")
			.write_hook([&p](Entry &, const uint8_t *, size_t) {
				return (p.cob_id & COB_INVALID) ? 0u : abort_code::STATE;
			});
	od_.bind_u16(com, 5, &p.event_ms, Access::rw, tx ? "Event timer" : "Event-timer (deadline)")
		.after([this, &p](Entry &) {
			p.deadline_armed = false;
			p.lost = false;
			if (p.tx)
				p.deadline = now_ + p.event_ms * NS_PER_MS;
		});

	std::snprintf(nm, sizeof nm, "%s mapping parameter %u", tx ? "TPDO" : "RPDO", n + 1u);
	od_.name_object(map, nm, ObjectType::RECORD);
	od_.bind_u8(map, 0, &p.map_count, Access::rw, "Number of mapped objects")
		.write_hook([this, &p](Entry &, const uint8_t *d, size_t) {
			if (!(p.cob_id & COB_INVALID))
				return abort_code::STATE;
			return build_map(p, d[0]);
		});
	unsigned entries = cfg_.fd ? MAX_MAP_FD : MAX_MAP_CLASSIC;
	for (unsigned i = 0; i < entries; i++) {
		std::snprintf(nm, sizeof nm, "Mapped object %u", i + 1u);
		od_.bind_u32(map, static_cast<uint8_t>(i + 1u), &p.map[i], Access::rw, nm)
			.write_hook([this, &p](Entry &, const uint8_t *d, size_t) {
				if (!(p.cob_id & COB_INVALID) || p.map_count != 0)
					return abort_code::STATE;
				MapItem it;
				return check_map_entry(p, rd32(d), &it);
			});
	}
}

/* Sets the PDO's parameters to p.def and refreshes the default values
 * the dictionary (and the EDS) show for them. */
void Node::apply_default(Pdo &p)
{
	p.cob_id = p.def.cob_id | (p.def.valid ? 0u : COB_INVALID);
	p.trans = p.def.trans_type;
	p.inhibit = p.def.inhibit_100us;
	p.event_ms = p.def.event_ms;
	std::fill(std::begin(p.map), std::end(p.map), 0u);
	std::copy(p.def.map.begin(), p.def.map.end(), p.map);
	p.map_count = static_cast<uint8_t>(p.def.map.size());
	if (build_map(p, p.map_count))
		throw std::invalid_argument("invalid default PDO mapping");
	p.pending = false;
	p.sync_count = 0;
	p.deadline_armed = false;
	p.lost = false;
	p.inhibit_until = 0;
	const uint16_t com = static_cast<uint16_t>((p.tx ? 0x1800u : 0x1400u) + p.num);
	const uint16_t map = static_cast<uint16_t>((p.tx ? 0x1A00u : 0x1600u) + p.num);
	for (unsigned s = 0; s <= MAX_MAP_FD; s++) {
		for (uint16_t idx : {com, map}) {
			Entry *e = od_.find(idx, static_cast<uint8_t>(s));
			if (e)
				e->default_value.assign(e->ptr, e->ptr + e->size);
		}
	}
}

/* A PDO's default (COB-ID 0: the pre-defined connection set's cob_base +
 * 0x100 n + node-ID); on an invalid one the previous default stays. */
void Node::set_pdo_default(Pdo &p, unsigned n, uint32_t cob_base, uint16_t comm_index, const PdoDefault &d,
			   const char *what)
{
	PdoDefault old = p.def;
	p.def = d;
	const uint32_t predefined = cob_base + 0x100u * n + cfg_.node_id;
	if (!p.def.cob_id)
		p.def.cob_id = predefined;
	if (check_cob_id(p.def.cob_id) || (p.def.cob_id & COB_INVALID) ||
	    p.def.map.size() > (cfg_.fd ? MAX_MAP_FD : MAX_MAP_CLASSIC)) {
		p.def = old;
		throw std::invalid_argument(std::string("invalid default ") + what);
	}
	try {
		apply_default(p);
	} catch (...) {
		p.def = old;
		apply_default(p);
		throw;
	}
	Entry *e = od_.find(static_cast<uint16_t>(comm_index + n), 1);
	if (e && (p.def.cob_id & 0x7FFu) != predefined)
		e->nodeid_relative = false;
}

void Node::set_rpdo_default(unsigned n, const PdoDefault &d)
{
	if (n >= cfg_.n_rpdo)
		throw std::invalid_argument("no such RPDO");
	set_pdo_default(rpdo_p_[n], n, 0x200u, 0x1400u, d, "RPDO");
}

void Node::set_tpdo_default(unsigned n, const PdoDefault &d)
{
	if (n >= cfg_.n_tpdo)
		throw std::invalid_argument("no such TPDO");
	set_pdo_default(tpdo_p_[n], n, 0x180u, 0x1800u, d, "TPDO");
}

bool Node::heartbeat_lost(uint8_t id) const
{
	for (const auto &h : hb_)
		if (((h.param >> 16) & 0xFFu) == id && (h.param & 0xFFFFu))
			return h.lost;
	return false;
}

void Node::set_state(NmtState s)
{
	if (s == state_)
		return;
	NmtState old = state_;
	state_ = s;
	if (s == NmtState::STOPPED || s == NmtState::INITIALISATION)
		sdo_state_ = Sdo::IDLE;
	if (s == NmtState::OPERATIONAL || old == NmtState::OPERATIONAL) {
		for (unsigned n = 0; n < cfg_.n_rpdo; n++) {
			rpdo_p_[n].pending = false;
			rpdo_p_[n].latched = false;
			rpdo_p_[n].deadline_armed = false;
			rpdo_p_[n].lost = false;
		}
		for (unsigned n = 0; n < cfg_.n_tpdo; n++) {
			Pdo &p = tpdo_p_[n];
			p.sync_count = 0;
			p.pending = (s == NmtState::OPERATIONAL) && p.trans >= 254;
			p.deadline = now_ + p.event_ms * NS_PER_MS;
			p.inhibit_until = 0;
		}
	}
	emit(NodeEvent::NMT_STATE, cfg_.node_id, 0);
}

void Node::send_heartbeat(uint8_t state_byte)
{
	hal_can_frame_t f{};
	f.id = 0x700u + cfg_.node_id;
	f.len = 1;
	f.data[0] = state_byte;
	send(f);
}

void Node::reset_communication(uint64_t now_ns)
{
	set_state(NmtState::INITIALISATION);
	sdo_state_ = Sdo::IDLE;
	od_.restore_defaults(0x1000, 0x1FFF);
	for (unsigned n = 0; n < cfg_.n_rpdo; n++)
		apply_default(rpdo_p_[n]);
	for (unsigned n = 0; n < cfg_.n_tpdo; n++)
		apply_default(tpdo_p_[n]);
	for (auto &h : hb_) {
		h.armed = false;
		h.lost = false;
	}
	send_heartbeat(0x00); /* boot-up */
	hb_next_ = now_ns + hb_ms_ * NS_PER_MS;
	set_state(NmtState::PRE_OPERATIONAL);
}

void Node::start(uint64_t now_ns)
{
	now_ = std::max(now_, now_ns);
	reset_communication(now_ns);
}

void Node::emcy(uint16_t code, uint8_t reg_bits, const uint8_t *mfr)
{
	err_reg_ = static_cast<uint8_t>(err_reg_ | reg_bits | (code ? err_reg::GENERIC : 0));
	if (code) {
		std::copy_backward(hist_, hist_ + ERROR_HISTORY - 1, hist_ + ERROR_HISTORY);
		uint32_t extra = mfr ? static_cast<uint32_t>(mfr[0] | mfr[1] << 8) : 0u;
		hist_[0] = code | extra << 16;
		if (hist_count_ < ERROR_HISTORY)
			hist_count_++;
	}
	if (state_ == NmtState::STOPPED || state_ == NmtState::INITIALISATION || (emcy_cob_ & COB_INVALID))
		return;
	hal_can_frame_t f{};
	f.id = emcy_cob_ & 0x7FFu;
	f.len = 8;
	f.data[0] = static_cast<uint8_t>(code);
	f.data[1] = static_cast<uint8_t>(code >> 8);
	f.data[2] = err_reg_;
	if (mfr)
		std::memcpy(f.data + 3, mfr, 5);
	send(f);
}

void Node::error_reset()
{
	if (!err_reg_)
		return;
	err_reg_ = 0;
	emcy(emcy_code::NO_ERROR, 0, nullptr);
}

void Node::on_frame(const hal_can_frame_t &f, uint64_t now_ns)
{
	now_ = std::max(now_, now_ns);
	bump(stats_.frames_in);
	/* nothing here uses 29-bit identifiers, remote frames or error frames */
	if ((f.flags & (HAL_CAN_FLAG_ERR | HAL_CAN_FLAG_EFF | HAL_CAN_FLAG_RTR)) ||
	    ((f.flags & HAL_CAN_FLAG_FD) && !cfg_.fd) || f.len > HAL_CAN_MAX_DLEN ||
	    (f.len > 8 && !(f.flags & HAL_CAN_FLAG_FD)) || f.id > 0x7FFu) {
		bump(stats_.ignored);
		return;
	}
	if (f.id == 0) {
		handle_nmt(f, now_ns);
		return;
	}
	if (state_ == NmtState::INITIALISATION) {
		bump(stats_.ignored);
		return;
	}
	if (f.id > 0x700u && f.id <= 0x77Fu) {
		if (f.len == 1)
			handle_heartbeat(static_cast<uint8_t>(f.id - 0x700u), now_ns);
		else
			bump(stats_.ignored);
		return;
	}
	if (state_ == NmtState::STOPPED) {
		bump(stats_.ignored);
		return;
	}
	if (f.id == (sync_cob_ & 0x7FFu)) {
		handle_sync(f, now_ns);
		return;
	}
	if (f.id == sdo_rx_) {
		handle_sdo(f, now_ns);
		return;
	}
	for (unsigned n = 0; n < cfg_.n_rpdo; n++) {
		Pdo &p = rpdo_p_[n];
		if (!(p.cob_id & COB_INVALID) && f.id == (p.cob_id & 0x7FFu)) {
			if (pdo_active())
				handle_rpdo(p, f, now_ns);
			else
				bump(stats_.ignored);
			return;
		}
	}
}

void Node::handle_nmt(const hal_can_frame_t &f, uint64_t now_ns)
{
	if (f.len != 2 || (f.data[1] != 0 && f.data[1] != cfg_.node_id)) {
		if (f.len != 2)
			bump(stats_.ignored);
		return;
	}
	if (state_ == NmtState::INITIALISATION) {
		bump(stats_.ignored);
		return;
	}
	switch (f.data[0]) {
	case nmt_cs::START: set_state(NmtState::OPERATIONAL); break;
	case nmt_cs::STOP: set_state(NmtState::STOPPED); break;
	case nmt_cs::PRE_OPERATIONAL: set_state(NmtState::PRE_OPERATIONAL); break;
	case nmt_cs::RESET_NODE:
		od_.restore_defaults(0x2000, 0xFFFF);
		emit(NodeEvent::RESET_NODE, cfg_.node_id, 0);
		reset_communication(now_ns);
		break;
	case nmt_cs::RESET_COMM: reset_communication(now_ns); break;
	default: bump(stats_.ignored); break;
	}
}

void Node::handle_heartbeat(uint8_t id, uint64_t now_ns)
{
	for (auto &h : hb_) {
		uint16_t t = static_cast<uint16_t>(h.param & 0xFFFFu);
		if (((h.param >> 16) & 0xFFu) != id || t == 0)
			continue;
		h.deadline = now_ns + t * NS_PER_MS;
		h.armed = true;
		if (h.lost) {
			h.lost = false;
			emit(NodeEvent::HEARTBEAT_BACK, id, 0);
		}
	}
}

void Node::unpack(Pdo &p)
{
	unsigned off = 0;
	for (unsigned i = 0; i < p.nitems; i++) {
		const MapItem &it = p.items[i];
		if (it.e) {
			Entry &e = *it.e;
			if (e.on_write || e.after_write || e.has_min || e.has_max || e.type == DataType::BOOLEAN) {
				if (store_value(e, p.buf + off, it.bytes))
					bump(stats_.rpdo_refused);
			} else {
				std::memcpy(e.ptr, p.buf + off, it.bytes);
			}
		}
		off += it.bytes;
	}
}

void Node::handle_rpdo(Pdo &p, const hal_can_frame_t &f, uint64_t now_ns)
{
	bool ok = f.len == p.len || (p.len > 8 && f.len == fd_len(p.len));
	if (!ok) {
		bump(stats_.rpdo_length);
		emcy(emcy_code::PDO_LENGTH, err_reg::COMMUNICATION, nullptr);
		emit(NodeEvent::RPDO_LENGTH, cfg_.node_id, static_cast<uint8_t>(p.num));
		return;
	}
	std::memcpy(p.buf, f.data, p.len);
	if (p.event_ms) {
		p.deadline = now_ns + p.event_ms * NS_PER_MS;
		p.deadline_armed = true;
		p.lost = false;
	}
	if (p.trans <= 240) {
		p.pending = true;
	} else {
		unpack(p);
		if (rpdo_)
			rpdo_(p.num, now_ns);
	}
}

void Node::transmit_tpdo(Pdo &p, uint64_t now_ns)
{
	hal_can_frame_t f{};
	f.id = p.cob_id & 0x7FFu;
	unsigned off = 0;
	for (unsigned i = 0; i < p.nitems; i++) {
		const MapItem &it = p.items[i];
		Entry &e = *it.e;
		if (e.on_read)
			(void)e.on_read(e);
		std::memcpy(f.data + off, e.ptr, it.bytes);
		off += it.bytes;
	}
	f.len = fd_len(p.len);
	if (p.len > 8)
		f.flags = HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS;
	p.inhibit_until = now_ns + p.inhibit * 100000ull;
	send(f);
}

void Node::handle_sync(const hal_can_frame_t &f, uint64_t now_ns)
{
	if (f.len > 1) {
		bump(stats_.sync_length);
		emcy(emcy_code::SYNC_LENGTH, err_reg::COMMUNICATION, nullptr);
		return;
	}
	uint8_t counter = f.len == 1 ? f.data[0] : 0;
	bool op = pdo_active();
	if (op) {
		for (unsigned n = 0; n < cfg_.n_rpdo; n++) {
			Pdo &p = rpdo_p_[n];
			p.latched = p.pending && !(p.cob_id & COB_INVALID) && p.trans <= 240;
			if (p.latched) {
				unpack(p);
				p.pending = false;
			}
		}
	}
	if (sync_)
		sync_(counter, now_ns);
	if (!op)
		return;
	for (unsigned n = 0; n < cfg_.n_tpdo; n++) {
		Pdo &p = tpdo_p_[n];
		if ((p.cob_id & COB_INVALID) || p.trans > 240)
			continue;
		if (p.trans == 0) {
			if (p.pending) {
				p.pending = false;
				transmit_tpdo(p, now_ns);
			}
		} else if (++p.sync_count >= p.trans) {
			p.sync_count = 0;
			transmit_tpdo(p, now_ns);
		}
	}
}

void Node::trigger_tpdo(unsigned n, uint64_t now_ns)
{
	now_ = std::max(now_, now_ns);
	if (n >= cfg_.n_tpdo || !pdo_active())
		return;
	Pdo &p = tpdo_p_[n];
	if ((p.cob_id & COB_INVALID) || (p.trans >= 1 && p.trans <= 240))
		return;
	p.pending = true;
	if (p.trans >= 254 && now_ns >= p.inhibit_until) {
		p.pending = false;
		transmit_tpdo(p, now_ns);
		p.deadline = now_ns + p.event_ms * NS_PER_MS;
	}
}

void Node::rebase_time(uint64_t now_ns)
{
	now_ = now_ns;
	hb_next_ = now_ns + hb_ms_ * NS_PER_MS;
	for (auto &h : hb_) {
		if (h.armed) {
			h.deadline = now_ns + (h.param & 0xFFFFu) * NS_PER_MS;
		}
	}
	if (sdo_state_ != Sdo::IDLE) {
		sdo_deadline_ = now_ns + cfg_.sdo_timeout_ms * NS_PER_MS;
	}
	for (unsigned n = 0; n < cfg_.n_rpdo; n++) {
		rpdo_p_[n].deadline = now_ns + rpdo_p_[n].event_ms * NS_PER_MS;
		rpdo_p_[n].inhibit_until = now_ns;
	}
	for (unsigned n = 0; n < cfg_.n_tpdo; n++) {
		tpdo_p_[n].deadline = now_ns + tpdo_p_[n].event_ms * NS_PER_MS;
		tpdo_p_[n].inhibit_until = now_ns;
	}
}

void Node::tick(uint64_t now_ns)
{
	now_ = std::max(now_, now_ns);
	if (state_ == NmtState::INITIALISATION)
		return;
	if (hb_ms_ && now_ns >= hb_next_) {
		send_heartbeat(static_cast<uint8_t>(state_));
		hb_next_ += hb_ms_ * NS_PER_MS;
		if (hb_next_ <= now_ns)
			hb_next_ = now_ns + hb_ms_ * NS_PER_MS;
	}
	for (auto &h : hb_) {
		if (h.armed && !h.lost && (h.param & 0xFFFFu) && now_ns >= h.deadline) {
			h.lost = true;
			uint8_t id = static_cast<uint8_t>(h.param >> 16);
			emcy(emcy_code::HEARTBEAT, err_reg::COMMUNICATION, nullptr);
			emit(NodeEvent::HEARTBEAT_LOST, id, 0);
		}
	}
	if (sdo_state_ != Sdo::IDLE && now_ns >= sdo_deadline_) {
		sdo_abort(sdo_index_, sdo_sub_, abort_code::TIMEOUT);
		sdo_state_ = Sdo::IDLE;
	}
	if (!pdo_active())
		return;
	for (unsigned n = 0; n < cfg_.n_rpdo; n++) {
		Pdo &p = rpdo_p_[n];
		if (p.deadline_armed && !p.lost && p.event_ms && !(p.cob_id & COB_INVALID) &&
		    now_ns >= p.deadline) {
			p.lost = true;
			emcy(emcy_code::RPDO_TIMEOUT, err_reg::COMMUNICATION, nullptr);
			emit(NodeEvent::RPDO_LOST, cfg_.node_id, static_cast<uint8_t>(n));
		}
	}
	for (unsigned n = 0; n < cfg_.n_tpdo; n++) {
		Pdo &p = tpdo_p_[n];
		if ((p.cob_id & COB_INVALID) || p.trans < 254)
			continue;
		if (p.event_ms && now_ns >= p.deadline)
			p.pending = true;
		if (p.pending && now_ns >= p.inhibit_until) {
			p.pending = false;
			transmit_tpdo(p, now_ns);
			p.deadline = now_ns + p.event_ms * NS_PER_MS;
		}
	}
}

/* ---- SDO server ---- */

void Node::sdo_send(const uint8_t d[8])
{
	hal_can_frame_t f{};
	f.id = sdo_tx_;
	f.len = 8;
	std::memcpy(f.data, d, 8);
	send(f);
}

void Node::sdo_abort(uint16_t index, uint8_t sub, uint32_t code)
{
	uint8_t d[8] = {0x80, static_cast<uint8_t>(index), static_cast<uint8_t>(index >> 8), sub, 0, 0, 0, 0};
	wr32(d + 4, code);
	bump(stats_.sdo_aborts_sent);
	sdo_state_ = Sdo::IDLE;
	sdo_send(d);
}

void Node::sdo_upload_segment(uint8_t toggle)
{
	size_t k = std::min<size_t>(7, sdo_size_ - sdo_pos_);
	bool last = sdo_pos_ + k == sdo_size_;
	uint8_t d[8] = {};
	d[0] = static_cast<uint8_t>(toggle << 4 | (7u - k) << 1 | (last ? 1u : 0u));
	if (k > 0)  // an empty domain: no data (and sdo_buf_.data() may be null)
		std::memcpy(d + 1, sdo_buf_.data() + sdo_pos_, k);
	sdo_pos_ += k;
	sdo_toggle_ ^= 1u;
	if (last)
		sdo_state_ = Sdo::IDLE;
	sdo_send(d);
}

void Node::handle_sdo(const hal_can_frame_t &f, uint64_t now_ns)
{
	if (f.len != 8) { /* CiA 301: SDO frames always carry 8 bytes */
		bump(stats_.sdo_bad_dlc);
		return;
	}
	const uint8_t *d = f.data;
	const unsigned ccs = d[0] >> 5;
	const uint16_t index = rd16(d + 1);
	const uint8_t sub = d[3];
	sdo_deadline_ = now_ns + cfg_.sdo_timeout_ms * NS_PER_MS;

	switch (ccs) {
	case 4: /* abort from the client */
		sdo_state_ = Sdo::IDLE;
		return;
	case 1: { /* initiate download */
		sdo_state_ = Sdo::IDLE;
		Entry *e = od_.find(index, sub);
		if (!e)
			return sdo_abort(index, sub, od_.has_index(index) ? abort_code::NO_SUBINDEX : abort_code::NO_OBJECT);
		if (!e->writable())
			return sdo_abort(index, sub, abort_code::READ_ONLY);
		const size_t fixed = type_size(e->type);
		const bool expedited = d[0] & 0x02, sized = d[0] & 0x01;
		if (expedited) {
			size_t n = sized ? 4u - ((d[0] >> 2) & 3u) : (fixed && fixed <= 4 ? fixed : 4u);
			uint32_t rc = od_.write(index, sub, d + 4, n, true);
			if (rc)
				return sdo_abort(index, sub, rc);
			uint8_t r[8] = {0x60, d[1], d[2], sub, 0, 0, 0, 0};
			return sdo_send(r);
		}
		size_t cap = fixed ? fixed : e->capacity;
		if (sized) {
			size_t n = rd32(d + 4);
			if (fixed && n < fixed)
				return sdo_abort(index, sub, abort_code::LENGTH_LOW);
			if (n > cap)
				return sdo_abort(index, sub, abort_code::LENGTH_HIGH);
			sdo_size_ = n;
		}
		sdo_size_known_ = sized;
		if (!sized)
			sdo_size_ = cap;
		if (sdo_buf_.size() < cap)
			sdo_buf_.resize(cap);
		sdo_index_ = index;
		sdo_sub_ = sub;
		sdo_pos_ = 0;
		sdo_toggle_ = 0;
		sdo_state_ = Sdo::DOWNLOAD;
		uint8_t r[8] = {0x60, d[1], d[2], sub, 0, 0, 0, 0};
		return sdo_send(r);
	}
	case 0: { /* download segment */
		if (sdo_state_ != Sdo::DOWNLOAD) /* bytes 1-3 of a segment are data, not an index */
			return sdo_abort(sdo_state_ == Sdo::IDLE ? 0 : sdo_index_,
			                 sdo_state_ == Sdo::IDLE ? 0 : sdo_sub_, abort_code::COMMAND);
		const uint8_t t = (d[0] >> 4) & 1u;
		if (t != sdo_toggle_)
			return sdo_abort(sdo_index_, sdo_sub_, abort_code::TOGGLE);
		const size_t k = 7u - ((d[0] >> 1) & 7u);
		const bool last = d[0] & 1u;
		if (sdo_pos_ + k > sdo_size_)
			return sdo_abort(sdo_index_, sdo_sub_, abort_code::LENGTH_HIGH);
		std::memcpy(sdo_buf_.data() + sdo_pos_, d + 1, k);
		sdo_pos_ += k;
		sdo_toggle_ ^= 1u;
		if (last) {
			if (sdo_size_known_ && sdo_pos_ != sdo_size_)
				return sdo_abort(sdo_index_, sdo_sub_, abort_code::LENGTH_LOW);
			sdo_state_ = Sdo::IDLE;
			uint32_t rc = od_.write(sdo_index_, sdo_sub_, sdo_buf_.data(), sdo_pos_, true);
			if (rc)
				return sdo_abort(sdo_index_, sdo_sub_, rc);
		}
		uint8_t r[8] = {static_cast<uint8_t>(0x20u | t << 4), 0, 0, 0, 0, 0, 0, 0};
		return sdo_send(r);
	}
	case 2: { /* initiate upload */
		sdo_state_ = Sdo::IDLE;
		const Entry *e = nullptr;
		uint32_t rc = od_.read(index, sub, &e, true);
		if (rc)
			return sdo_abort(index, sub, rc);
		const size_t n = e->size;
		uint8_t r[8] = {0, d[1], d[2], sub, 0, 0, 0, 0};
		if (n >= 1 && n <= 4) {
			r[0] = static_cast<uint8_t>(0x43u | (4u - n) << 2);
			std::memcpy(r + 4, e->ptr, n);
			return sdo_send(r);
		}
		if (sdo_buf_.size() < n)
			sdo_buf_.resize(n);
		if (n)
			std::memcpy(sdo_buf_.data(), e->ptr, n);
		sdo_size_ = n;
		sdo_pos_ = 0;
		sdo_toggle_ = 0;
		sdo_index_ = index;
		sdo_sub_ = sub;
		sdo_state_ = Sdo::UPLOAD;
		r[0] = 0x41;
		wr32(r + 4, static_cast<uint32_t>(n));
		return sdo_send(r);
	}
	case 3: { /* upload segment */
		if (sdo_state_ != Sdo::UPLOAD)
			return sdo_abort(sdo_state_ == Sdo::IDLE ? 0 : sdo_index_,
			                 sdo_state_ == Sdo::IDLE ? 0 : sdo_sub_, abort_code::COMMAND);
		const uint8_t t = (d[0] >> 4) & 1u;
		if (t != sdo_toggle_)
			return sdo_abort(sdo_index_, sdo_sub_, abort_code::TOGGLE);
		return sdo_upload_segment(t);
	}
	default: /* 5 block upload, 6 block download, 7: not supported */
		sdo_state_ = Sdo::IDLE;
		return sdo_abort(index, sub, abort_code::COMMAND);
	}
}

} // namespace primo::co
