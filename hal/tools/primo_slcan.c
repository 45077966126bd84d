/*
 * primo-slcan — joins a serial-line CAN link (SLCAN / Lawicel) to any HAL
 * CAN channel: the Cortex-M7 under qemu (its UART0 on a host socket), or a
 * USB-CAN adapter that speaks SLCAN (CANable, CANtact: /dev/ttyACM0).
 *
 *   primo-slcan --serial PATH --can SPEC [--name NAME] [--no-open]
 *               [--connect-timeout-ms T]
 *
 * PATH is a Unix stream socket (qemu: -chardev socket,id=u,path=PATH,
 * server=on -serial chardev:u; retried for --connect-timeout-ms, default
 * 5000) or a character device (set to raw mode). At start the serial side is
 * sent "C", "S8" (1 Mbit/s) and "O" (open), unless --no-open.
 * Every frame line from the serial side is sent on the channel, every
 * classic frame from the channel is written as a frame line; CAN FD and
 * error frames cannot be carried by SLCAN and are counted as such. A frame
 * that could not be passed on is reported on stderr with its text, so none
 * is lost silently. Ends when the serial side closes (status 0: seen as
 * the end of its data, or as a write that finds no reader — the frames
 * then on their way to it are reported and counted apart, "for the closed
 * serial side"), on SIGINT / SIGTERM (0), or when the channel fails or a
 * frame was lost while both sides were up (1); prints its counts at the end.
 * Exit status 2: bad arguments.
 */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "hal/can.h"
#include "hal/can_text.h"
#include "hal/slcan.h"
#include "primo/err.h"

#define SEND_TIMEOUT_US 1000000 /* per frame onto the channel */
#define SERIAL_WRITE_TIMEOUT_MS 1000
#define POLL_MS 100

static const char usage_text[] =
	"usage: primo-slcan --serial PATH --can SPEC [--name NAME] [--no-open] [--connect-timeout-ms T]\n"
	"PATH: a Unix stream socket (qemu -chardev socket,path=PATH,server=on) or a tty\n"
	"SPEC: socketcan:IFNAME | simbus:PATH | loopback:N\n";

static volatile sig_atomic_t stop_requested;

typedef struct stats {
	uint64_t to_bus, to_serial, lost_to_bus, lost_to_serial, bad_lines, rejected, not_carried;
	uint64_t after_close; /* frames for the serial side once it had closed (EPIPE, ECONNRESET) */
} stats_t;

static int usage(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static int usage(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("primo-slcan: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	fputs(usage_text, stderr);
	return 2;
}

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static void catch_signals(void)
{
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigemptyset(&sa.sa_mask);
	(void)sigaction(SIGINT, &sa, NULL);
	(void)sigaction(SIGTERM, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
}

static int64_t now_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* A Unix stream socket (retried until the deadline) or a device. */
static int open_serial(const char *path, int connect_timeout_ms)
{
	struct stat st;
	if (stat(path, &st) == 0 && !S_ISSOCK(st.st_mode)) {
		const int fd = open(path, O_RDWR | O_NOCTTY | O_CLOEXEC);
		if (fd < 0) {
			fprintf(stderr, "primo-slcan: cannot open %s: %s\n", path, strerror(errno));
			return -1;
		}
		struct termios t;
		if (isatty(fd) && tcgetattr(fd, &t) == 0) {
			cfmakeraw(&t);
			(void)cfsetspeed(&t, B115200);
			(void)tcsetattr(fd, TCSANOW, &t);
		}
		return fd;
	}
	struct sockaddr_un sa;
	memset(&sa, 0, sizeof sa);
	sa.sun_family = AF_UNIX;
	if (strlen(path) >= sizeof sa.sun_path) {
		fprintf(stderr, "primo-slcan: socket path too long (at most %zu bytes): %s\n",
			sizeof sa.sun_path - 1, path);
		return -1;
	}
	memcpy(sa.sun_path, path, strlen(path));
	const int64_t deadline = now_ms() + connect_timeout_ms;
	int err = 0;
	do {
		const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
		if (fd < 0) {
			fprintf(stderr, "primo-slcan: socket: %s\n", strerror(errno));
			return -1;
		}
		if (connect(fd, (const struct sockaddr *)&sa, sizeof sa) == 0) {
			return fd;
		}
		err = errno;
		close(fd);
		if (stop_requested) {
			break;
		}
		const struct timespec pause = { 0, 20 * 1000 * 1000 };
		nanosleep(&pause, NULL);
	} while (now_ms() < deadline);
	fprintf(stderr, "primo-slcan: cannot connect to %s within %d ms: %s\n", path, connect_timeout_ms,
		strerror(err));
	return -1;
}

/* All n bytes, or -1 after SERIAL_WRITE_TIMEOUT_MS or an error. */
static int write_all(int fd, const char *buf, size_t n)
{
	const int64_t deadline = now_ms() + SERIAL_WRITE_TIMEOUT_MS;
	while (n > 0) {
		const ssize_t w = write(fd, buf, n);
		if (w > 0) {
			buf += w;
			n -= (size_t)w;
			continue;
		}
		if (w < 0 && errno != EAGAIN && errno != EINTR) {
			return -1;
		}
		const int64_t left = deadline - now_ms();
		if (left <= 0) {
			return -1;
		}
		struct pollfd p = { fd, POLLOUT, 0 };
		(void)poll(&p, 1, (int)left);
	}
	return 0;
}

static void frame_text(const hal_can_frame_t *f, char *buf, size_t size)
{
	if (hal_can_text_format_frame(buf, size, f) < 0) {
		snprintf(buf, size, "(id %" PRIx32 ")", f->id);
	}
}

/* One complete line from the serial side. */
static void serial_line(hal_can_chan_t *ch, const char *line, size_t len, stats_t *s)
{
	hal_can_frame_t f;
	const int rc = slcan_decode(line, len, &f);
	if (rc == PRIMO_ENOTSUP) {
		return; /* an answer to a command: "", "z", "Z", "V0101", ... */
	}
	if (rc != 0) {
		s->bad_lines++;
		fprintf(stderr, "primo-slcan: malformed frame line from the serial side: \"%.*s\"\n", (int)len, line);
		return;
	}
	const int src = hal_can_send(ch, &f, SEND_TIMEOUT_US);
	if (src != 0) {
		char text[64];
		frame_text(&f, text, sizeof text);
		s->lost_to_bus++;
		fprintf(stderr, "primo-slcan: frame %s from the serial side not sent: %s\n", text, primo_strerror(src));
		return;
	}
	s->to_bus++;
}

/* Frames from the channel to the serial side; 0, 1 when the serial side
 * has closed (a write finds no reader: the device ended, each frame that
 * finds it so is reported and counted apart), or -1 when the channel or
 * the write failed. */
static int channel_to_serial(hal_can_chan_t *ch, int sfd, stats_t *s)
{
	for (int k = 0; k < 256; k++) {
		hal_can_frame_t f;
		const int rc = hal_can_recv(ch, &f, 0);
		if (rc == PRIMO_EAGAIN || rc == PRIMO_ETIMEDOUT) {
			return 0;
		}
		if (rc != 0) {
			fprintf(stderr, "primo-slcan: channel failed: %s\n", primo_strerror(rc));
			return -1;
		}
		char line[SLCAN_LINE_MAX];
		const int n = slcan_encode(&f, line, sizeof line);
		if (n < 0) {
			char text[96];
			frame_text(&f, text, sizeof text);
			s->not_carried++;
			if ((f.flags & HAL_CAN_FLAG_ERR) == 0) {
				fprintf(stderr, "primo-slcan: frame %s cannot be carried by SLCAN (classic CAN only)\n", text);
			}
			continue;
		}
		if (write_all(sfd, line, (size_t)n) != 0) {
			char text[64];
			frame_text(&f, text, sizeof text);
			if (errno == EPIPE || errno == ECONNRESET) {
				s->after_close++;
				fprintf(stderr, "primo-slcan: frame %s not written: the serial side has closed\n", text);
				return 1;
			}
			s->lost_to_serial++;
			fprintf(stderr, "primo-slcan: frame %s not written to the serial side: %s\n", text,
				strerror(errno));
			return -1;
		}
		s->to_serial++;
	}
	return 0;
}

int main(int argc, char **argv)
{
	const char *serial = NULL, *spec = NULL, *name = "primo-slcan";
	bool send_open = true;
	int connect_timeout_ms = 5000;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		if (strcmp(a, "--serial") == 0 && i + 1 < argc) {
			serial = argv[++i];
		} else if (strcmp(a, "--can") == 0 && i + 1 < argc) {
			spec = argv[++i];
		} else if (strcmp(a, "--name") == 0 && i + 1 < argc) {
			name = argv[++i];
		} else if (strcmp(a, "--no-open") == 0) {
			send_open = false;
		} else if (strcmp(a, "--connect-timeout-ms") == 0 && i + 1 < argc) {
			char *end = NULL;
			const long v = strtol(argv[++i], &end, 10);
			if (*end != '\0' || end == argv[i] || v < 0 || v > 3600000) {
				return usage("--connect-timeout-ms wants 0..3600000, got \"%s\"", argv[i]);
			}
			connect_timeout_ms = (int)v;
		} else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
			fputs(usage_text, stdout);
			return 0;
		} else {
			return usage("unknown or incomplete argument \"%s\"", a);
		}
	}
	if (serial == NULL || spec == NULL) {
		return usage("--serial and --can are required");
	}
	char msg[256];
	if (hal_can_spec_check(spec, msg, sizeof msg) != 0) {
		return usage("%s", msg);
	}
	catch_signals();
	hal_can_chan_t ch;
	const hal_can_config_t cfg = { .spec = spec, .client_name = name, .recv_own = false };
	if (hal_can_open_msg(&ch, &cfg, msg, sizeof msg) != 0) {
		fprintf(stderr, "primo-slcan: %s\n", msg);
		return 1;
	}
	const int sfd = open_serial(serial, connect_timeout_ms);
	if (sfd < 0) {
		hal_can_close(&ch);
		return 1;
	}
	if (send_open && write_all(sfd, "C\rS8\rO\r", 7) != 0) {
		fprintf(stderr, "primo-slcan: cannot write to %s: %s\n", serial, strerror(errno));
		close(sfd);
		hal_can_close(&ch);
		return 1;
	}
	stats_t s;
	memset(&s, 0, sizeof s);
	char line[SLCAN_LINE_MAX + 4];
	size_t line_len = 0;
	bool line_bad = false;
	int status = 0;
	const char *why = "stopped";
	while (!stop_requested) {
		struct pollfd p[2] = { { sfd, POLLIN, 0 }, { hal_can_get_fd(&ch), POLLIN, 0 } };
		const int pr = poll(p, p[1].fd >= 0 ? 2 : 1, POLL_MS);
		if (pr < 0 && errno != EINTR) {
			why = "poll failed";
			status = 1;
			break;
		}
		const int cs = channel_to_serial(&ch, sfd, &s);
		if (cs > 0) {
			why = "serial side closed";
			break;
		}
		if (cs < 0) {
			why = "channel failed";
			status = 1;
			break;
		}
		if ((p[0].revents & (POLLIN | POLLHUP | POLLERR)) == 0) {
			continue;
		}
		char buf[4096];
		const ssize_t n = read(sfd, buf, sizeof buf);
		if (n == 0 || (n < 0 && errno == ECONNRESET)) {
			why = "serial side closed";
			break;
		}
		if (n < 0 && errno != EAGAIN && errno != EINTR) {
			why = "serial read failed";
			status = 1;
			break;
		}
		for (ssize_t i = 0; i < n; i++) {
			const char c = buf[i];
			if (c == SLCAN_BEL) {
				s.rejected++;
				fprintf(stderr, "primo-slcan: the serial side rejected a line (BEL)\n");
			} else if (c == SLCAN_CR || c == '\n') {
				if (line_bad) {
					s.bad_lines++;
					fprintf(stderr, "primo-slcan: line from the serial side too long, dropped\n");
				} else {
					serial_line(&ch, line, line_len, &s);
				}
				line_len = 0;
				line_bad = false;
			} else if (line_len < sizeof line) {
				line[line_len++] = c;
			} else {
				line_bad = true;
			}
		}
	}
	if (status == 0 && s.after_close == 0) {
		(void)channel_to_serial(&ch, sfd, &s); /* what came in meanwhile */
	}
	fprintf(stderr,
		"primo-slcan: %s; serial->bus %" PRIu64 ", bus->serial %" PRIu64 ", lost %" PRIu64 " / %" PRIu64
		", malformed %" PRIu64 ", rejected %" PRIu64 ", not carried (FD/error) %" PRIu64
		", for the closed serial side %" PRIu64 "\n",
		why, s.to_bus, s.to_serial, s.lost_to_bus, s.lost_to_serial, s.bad_lines, s.rejected, s.not_carried,
		s.after_close);
	close(sfd);
	hal_can_close(&ch);
	return (status != 0 || s.lost_to_bus != 0 || s.lost_to_serial != 0) ? 1 : 0;
}
