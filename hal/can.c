/*
 * hal/can.c — channel strings, frame validation, DLC helpers and the ops
 * table wrappers of the CAN transport (hal/can.h).
 */
#include "hal/can.h"

#include <stdio.h>
#include <string.h>

#include "can_priv.h"

static const uint8_t fd_lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

enum spec_kind { SPEC_SOCKETCAN, SPEC_SIMBUS, SPEC_LOOPBACK };

struct spec {
	enum spec_kind kind;
	const char *arg; /* interface name or path, inside the spec string */
	unsigned bus;    /* loopback bus index */
};

void hal_can_set_msg(char *msg, size_t msg_size, const char *fmt, ...)
{
	if (msg == NULL || msg_size == 0u) {
		return;
	}
	va_list ap;
	va_start(ap, fmt);
	(void)vsnprintf(msg, msg_size, fmt, ap);
	va_end(ap);
}

static bool prefix(const char *s, const char *p, const char **rest)
{
	const size_t n = strlen(p);
	if (strncmp(s, p, n) != 0) {
		return false;
	}
	*rest = s + n;
	return true;
}

static int parse_loopback(const char *arg, struct spec *sp, char *msg, size_t msg_size)
{
	const size_t n = strlen(arg);
	if (n == 0u) {
		hal_can_set_msg(msg, msg_size, "loopback bus index missing (expected loopback:N, N in 0..%u)",
		                HAL_CAN_LOOPBACK_BUSES - 1u);
		return PRIMO_EINVAL;
	}
	unsigned v = 0;
	for (size_t i = 0; i < n; i++) {
		if (arg[i] < '0' || arg[i] > '9') {
			hal_can_set_msg(msg, msg_size, "loopback bus index \"%.20s\" is not a number", arg);
			return PRIMO_EINVAL;
		}
		if (i >= 4u) {
			v = HAL_CAN_LOOPBACK_BUSES; /* too many digits: out of range */
			break;
		}
		v = v * 10u + (unsigned)(arg[i] - '0');
	}
	if (v >= HAL_CAN_LOOPBACK_BUSES) {
		hal_can_set_msg(msg, msg_size, "loopback bus index \"%.20s\" out of range 0..%u", arg,
		                HAL_CAN_LOOPBACK_BUSES - 1u);
		return PRIMO_EINVAL;
	}
	sp->bus = v;
	return 0;
}

static int parse_ifname(const char *arg, char *msg, size_t msg_size)
{
	const size_t n = strlen(arg);
	if (n == 0u) {
		hal_can_set_msg(msg, msg_size, "interface name missing (expected socketcan:IFNAME)");
		return PRIMO_EINVAL;
	}
	if (n >= HAL_CAN_IFNAME_MAX) {
		hal_can_set_msg(msg, msg_size, "interface name too long (%zu characters, at most %u)", n,
		                HAL_CAN_IFNAME_MAX - 1u);
		return PRIMO_EINVAL;
	}
	for (size_t i = 0; i < n; i++) {
		const unsigned char c = (unsigned char)arg[i];
		if (c <= ' ' || c == '/' || c == ':' || c >= 0x7Fu) {
			hal_can_set_msg(msg, msg_size, "invalid character in interface name \"%s\"", arg);
			return PRIMO_EINVAL;
		}
	}
	return 0;
}

static int parse_path(const char *arg, char *msg, size_t msg_size)
{
	const size_t n = strlen(arg);
	if (n == 0u) {
		hal_can_set_msg(msg, msg_size, "socket path missing (expected simbus:PATH)");
		return PRIMO_EINVAL;
	}
	if (n >= HAL_CAN_SPEC_MAX) {
		hal_can_set_msg(msg, msg_size, "socket path too long (%zu bytes, at most %u)", n,
		                HAL_CAN_SPEC_MAX - 1u);
		return PRIMO_EINVAL;
	}
	return 0;
}

static int parse_spec(const char *spec, struct spec *sp, char *msg, size_t msg_size)
{
	if (spec == NULL || spec[0] == '\0') {
		hal_can_set_msg(msg, msg_size,
		                "empty CAN channel (expected socketcan:IFNAME, simbus:PATH or loopback:N)");
		return PRIMO_EINVAL;
	}
	const char *rest;
	if (prefix(spec, "socketcan:", &rest)) {
		sp->kind = SPEC_SOCKETCAN;
		sp->arg = rest;
		return parse_ifname(rest, msg, msg_size);
	}
	if (prefix(spec, "simbus:", &rest)) {
		sp->kind = SPEC_SIMBUS;
		sp->arg = rest;
		return parse_path(rest, msg, msg_size);
	}
	if (prefix(spec, "loopback:", &rest)) {
		sp->kind = SPEC_LOOPBACK;
		sp->arg = rest;
		return parse_loopback(rest, sp, msg, msg_size);
	}
	size_t n = 0;
	while (spec[n] != '\0' && spec[n] != ':' && n < 40u) {
		n++;
	}
	hal_can_set_msg(msg, msg_size,
	                "unknown CAN backend \"%.*s\" (expected socketcan:IFNAME, simbus:PATH or "
	                "loopback:N)",
	                (int)n, spec);
	return PRIMO_EINVAL;
}

int hal_can_spec_check(const char *spec, char *msg, size_t msg_size)
{
	struct spec sp;
	return parse_spec(spec, &sp, msg, msg_size);
}

int hal_can_open_msg(hal_can_chan_t *ch, const hal_can_config_t *cfg, char *msg, size_t msg_size)
{
	hal_can_set_msg(msg, msg_size, "%s", "");
	if (ch == NULL || cfg == NULL) {
		hal_can_set_msg(msg, msg_size, "no channel or configuration given");
		return PRIMO_EINVAL;
	}
	memset(ch, 0, sizeof(*ch));
	ch->ops = NULL;
	struct spec sp;
	int rc = parse_spec(cfg->spec, &sp, msg, msg_size);
	if (rc != 0) {
		return rc;
	}
	switch (sp.kind) {
	case SPEC_SOCKETCAN:
		rc = hal_can_socketcan_open(ch, sp.arg, cfg, msg, msg_size);
		break;
	case SPEC_SIMBUS:
		rc = hal_can_simbus_open(ch, sp.arg, cfg, msg, msg_size);
		break;
	case SPEC_LOOPBACK:
	default:
		rc = hal_can_loopback_open(ch, sp.bus, cfg, msg, msg_size);
		break;
	}
	if (rc != 0) {
		ch->ops = NULL;
	}
	return rc;
}

int hal_can_open(hal_can_chan_t *ch, const hal_can_config_t *cfg)
{
	return hal_can_open_msg(ch, cfg, NULL, 0);
}

bool hal_can_frame_valid(const hal_can_frame_t *f)
{
	if (f == NULL || (f->flags & (uint8_t)~HAL_CAN_FLAG_WIRE_MASK) != 0u) {
		return false;
	}
	const uint32_t max_id = (f->flags & HAL_CAN_FLAG_EFF) ? 0x1FFFFFFFu : 0x7FFu;
	if (f->id > max_id) {
		return false;
	}
	if (f->flags & HAL_CAN_FLAG_FD) {
		return (f->flags & HAL_CAN_FLAG_RTR) == 0u && f->len <= HAL_CAN_MAX_DLEN &&
		       hal_can_fd_len_round(f->len) == f->len;
	}
	return (f->flags & (HAL_CAN_FLAG_BRS | HAL_CAN_FLAG_ESI)) == 0u && f->len <= 8u;
}

uint8_t hal_can_fd_len_round(uint8_t len)
{
	for (size_t i = 0; i < sizeof(fd_lens); i++) {
		if (fd_lens[i] >= len) {
			return fd_lens[i];
		}
	}
	return HAL_CAN_MAX_DLEN;
}

uint8_t hal_can_len_to_dlc(uint8_t len)
{
	for (uint8_t i = 0; i < (uint8_t)sizeof(fd_lens); i++) {
		if (fd_lens[i] >= len) {
			return i;
		}
	}
	return 15u;
}

uint8_t hal_can_dlc_to_len(uint8_t dlc, bool fd)
{
	if (dlc > 15u) {
		dlc = 15u;
	}
	if (!fd && dlc > 8u) {
		return 8u;
	}
	return fd_lens[dlc];
}

void hal_can_filters_store(hal_can_filter_t *dst, uint8_t *dst_n, const hal_can_filter_t *flt, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		dst[i] = flt[i];
	}
	*dst_n = (uint8_t)n;
}

bool hal_can_filters_accept(const hal_can_filter_t *flt, size_t n, const hal_can_frame_t *f)
{
	if (n == 0u || (f->flags & HAL_CAN_FLAG_ERR)) {
		return true;
	}
	const bool eff = (f->flags & HAL_CAN_FLAG_EFF) != 0u;
	for (size_t i = 0; i < n && i < HAL_CAN_MAX_FILTERS; i++) {
		if (flt[i].eff == eff && (f->id & flt[i].mask) == (flt[i].id & flt[i].mask)) {
			return true;
		}
	}
	return false;
}

void hal_can_err_frame_update(hal_can_status_t *st, const hal_can_frame_t *ef)
{
	hal_can_count(&st->error_frames);
	const uint32_t cls = ef->id;
	if (cls & HAL_CAN_ERR_BUSOFF) {
		st->state = HAL_CAN_STATE_BUS_OFF;
	} else if (cls & HAL_CAN_ERR_RESTARTED) {
		st->state = HAL_CAN_STATE_ERROR_ACTIVE;
	}
	if ((cls & HAL_CAN_ERR_CRTL) && (cls & HAL_CAN_ERR_BUSOFF) == 0u) {
		const uint8_t c = ef->data[1];
		if (c & (HAL_CAN_ERR_CRTL_RX_PASSIVE | HAL_CAN_ERR_CRTL_TX_PASSIVE)) {
			st->state = HAL_CAN_STATE_ERROR_PASSIVE;
		} else if (c & (HAL_CAN_ERR_CRTL_RX_WARNING | HAL_CAN_ERR_CRTL_TX_WARNING)) {
			st->state = HAL_CAN_STATE_ERROR_WARNING;
		} else if (c & HAL_CAN_ERR_CRTL_ACTIVE) {
			st->state = HAL_CAN_STATE_ERROR_ACTIVE;
		}
	}
	if (cls & (HAL_CAN_ERR_CNT | HAL_CAN_ERR_CRTL)) {
		st->tx_err = ef->data[6];
		st->rx_err = ef->data[7];
	}
}

int hal_can_send(hal_can_chan_t *ch, const hal_can_frame_t *f, int32_t timeout_us)
{
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (!hal_can_frame_valid(f)) {
		return PRIMO_EINVAL;
	}
	return ch->ops->send(ch, f, timeout_us);
}

int hal_can_send_batch(hal_can_chan_t *ch, const hal_can_frame_t *f, size_t n, int32_t timeout_us,
                       size_t *sent)
{
	if (sent == NULL) {
		return PRIMO_EINVAL;
	}
	*sent = 0;
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (n > 0u && f == NULL) {
		return PRIMO_EINVAL;
	}
	size_t valid = 0; /* the frames up to the first invalid one go out */
	while (valid < n && hal_can_frame_valid(&f[valid])) {
		valid++;
	}
	int rc = 0;
	if (ch->ops->send_batch != NULL && valid > 0u) {
		rc = ch->ops->send_batch(ch, f, valid, timeout_us, sent);
	} else {
		for (size_t i = 0; i < valid && rc == 0; i++) {
			rc = ch->ops->send(ch, &f[i], timeout_us);
			if (rc == 0) {
				(*sent)++;
			}
		}
	}
	if (rc == 0 && valid < n) {
		rc = PRIMO_EINVAL;
	}
	return rc;
}

int hal_can_recv(hal_can_chan_t *ch, hal_can_frame_t *f, int32_t timeout_us)
{
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (f == NULL) {
		return PRIMO_EINVAL;
	}
	return ch->ops->recv(ch, f, timeout_us);
}

int hal_can_set_filters(hal_can_chan_t *ch, const hal_can_filter_t *flt, size_t n)
{
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (n > HAL_CAN_MAX_FILTERS || (n > 0u && flt == NULL)) {
		return PRIMO_EINVAL;
	}
	if (ch->ops->set_filters == NULL) {
		return PRIMO_ENOTSUP;
	}
	return ch->ops->set_filters(ch, flt, n);
}

int hal_can_get_status(hal_can_chan_t *ch, hal_can_status_t *st)
{
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (st == NULL) {
		return PRIMO_EINVAL;
	}
	if (ch->ops->get_status == NULL) {
		return PRIMO_ENOTSUP;
	}
	return ch->ops->get_status(ch, st);
}

int hal_can_get_fd(const hal_can_chan_t *ch)
{
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (ch->ops->get_fd == NULL) {
		return PRIMO_ENOTSUP;
	}
	return ch->ops->get_fd(ch);
}

int hal_can_flush(hal_can_chan_t *ch, int32_t timeout_us)
{
	if (ch == NULL || ch->ops == NULL) {
		return PRIMO_ECLOSED;
	}
	if (ch->ops->flush == NULL) {
		return PRIMO_ENOTSUP;
	}
	return ch->ops->flush(ch, timeout_us);
}

uint64_t hal_can_epoch_ns(const hal_can_chan_t *ch)
{
	if (ch == NULL || ch->ops == NULL || ch->ops->epoch_ns == NULL) {
		return 0;
	}
	return ch->ops->epoch_ns(ch);
}

const char *hal_can_closed_why(const hal_can_chan_t *ch)
{
	if (ch == NULL || ch->ops == NULL || ch->ops->closed_why == NULL) {
		return "";
	}
	return ch->ops->closed_why(ch);
}

void hal_can_close(hal_can_chan_t *ch)
{
	if (ch == NULL || ch->ops == NULL) {
		return;
	}
	const struct hal_can_ops *ops = ch->ops;
	ch->ops = NULL;
	ops->close(ch);
}
