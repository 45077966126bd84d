/*
 * cm_mp_net.h — an MP net placed in the board's flash: parsed on the host
 * at build time by hal/cortex-m/mp_flash (the firmware's own parser, with
 * this board's pool sizes checked), written out as a const mp_net_t. The
 * controller then needs no RAM for the net and no parser on the target.
 */
#ifndef CM_MP_NET_H
#define CM_MP_NET_H

#include <stdint.h>

#include "mp/mp.h"

extern const mp_net_t cm_mp_net;
/* the MP file it was made from: its length and FNV-1a 32 hash, so that the
 * board can refuse to run a net that is not the file it was asked for */
extern const uint32_t cm_mp_net_len;
extern const uint32_t cm_mp_net_hash;
extern const char cm_mp_net_source[]; /* the file's name, for messages */

/* FNV-1a 32 over buf[0..n), continuing from h (start: CM_FNV_BASIS) */
#define CM_FNV_BASIS 2166136261u
#define CM_FNV_PRIME 16777619u

#endif /* CM_MP_NET_H */
