/*
 * canopen/node.hpp — a CiA 301 slave node over an ObjectDictionary.
 *
 * Transport-agnostic: frames come in through on_frame(), time-driven
 * services run in tick(), frames go out through the send callback. Time is
 * always the caller's simulated time in nanoseconds; the node never reads a
 * clock and has no threads.
 *
 * Services: NMT slave (boot-up, start/stop/pre-operational/reset node/reset
 * communication), heartbeat producer 0x1017 and consumer 0x1016, SDO server
 * 0x600+id -> 0x580+id (expedited and segmented, both directions; block
 * transfer is refused with abort 0x05040001), SYNC consumer 0x1005, up to
 * 4 RPDOs and 4 TPDOs (0x1400-0x1403/0x1600-0x1603, 0x1800-0x1803/0x1A00-
 * 0x1A03), EMCY producer 0x1014 with error register 0x1001 and history
 * 0x1003, identity 0x1018, device type 0x1000, device name 0x1008.
 *
 * The node registers these objects in the dictionary given to it (which the
 * application fills with its own objects, before or after). The SYNC path
 * (latch RPDOs, sync hook, pack TPDOs) does not allocate.
 */
#ifndef PRIMO_CO_NODE_HPP
#define PRIMO_CO_NODE_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "canopen/od.hpp"
#include "hal/can.h"

namespace primo::co {

enum class NmtState : uint8_t {
	INITIALISATION = 0x00, /* also the boot-up heartbeat byte */
	STOPPED = 0x04,
	OPERATIONAL = 0x05,
	PRE_OPERATIONAL = 0x7F,
};
const char *nmt_state_name(NmtState s);

/* NMT command specifiers (first byte of COB-ID 0x000). */
namespace nmt_cs {
constexpr uint8_t START = 0x01, STOP = 0x02, PRE_OPERATIONAL = 0x80, RESET_NODE = 0x81,
                  RESET_COMM = 0x82;
}

/* EMCY error codes the stack itself produces (CiA 301 table 21). */
namespace emcy_code {
constexpr uint16_t NO_ERROR = 0x0000;       /* error reset */
constexpr uint16_t HEARTBEAT = 0x8130;      /* life guard / heartbeat error */
constexpr uint16_t PDO_LENGTH = 0x8210;     /* PDO not processed due to length error */
constexpr uint16_t SYNC_LENGTH = 0x8240;    /* unexpected SYNC data length */
constexpr uint16_t RPDO_TIMEOUT = 0x8250;   /* RPDO timeout */
}

/* Error register 0x1001 bits. */
namespace err_reg {
constexpr uint8_t GENERIC = 0x01, CURRENT = 0x02, VOLTAGE = 0x04, TEMPERATURE = 0x08,
                  COMMUNICATION = 0x10, PROFILE = 0x20, MANUFACTURER = 0x80;
}

constexpr unsigned MAX_PDO = 4;                /* RPDOs and TPDOs each */
constexpr unsigned MAX_MAP_CLASSIC = 8;        /* mapping entries per PDO, classic */
constexpr unsigned MAX_MAP_FD = 64;            /* ... fd profile */
constexpr unsigned ERROR_HISTORY = 8;          /* entries of 0x1003 */
constexpr unsigned HB_CONSUMERS = 4;           /* entries of 0x1016 */

struct NodeConfig {
	uint8_t node_id = 1;                 /* 1..127 */
	bool fd = false;                     /* fd profile: PDOs up to 64 bytes (CAN FD + BRS) */
	uint32_t device_type = 0;            /* 0x1000 */
	std::string device_name = "primo";   /* 0x1008 */
	std::string hw_version, sw_version;  /* 0x1009, 0x100A (omitted when empty) */
	uint32_t vendor_id = 0, product_code = 0, revision = 0, serial = 0; /* 0x1018 */
	uint16_t heartbeat_ms = 0;           /* 0x1017 default */
	uint32_t sdo_timeout_ms = 1000;      /* server gives up on a silent segmented transfer */
	unsigned n_rpdo = MAX_PDO, n_tpdo = MAX_PDO;
};

/* Default PDO set-up (applied at construction and at reset communication). */
struct PdoDefault {
	uint32_t cob_id = 0;        /* 0: 0x200/0x300/0x400/0x500 + 0x100*n + id style default */
	bool valid = true;
	uint8_t trans_type = 255;
	uint16_t inhibit_100us = 0; /* TPDO only */
	uint16_t event_ms = 0;
	std::vector<uint32_t> map;  /* index<<16 | sub<<8 | bits */
};

/* Something the application may want to react to. */
struct NodeEvent {
	enum Kind : uint8_t {
		NMT_STATE,       /* state changed to `state` */
		RESET_NODE,      /* NMT reset node: objects 0x2000-0xFFFF are back at their
		                    registration-time values; the communication reset follows */
		HEARTBEAT_LOST,  /* consumer: no heartbeat of node `id` within its time */
		HEARTBEAT_BACK,  /* consumer: heartbeat of node `id` seen again after a loss */
		RPDO_LOST,       /* RPDO `pdo` (0-based) not received within its event timer */
		RPDO_LENGTH,     /* RPDO `pdo` with the wrong length: ignored, EMCY 0x8210 sent */
	} kind;
	NmtState state;
	uint8_t id;
	uint8_t pdo;
};

/* Counters of ignored input (saturating). */
struct NodeStats {
	uint32_t frames_in = 0;
	uint32_t ignored = 0;        /* malformed or not for a service active in this state */
	uint32_t sdo_bad_dlc = 0;
	uint32_t rpdo_length = 0;
	uint32_t rpdo_refused = 0;   /* mapped object refused the value (range or hook) */
	uint32_t sync_length = 0;
	uint32_t sdo_aborts_sent = 0;
	uint32_t frames_out = 0;
};

class Node {
public:
	using SendFn = std::function<void(const hal_can_frame_t &)>;
	using EventFn = std::function<void(const NodeEvent &)>;
	/* Called at every SYNC in PRE-OPERATIONAL and OPERATIONAL, after the
	 * synchronous RPDO data has been written to the mapped objects and
	 * before the synchronous TPDOs are packed: the drive latches its
	 * set-points and refreshes its actual values here. */
	using SyncFn = std::function<void(uint8_t counter, uint64_t now_ns)>;
	/* Called after an event-driven RPDO (type 254/255) wrote its objects. */
	using RpdoFn = std::function<void(unsigned pdo, uint64_t now_ns)>;

	/* Registers the communication objects in od. Throws std::invalid_argument
	 * for a node-ID outside 1..127, more than 4 PDOs, or a clash in od. The
	 * node stays in INITIALISATION until start(). */
	Node(ObjectDictionary &od, const NodeConfig &cfg, SendFn send);
	Node(const Node &) = delete;
	Node &operator=(const Node &) = delete;

	/* Default PDO set-up, applied now and at each reset communication.
	 * Throws std::invalid_argument when the mapping is not valid. */
	void set_rpdo_default(unsigned n, const PdoDefault &d);
	void set_tpdo_default(unsigned n, const PdoDefault &d);

	void on_event(EventFn f) { event_ = std::move(f); }
	void on_sync(SyncFn f) { sync_ = std::move(f); }
	void on_rpdo(RpdoFn f) { rpdo_ = std::move(f); }

	/* Power-on: communication objects to their defaults, boot-up message,
	 * PRE-OPERATIONAL. Application objects keep their current values. */
	void start(uint64_t now_ns);
	void on_frame(const hal_can_frame_t &f, uint64_t now_ns);
	/* Heartbeat producer/consumer, SDO timeout, RPDO deadlines, event-driven
	 * TPDO timers and inhibit times. Call at least once per millisecond. */
	void tick(uint64_t now_ns);
	/* Moves the node's clock to now_ns, which may be earlier than the time
	 * it has seen (the plant's wall-clock time before the first SYNC, then
	 * simulated time): every running timer (heartbeat producer and
	 * consumers, SDO timeout, PDO deadlines, inhibit times) restarts at
	 * now_ns, as at power-on. */
	void rebase_time(uint64_t now_ns);

	/* Application event for TPDO n (type 0: sent at the next SYNC; 254/255:
	 * sent now, or when its inhibit time has passed). */
	void trigger_tpdo(unsigned n, uint64_t now_ns);

	/* EMCY: sets reg_bits (and bit 0) in 0x1001, records code in 0x1003 and
	 * sends the EMCY frame (not in STOPPED). mfr: 5 manufacturer bytes or nullptr. */
	void emcy(uint16_t code, uint8_t reg_bits, const uint8_t *mfr = nullptr);
	/* Clears 0x1001 and sends EMCY 0x0000 (error reset), if it was non-zero. */
	void error_reset();

	NmtState state() const { return state_; }
	uint8_t node_id() const { return cfg_.node_id; }
	uint8_t error_register() const { return err_reg_; }
	const NodeStats &stats() const { return stats_; }
	bool heartbeat_lost(uint8_t id) const;
	/* True when synchronous RPDO n brought new data at the last SYNC (the
	 * drive side of a working counter: false = no set-point this cycle). */
	bool rpdo_latched(unsigned n) const { return n < MAX_PDO && n < cfg_.n_rpdo && rpdo_p_[n].latched; }
	bool fd() const { return cfg_.fd; }
	/* Valid CAN FD data lengths: the smallest DLC length >= n (n <= 64). */
	static uint8_t fd_len(size_t n);

private:
	struct MapItem {
		Entry *e;      /* nullptr: dummy (RPDO) */
		uint8_t bytes;
	};
	struct Pdo {
		/* OD-visible parameters */
		uint8_t com_count = 5;
		uint32_t cob_id = 0;
		uint8_t trans = 255;
		uint16_t inhibit = 0;
		uint16_t event_ms = 0;
		uint8_t map_count = 0;
		uint32_t map[MAX_MAP_FD] = {};
		/* run-time */
		MapItem items[MAX_MAP_FD] = {};
		unsigned nitems = 0;
		unsigned len = 0;
		uint8_t buf[64] = {};
		bool pending = false;     /* RPDO: data waits for SYNC; TPDO: event pending */
		bool latched = false;     /* RPDO: new data written at the last SYNC */
		unsigned sync_count = 0;
		uint64_t deadline = 0;    /* RPDO timeout / TPDO event timer */
		bool deadline_armed = false;
		bool lost = false;
		uint64_t inhibit_until = 0;
		bool tx = false;
		unsigned num = 0;
		PdoDefault def;
	};
	struct HbConsumer {
		uint32_t param = 0; /* 0x1016:n */
		uint64_t deadline = 0;
		bool armed = false;
		bool lost = false;
	};
	enum class Sdo : uint8_t { IDLE, DOWNLOAD, UPLOAD };

	void register_objects();
	void register_pdo(Pdo &p, bool tx, unsigned n);
	void apply_default(Pdo &p);
	void set_pdo_default(Pdo &p, unsigned n, uint32_t cob_base, uint16_t comm_index, const PdoDefault &d,
			     const char *what);
	uint32_t check_map_entry(const Pdo &p, uint32_t v, MapItem *out) const;
	uint32_t build_map(Pdo &p, unsigned count);
	uint32_t check_cob_id(uint32_t v) const;
	void reset_communication(uint64_t now_ns);
	void set_state(NmtState s);
	void send(const hal_can_frame_t &f);
	void send_heartbeat(uint8_t state_byte);
	void handle_nmt(const hal_can_frame_t &f, uint64_t now_ns);
	void handle_sync(const hal_can_frame_t &f, uint64_t now_ns);
	void handle_sdo(const hal_can_frame_t &f, uint64_t now_ns);
	void handle_rpdo(Pdo &p, const hal_can_frame_t &f, uint64_t now_ns);
	void handle_heartbeat(uint8_t id, uint64_t now_ns);
	void sdo_abort(uint16_t index, uint8_t sub, uint32_t code);
	void sdo_send(const uint8_t d[8]);
	void sdo_upload_segment(uint8_t toggle);
	void unpack(Pdo &p);
	void transmit_tpdo(Pdo &p, uint64_t now_ns);
	bool pdo_active() const { return state_ == NmtState::OPERATIONAL; }
	void emit(NodeEvent::Kind k, uint8_t id, uint8_t pdo);

	ObjectDictionary &od_;
	NodeConfig cfg_;
	SendFn send_;
	EventFn event_;
	SyncFn sync_;
	RpdoFn rpdo_;
	NmtState state_ = NmtState::INITIALISATION;
	NodeStats stats_;

	/* communication objects (bound into the dictionary) */
	uint32_t device_type_ = 0;
	uint8_t err_reg_ = 0;
	uint8_t hist_count_ = 0;
	uint32_t hist_[ERROR_HISTORY] = {};
	uint32_t sync_cob_ = 0x80;
	uint32_t emcy_cob_ = 0;
	uint8_t hb_count_ = HB_CONSUMERS;
	HbConsumer hb_[HB_CONSUMERS];
	uint16_t hb_ms_ = 0;
	uint8_t sdo_count_ = 2;
	uint32_t sdo_rx_ = 0, sdo_tx_ = 0;
	uint8_t id_count_ = 4;
	uint32_t vendor_ = 0, product_ = 0, revision_ = 0, serial_ = 0;
	Pdo rpdo_p_[MAX_PDO];
	Pdo tpdo_p_[MAX_PDO];

	/* heartbeat producer */
	uint64_t hb_next_ = 0;
	uint64_t now_ = 0;

	/* SDO server */
	Sdo sdo_state_ = Sdo::IDLE;
	uint16_t sdo_index_ = 0;
	uint8_t sdo_sub_ = 0;
	uint8_t sdo_toggle_ = 0;
	bool sdo_size_known_ = false;
	size_t sdo_size_ = 0;
	size_t sdo_pos_ = 0;
	uint64_t sdo_deadline_ = 0;
	std::vector<uint8_t> sdo_buf_;
};

} // namespace primo::co

#endif
