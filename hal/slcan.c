/*
 * hal/slcan.c — SLCAN (Lawicel) line codec (hal/slcan.h).
 */
#include "hal/slcan.h"

#include <stdint.h>

static const char slcan_hex[] = "0123456789ABCDEF";

static int hex_digit(char c)
{
	if (c >= '0' && c <= '9') {
		return c - '0';
	}
	if (c >= 'A' && c <= 'F') {
		return c - 'A' + 10;
	}
	if (c >= 'a' && c <= 'f') {
		return c - 'a' + 10;
	}
	return -1;
}

/* n hex digits at s: 0 and the value in *v, or -1 */
static int hex_field(const char *s, size_t n, uint32_t *v)
{
	uint32_t x = 0;
	for (size_t i = 0; i < n; i++) {
		const int d = hex_digit(s[i]);
		if (d < 0) {
			return -1;
		}
		x = (x << 4) | (uint32_t)d;
	}
	*v = x;
	return 0;
}

int slcan_encode(const hal_can_frame_t *f, char *buf, size_t size)
{
	if ((f->flags & (HAL_CAN_FLAG_FD | HAL_CAN_FLAG_ERR | HAL_CAN_FLAG_BRS | HAL_CAN_FLAG_ESI)) != 0 ||
	    f->len > 8u) {
		return PRIMO_EINVAL;
	}
	const bool eff = (f->flags & HAL_CAN_FLAG_EFF) != 0;
	const bool rtr = (f->flags & HAL_CAN_FLAG_RTR) != 0;
	if (f->id > (eff ? 0x1FFFFFFFu : 0x7FFu)) {
		return PRIMO_EINVAL;
	}
	const size_t id_digits = eff ? 8u : 3u;
	const size_t need = 1u + id_digits + 1u + (rtr ? 0u : 2u * f->len) + 1u;
	if (size < need) {
		return PRIMO_ENOSPC;
	}
	size_t n = 0;
	buf[n++] = rtr ? (eff ? 'R' : 'r') : (eff ? 'T' : 't');
	for (size_t i = 0; i < id_digits; i++) {
		buf[n++] = slcan_hex[(f->id >> (4u * (id_digits - 1u - i))) & 0xFu];
	}
	buf[n++] = (char)('0' + f->len);
	for (size_t i = 0; !rtr && i < f->len; i++) {
		buf[n++] = slcan_hex[f->data[i] >> 4];
		buf[n++] = slcan_hex[f->data[i] & 0xFu];
	}
	buf[n++] = SLCAN_CR;
	return (int)n;
}

int slcan_decode(const char *line, size_t len, hal_can_frame_t *f)
{
	while (len > 0 && (line[len - 1u] == '\r' || line[len - 1u] == '\n')) {
		len--;
	}
	if (len == 0) {
		return PRIMO_ENOTSUP;
	}
	const char kind = line[0];
	if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') {
		return PRIMO_ENOTSUP;
	}
	const bool eff = kind == 'T' || kind == 'R';
	const bool rtr = kind == 'r' || kind == 'R';
	const size_t id_digits = eff ? 8u : 3u;
	uint32_t id, dlc;
	if (len < 1u + id_digits + 1u || hex_field(line + 1, id_digits, &id) != 0 ||
	    id > (eff ? 0x1FFFFFFFu : 0x7FFu)) {
		return PRIMO_EINVAL;
	}
	const char lc = line[1u + id_digits];
	if (lc < '0' || lc > '8') {
		return PRIMO_EINVAL;
	}
	dlc = (uint32_t)(lc - '0');
	const size_t body = 1u + id_digits + 1u;
	if (len != body + (rtr ? 0u : 2u * dlc)) {
		return PRIMO_EINVAL;
	}
	hal_can_frame_t g = { 0 };
	for (size_t i = 0; !rtr && i < dlc; i++) {
		uint32_t b;
		if (hex_field(line + body + 2u * i, 2u, &b) != 0) {
			return PRIMO_EINVAL;
		}
		g.data[i] = (uint8_t)b;
	}
	g.id = id;
	g.len = (uint8_t)dlc;
	g.flags = (uint8_t)((eff ? HAL_CAN_FLAG_EFF : 0u) | (rtr ? HAL_CAN_FLAG_RTR : 0u));
	*f = g;
	return 0;
}
