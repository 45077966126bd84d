/* The moves file parser: every form, every error with line and column. */
#include "app/app.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

static app_program_t prog;
static app_parse_err_t err;

static int parse(const char *s)
{
	return app_moves_parse(s, strlen(s), &prog, &err);
}

static void test_joint_and_cart(void **state)
{
	(void)state;
	const char *s = "# a program\n"
			"joint 10 -20 30 0 45 90   # degrees\n"
			"\n"
			"cart 400 0 500 180 0 90 after=0.5 speed=0.5 dwell=0.25\n"
			"  joint 0 0 0 0 0 0 speed=1e-1\r\n";
	assert_int_equal(parse(s), 0);
	assert_int_equal(prog.n, 3);
	assert_int_equal(prog.move[0].kind, APP_MOVE_JOINT);
	assert_true(fabs(prog.move[0].q_rad[1] + 20.0 * 3.14159265358979323846 / 180.0) < 1e-15);
	assert_true(fabs(prog.move[0].q_rad[5] - 3.14159265358979323846 / 2) < 1e-15);
	assert_true(prog.move[0].after_s < 0);
	assert_int_equal(prog.move[0].line, 2);
	const app_move_t *c = &prog.move[1];
	assert_int_equal(c->kind, APP_MOVE_CART);
	assert_int_equal(c->line, 4);
	assert_true(fabs(c->pose.p[0] - 0.4) < 1e-15 && fabs(c->pose.p[2] - 0.5) < 1e-15);
	assert_true(fabs(c->after_s - 0.5) < 1e-15 && fabs(c->speed - 0.5) < 1e-15 && fabs(c->dwell_s - 0.25) < 1e-15);
	/* roll 180, yaw 90: R = Rz(90) Rx(180) -> x_tool = (0,1,0), z_tool = (0,0,-1) */
	assert_true(fabs(c->pose.r[3 * 1 + 0] - 1.0) < 1e-12);
	assert_true(fabs(c->pose.r[3 * 2 + 2] + 1.0) < 1e-12);
	assert_true(fabs(prog.move[2].speed - 0.1) < 1e-15);
}

static void expect_err(const char *s, int rc, uint32_t line, uint32_t col, const char *msg_part)
{
	assert_int_equal(parse(s), rc);
	assert_int_equal(prog.n, 0); /* nothing half-loaded */
	assert_int_equal(err.line, line);
	assert_int_equal(err.col, col);
	if (!strstr(err.msg, msg_part))
		fail_msg("message '%s' lacks '%s'", err.msg, msg_part);
}

static void test_errors(void **state)
{
	(void)state;
	expect_err("jiont 1 2 3 4 5 6\n", PRIMO_EINVAL, 1, 1, "expected 'joint' or 'cart'");
	expect_err("joint 1 2 3\n", PRIMO_EINVAL, 1, 13, "expected 6 joint angles");
	expect_err("joint 0 0 0 0 0 0\ncart 1 2 x 0 0 0\n", PRIMO_EINVAL, 2, 10, "expected a number");
	expect_err("joint 1 2 3 4 5 6 speed=2\n", PRIMO_ERANGE, 1, 19, "speed=");
	expect_err("joint 1 2 3 4 5 6 speed=0\n", PRIMO_ERANGE, 1, 19, "speed=");
	expect_err("joint 1 2 3 4 5 6 after=-1\n", PRIMO_ERANGE, 1, 19, "after=");
	expect_err("joint 1 2 3 4 5 6 after=\n", PRIMO_EINVAL, 1, 25, "expected a number after 'after='");
	expect_err("joint 1 2 3 4 5 6 fast\n", PRIMO_EINVAL, 1, 19, "expected an option");
	expect_err("joint 1 2 3 4 5 6 foo=1\n", PRIMO_EINVAL, 1, 19, "unknown option");
	expect_err("joint 1 2 3 4 5 1e999\n", PRIMO_ERANGE, 1, 17, "number out of range");
	expect_err("joint 1 2 3 4 5 nan\n", PRIMO_EINVAL, 1, 17, "expected a number");
	expect_err("joint 1 2 3 4 5 2e6\n", PRIMO_ERANGE, 1, 17, "out of range");
	expect_err("# only comments\n\n", PRIMO_EINVAL, 2, 1, "no moves");
	expect_err("", PRIMO_EINVAL, 1, 1, "no moves");
	const char nul[] = "joint 1 2\0 3 4 5 6\n";
	assert_int_equal(app_moves_parse(nul, sizeof nul - 1, &prog, &err), PRIMO_EINVAL);
	assert_int_equal(err.col, 10);
}

static void test_too_many(void **state)
{
	(void)state;
	static char big[(APP_MAX_MOVES + 1) * 24];
	size_t n = 0;
	for (int i = 0; i <= APP_MAX_MOVES; i++) {
		memcpy(big + n, "joint 0 0 0 0 0 0\n", 18);
		n += 18;
	}
	assert_int_equal(app_moves_parse(big, n, &prog, &err), PRIMO_ENOSPC);
	assert_int_equal(err.line, APP_MAX_MOVES + 1);
	assert_int_equal(prog.n, 0);
	assert_int_equal(app_moves_parse(big, n - 18, &prog, &err), 0);
	assert_int_equal(prog.n, APP_MAX_MOVES);
}

/* garbage in: never a crash, always 0 or an error with a position */
static void test_garbage(void **state)
{
	(void)state;
	uint32_t x = 12345;
	static char buf[512];
	for (int k = 0; k < 20000; k++) {
		const size_t len = (size_t)(x % sizeof buf);
		for (size_t i = 0; i < len; i++) {
			x = x * 1103515245u + 12345u;
			static const char alphabet[] = "jointcar 0123456789.-+eE#=\n\tafterspeeddwell";
			buf[i] = alphabet[(x >> 16) % (sizeof alphabet - 1)];
		}
		x = x * 1103515245u + 12345u;
		const int rc = app_moves_parse(buf, len, &prog, &err);
		if (rc != 0) {
			assert_true(err.line >= 1);
			assert_true(err.msg[0] != '\0');
			assert_int_equal(prog.n, 0);
		} else {
			assert_true(prog.n >= 1);
		}
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_joint_and_cart),
		cmocka_unit_test(test_errors),
		cmocka_unit_test(test_too_many),
		cmocka_unit_test(test_garbage),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
