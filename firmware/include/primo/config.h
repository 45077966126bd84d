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
#define APP_MAX_MOVES 64   /* moves in a moves program */

_Static_assert(CO_MAX_NODES >= PRIMO_MAX_AXES + 2, "room for the drives and both sensors");
_Static_assert(CO_TXQ_LEN >= 2 * CO_MAX_NODES + 2, "a cycle's SYNC, heartbeat and RPDOs fit");

#endif /* PRIMO_CONFIG_H */
