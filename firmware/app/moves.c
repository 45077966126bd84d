/*
 * The moves file: one move per line, bounded parser over a text buffer.
 *
 *   # comment (also after a move)
 *   joint Q1 Q2 Q3 Q4 Q5 Q6 [OPTION...]        joint angles, degrees
 *   cart  X Y Z ROLL PITCH YAW [OPTION...]     tool pose in the base frame:
 *                                              mm and degrees, R = Rz(yaw) Ry(pitch) Rx(roll)
 *   OPTION: after=S  dwell=S  speed=F
 *
 * Numbers are decimal with an optional sign, fraction and exponent.
 */
#include "app/app.h"
#include "text.h"

#include <math.h>

#define MOVES_MAX_LINE 1024u /* characters per line */
#define MOVES_MAX_TOKENS 16u

static const double PI = 3.14159265358979323846;

typedef struct tok {
	const char *s;
	uint32_t len;
	uint32_t col; /* 1-based */
} tok_t;

static void fail(app_parse_err_t *err, uint32_t line, uint32_t col, const char *a, const char *b,
		 const char *c)
{
	if (!err)
		return;
	err->line = line;
	err->col = col;
	text_buf_t tb;
	text_init(&tb, err->msg, sizeof err->msg);
	text_str(&tb, a);
	text_str(&tb, b);
	text_str(&tb, c);
}

static bool tok_is(const tok_t *t, const char *word)
{
	uint32_t i = 0;
	for (; i < t->len && word[i]; i++)
		if (t->s[i] != word[i])
			return false;
	return i == t->len && word[i] == '\0';
}

/* splits one line into tokens (space/tab separated, '#' ends the line) */
static uint32_t tokenize(const char *s, uint32_t len, tok_t *tok, uint32_t max, bool *too_many)
{
	uint32_t n = 0, i = 0;
	*too_many = false;
	while (i < len) {
		while (i < len && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r'))
			i++;
		if (i >= len || s[i] == '#')
			break;
		const uint32_t start = i;
		while (i < len && s[i] != ' ' && s[i] != '\t' && s[i] != '\r' && s[i] != '#')
			i++;
		if (n == max) {
			*too_many = true;
			break;
		}
		tok[n].s = s + start;
		tok[n].len = i - start;
		tok[n].col = start + 1;
		n++;
	}
	return n;
}

static int parse_option(const tok_t *t, app_move_t *mv, uint32_t line, app_parse_err_t *err)
{
	uint32_t eq = 0;
	while (eq < t->len && t->s[eq] != '=')
		eq++;
	if (eq == t->len || eq == 0) {
		fail(err, line, t->col, "expected an option after=S, dwell=S or speed=F", "", "");
		return PRIMO_EINVAL;
	}
	const tok_t key = {t->s, eq, t->col};
	double v;
	if (!text_parse_double(t->s + eq + 1, t->len - eq - 1, &v)) {
		if (err) {
			err->line = line;
			err->col = t->col + eq + 1;
			text_buf_t tb;
			text_init(&tb, err->msg, sizeof err->msg);
			text_str(&tb, "expected a number after '");
			text_strn(&tb, t->s, eq + 1);
			text_str(&tb, "'");
		}
		return PRIMO_EINVAL;
	}
	if (tok_is(&key, "after")) {
		if (v < 0) {
			fail(err, line, t->col, "after= must be >= 0 s", "", "");
			return PRIMO_ERANGE;
		}
		mv->after_s = v;
	} else if (tok_is(&key, "dwell")) {
		if (v < 0) {
			fail(err, line, t->col, "dwell= must be >= 0 s", "", "");
			return PRIMO_ERANGE;
		}
		mv->dwell_s = v;
	} else if (tok_is(&key, "speed")) {
		if (!(v > 0 && v <= 1)) {
			fail(err, line, t->col, "speed= must be in (0, 1]", "", "");
			return PRIMO_ERANGE;
		}
		mv->speed = v;
	} else {
		fail(err, line, t->col, "unknown option (expected after=, dwell= or speed=)", "", "");
		return PRIMO_EINVAL;
	}
	return 0;
}

static int parse_line(const char *s, uint32_t len, uint32_t line, app_program_t *prog,
		      app_parse_err_t *err)
{
	tok_t tok[MOVES_MAX_TOKENS];
	bool too_many;
	const uint32_t n = tokenize(s, len, tok, MOVES_MAX_TOKENS, &too_many);
	if (too_many) {
		fail(err, line, tok[MOVES_MAX_TOKENS - 1].col, "too many words on one line", "", "");
		return PRIMO_EINVAL;
	}
	if (n == 0)
		return 0;
	app_move_t mv;
	mv.after_s = -1.0;
	mv.dwell_s = 0.0;
	mv.speed = 1.0;
	mv.line = (uint16_t)(line > 0xFFFFu ? 0xFFFFu : line);
	kin_frame_identity(&mv.pose);
	for (uint32_t i = 0; i < PRIMO_MAX_AXES; i++)
		mv.q_rad[i] = 0.0;
	if (tok_is(&tok[0], "joint"))
		mv.kind = APP_MOVE_JOINT;
	else if (tok_is(&tok[0], "cart"))
		mv.kind = APP_MOVE_CART;
	else {
		fail(err, line, tok[0].col, "expected 'joint' or 'cart' (or a # comment)", "", "");
		return PRIMO_EINVAL;
	}
	double val[6];
	for (uint32_t i = 0; i < 6; i++) {
		if (1 + i >= n) {
			const uint32_t col = tok[n - 1].col + tok[n - 1].len + 1;
			fail(err, line, col, mv.kind == APP_MOVE_JOINT ? "expected 6 joint angles (degrees)"
								      : "expected x y z (mm) roll pitch yaw (degrees)",
			     "", "");
			return PRIMO_EINVAL;
		}
		const enum text_num r = text_parse_number(tok[1 + i].s, tok[1 + i].len, &val[i]);
		if (r == TEXT_NUM_SYNTAX) {
			fail(err, line, tok[1 + i].col, "expected a number", "", "");
			return PRIMO_EINVAL;
		}
		if (r == TEXT_NUM_RANGE || fabs(val[i]) > 1e6) {
			fail(err, line, tok[1 + i].col, "number out of range (|x| <= 1e6)", "", "");
			return PRIMO_ERANGE;
		}
	}
	for (uint32_t i = 7; i < n; i++) {
		const int rc = parse_option(&tok[i], &mv, line, err);
		if (rc)
			return rc;
	}
	if (mv.kind == APP_MOVE_JOINT) {
		for (uint32_t i = 0; i < 6; i++)
			mv.q_rad[i] = val[i] * PI / 180.0;
	} else {
		for (uint32_t i = 0; i < 3; i++)
			mv.pose.p[i] = val[i] * 1e-3;
		kin_rpy_to_rot(val[3] * PI / 180.0, val[4] * PI / 180.0, val[5] * PI / 180.0, mv.pose.r);
	}
	if (prog->n >= APP_MAX_MOVES) {
		fail(err, line, 1, "too many moves (at most APP_MAX_MOVES)", "", "");
		return PRIMO_ENOSPC;
	}
	prog->move[prog->n++] = mv;
	return 0;
}

int app_moves_parse(const char *text, size_t len, app_program_t *prog, app_parse_err_t *err)
{
	prog->n = 0;
	if (err) {
		err->line = 0;
		err->col = 0;
		err->msg[0] = '\0';
	}
	size_t i = 0;
	uint32_t line = 1;
	while (i < len) {
		size_t e = i;
		while (e < len && text[e] != '\n')
			e++;
		if (e - i > MOVES_MAX_LINE) {
			fail(err, line, (uint32_t)MOVES_MAX_LINE, "line too long", "", "");
			prog->n = 0;
			return PRIMO_EINVAL;
		}
		for (size_t k = i; k < e; k++) {
			if (text[k] == '\0') {
				fail(err, line, (uint32_t)(k - i + 1), "NUL byte in the text", "", "");
				prog->n = 0;
				return PRIMO_EINVAL;
			}
		}
		const int rc = parse_line(text + i, (uint32_t)(e - i), line, prog, err);
		if (rc) {
			prog->n = 0; /* nothing half-loaded */
			return rc;
		}
		i = e + 1;
		line++;
	}
	if (prog->n == 0) {
		fail(err, line > 1 ? line - 1 : 1, 1, "no moves in the file", "", "");
		return PRIMO_EINVAL;
	}
	return 0;
}
