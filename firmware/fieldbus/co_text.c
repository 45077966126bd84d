/*
 * fieldbus/co_text.c — names and meanings: phases, CiA 402 states, event
 * kinds, EMCY error codes (CiA 301 and CiA 402), SDO abort codes (CiA 301),
 * and the statusword decoding. Static strings only.
 */
#include "fieldbus/co_master.h"

const char *co_phase_name(enum co_phase p)
{
	switch (p) {
	case CO_PHASE_INIT: return "init";
	case CO_PHASE_BOOT: return "boot";
	case CO_PHASE_IDENTIFY: return "identify";
	case CO_PHASE_CONFIGURE: return "configure";
	case CO_PHASE_START: return "start";
	case CO_PHASE_OPERATIONAL: return "operational";
	case CO_PHASE_FAILED: return "failed";
	}
	return "unknown phase";
}

const char *co_402_state_name(enum co_402_state s)
{
	switch (s) {
	case CO_402_UNKNOWN: return "unknown";
	case CO_402_NOT_READY: return "not ready to switch on";
	case CO_402_SWITCH_ON_DISABLED: return "switch on disabled";
	case CO_402_READY_TO_SWITCH_ON: return "ready to switch on";
	case CO_402_SWITCHED_ON: return "switched on";
	case CO_402_OPERATION_ENABLED: return "operation enabled";
	case CO_402_QUICK_STOP_ACTIVE: return "quick stop active";
	case CO_402_FAULT_REACTION_ACTIVE: return "fault reaction active";
	case CO_402_FAULT: return "fault";
	}
	return "unknown";
}

const char *co_event_kind_name(enum co_event_kind k)
{
	switch (k) {
	case CO_EV_BOOT_DONE: return "boot done";
	case CO_EV_BOOT_TIMEOUT: return "boot-up missing";
	case CO_EV_IDENTITY: return "identity mismatch";
	case CO_EV_SDO_ABORT: return "SDO abort";
	case CO_EV_SDO_TIMEOUT: return "SDO timeout";
	case CO_EV_EMCY: return "emergency";
	case CO_EV_HEARTBEAT_LOST: return "heartbeat lost";
	case CO_EV_NODE_STATE: return "unexpected NMT state";
	case CO_EV_TPDO_MISSING: return "TPDO missing";
	case CO_EV_DRIVE_FAULT: return "drive fault";
	case CO_EV_FOLLOWING_ERROR: return "following error";
	case CO_EV_BUS_OFF: return "bus-off";
	case CO_EV_BUS_ERROR: return "bus error";
	case CO_EV_BAD_INPUT: return "bad input";
	}
	return "unknown event";
}

/* Statusword bits 0-3, 5, 6 (CiA 402 table of the power states). */
enum co_402_state co_402_decode(uint16_t sw)
{
	if ((sw & 0x4Fu) == 0x00u)
		return CO_402_NOT_READY;
	if ((sw & 0x4Fu) == 0x40u)
		return CO_402_SWITCH_ON_DISABLED;
	if ((sw & 0x6Fu) == 0x21u)
		return CO_402_READY_TO_SWITCH_ON;
	if ((sw & 0x6Fu) == 0x23u)
		return CO_402_SWITCHED_ON;
	if ((sw & 0x6Fu) == 0x27u)
		return CO_402_OPERATION_ENABLED;
	if ((sw & 0x6Fu) == 0x07u)
		return CO_402_QUICK_STOP_ACTIVE;
	if ((sw & 0x4Fu) == 0x0Fu)
		return CO_402_FAULT_REACTION_ACTIVE;
	if ((sw & 0x4Fu) == 0x08u)
		return CO_402_FAULT;
	return CO_402_UNKNOWN;
}

typedef struct code_text {
	uint32_t code;
	const char *text;
} code_text_t;

static const code_text_t sdo_aborts[] = {
	{0x05030000u, "toggle bit not alternated"},
	{0x05040000u, "SDO protocol timed out"},
	{0x05040001u, "command specifier unknown or invalid"},
	{0x05040002u, "invalid block size (block mode)"},
	{0x05040003u, "invalid sequence number (block mode)"},
	{0x05040004u, "CRC error (block mode)"},
	{0x05040005u, "out of memory"},
	{0x06010000u, "unsupported access to the object"},
	{0x06010001u, "the object is write-only: it cannot be read"},
	{0x06010002u, "the object is read-only: it cannot be written"},
	{0x06020000u, "no such object in the object dictionary"},
	{0x06040041u, "the object cannot be mapped into a PDO"},
	{0x06040042u, "the mapped objects would not fit into the PDO"},
	{0x06040043u, "parameters incompatible (general)"},
	{0x06040047u, "incompatibility inside the device (general)"},
	{0x06060000u, "access failed: hardware error"},
	{0x06070010u, "data type or length of the parameter does not match"},
	{0x06070012u, "data longer than the object"},
	{0x06070013u, "data shorter than the object"},
	{0x06090011u, "no such sub-index"},
	{0x06090030u, "value outside the permitted values"},
	{0x06090031u, "value above the maximum"},
	{0x06090032u, "value below the minimum"},
	{0x06090036u, "maximum below minimum"},
	{0x060A0023u, "resource not available: SDO connection"},
	{0x08000000u, "general error"},
	{0x08000020u, "data cannot be transferred to or stored in the application"},
	{0x08000021u, "data cannot be transferred or stored: local control"},
	{0x08000022u, "data cannot be transferred or stored in the present device state"},
	{0x08000023u, "no object dictionary (dynamic generation failed or none present)"},
	{0x08000024u, "no data available"},
};

const char *co_sdo_abort_text(uint32_t abort)
{
	for (size_t i = 0; i < sizeof sdo_aborts / sizeof sdo_aborts[0]; i++)
		if (sdo_aborts[i].code == abort)
			return sdo_aborts[i].text;
	return "unknown SDO abort code";
}

/* Specific codes first (CiA 301 communication, CiA 402 drive), then classes. */
static const code_text_t emcy_codes[] = {
	{0x0000u, "error reset or no error"},
	{0x1000u, "generic error"},
	{0x2310u, "continuous over-current"},
	{0x3210u, "DC link over-voltage"},
	{0x3220u, "DC link under-voltage"},
	{0x4310u, "drive temperature too high"},
	{0x5000u, "device hardware fault"},
	{0x6100u, "internal software error"},
	{0x6200u, "user software error"},
	{0x6300u, "data set error"},
	{0x7305u, "incremental encoder 1 fault"},
	{0x8100u, "communication error"},
	{0x8110u, "CAN overrun: frames lost"},
	{0x8120u, "CAN in error passive mode"},
	{0x8130u, "life guard or heartbeat error"},
	{0x8140u, "recovered from bus-off"},
	{0x8150u, "CAN-ID collision"},
	{0x8200u, "protocol error"},
	{0x8210u, "PDO not processed: length error"},
	{0x8220u, "PDO length exceeded"},
	{0x8230u, "destination of an MPDO not available"},
	{0x8240u, "unexpected SYNC data length"},
	{0x8250u, "RPDO timeout"},
	{0x8611u, "following error"},
	{0x8612u, "reference limit"},
	{0xFF00u, "device-specific error"},
};

static const code_text_t emcy_classes[] = {
	{0x1u, "generic error"},
	{0x2u, "current"},
	{0x3u, "voltage"},
	{0x4u, "temperature"},
	{0x5u, "device hardware"},
	{0x6u, "device software"},
	{0x7u, "additional modules"},
	{0x8u, "monitoring"},
	{0x9u, "external error"},
	{0xFu, "additional functions or device-specific"},
};

const char *co_emcy_text(uint16_t code)
{
	for (size_t i = 0; i < sizeof emcy_codes / sizeof emcy_codes[0]; i++)
		if (emcy_codes[i].code == code)
			return emcy_codes[i].text;
	for (size_t i = 0; i < sizeof emcy_classes / sizeof emcy_classes[0]; i++)
		if (emcy_classes[i].code == (uint32_t)(code >> 12))
			return emcy_classes[i].text;
	return "unknown error code";
}
