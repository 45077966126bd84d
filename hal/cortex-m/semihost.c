/*
 * hal/cortex-m/semihost.c — ARM semihosting (BKPT 0xAB): the console, host
 * files and the exit status, through a debugger or qemu -semihosting.
 * A real board without a debugger attached would fault on BKPT: its port
 * routes the console to a UART instead (README, "Targets").
 */
#include "cm_board.h"

#include <stdint.h>

enum {
	CM_SYS_OPEN = 0x01,
	CM_SYS_CLOSE = 0x02,
	CM_SYS_WRITE0 = 0x04,
	CM_SYS_WRITE = 0x05,
	CM_SYS_READ = 0x06,
	CM_SYS_GET_CMDLINE = 0x15,
	CM_SYS_EXIT = 0x18
};

#define CM_ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define CM_ADP_STOPPED_RUNTIME_ERROR 0x20023u
#define CM_CONSOLE_CHUNK 128u

static uint32_t cm_semihost(uint32_t op, const void *arg)
{
	register uint32_t r0 __asm__("r0") = op;
	register const void *r1 __asm__("r1") = arg;
	__asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
	return r0;
}

void cm_console_puts(const char *s)
{
	(void)cm_semihost(CM_SYS_WRITE0, s);
}

void cm_console_write(const void *buf, size_t n)
{
	const char *p = buf;
	char chunk[CM_CONSOLE_CHUNK + 1u];
	while (n > 0) {
		const size_t k = n < CM_CONSOLE_CHUNK ? n : CM_CONSOLE_CHUNK;
		for (size_t i = 0; i < k; i++) {
			chunk[i] = p[i];
		}
		chunk[k] = '\0';
		cm_console_puts(chunk);
		p += k;
		n -= k;
	}
}

size_t cm_fmt_u32(char *buf, uint32_t x)
{
	char tmp[10];
	size_t k = 0;
	do {
		tmp[k++] = (char)('0' + x % 10u);
		x /= 10u;
	} while (x != 0 && k < sizeof tmp);
	size_t n = 0;
	while (k > 0) {
		buf[n++] = tmp[--k];
	}
	return n;
}

void cm_console_u32(const char *label, uint32_t x)
{
	char d[11];
	d[cm_fmt_u32(d, x)] = '\0';
	cm_console_puts(label);
	cm_console_puts(d);
}

static size_t cm_strlen(const char *s)
{
	size_t n = 0;
	while (s[n] != '\0') {
		n++;
	}
	return n;
}

int cm_host_open(const char *path, const char *mode)
{
	/* semihosting modes: 1 = "rb", 5 = "wb" */
	const uint32_t m = mode[0] == 'w' ? 5u : 1u;
	const uint32_t args[3] = { (uint32_t)(uintptr_t)path, m, (uint32_t)cm_strlen(path) };
	const uint32_t r = cm_semihost(CM_SYS_OPEN, args);
	return r == 0xFFFFFFFFu ? -1 : (int)r;
}

long cm_host_read(int fd, void *buf, size_t n)
{
	const uint32_t args[3] = { (uint32_t)fd, (uint32_t)(uintptr_t)buf, (uint32_t)n };
	const uint32_t left = cm_semihost(CM_SYS_READ, args); /* bytes NOT read */
	return left > n ? -1 : (long)(n - left);
}

int cm_host_write(int fd, const void *buf, size_t n)
{
	const uint32_t args[3] = { (uint32_t)fd, (uint32_t)(uintptr_t)buf, (uint32_t)n };
	return cm_semihost(CM_SYS_WRITE, args) == 0 ? 0 : -1; /* bytes NOT written */
}

int cm_host_close(int fd)
{
	const uint32_t args[1] = { (uint32_t)fd };
	return cm_semihost(CM_SYS_CLOSE, args) == 0 ? 0 : -1;
}

int cm_host_cmdline(char *buf, size_t size)
{
	uint32_t args[2] = { (uint32_t)(uintptr_t)buf, (uint32_t)size };
	if (size == 0 || cm_semihost(CM_SYS_GET_CMDLINE, args) != 0) {
		return -1;
	}
	buf[size - 1u] = '\0';
	return 0;
}

void cm_exit(int status)
{
	/* AArch32: the reason is the argument itself, not a parameter block */
	const uintptr_t reason = status == 0 ? CM_ADP_STOPPED_APPLICATION_EXIT : CM_ADP_STOPPED_RUNTIME_ERROR;
	(void)cm_semihost(CM_SYS_EXIT, (const void *)reason);
	for (;;) {
		__asm__ volatile("wfi");
	}
}
