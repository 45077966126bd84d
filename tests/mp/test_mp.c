/* firmware/mp through its public API: the MP file's tokenizer and parser
 * (every error with its line:column), the net's checks, the compiled
 * conditions (precedence, units, three-valued logic), the filters against
 * hand-computed sequences, the evaluator's cycle and the rotation of filter
 * states; seeded random expressions and garbage. */
#include "mp/mp.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

static const double PI = 3.14159265358979323846;

static mp_net_t net;
static mp_state_t st;
static mp_parse_err_t err;
static mp_signals_t sig;

static int parse(const char *s)
{
	return mp_parse(s, strlen(s), &net, &err);
}

static void parse_ok(const char *s)
{
	int rc = parse(s);
	if (rc)
		fail_msg("parse failed %d at %u:%u: %s\n--\n%s", rc, err.line, err.col, err.msg, s);
}

static void clear_signals(void)
{
	memset(&sig, 0, sizeof sig);
	sig.din_valid = 0xff;
}

static size_t read_file(const char *rel, char *buf, size_t cap)
{
	char path[512];
	snprintf(path, sizeof path, "%s/%s", PRIMO_SOURCE_DIR, rel);
	FILE *f = fopen(path, "rb");
	if (!f)
		fail_msg("cannot open %s", path);
	size_t n = fread(buf, 1, cap, f);
	fclose(f);
	return n;
}

/* ---- the examples ---- */

static void test_examples_parse(void **state)
{
	(void)state;
	static char buf[65536];
	size_t n = read_file("tests/mp/examples/three_switches.mp", buf, sizeof buf);
	int rc = mp_parse(buf, n, &net, &err);
	if (rc)
		fail_msg("three_switches.mp %u:%u: %s", err.line, err.col, err.msg);
	assert_int_equal(net.n_prims, 3);
	int a = mp_find(&net, "approach"), s = mp_find(&net, "slide"), r = mp_find(&net, "retreat");
	assert_true(a >= 0 && s >= 0 && r >= 0);
	assert_int_equal(net.start, a);
	const mp_prim_t *pa = &net.prim[a];
	assert_int_equal(pa->space, MP_SPACE_TASK);
	assert_int_equal(pa->tf.rf, MP_FRAME_BF);
	assert_int_equal(pa->tf.anc, MP_FRAME_BF);
	assert_int_equal(pa->tf.ffc, MP_FRAME_NONE);
	assert_true(fabs(pa->tf.theta[0] - 0.4) < 1e-15 && fabs(pa->tf.theta[2] - 0.3) < 1e-15);
	assert_true(fabs(pa->tf.theta[3] - PI) < 1e-15);
	/* y: force 10 N (gain 2 mm/s/N) else pose 40 mm */
	const mp_dof_t *y = &pa->dof[1];
	assert_int_equal(y->n, 2);
	assert_int_equal(net.sp[y->first].ctrl, MP_CTRL_FORCE);
	assert_true(fabs(net.sp[y->first].target - 10.0) < 1e-15);
	assert_true(fabs(net.sp[y->first].gain - 0.002) < 1e-15);
	assert_int_equal(net.sp[y->first + 1].ctrl, MP_CTRL_POSE);
	assert_true(fabs(net.sp[y->first + 1].target - 0.04) < 1e-15);
	assert_true(fabs(net.sp[y->first + 1].v_max - 0.05) < 1e-15);
	/* DOFs not written hold */
	const mp_dof_t *rz = &pa->dof[5];
	assert_int_equal(rz->n, 1);
	assert_true(net.sp[rz->first].hold);
	assert_int_equal(pa->n_trans, 2);
	assert_int_equal(net.trans[pa->trans].next, s);
	assert_int_equal(net.trans[pa->trans + 1].next, MP_NEXT_ERROR);
	const mp_prim_t *ps = &net.prim[s];
	assert_int_equal(ps->tf.rf, MP_FRAME_HF);
	assert_int_equal(ps->tf.anc, MP_FRAME_WF);
	assert_int_equal(ps->do_mask, 1);
	assert_int_equal(ps->do_value, 1);
	assert_int_equal(net.sp[ps->dof[2].first].ctrl, MP_CTRL_DISTANCE);
	assert_true(fabs(net.sp[ps->dof[2].first].target - 0.015) < 1e-15);
	const mp_prim_t *pr = &net.prim[r];
	assert_int_equal(pr->space, MP_SPACE_JOINT);
	assert_true(fabs(net.sp[pr->dof[1].first].target + 10.0 * PI / 180.0) < 1e-15);
	assert_int_equal(pr->do_mask, 1);
	assert_int_equal(pr->do_value, 0);
	assert_int_equal(net.trans[pr->trans].next, MP_NEXT_SUCCESS);

	assert_int_equal(mp_switch_kind(&net, a, s), MP_SWITCH_NEW_FRAME);
	assert_int_equal(mp_switch_kind(&net, s, r), MP_SWITCH_TO_JOINT);
	assert_int_equal(mp_switch_kind(&net, r, a), MP_SWITCH_TO_TASK);
	assert_int_equal(mp_switch_kind(&net, r, r), MP_SWITCH_JOINT);
	assert_int_equal(mp_switch_kind(&net, a, a), MP_SWITCH_SAME_FRAME);
	assert_int_equal(mp_switch_kind(&net, r, MP_NEXT_SUCCESS), MP_SWITCH_END);
	assert_int_equal(mp_switch_kind(&net, 3, 0), MP_SWITCH_END);

	n = read_file("tests/mp/examples/conveyor.mp", buf, sizeof buf);
	rc = mp_parse(buf, n, &net, &err);
	if (rc)
		fail_msg("conveyor.mp %u:%u: %s", err.line, err.col, err.msg);
	assert_int_equal(net.prim[0].tf.rf, MP_FRAME_EF);
	assert_int_equal(net.prim[0].tf.ffc, MP_FRAME_EF);
	assert_int_equal(net.prim[1].tf.anc, MP_FRAME_EF); /* anc defaults to rf */
	assert_int_equal(net.n_filters, 1);                /* avg(Fz, 20) shared by both MPs */
	assert_int_equal(mp_switch_kind(&net, 0, 1), MP_SWITCH_SAME_FRAME); /* the same TF written twice */
}

/* ---- errors: each kind, with its line and column ---- */

static void expect_err(const char *s, int rc, uint32_t line, uint32_t col, const char *part)
{
	/* a good net first: an error must leave nothing of it */
	parse_ok("mp ok\n when t > 1 -> success\n");
	int got = parse(s);
	if (got != rc || err.line != line || err.col != col || !strstr(err.msg, part))
		fail_msg("for\n%s\ngot %d at %u:%u '%s', expected %d at %u:%u '%s'", s, got, err.line, err.col,
			 err.msg, rc, line, col, part);
	assert_int_equal(net.n_prims, 0);
	assert_int_equal(net.n_trans, 0);
	assert_int_equal(net.n_nodes, 0);
	assert_int_equal(net.n_filters, 0);
}

#define OK_T " when t > 1 -> success\n"

static void test_errors_syntax(void **state)
{
	(void)state;
	expect_err("", PRIMO_EINVAL, 1, 1, "defines no MP");
	expect_err("# only a comment\n\n", PRIMO_EINVAL, 3, 1, "defines no MP");
	expect_err("mpp a\n", PRIMO_EINVAL, 1, 1, "unknown statement 'mpp'");
	expect_err("mp\n", PRIMO_EINVAL, 1, 3, "expected an MP name, found the end of the line");
	expect_err("mp 3a\n", PRIMO_EINVAL, 1, 4, "malformed number '3a'");
	expect_err("mp a b\n", PRIMO_EINVAL, 1, 6, "expected 'task', 'joint' or the end of the line, found 'b'");
	expect_err("mp success\n", PRIMO_EINVAL, 1, 4, "'success' is a reserved word");
	expect_err("mp Fz\n", PRIMO_EINVAL, 1, 4, "reserved word or a signal");
	expect_err("mp abcdefghijklmnopqrstuvwxyz\n", PRIMO_EINVAL, 1, 4, "name too long");
	expect_err("x pose 1\n", PRIMO_EINVAL, 1, 1, "'x' must follow an 'mp NAME' line");
	expect_err("when t > 1 -> success\n", PRIMO_EINVAL, 1, 1, "'when' must follow");
	expect_err("mp a\n x pose 1 $\n", PRIMO_EINVAL, 2, 11, "unexpected character '$'");
	expect_err("mp a\n x pose 1\x01\n", PRIMO_EINVAL, 2, 10, "unexpected byte");
	expect_err("mp a\n x pose 5mm\n", PRIMO_EINVAL, 2, 9, "malformed number '5mm'");
	expect_err("mp a\n x pose 1.2.3\n", PRIMO_EINVAL, 2, 9, "malformed number '1.2.3'");
	expect_err("mp a\n x pose 1e999\n", PRIMO_ERANGE, 2, 9, "number '1e999' out of range");
	expect_err("mp a\n x pose 2e308\n", PRIMO_ERANGE, 2, 9, "number '2e308' out of range");
	expect_err("mp a\n x pose 1e999x\n", PRIMO_EINVAL, 2, 9, "malformed number '1e999x'");
	expect_err("mp a\n x\n", PRIMO_EINVAL, 2, 3, "expected a controller");
	expect_err("mp a\n x push 3\n", PRIMO_EINVAL, 2, 4, "unknown controller 'push'");
	expect_err("mp a\n x pose\n", PRIMO_EINVAL, 2, 8, "expected a target position or 'hold'");
	expect_err("mp a\n x pose 1 w=3\n" OK_T, PRIMO_EINVAL, 2, 11, "expected the end of the line, found 'w'");
	expect_err("mp a\n x pose 1 v 3\n" OK_T, PRIMO_EINVAL, 2, 13, "expected '='");
	expect_err("mp a\n x pose 1 v=1 v=2\n" OK_T, PRIMO_EINVAL, 2, 15, "duplicate option 'v'");
	expect_err("mp a\n x pose 1 gain=2\n" OK_T, PRIMO_EINVAL, 2, 11, "option 'gain' is not one of pose");
	expect_err("mp a\n x velocity 1 v=2 else pose hold\n" OK_T, PRIMO_EINVAL, 2, 15, "not one of velocity");
	expect_err("mp a\n x force 5 v=2 else pose hold\n" OK_T, PRIMO_EINVAL, 2, 12, "not one of this controller");
	expect_err("mp a\n x force 5 else pose hold\n" OK_T, PRIMO_EINVAL, 2, 12, "expected gain=");
	expect_err("mp a\n x force 5 gain=1\n" OK_T, PRIMO_EINVAL, 2, 18, "expected 'else' and a lower level");
	expect_err("mp a\n x force 5 gain=1 pose 0\n" OK_T, PRIMO_EINVAL, 2, 19, "expected 'else'");
	expect_err("mp a\n x pose 0 else force 5 gain=1\n" OK_T, PRIMO_EINVAL, 2, 11, "'else' after pose");
	expect_err("mp a\n x velocity 1 else velocity 2 else velocity 3 else velocity 4 else pose 0\n" OK_T,
		   PRIMO_ENOSPC, 2, 68, "too many levels");
	expect_err("mp a\n x pose 1\n x pose 2\n" OK_T, PRIMO_EINVAL, 3, 2, "duplicate DOF 'x'");
	expect_err("mp a\n q1 pose 1\n" OK_T, PRIMO_EINVAL, 2, 2, "'q1' is a joint; this MP is in task space");
	expect_err("mp a joint\n x pose 1\n" OK_T, PRIMO_EINVAL, 2, 2, "'x' is a task-space DOF");
	expect_err("mp a joint\n q1 force 1 gain=1 else pose 0\n" OK_T, PRIMO_EINVAL, 2, 5, "'force' control needs a task frame");
	expect_err("mp a\n rx distance 10 gain=1 else pose 0\n" OK_T, PRIMO_EINVAL, 2, 5, "'distance' control is for x, y or z");
	expect_err("mp a\n set\n" OK_T, PRIMO_EINVAL, 2, 5, "expected an output");
	expect_err("mp a\n set do9=1\n" OK_T, PRIMO_EINVAL, 2, 6, "unknown output 'do9'");
	expect_err("mp a\n set do1=2\n" OK_T, PRIMO_EINVAL, 2, 10, "expected 0 or 1, found '2'");
	expect_err("mp a\n set do1=1 do1=0\n" OK_T, PRIMO_EINVAL, 2, 12, "duplicate output 'do1'");
	expect_err("mp a\n frame rf=BF rf=WF\n" OK_T, PRIMO_EINVAL, 2, 14, "duplicate 'rf'");
	expect_err("mp a\n frame\n frame\n" OK_T, PRIMO_EINVAL, 3, 2, "duplicate 'frame'");
	expect_err("mp a\n frame at 1 2 3 4 5\n" OK_T, PRIMO_EINVAL, 2, 20, "6 numbers after 'at'");
	expect_err("mp a\n frame size=3\n" OK_T, PRIMO_EINVAL, 2, 8, "expected rf=, anc=, ffc=, 'at'");
	expect_err("mp a joint\n frame rf=BF\n" OK_T, PRIMO_EINVAL, 2, 2, "a joint MP has no task frame");
	expect_err("mp a\n start a\n start a\n" OK_T, PRIMO_EINVAL, 3, 2, "duplicate 'start'");
	char longline[1200];
	memset(longline, 'x', sizeof longline);
	memcpy(longline, "mp a\n#", 6);
	longline[sizeof longline - 1] = '\0';
	expect_err(longline, PRIMO_EINVAL, 2, 1025, "line too long");
}

static void test_errors_frames(void **state)
{
	(void)state;
	expect_err("mp a\n frame rf=XF\n" OK_T, PRIMO_EINVAL, 2, 11, "unknown frame 'XF' (expected HF, WF, BF or EF)");
	expect_err("mp a\n frame anc=none\n" OK_T, PRIMO_EINVAL, 2, 12, "unknown frame 'none'");
	expect_err("mp a\n frame ffc=HF\n" OK_T, PRIMO_EINVAL, 2, 12, "unknown frame 'HF' (expected none, WF, BF or EF)");
	expect_err("mp a\n frame rf=3\n" OK_T, PRIMO_EINVAL, 2, 11, "expected a frame");
	parse_ok("mp a\n frame rf=EF anc=WF ffc=EF at -1 2 +3 .5 5. 6e1\n" OK_T);
	assert_int_equal(net.prim[0].tf.anc, MP_FRAME_WF);
	assert_true(fabs(net.prim[0].tf.theta[0] + 0.001) < 1e-18);
	assert_true(fabs(net.prim[0].tf.theta[5] - 60.0 * PI / 180.0) < 1e-15);
}

static void test_errors_limits(void **state)
{
	(void)state;
	expect_err("mp a\n x pose 1 v=0\n" OK_T, PRIMO_ERANGE, 2, 13, "the velocity limit v must be > 0");
	expect_err("mp a\n x pose 1 a=-5\n" OK_T, PRIMO_ERANGE, 2, 13, "the acceleration limit a must be > 0");
	expect_err("mp a\n x pose 1 j=0\n" OK_T, PRIMO_ERANGE, 2, 13, "the jerk limit j must be > 0");
	expect_err("mp a\n x force 1 gain=0 else pose 0\n" OK_T, PRIMO_ERANGE, 2, 17, "the gain must be > 0");
	expect_err("mp a\n x distance 0 gain=1 else pose 0\n" OK_T, PRIMO_ERANGE, 2, 13, "a distance must be > 0");
}

static void test_errors_conditions(void **state)
{
	(void)state;
	expect_err("mp a\n when Fq > 1 -> success\n", PRIMO_EINVAL, 2, 7, "unknown signal 'Fq'");
	expect_err("mp a\n when -> success\n", PRIMO_EINVAL, 2, 7, "expected a condition after 'when'");
	expect_err("mp a\n when t > 1\n", PRIMO_EINVAL, 2, 12, "expected an operator or '->'");
	expect_err("mp a\n when t > 1 ->\n", PRIMO_EINVAL, 2, 15, "expected an MP name");
	expect_err("mp a\n when t -> success\n", PRIMO_EINVAL, 2, 7, "expected a condition");
	expect_err("mp a\n when t + (t > 1) > 0 -> success\n", PRIMO_EINVAL, 2, 11, "expected a number");
	expect_err("mp a\n when t and t > 1 -> success\n", PRIMO_EINVAL, 2, 7, "expected a condition");
	expect_err("mp a\n when not t -> success\n", PRIMO_EINVAL, 2, 11, "expected a condition");
	expect_err("mp a\n when 0 < t < 1 -> success\n", PRIMO_EINVAL, 2, 13, "comparisons do not chain");
	expect_err("mp a\n when (t > 1 -> success\n", PRIMO_EINVAL, 2, 14, "expected ')'");
	expect_err("mp a\n when t > * 1 -> success\n", PRIMO_EINVAL, 2, 11, "expected a signal, a number");
	expect_err("mp a\n when abs t > 1 -> success\n", PRIMO_EINVAL, 2, 11, "expected '(' after abs");
	expect_err("mp a\n when abs(t > 1) -> success\n", PRIMO_EINVAL, 2, 11, "expected a number");
	expect_err("mp a\n when lowpass(Fz) > 1 -> success\n", PRIMO_EINVAL, 2, 17, "',' and the time constant");
	expect_err("mp a\n when lowpass(Fz, 0) > 1 -> success\n", PRIMO_ERANGE, 2, 19, "lowpass time constant out of range");
	expect_err("mp a\n when lowpass(Fz, 61) > 1 -> success\n", PRIMO_ERANGE, 2, 19, "out of range");
	expect_err("mp a\n when avg(Fz, 2.5) > 1 -> success\n", PRIMO_ERANGE, 2, 15, "avg window out of range");
	expect_err("mp a\n when avg(Fz, 1001) > 1 -> success\n", PRIMO_ERANGE, 2, 15, "avg window out of range");
	expect_err("mp a\n when avg(Fz, 0) > 1 -> success\n", PRIMO_ERANGE, 2, 15, "avg window");
	expect_err("mp a\n when debounce(t > 1, -1) -> success\n", PRIMO_ERANGE, 2, 23, "debounce time out of range");
	expect_err("mp a\n when debounce(t, 1) -> success\n", PRIMO_EINVAL, 2, 16, "expected a condition");
	expect_err("mp a\n when lowpass(reached, 1) -> success\n", PRIMO_EINVAL, 2, 15, "expected a number");
	expect_err("mp a\n when debounce(t > 1, x) -> success\n", PRIMO_EINVAL, 2, 23, "expected a time in s");
	expect_err("mp a\n when avg(Fz, 5 > 1 -> success\n", PRIMO_EINVAL, 2, 17, "expected ')' closing the filter");
	expect_err("mp a\n when lowpass Fz -> success\n", PRIMO_EINVAL, 2, 15, "expected '(' after the filter");
	/* depth and size */
	char deep[400];
	strcpy(deep, "mp a\n when ");
	for (int i = 0; i < 70; i++)
		strcat(deep, "(");
	strcat(deep, "t > 1 -> success\n");
	expect_err(deep, PRIMO_ENOSPC, 2, 28, "nested too deeply");
	char big[2000];
	strcpy(big, "mp a\n when t");
	for (int i = 0; i < 60; i++)
		strcat(big, " + 1");
	strcat(big, " > 1 -> success\n");
	expect_err(big, PRIMO_ENOSPC, 2, 201, "condition too long");
}

static void test_errors_net(void **state)
{
	(void)state;
	expect_err("mp a\n when t > 1 -> b\n", PRIMO_EINVAL, 2, 16, "unknown MP 'b' (expected an MP of this file, success or error)");
	expect_err("start b\nmp a\n" OK_T, PRIMO_EINVAL, 1, 7, "unknown MP 'b'");
	expect_err("start success\nmp a\n" OK_T, PRIMO_EINVAL, 1, 7, "start 'success' is a terminal state");
	expect_err("mp a\n" OK_T "mp a\n" OK_T, PRIMO_EINVAL, 3, 4, "duplicate MP name 'a'");
	expect_err("mp a\n" OK_T "mp b\n" OK_T, PRIMO_EINVAL, 3, 4, "MP 'b' is unreachable");
	expect_err("mp a\n when t > 1 -> b\nmp b\n when t > 1 -> a\n", PRIMO_EINVAL, 1, 4,
		   "MP 'a' has no path to success or error");
	expect_err("mp a\n when t > 1 -> b\nmp  b\n", PRIMO_EINVAL, 3, 5, "MP 'b' has no transition");
	expect_err("mp a\n when t > 1 -> b\n when t > 2 -> error\nmp b\n when t > 1 -> c\nmp c\n when t > 1 -> b\n",
		   PRIMO_EINVAL, 4, 4, "MP 'b' has no path to success or error");
	/* a start that is not the first MP; a cycle with an exit */
	parse_ok("start b\nmp a\n when t > 1 -> b\n when x > 3 -> success\nmp b\n when t > 1 -> a\n");
	assert_int_equal(net.start, 1);
	/* pools */
	static char many[8192];
	many[0] = '\0';
	for (int i = 0; i < MP_MAX_PRIMS + 1; i++) {
		char l[64];
		snprintf(l, sizeof l, "mp m%d\n when t > 1 -> m%d\n", i, i + 1);
		strcat(many, l);
	}
	expect_err(many, PRIMO_ENOSPC, 2 * MP_MAX_PRIMS + 1, 4, "too many MPs");
}

/* ---- conditions ---- */

/* condition of a one-MP net */
static int cond(const char *expr, uint64_t *un)
{
	char s[1024];
	snprintf(s, sizeof s, "mp a\n when %s -> success\n", expr);
	parse_ok(s);
	mp_state_init(&net, &st);
	*un = 0;
	return mp_eval_condition(&net, &st, &sig, 0, un);
}

static void expect_cond(const char *expr, int want)
{
	uint64_t un;
	int got = cond(expr, &un);
	if (got != want)
		fail_msg("'%s' = %d, expected %d", expr, got, want);
}

static void test_precedence(void **state)
{
	(void)state;
	clear_signals();
	expect_cond("1 + 2 * 3 == 7", 1);
	expect_cond("(1 + 2) * 3 == 9", 1);
	expect_cond("10 - 4 - 3 == 3", 1);
	expect_cond("8 / 4 / 2 == 1", 1);
	expect_cond("-2 * -3 == 6", 1);
	expect_cond("- -2 == 2", 1);
	expect_cond("2 * -3 + 1 == -5", 1);
	expect_cond("abs(2 - 5) == 3", 1);
	expect_cond("true or false and false", 1);  /* and binds tighter */
	expect_cond("(true or false) and false", 0);
	expect_cond("not false and false", 0);       /* not binds tighter than and */
	expect_cond("not 1 > 2", 1);                 /* ... and looser than a comparison */
	expect_cond("not not true", 1);
	expect_cond("1 < 2 and 2 <= 2 and 3 > 2 and 3 >= 3 and 1 == 1 and 1 != 2", 1);
	expect_cond("1 >= 2 or 2 < 1 or 1 != 1", 0);
	expect_cond("1e3 == 1000 and .5 == 0.5 and 2.5e-1 == 0.25", 1);
	expect_cond("1 / 0 > 0", -1);                /* not a number: unknown */
	expect_cond("t>=0 and(t<1)", 1);             /* no blanks needed around symbols */
}

static void test_signals_units(void **state)
{
	(void)state;
	clear_signals();
	sig.ft[0] = 3.0;
	sig.ft[1] = 4.0;
	sig.ft[2] = -12.0;
	sig.ft[5] = 0.5;
	sig.dist_m = 0.0425;
	sig.pose[0] = 0.25;
	sig.pose[4] = PI / 2;
	sig.vel[2] = -0.01;
	sig.q_rad[5] = -PI / 4;
	sig.reached = true;
	sig.din = 0x84;
	expect_cond("Fx == 3 and Fy == 4 and Fz == -12 and Tz == 0.5", 1);
	expect_cond("F == 13", 1);
	expect_cond("abs(dist - 42.5) < 1e-9", 1);
	expect_cond("x == 250", 1);
	expect_cond("abs(ry - 90) < 1e-12", 1);
	expect_cond("abs(vz + 10) < 1e-12", 1);
	expect_cond("abs(q6 + 45) < 1e-12", 1);
	expect_cond("reached and din3 and din8 and not din1", 1);
	expect_cond("t == 0", 1);
}

static void test_unavailable(void **state)
{
	(void)state;
	clear_signals();
	sig.ft[2] = (double)NAN;
	sig.dist_m = (double)INFINITY;
	sig.din_valid = 0xfe;
	uint64_t un;
	assert_int_equal(cond("Fz > 5", &un), -1);
	assert_true(un == (1ull << MP_SIG_FZ));
	assert_int_equal(cond("not (Fz > 5)", &un), -1); /* never fires on a missing signal */
	assert_int_equal(cond("Fz > 5 or t >= 0", &un), 1);
	assert_int_equal(cond("Fz > 5 and t > 1", &un), 0);
	assert_int_equal(cond("Fz > 5 and t >= 0", &un), -1);
	assert_int_equal(cond("F > 1", &un), -1);
	assert_true(un == (1ull << MP_SIG_F));
	assert_int_equal(cond("dist < 100", &un), -1);
	assert_true(un == (1ull << MP_SIG_DIST));
	assert_int_equal(cond("din1", &un), -1);
	assert_true(un == (1ull << MP_SIG_DIN1));
	assert_int_equal(cond("din2 or din1", &un), -1);
	assert_int_equal(cond("Fz != Fz", &un), -1);
	/* through the cycle: reported, not fired */
	parse_ok("mp a\n when Fz > 5 -> success\n when dist < 10 -> error\n");
	mp_state_init(&net, &st);
	mp_fired_t fired;
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &fired), 0);
	assert_int_equal(fired.trans, -1);
	assert_int_equal(fired.next, -1);
	assert_true(fired.unavailable == ((1ull << MP_SIG_FZ) | (1ull << MP_SIG_DIST)));
	assert_string_equal(mp_sig_name(MP_SIG_FZ), "Fz");
	assert_string_equal(mp_sig_name(MP_SIG_DIN8), "din8");
	assert_string_equal(mp_sig_name(MP_SIG_COUNT), "?");
}

/* ---- filters against hand-computed sequences ---- */

static void step_fz(double fz)
{
	sig.ft[2] = fz;
	mp_fired_t fired;
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &fired), 0);
}

static void test_lowpass(void **state)
{
	(void)state;
	clear_signals();
	/* alpha = dt / (tau + dt) = 0.001 / 0.01 = 0.1 */
	parse_ok("mp a\n when lowpass(Fz, 0.009) > 2.7 -> success\n");
	mp_state_init(&net, &st);
	assert_true(isnan(st.f[0].out));
	const double x[] = { 0, 10, 10, 10 };
	const double y[] = { 0, 1, 1.9, 2.71 };
	for (int i = 0; i < 4; i++) {
		assert_int_equal(st.active, 0);
		step_fz(x[i]);
		assert_true(fabs(st.f[0].out - y[i]) < 1e-12);
	}
	assert_int_equal(st.active, MP_NEXT_SUCCESS); /* fired at 2.71, the fourth cycle */
	/* a missing sample: unknown, then it starts again from the next sample */
	parse_ok("mp a\n when lowpass(Fz, 0.009) > 100 -> success\n");
	mp_state_init(&net, &st);
	step_fz(10);
	step_fz(20);
	assert_true(fabs(st.f[0].out - 11.0) < 1e-12);
	step_fz((double)NAN);
	assert_true(isnan(st.f[0].out));
	step_fz(5);
	assert_true(fabs(st.f[0].out - 5.0) < 1e-12);
}

static void test_avg(void **state)
{
	(void)state;
	clear_signals();
	parse_ok("mp a\n when avg(Fz, 3) >= 9 -> success\n");
	mp_state_init(&net, &st);
	const double x[] = { 3, 6, 9, 12 };
	const double y[] = { 3, 4.5, 6, 9 };
	for (int i = 0; i < 4; i++) {
		assert_int_equal(st.active, 0);
		step_fz(x[i]);
		assert_true(fabs(st.f[0].out - y[i]) < 1e-12);
	}
	assert_int_equal(st.active, MP_NEXT_SUCCESS);
	/* a long run: the window mean is exact after many wraps */
	parse_ok("mp a\n when avg(Fz + 0, 7) > 1e9 -> success\n");
	mp_state_init(&net, &st);
	for (int i = 0; i < 10000; i++)
		step_fz(0.1 * (i % 13));
	double want = 0;
	for (int i = 10000 - 7; i < 10000; i++)
		want += 0.1 * (i % 13);
	assert_true(fabs(st.f[0].out - want / 7) < 1e-12);
	step_fz((double)NAN);
	assert_true(isnan(st.f[0].out));
	step_fz(2);
	assert_true(fabs(st.f[0].out - 2) < 1e-15);
}

static void test_debounce(void **state)
{
	(void)state;
	clear_signals();
	/* held for 3 ms: the 4th true cycle at 1 kHz (the first counts as 0 s) */
	parse_ok("mp a\n when debounce(Fz > 1, 0.003) -> success\n");
	mp_state_init(&net, &st);
	const double x[] = { 2, 2, 0, 2, 2, 2 };
	const double y[] = { 0, 0, 0, 0, 0, 0 };
	for (int i = 0; i < 6; i++) {
		step_fz(x[i]);
		assert_true(st.f[0].out == y[i]);
		assert_int_equal(st.active, 0);
	}
	step_fz(2);
	assert_true(st.f[0].out == 1.0);
	assert_int_equal(st.active, MP_NEXT_SUCCESS);
	/* 0.1 s at 1 kHz: cycle 101, exactly, in spite of the rounding of 100 x 0.001 */
	parse_ok("mp a\n when debounce(Fz > 1, 0.1) -> success\n");
	mp_state_init(&net, &st);
	int k = 0;
	for (; k < 200 && st.active == 0; k++)
		step_fz(5);
	assert_int_equal(k, 101);
	/* unknown input: unknown and the time starts again */
	parse_ok("mp a\n when debounce(Fz > 1, 0.002) -> success\n");
	mp_state_init(&net, &st);
	step_fz(5);
	step_fz(5);
	step_fz((double)NAN);
	assert_true(isnan(st.f[0].out));
	step_fz(5);
	step_fz(5);
	assert_int_equal(st.active, 0);
	step_fz(5);
	assert_int_equal(st.active, MP_NEXT_SUCCESS);
	/* debounce 0 is the condition itself */
	parse_ok("mp a\n when debounce(Fz > 1, 0) -> success\n");
	mp_state_init(&net, &st);
	step_fz(5);
	assert_int_equal(st.active, MP_NEXT_SUCCESS);
}

static void test_filters_shared_and_nested(void **state)
{
	(void)state;
	clear_signals();
	parse_ok("mp a\n when debounce(lowpass(Fz, 0.009) > 2, 0.001) -> b\n when t > 1 -> error\n"
		 "mp b\n when lowpass(Fz, 0.009) < 0.5 -> success\n when lowpass(Fz,0.009)>50 -> error\n");
	assert_int_equal(net.n_filters, 2); /* one lowpass, one debounce */
	mp_state_init(&net, &st);
	/* y: 0 1 1.9 2.71 3.439 -> the debounce is true at 2.71 (held 0) and 3.439 (held 1 ms) */
	const double x[] = { 0, 10, 10, 10, 10 };
	for (int i = 0; i < 5; i++)
		step_fz(x[i]);
	assert_int_equal(st.active, 1);
	/* the lowpass goes on in b from where it was (the signal's filter, not the MP's) */
	step_fz(0);
	assert_true(fabs(st.f[0].out - 0.9 * 3.439) < 1e-12);
	for (int i = 0; i < 100 && st.active == 1; i++)
		step_fz(0);
	assert_int_equal(st.active, MP_NEXT_SUCCESS);
}

/* ---- the adaptive selection matrix ---- */

static void test_select(void **state)
{
	(void)state;
	parse_ok("mp a\n y force -3 gain=1 else velocity 2 else pose 10\n z distance 20 gain=4 else pose hold\n"
		 " when t > 1 -> success\n");
	const uint8_t F = 1u << MP_CTRL_FORCE, V = 1u << MP_CTRL_VELOCITY, D = 1u << MP_CTRL_DISTANCE;
	int y0 = net.prim[0].dof[1].first, z0 = net.prim[0].dof[2].first, x0 = net.prim[0].dof[0].first;
	assert_int_equal(mp_select(&net, 0, 1, F | V | D), y0);
	assert_int_equal(mp_select(&net, 0, 1, F), y0);
	assert_int_equal(mp_select(&net, 0, 1, V), y0 + 1);     /* no contact: the next level */
	assert_int_equal(mp_select(&net, 0, 1, D), y0 + 2);     /* neither: pose, the backup */
	assert_int_equal(mp_select(&net, 0, 1, 0), y0 + 2);
	assert_int_equal(net.sp[y0 + 2].ctrl, MP_CTRL_POSE);
	assert_int_equal(mp_select(&net, 0, 2, D), z0);
	assert_int_equal(mp_select(&net, 0, 2, F | V), z0 + 1); /* the distance sensor sees nothing */
	assert_int_equal(mp_select(&net, 0, 0, 0xff), x0);      /* x: pose hold only */
	assert_true(net.sp[x0].hold);
	assert_true(fabs(net.sp[y0].target + 3.0) < 1e-15 && fabs(net.sp[y0 + 1].target - 0.002) < 1e-15);
	assert_true(fabs(net.sp[z0].target - 0.02) < 1e-15 && fabs(net.sp[z0].gain - 4.0) < 1e-15);
	assert_int_equal(mp_select(&net, 1, 0, 0), -1);
	assert_int_equal(mp_select(&net, -1, 0, 0), -1);
	assert_int_equal(mp_select(&net, 0, 6, 0), -1);
	/* a joint MP: velocity else pose, in rad */
	parse_ok("mp j joint\n q2 velocity -5 else pose hold\n q6 pose 90 a=100\n when reached -> success\n");
	int q2 = net.prim[0].dof[1].first, q6 = net.prim[0].dof[5].first;
	assert_int_equal(mp_select(&net, 0, 1, V), q2);
	assert_true(fabs(net.sp[q2].target + 5.0 * PI / 180.0) < 1e-15);
	assert_true(fabs(net.sp[q6].target - PI / 2) < 1e-15 && fabs(net.sp[q6].a_max - 100.0 * PI / 180.0) < 1e-15);
	assert_true(net.sp[q6].v_max == 0.0); /* not given: the cycle's default */
}

/* ---- the cycle ---- */

static void test_eval_step(void **state)
{
	(void)state;
	clear_signals();
	parse_ok("mp a\n when t >= 0.0025 -> b\n when t >= 0.002 -> error\n"
		 "mp b\n when t >= 0.001 and x > 100 -> success\n when t >= 0.001 -> a\n");
	mp_state_init(&net, &st);
	mp_fired_t f;
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.0, &f), PRIMO_EINVAL);
	assert_int_equal(mp_eval_step(&net, &st, &sig, (double)NAN, &f), PRIMO_EINVAL);
	assert_int_equal(mp_eval_step(&net, &st, &sig, -1.0, &f), PRIMO_EINVAL);
	assert_int_equal(st.cycles, 0);
	/* t = 0, 0.001, 0.002: the second transition fires first at 0.002, priority decides only among true ones */
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), 0);
	assert_int_equal(f.trans, -1);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), 0);
	assert_int_equal(f.trans, -1);
	assert_true(fabs(st.t_s - 0.002) < 1e-15);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), 0);
	assert_int_equal(f.trans, 1);
	assert_int_equal(f.next, MP_NEXT_ERROR);
	assert_int_equal(st.active, MP_NEXT_ERROR);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), PRIMO_ESTATE);
	assert_int_equal(f.trans, -1);

	/* both true: the first written wins; the next MP starts with t = 0 */
	mp_state_init(&net, &st);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.003, &f), 0); /* t = 0 */
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.003, &f), 0); /* t = 0.003: both true */
	assert_int_equal(f.trans, 0);
	assert_int_equal(f.next, 1);
	assert_int_equal(st.active, 1);
	assert_true(st.t_s == 0.0);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), 0);
	assert_int_equal(f.trans, -1);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), 0);
	assert_int_equal(f.next, 0); /* back to a: x is 0 */
	sig.pose[0] = 0.2;
	mp_eval_step(&net, &st, &sig, 0.003, &f);
	mp_eval_step(&net, &st, &sig, 0.003, &f);
	assert_int_equal(st.active, 1);
	mp_eval_step(&net, &st, &sig, 0.001, &f);
	mp_eval_step(&net, &st, &sig, 0.001, &f);
	assert_int_equal(f.next, MP_NEXT_SUCCESS);
	assert_int_equal(st.active, MP_NEXT_SUCCESS);
	/* an empty net has ended */
	memset(&net, 0, sizeof net);
	mp_state_init(&net, &st);
	assert_int_equal(mp_eval_step(&net, &st, &sig, 0.001, &f), PRIMO_ESTATE);
}

/* ---- filter states in a new task frame ---- */

static void test_filters_transform(void **state)
{
	(void)state;
	clear_signals();
	parse_ok("mp a\n when lowpass(Fx, 0.05) > 1e6 or lowpass(Fy, 0.05) > 1e6 or avg(Fx, 4) > 1e6"
		 " or avg(Fy, 4) > 1e6 or lowpass(F, 0.05) > 1e6 or lowpass(Fz + 0, 0.05) > 1e6 -> success\n");
	assert_int_equal(net.n_filters, 6);
	mp_state_init(&net, &st);
	sig.ft[0] = 10.0;
	sig.ft[2] = 2.0;
	mp_fired_t f;
	for (int i = 0; i < 3; i++)
		mp_eval_step(&net, &st, &sig, 0.001, &f);
	/* the new frame: turned +90 deg about z; old x is new -y: v_new = R v_old */
	const double r[9] = { 0, 1, 0, -1, 0, 0, 0, 0, 1 };
	mp_filters_transform(&net, &st, r);
	assert_true(fabs(st.f[0].out - 0.0) < 1e-12);   /* lowpass Fx */
	assert_true(fabs(st.f[1].out + 10.0) < 1e-12);  /* lowpass Fy */
	assert_true(fabs(st.f[2].out - 0.0) < 1e-12);   /* avg Fx */
	assert_true(fabs(st.f[3].out + 10.0) < 1e-12);  /* avg Fy */
	assert_true(fabs(st.f[4].out - sqrt(104.0)) < 1e-12); /* |F| is not transformed */
	assert_true(fabs(st.f[5].out - 2.0) < 1e-12);   /* an expression is not transformed */
	/* the same force seen in the new frame: the filtered values do not jump */
	sig.ft[0] = 0.0;
	sig.ft[1] = -10.0;
	for (int i = 0; i < 5; i++) {
		mp_eval_step(&net, &st, &sig, 0.001, &f);
		assert_true(fabs(st.f[0].out) < 1e-12);
		assert_true(fabs(st.f[1].out + 10.0) < 1e-12);
		assert_true(fabs(st.f[2].out) < 1e-12);
		assert_true(fabs(st.f[3].out + 10.0) < 1e-12);
	}
	/* without the transformation the avg would have mixed both frames */
	mp_state_init(&net, &st);
	sig.ft[0] = 10.0;
	sig.ft[1] = 0.0;
	for (int i = 0; i < 3; i++)
		mp_eval_step(&net, &st, &sig, 0.001, &f);
	sig.ft[0] = 0.0;
	sig.ft[1] = -10.0;
	mp_eval_step(&net, &st, &sig, 0.001, &f);
	assert_true(fabs(st.f[3].out + 2.5) < 1e-12);
}

/* ---- seeded random expressions against a reference ---- */

static uint64_t rng;

static uint32_t rnd(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return (uint32_t)(rng >> 11);
}

/* a random arithmetic expression over small integers and x (mm); its value */
static double gen(char *out, size_t cap, int depth)
{
	uint32_t r = rnd() % (depth > 0 ? 7u : 2u);
	if (r == 0) {
		int k = (int)(rnd() % 9u);
		snprintf(out, cap, "%d", k);
		return k;
	}
	if (r == 1) {
		snprintf(out, cap, "x");
		return 7.0; /* sig.pose[0] = 0.007 m */
	}
	char a[560], b[560];
	double va = gen(a, sizeof a, depth - 1), vb = gen(b, sizeof b, depth - 1);
	const char *sp = (rnd() & 1u) ? " " : "";
	int w;
	double v;
	switch (r) {
	case 2: w = snprintf(out, cap, "(%s%s+%s%s)", a, sp, sp, b); v = va + vb; break;
	case 3: w = snprintf(out, cap, "(%s%s-%s%s)", a, sp, sp, b); v = va - vb; break;
	case 4: w = snprintf(out, cap, "%s%s*%s(%s)", a, sp, sp, b); v = va * vb; break;
	case 5: w = snprintf(out, cap, "abs(%s)", a); v = fabs(va); break;
	default: w = snprintf(out, cap, "-(%s)", a); v = -va; break;
	}
	if (w < 0 || (size_t)w >= cap)
		fail_msg("expression too long for the test's buffer");
	return v;
}

static void test_random_expressions(void **state)
{
	(void)state;
	const char *env = getenv("MP_RANDOM_SEED");
	rng = env ? strtoull(env, NULL, 0) : 0x9e3779b97f4a7c15ull;
	if (!rng)
		rng = 1;
	clear_signals();
	sig.pose[0] = 0.007;
	int checked = 0, too_big = 0;
	for (int i = 0; i < 2000; i++) {
		char e[1200];
		double v = gen(e, sizeof e, 1 + (int)(rnd() % 4u));
		char c[1400], s[1600];
		int w1 = snprintf(c, sizeof c, "abs(%s - %.17g) <= 1e-9 * (1 + abs(%.17g))", e, v, v);
		int w2 = snprintf(s, sizeof s, "mp a\n when %s -> success\n", c);
		assert_true(w1 > 0 && (size_t)w1 < sizeof c && w2 > 0 && (size_t)w2 < sizeof s);
		int rc = parse(s);
		if (rc == PRIMO_ENOSPC) {
			too_big++;
			continue;
		}
		if (rc)
			fail_msg("'%s': %u:%u %s", c, err.line, err.col, err.msg);
		mp_state_init(&net, &st);
		uint64_t un = 0;
		if (mp_eval_condition(&net, &st, &sig, 0, &un) != 1)
			fail_msg("'%s' is not %.17g", e, v);
		checked++;
	}
	assert_true(checked > 1500);
	(void)too_big;
}

/* ---- seeded garbage and mutations: never a crash, never half-loaded ---- */

static void check_net_invariants(void)
{
	assert_true(net.n_prims >= 1 && net.n_prims <= MP_MAX_PRIMS);
	assert_true(net.start >= 0 && net.start < net.n_prims);
	for (uint16_t i = 0; i < net.n_trans; i++) {
		const mp_transition_t *t = &net.trans[i];
		assert_true(t->next == MP_NEXT_SUCCESS || t->next == MP_NEXT_ERROR ||
			    (t->next >= 0 && t->next < net.n_prims));
		assert_true(t->prog + t->prog_len <= net.n_nodes && t->prog_len > 0);
	}
	for (uint16_t i = 0; i < net.n_prims; i++)
		for (int d = 0; d < MP_DOFS; d++) {
			const mp_dof_t *dof = &net.prim[i].dof[d];
			assert_true(dof->n >= 1 && dof->n <= MP_MAX_LEVELS && dof->first + dof->n <= net.n_sp);
			assert_int_equal(net.sp[dof->first + dof->n - 1].ctrl, MP_CTRL_POSE);
		}
}

static void test_random_garbage(void **state)
{
	(void)state;
	static char base[65536], buf[65536];
	size_t n0 = read_file("tests/mp/examples/three_switches.mp", base, sizeof base);
	const char *env = getenv("MP_RANDOM_SEED");
	rng = env ? strtoull(env, NULL, 0) : 12345;
	if (!rng)
		rng = 1;
	static const char alphabet[] = "mp when -> ( ) , = < > ! + - * / 1 2.5 e x y Fz t and or not else pose force "
				       "gain hold frame rf EF set do1 \n\n#\t\r\x01\xff";
	int ok = 0, bad = 0;
	for (int i = 0; i < 3000; i++) {
		size_t n;
		if (i % 3 == 0) {
			n = rnd() % 400u;
			for (size_t k = 0; k < n; k++)
				buf[k] = (i % 2) ? (char)(rnd() & 0xffu) : alphabet[rnd() % (sizeof alphabet - 1)];
		} else {
			memcpy(buf, base, n0);
			n = n0;
			int edits = 1 + (int)(rnd() % 4u);
			for (int e = 0; e < edits; e++) {
				size_t at = rnd() % n;
				uint32_t kind = rnd() % 3u;
				if (kind == 0) {
					buf[at] = alphabet[rnd() % (sizeof alphabet - 1)];
				} else if (kind == 1 && n > 1) {
					memmove(buf + at, buf + at + 1, n - at - 1);
					n--;
				} else if (n + 1 < sizeof buf) {
					memmove(buf + at + 1, buf + at, n - at);
					buf[at] = (char)(rnd() & 0xffu);
					n++;
				}
			}
		}
		int rc = mp_parse(buf, n, &net, &err);
		if (rc == 0) {
			check_net_invariants();
			mp_state_init(&net, &st);
			clear_signals();
			for (int c = 0; c < 20; c++) {
				sig.ft[2] = (rnd() % 5u) ? (double)(rnd() % 100u) : (double)NAN;
				sig.dist_m = (double)(rnd() % 100u) * 1e-3;
				mp_fired_t f;
				int r = mp_eval_step(&net, &st, &sig, 0.001, &f);
				assert_true(r == 0 || r == PRIMO_ESTATE);
			}
			ok++;
		} else {
			assert_true(rc == PRIMO_EINVAL || rc == PRIMO_ERANGE || rc == PRIMO_ENOSPC);
			assert_int_equal(net.n_prims, 0);
			assert_true(err.line >= 1);
			assert_true(err.msg[0] != '\0');
			bad++;
		}
	}
	assert_true(ok > 10 && bad > 1000);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_examples_parse),
		cmocka_unit_test(test_errors_syntax),
		cmocka_unit_test(test_errors_frames),
		cmocka_unit_test(test_errors_limits),
		cmocka_unit_test(test_errors_conditions),
		cmocka_unit_test(test_errors_net),
		cmocka_unit_test(test_precedence),
		cmocka_unit_test(test_signals_units),
		cmocka_unit_test(test_unavailable),
		cmocka_unit_test(test_lowpass),
		cmocka_unit_test(test_avg),
		cmocka_unit_test(test_debounce),
		cmocka_unit_test(test_filters_shared_and_nested),
		cmocka_unit_test(test_select),
		cmocka_unit_test(test_eval_step),
		cmocka_unit_test(test_filters_transform),
		cmocka_unit_test(test_random_expressions),
		cmocka_unit_test(test_random_garbage),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
