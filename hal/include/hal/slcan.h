/*
 * hal/slcan.h — CAN frames as SLCAN (Lawicel) lines, the serial-line CAN
 * protocol of USB-CAN adapters (CANable, CANtact, Lawicel CANUSB), Linux
 * slcand and python-can's "slcan" interface.
 *
 * Frames (classic CAN only; hex digits upper case when encoding, either case
 * when decoding; a line ends with CR):
 *   tIIILDD..   11-bit data frame: 3 id digits, length 0..8, 2 digits a byte
 *   TIIIIIIIILDD..  29-bit data frame: 8 id digits
 *   rIIIL / RIIIIIIIIL  remote frames (length only)
 * Any other line is a command (O open, C close, S0..S8 bit rate, V version,
 * N serial number, F status flags, Z time stamps); an adapter answers a
 * command with CR (done) or BEL (error).
 *
 * C99, no heap, no libc: used by the Cortex-M board's CAN driver and by the
 * host bridge primo-slcan alike.
 */
#ifndef HAL_SLCAN_H
#define HAL_SLCAN_H

#include <stddef.h>

#include "hal/can.h"

#define SLCAN_LINE_MAX 28u /* longest line: T + 8 + 1 + 16 + CR, with slack */
#define SLCAN_CR '\r'
#define SLCAN_BEL '\a'

/*
 * Encodes a classic frame as one line, CR included, into buf (no NUL).
 * @return the line's length (> 0)
 * @retval PRIMO_EINVAL  FD or error frame, len > 8, id out of range
 * @retval PRIMO_ENOSPC  buf shorter than the line
 */
int slcan_encode(const hal_can_frame_t *f, char *buf, size_t size);

/*
 * Decodes one line (without its CR; a trailing CR or LF is ignored).
 * @retval 0             a frame: *f filled (ts_ns = 0)
 * @retval PRIMO_ENOTSUP a command line, not a frame (first character
 *                       other than t, T, r, R); *f untouched
 * @retval PRIMO_EINVAL  a malformed frame line (digits, length, id range,
 *                       characters left over)
 */
int slcan_decode(const char *line, size_t len, hal_can_frame_t *f);

#endif /* HAL_SLCAN_H */
