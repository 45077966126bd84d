/*
 * primo/config.h — the compile-time sizes of the firmware. Every pool and
 * queue is sized here; nothing is allocated at run time.
 */
#ifndef PRIMO_CONFIG_H
#define PRIMO_CONFIG_H

#define PRIMO_MAX_AXES 6   /* drives (joints) the controller commands */
#define CO_MAX_NODES 12    /* CANopen nodes the master manages (6 drives, sensors, I/O) */
#define CO_TXQ_LEN 48      /* frames one master call may queue */
#define CO_EVQ_LEN 16      /* pending events (oldest kept; overflow counted) */
#define CO_BOOT_MAX_SDO 64 /* SDO requests per node in the boot sequence */
#define APP_MAX_MOVES 32   /* moves in a moves program (the Cortex-M7 budget: 64 KiB RAM) */

/* Compile-time checks that C99 (-pedantic) and C++ both accept: an array of
 * negative size when the relation fails. */
typedef char primo_cfg_room_for_drives_and_sensors[(CO_MAX_NODES >= PRIMO_MAX_AXES + 2) ? 1 : -1];
typedef char primo_cfg_cycle_frames_fit[(CO_TXQ_LEN >= 2 * CO_MAX_NODES + 2) ? 1 : -1];

#endif /* PRIMO_CONFIG_H */
