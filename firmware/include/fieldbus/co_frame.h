/*
 * fieldbus/co_frame.h — a CAN frame as the firmware sees it, and a bounded
 * queue of frames to send. The flag values equal the HAL's (hal/can.h), so
 * a board converts a hal_can_frame_t by copying the fields.
 */
#ifndef FIELDBUS_CO_FRAME_H
#define FIELDBUS_CO_FRAME_H

#include <stdint.h>

#include "primo/config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CO_FRAME_EFF 0x01u /* 29-bit identifier */
#define CO_FRAME_RTR 0x02u /* remote request */
#define CO_FRAME_FD 0x04u  /* CAN FD */
#define CO_FRAME_BRS 0x08u /* FD bit-rate switch */
#define CO_FRAME_ERR 0x20u /* error frame (received only): id = HAL_CAN_ERR_* class bits */
#define CO_FRAME_MAX_DLEN 64u

/* error-frame classes the master reacts to (values of hal/can.h) */
#define CO_ERR_CRTL 0x004u   /* controller state change, data[1] */
#define CO_ERR_BUSOFF 0x040u
#define CO_ERR_RESTARTED 0x100u /* the controller left bus-off */

typedef struct co_frame {
	uint32_t id;
	uint8_t flags; /* CO_FRAME_* */
	uint8_t len;   /* 0..8 classic, FD lengths up to 64 */
	uint8_t data[CO_FRAME_MAX_DLEN];
} co_frame_t;

typedef struct co_txq {
	uint16_t n; /* frames queued, in send order */
	co_frame_t f[CO_TXQ_LEN];
} co_txq_t;

static inline void co_txq_clear(co_txq_t *q) { q->n = 0; }

#ifdef __cplusplus
}
#endif

#endif /* FIELDBUS_CO_FRAME_H */
