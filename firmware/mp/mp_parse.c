/*
 * The MP file: a bounded tokenizer, a statement parser, the compiler of the
 * termination conditions into postfix programs, and the net's checks.
 * The format is described in firmware/mp/README.md.
 */
#include "mp_priv.h"
#include "../app/text.h"

#include <math.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* ---- tokens ---- */

typedef enum tk {
	TK_EOF = 0, TK_NL, TK_ID, TK_NUM, TK_LP, TK_RP, TK_COMMA, TK_ASSIGN, TK_ARROW,
	TK_LT, TK_LE, TK_GT, TK_GE, TK_EQ, TK_NE, TK_PLUS, TK_MINUS, TK_STAR, TK_SLASH
} tk_t;

typedef struct tok {
	tk_t kind;
	const char *s;
	uint32_t len, line, col;
	double num;
} tok_t;

typedef struct ref {
	const char *s;
	uint32_t len, line, col;
} ref_t;

typedef struct parser {
	const char *text;
	size_t len, pos;
	uint32_t line;
	size_t line_start;
	tok_t t;        /* the current token */
	mp_net_t *net;
	mp_parse_err_t *err;
	int rc;
	int cur;        /* the MP being read, -1 before the first */
	uint8_t dof_seen[MP_MAX_PRIMS];
	uint32_t name_col[MP_MAX_PRIMS];
	bool frame_seen[MP_MAX_PRIMS];
	bool set_seen[MP_MAX_PRIMS];
	ref_t next[MP_MAX_TRANS]; /* target names of the transitions */
	ref_t start;
	bool has_start;
	uint16_t depth;
	uint16_t expr_first; /* first node of the condition being compiled */
	int sdepth, smax;    /* evaluation stack depth while compiling */
} parser_t;

/* ---- errors ---- */

static void err_at(parser_t *p, int rc, uint32_t line, uint32_t col, const char *a, const char *b,
		   const char *c)
{
	if (p->rc)
		return;
	p->rc = rc;
	if (!p->err)
		return;
	p->err->line = line;
	p->err->col = col;
	text_buf_t tb;
	text_init(&tb, p->err->msg, sizeof p->err->msg);
	text_str(&tb, a);
	text_str(&tb, b);
	text_str(&tb, c);
}

/* "what was expected, found 'token'" at the current token */
static void expected(parser_t *p, const char *what)
{
	if (p->rc)
		return;
	const tok_t *t = &p->t;
	err_at(p, PRIMO_EINVAL, t->line, t->col, "expected ", what, "");
	if (!p->err)
		return;
	text_buf_t tb = { p->err->msg, sizeof p->err->msg, 0 };
	for (tb.n = 0; tb.n < tb.cap && p->err->msg[tb.n]; tb.n++) {
	}
	if (t->kind == TK_EOF) {
		text_str(&tb, ", found the end of the file");
	} else if (t->kind == TK_NL) {
		text_str(&tb, ", found the end of the line");
	} else {
		text_str(&tb, ", found '");
		text_strn(&tb, t->s, t->len > 32 ? 32 : t->len);
		text_str(&tb, "'");
	}
}

static void err_tok(parser_t *p, int rc, const tok_t *t, const char *a, const char *b)
{
	if (p->rc)
		return;
	err_at(p, rc, t->line, t->col, a, "", "");
	if (!p->err)
		return;
	text_buf_t tb = { p->err->msg, sizeof p->err->msg, 0 };
	for (tb.n = 0; tb.n < tb.cap && p->err->msg[tb.n]; tb.n++) {
	}
	text_str(&tb, "'");
	text_strn(&tb, t->s, t->len > 32 ? 32 : t->len);
	text_str(&tb, "'");
	text_str(&tb, b);
}

/* ---- tokenizer ---- */

static bool is_alpha(char c)
{
	return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

static bool is_digit(char c)
{
	return c >= '0' && c <= '9';
}

static uint32_t col_of(const parser_t *p, size_t pos)
{
	return (uint32_t)(pos - p->line_start + 1u);
}

/* the length of the line that starts at pos, bounded by the text */
static void check_line(parser_t *p)
{
	size_t i = p->line_start;
	size_t end = i + MP_MAX_LINE + 1u;
	while (i < p->len && i < end && p->text[i] != '\n')
		i++;
	if (i - p->line_start > MP_MAX_LINE)
		err_at(p, PRIMO_EINVAL, p->line, MP_MAX_LINE + 1u, "line too long (at most 1024 characters)",
		       "", "");
}

static void next(parser_t *p)
{
	tok_t *t = &p->t;
	const char *s = p->text;
	if (p->rc) {
		t->kind = TK_EOF;
		return;
	}
	/* blanks and comments; each pass consumes at least one character */
	while (p->pos < p->len) {
		char c = s[p->pos];
		if (c == ' ' || c == '\t' || c == '\r') {
			p->pos++;
		} else if (c == '#') {
			while (p->pos < p->len && s[p->pos] != '\n')
				p->pos++;
		} else {
			break;
		}
	}
	t->s = s + p->pos;
	t->line = p->line;
	t->col = col_of(p, p->pos);
	t->len = 1;
	if (p->pos >= p->len) {
		t->kind = TK_EOF;
		t->len = 0;
		return;
	}
	char c = s[p->pos];
	char d = p->pos + 1 < p->len ? s[p->pos + 1] : '\0';
	if (c == '\n') {
		t->kind = TK_NL;
		p->pos++;
		p->line++;
		p->line_start = p->pos;
		check_line(p);
		return;
	}
	if (is_alpha(c)) {
		size_t i = p->pos;
		while (i < p->len && (is_alpha(s[i]) || is_digit(s[i])))
			i++;
		t->kind = TK_ID;
		t->len = (uint32_t)(i - p->pos);
		p->pos = i;
		return;
	}
	if (is_digit(c) || (c == '.' && is_digit(d))) {
		size_t i = p->pos;
		while (i < p->len && (is_digit(s[i]) || s[i] == '.'))
			i++;
		if (i < p->len && (s[i] == 'e' || s[i] == 'E')) {
			size_t j = i + 1;
			if (j < p->len && (s[j] == '+' || s[j] == '-'))
				j++;
			if (j < p->len && is_digit(s[j])) {
				i = j;
				while (i < p->len && is_digit(s[i]))
					i++;
			}
		}
		while (i < p->len && (is_alpha(s[i]) || is_digit(s[i]) || s[i] == '.'))
			i++; /* glued letters make it malformed, reported below */
		t->kind = TK_NUM;
		t->len = (uint32_t)(i - p->pos);
		p->pos = i;
		const enum text_num r = text_parse_number(t->s, t->len, &t->num);
		if (r == TEXT_NUM_RANGE)
			err_tok(p, PRIMO_ERANGE, t, "number ", " out of range (expected |x| <= 1.79e308)");
		else if (r != TEXT_NUM_OK)
			err_tok(p, PRIMO_EINVAL, t, "malformed number ", " (expected digits, '.', an exponent)");
		return;
	}
	t->kind = TK_EOF;
	uint32_t two = 2;
	switch (c) {
	case '(': t->kind = TK_LP; break;
	case ')': t->kind = TK_RP; break;
	case ',': t->kind = TK_COMMA; break;
	case '+': t->kind = TK_PLUS; break;
	case '*': t->kind = TK_STAR; break;
	case '/': t->kind = TK_SLASH; break;
	case '-':
		t->kind = d == '>' ? TK_ARROW : TK_MINUS;
		t->len = d == '>' ? two : 1u;
		break;
	case '<':
		t->kind = d == '=' ? TK_LE : TK_LT;
		t->len = d == '=' ? two : 1u;
		break;
	case '>':
		t->kind = d == '=' ? TK_GE : TK_GT;
		t->len = d == '=' ? two : 1u;
		break;
	case '=':
		t->kind = d == '=' ? TK_EQ : TK_ASSIGN;
		t->len = d == '=' ? two : 1u;
		break;
	case '!':
		if (d == '=') {
			t->kind = TK_NE;
			t->len = two;
		}
		break;
	default:
		break;
	}
	if (t->kind == TK_EOF) {
		if ((unsigned char)c >= 0x20 && (unsigned char)c < 0x7f)
			err_tok(p, PRIMO_EINVAL, t, "unexpected character ", "");
		else
			err_at(p, PRIMO_EINVAL, t->line, t->col,
			       "unexpected byte (expected printable ASCII text)", "", "");
		return;
	}
	p->pos += t->len;
}

static bool tok_is(const tok_t *t, const char *w)
{
	if (t->kind != TK_ID)
		return false;
	uint32_t i = 0;
	for (; i < t->len && w[i]; i++)
		if (t->s[i] != w[i])
			return false;
	return i == t->len && w[i] == '\0';
}

static bool str_eq(const char *a, uint32_t alen, const char *b)
{
	uint32_t i = 0;
	for (; i < alen && i < MP_NAME_MAX && b[i]; i++)
		if (a[i] != b[i])
			return false;
	return i == alen && (i >= MP_NAME_MAX || b[i] == '\0');
}

/* the end of a statement: a new line or the end of the file */
static void end_of_statement(parser_t *p)
{
	if (p->t.kind != TK_NL && p->t.kind != TK_EOF)
		expected(p, "the end of the line");
}

/* [+-]NUMBER */
static bool number(parser_t *p, double *out, const char *what)
{
	double sign = 1.0;
	if (p->t.kind == TK_MINUS || p->t.kind == TK_PLUS) {
		sign = p->t.kind == TK_MINUS ? -1.0 : 1.0;
		next(p);
	}
	if (p->t.kind != TK_NUM) {
		expected(p, what);
		return false;
	}
	*out = sign * p->t.num;
	next(p);
	return !p->rc;
}

/* ---- signals ---- */

static const char *const SIG_NAME[MP_SIG_COUNT] = {
	"Fx", "Fy", "Fz", "Tx", "Ty", "Tz", "F", "dist", "x", "y", "z", "rx", "ry", "rz",
	"vx", "vy", "vz", "q1", "q2", "q3", "q4", "q5", "q6", "t", "reached",
	"din1", "din2", "din3", "din4", "din5", "din6", "din7", "din8"
};

const char *mp_sig_name(mp_sig_t s)
{
	return (unsigned)s < MP_SIG_COUNT ? SIG_NAME[s] : "?";
}

static double sig_scale(int s)
{
	if (s == MP_SIG_DIST || (s >= MP_SIG_X && s <= MP_SIG_Z) || (s >= MP_SIG_VX && s <= MP_SIG_VZ))
		return 1000.0; /* m -> mm */
	if ((s >= MP_SIG_RX && s <= MP_SIG_RZ) || (s >= MP_SIG_Q1 && s <= MP_SIG_Q6))
		return 180.0 / PI; /* rad -> deg */
	return 1.0;
}

static bool sig_is_bool(int s)
{
	return s == MP_SIG_REACHED || s >= MP_SIG_DIN1;
}

static int find_sig(const tok_t *t)
{
	for (int s = 0; s < MP_SIG_COUNT; s++)
		if (tok_is(t, SIG_NAME[s]))
			return s;
	return -1;
}

/* ---- the expression compiler ---- */

enum ty { TY_NUM = 0, TY_BOOL = 1 };

static void emit(parser_t *p, uint8_t op, uint8_t arg, uint16_t idx, double k, int push)
{
	mp_net_t *n = p->net;
	if (p->rc)
		return;
	if (n->n_nodes >= MP_MAX_NODES) {
		err_at(p, PRIMO_ENOSPC, p->t.line, p->t.col, "too many expression nodes in the file",
		       " (at most 1024)", "");
		return;
	}
	if (n->n_nodes - p->expr_first >= MP_MAX_EXPR_NODES) {
		err_at(p, PRIMO_ENOSPC, p->t.line, p->t.col, "condition too long (at most 96 operands and operators)",
		       "", "");
		return;
	}
	mp_node_t *nd = &n->node[n->n_nodes++];
	nd->op = op;
	nd->arg = arg;
	nd->idx = idx;
	nd->k = k;
	p->sdepth += push;
	if (p->sdepth > p->smax)
		p->smax = p->sdepth;
	if (p->smax > MP_STACK)
		err_at(p, PRIMO_ENOSPC, p->t.line, p->t.col, "condition nested too deeply", "", "");
}

static int expr_or(parser_t *p);

static bool want_type(parser_t *p, const tok_t *at, int got, int want)
{
	if (p->rc)
		return false;
	if (got == want)
		return true;
	err_at(p, PRIMO_EINVAL, at->line, at->col,
	       want == TY_BOOL ? "expected a condition (a comparison, reached, dinN, a debounce),"
			       : "expected a number (a signal, a constant, arithmetic),",
	       want == TY_BOOL ? " found a number" : " found a condition", "");
	return false;
}

static bool same_prog(const mp_net_t *n, uint16_t a, uint16_t b, uint16_t len)
{
	for (uint16_t i = 0; i < len; i++) {
		const mp_node_t *x = &n->node[a + i], *y = &n->node[b + i];
		if (x->op != y->op || x->arg != y->arg || x->idx != y->idx || !(x->k == y->k))
			return false;
	}
	return true;
}

/* lowpass(num, tau_s) | avg(num, n) | debounce(cond, s): the name is the current token */
static int filter(parser_t *p, mp_filter_kind_t kind)
{
	tok_t name = p->t;
	next(p);
	if (p->t.kind != TK_LP) {
		expected(p, "'(' after the filter's name");
		return TY_NUM;
	}
	next(p);
	tok_t arg_at = p->t;
	uint16_t a0 = p->net->n_nodes;
	int ty = expr_or(p);
	if (!want_type(p, &arg_at, ty, kind == MP_FILTER_DEBOUNCE ? TY_BOOL : TY_NUM))
		return TY_NUM;
	uint16_t alen = (uint16_t)(p->net->n_nodes - a0);
	if (p->t.kind != TK_COMMA) {
		expected(p, kind == MP_FILTER_LOWPASS ? "',' and the time constant (s)"
			    : kind == MP_FILTER_AVG ? "',' and the number of cycles"
						    : "',' and the time (s)");
		return TY_NUM;
	}
	next(p);
	tok_t par_at = p->t;
	double v = 0.0;
	if (!number(p, &v, kind == MP_FILTER_AVG ? "the number of cycles" : "a time in s"))
		return TY_NUM;
	bool ok = kind == MP_FILTER_LOWPASS ? (v > 0.0 && v <= 60.0)
		  : kind == MP_FILTER_AVG ? (v >= 1.0 && v <= MP_AVG_MAX_N && v == floor(v))
					  : (v >= 0.0 && v <= 3600.0);
	if (!ok) {
		err_at(p, PRIMO_ERANGE, par_at.line, par_at.col,
		       kind == MP_FILTER_LOWPASS ? "lowpass time constant out of range (expected 0 < tau <= 60 s)"
		       : kind == MP_FILTER_AVG ? "avg window out of range (expected a whole number of cycles, 1..1000)"
					       : "debounce time out of range (expected 0 <= s <= 3600)",
		       "", "");
		return TY_NUM;
	}
	if (p->t.kind != TK_RP) {
		expected(p, "')' closing the filter");
		return TY_NUM;
	}
	next(p);

	mp_net_t *n = p->net;
	uint8_t group = 0, comp = 0;
	if (alen == 1 && n->node[a0].op == MP_OP_SIG) {
		uint8_t s = n->node[a0].arg;
		if (s <= MP_SIG_FZ) {
			group = 1;
			comp = (uint8_t)(s - MP_SIG_FX);
		} else if (s >= MP_SIG_TX && s <= MP_SIG_TZ) {
			group = 2;
			comp = (uint8_t)(s - MP_SIG_TX);
		} else if (s >= MP_SIG_VX && s <= MP_SIG_VZ) {
			group = 3;
			comp = (uint8_t)(s - MP_SIG_VX);
		}
	}
	int found = -1;
	for (uint16_t i = 0; i < n->n_filters && found < 0; i++) {
		const mp_filter_t *f = &n->filter[i];
		if (f->kind != kind || !(f->param == v) || f->group != group || f->comp != comp)
			continue;
		if (group || (f->prog_len == alen && same_prog(n, f->prog, a0, alen)))
			found = i;
	}
	if (found < 0) {
		if (n->n_filters >= MP_MAX_FILTERS) {
			err_at(p, PRIMO_ENOSPC, name.line, name.col, "too many filters in the file (at most 32 distinct)", "", "");
			return TY_NUM;
		}
		mp_filter_t *f = &n->filter[n->n_filters];
		f->kind = kind;
		f->group = group;
		f->comp = comp;
		f->prog = a0;
		f->prog_len = alen;
		f->param = v;
		f->line = (uint16_t)(name.line > 65535u ? 65535u : name.line);
		f->col = (uint16_t)(name.col > 65535u ? 65535u : name.col);
		f->ring = 0;
		f->n = 0;
		if (kind == MP_FILTER_AVG) {
			uint32_t need = (uint32_t)v * (group ? 3u : 1u);
			if (n->n_ring + need > MP_AVG_POOL) {
				err_at(p, PRIMO_ENOSPC, name.line, name.col,
				       "avg windows too long in total (at most 2048 samples; a force, torque or velocity one takes 3 per cycle)",
				       "", "");
				return TY_NUM;
			}
			f->ring = n->n_ring;
			f->n = (uint16_t)v;
			n->n_ring = (uint16_t)(n->n_ring + need);
		}
		found = n->n_filters++;
	}
	emit(p, MP_OP_FILT, (uint8_t)kind, (uint16_t)found, 0.0, 0);
	return kind == MP_FILTER_DEBOUNCE ? TY_BOOL : TY_NUM;
}

static int primary(parser_t *p)
{
	tok_t at = p->t;
	if (p->t.kind == TK_NUM) {
		emit(p, MP_OP_CONST, 0, 0, p->t.num, 1);
		next(p);
		return TY_NUM;
	}
	if (p->t.kind == TK_LP) {
		next(p);
		int ty = expr_or(p);
		if (!p->rc && p->t.kind != TK_RP)
			expected(p, "')'");
		next(p);
		return ty;
	}
	if (p->t.kind != TK_ID) {
		expected(p, "a signal, a number, '(' or a function");
		return TY_NUM;
	}
	if (tok_is(&at, "true") || tok_is(&at, "false")) {
		emit(p, MP_OP_CONST, 0, 0, tok_is(&at, "true") ? 1.0 : 0.0, 1);
		next(p);
		return TY_BOOL;
	}
	if (tok_is(&at, "abs")) {
		next(p);
		if (p->t.kind != TK_LP) {
			expected(p, "'(' after abs");
			return TY_NUM;
		}
		next(p);
		tok_t arg = p->t;
		int ty = expr_or(p);
		if (!want_type(p, &arg, ty, TY_NUM))
			return TY_NUM;
		if (p->t.kind != TK_RP) {
			expected(p, "')' closing abs");
			return TY_NUM;
		}
		next(p);
		emit(p, MP_OP_ABS, 0, 0, 0.0, 0);
		return TY_NUM;
	}
	if (tok_is(&at, "lowpass"))
		return filter(p, MP_FILTER_LOWPASS);
	if (tok_is(&at, "avg"))
		return filter(p, MP_FILTER_AVG);
	if (tok_is(&at, "debounce"))
		return filter(p, MP_FILTER_DEBOUNCE);
	int s = find_sig(&at);
	if (s < 0) {
		err_tok(p, PRIMO_EINVAL, &at, "unknown signal ",
			" (expected a signal: Fx Fy Fz Tx Ty Tz F dist x y z rx ry rz vx vy vz q1..q6 t reached"
			" din1..din8, or abs lowpass avg debounce)");
		return TY_NUM;
	}
	emit(p, MP_OP_SIG, (uint8_t)s, 0, sig_scale(s), 1);
	next(p);
	return sig_is_bool(s) ? TY_BOOL : TY_NUM;
}

static bool enter(parser_t *p)
{
	if (++p->depth > MP_MAX_DEPTH) {
		err_at(p, PRIMO_ENOSPC, p->t.line, p->t.col, "condition nested too deeply (at most 64 levels of operators and parentheses)", "", "");
		return false;
	}
	return !p->rc;
}

static int unary(parser_t *p)
{
	if (!enter(p))
		return TY_NUM;
	int ty;
	if (p->t.kind == TK_MINUS || p->t.kind == TK_PLUS) {
		bool neg = p->t.kind == TK_MINUS;
		next(p);
		tok_t at = p->t;
		ty = unary(p);
		want_type(p, &at, ty, TY_NUM);
		if (neg)
			emit(p, MP_OP_NEG, 0, 0, 0.0, 0);
		ty = TY_NUM;
	} else {
		ty = primary(p);
	}
	p->depth--;
	return ty;
}

static int product(parser_t *p)
{
	tok_t at = p->t;
	int ty = unary(p);
	for (uint32_t guard = 0; guard < MP_MAX_EXPR_NODES && !p->rc; guard++) {
		if (p->t.kind != TK_STAR && p->t.kind != TK_SLASH)
			break;
		uint8_t op = p->t.kind == TK_STAR ? MP_OP_MUL : MP_OP_DIV;
		want_type(p, &at, ty, TY_NUM);
		next(p);
		at = p->t;
		want_type(p, &at, unary(p), TY_NUM);
		emit(p, op, 0, 0, 0.0, -1);
		ty = TY_NUM;
	}
	return ty;
}

static int sum(parser_t *p)
{
	tok_t at = p->t;
	int ty = product(p);
	for (uint32_t guard = 0; guard < MP_MAX_EXPR_NODES && !p->rc; guard++) {
		if (p->t.kind != TK_PLUS && p->t.kind != TK_MINUS)
			break;
		uint8_t op = p->t.kind == TK_PLUS ? MP_OP_ADD : MP_OP_SUB;
		want_type(p, &at, ty, TY_NUM);
		next(p);
		at = p->t;
		want_type(p, &at, product(p), TY_NUM);
		emit(p, op, 0, 0, 0.0, -1);
		ty = TY_NUM;
	}
	return ty;
}

static int compare(parser_t *p)
{
	tok_t at = p->t;
	int ty = sum(p);
	uint8_t op;
	switch (p->t.kind) {
	case TK_LT: op = MP_OP_LT; break;
	case TK_LE: op = MP_OP_LE; break;
	case TK_GT: op = MP_OP_GT; break;
	case TK_GE: op = MP_OP_GE; break;
	case TK_EQ: op = MP_OP_EQ; break;
	case TK_NE: op = MP_OP_NE; break;
	default: return ty;
	}
	if (!want_type(p, &at, ty, TY_NUM))
		return TY_BOOL;
	next(p);
	at = p->t;
	want_type(p, &at, sum(p), TY_NUM);
	emit(p, op, 0, 0, 0.0, -1);
	if (!p->rc && p->t.kind >= TK_LT && p->t.kind <= TK_NE)
		err_tok(p, PRIMO_EINVAL, &p->t, "comparisons do not chain: ", " (write 'a < b and b < c')");
	return TY_BOOL;
}

static int negation(parser_t *p)
{
	if (!enter(p))
		return TY_BOOL;
	int ty;
	if (tok_is(&p->t, "not")) {
		next(p);
		tok_t at = p->t;
		want_type(p, &at, negation(p), TY_BOOL);
		emit(p, MP_OP_NOT, 0, 0, 0.0, 0);
		ty = TY_BOOL;
	} else {
		ty = compare(p);
	}
	p->depth--;
	return ty;
}

static int conjunction(parser_t *p)
{
	tok_t at = p->t;
	int ty = negation(p);
	for (uint32_t guard = 0; guard < MP_MAX_EXPR_NODES && !p->rc; guard++) {
		if (!tok_is(&p->t, "and"))
			break;
		want_type(p, &at, ty, TY_BOOL);
		next(p);
		at = p->t;
		want_type(p, &at, negation(p), TY_BOOL);
		emit(p, MP_OP_AND, 0, 0, 0.0, -1);
		ty = TY_BOOL;
	}
	return ty;
}

static int expr_or(parser_t *p)
{
	if (!enter(p))
		return TY_BOOL;
	tok_t at = p->t;
	int ty = conjunction(p);
	for (uint32_t guard = 0; guard < MP_MAX_EXPR_NODES && !p->rc; guard++) {
		if (!tok_is(&p->t, "or"))
			break;
		want_type(p, &at, ty, TY_BOOL);
		next(p);
		at = p->t;
		want_type(p, &at, conjunction(p), TY_BOOL);
		emit(p, MP_OP_OR, 0, 0, 0.0, -1);
		ty = TY_BOOL;
	}
	p->depth--;
	return ty;
}

/* ---- statements ---- */

static const char *const DOF_TASK[MP_DOFS] = { "x", "y", "z", "rx", "ry", "rz" };
static const char *const DOF_JOINT[MP_DOFS] = { "q1", "q2", "q3", "q4", "q5", "q6" };

static int find_word(const tok_t *t, const char *const *w, int n)
{
	for (int i = 0; i < n; i++)
		if (tok_is(t, w[i]))
			return i;
	return -1;
}

static void name_into(char *dst, const tok_t *t)
{
	uint32_t i = 0;
	for (; i < t->len && i + 1 < MP_NAME_MAX; i++)
		dst[i] = t->s[i];
	dst[i] = '\0';
}

static bool reserved(const tok_t *t)
{
	static const char *const R[] = { "success", "error", "and", "or", "not", "true", "false",
					 "abs", "lowpass", "avg", "debounce", "mp", "start", "when" };
	for (size_t i = 0; i < sizeof R / sizeof R[0]; i++)
		if (tok_is(t, R[i]))
			return true;
	return find_sig(t) >= 0;
}

/* an MP or terminal name at the current token */
static bool mp_name(parser_t *p, ref_t *r)
{
	if (p->t.kind != TK_ID) {
		expected(p, "an MP name");
		return false;
	}
	if (p->t.len + 1u > MP_NAME_MAX) {
		err_tok(p, PRIMO_EINVAL, &p->t, "name too long: ", " (at most 23 characters)");
		return false;
	}
	r->s = p->t.s;
	r->len = p->t.len;
	r->line = p->t.line;
	r->col = p->t.col;
	next(p);
	return !p->rc;
}

/* mp NAME [task|joint] */
static void st_mp(parser_t *p)
{
	mp_net_t *n = p->net;
	uint32_t line = p->t.line;
	next(p);
	tok_t nm = p->t;
	ref_t r;
	if (!mp_name(p, &r))
		return;
	if (reserved(&nm)) {
		err_tok(p, PRIMO_EINVAL, &nm, "", " is a reserved word or a signal (expected an MP name)");
		return;
	}
	for (uint16_t i = 0; i < n->n_prims; i++) {
		if (str_eq(nm.s, nm.len, n->prim[i].name)) {
			err_tok(p, PRIMO_EINVAL, &nm, "duplicate MP name ", "");
			return;
		}
	}
	if (n->n_prims >= MP_MAX_PRIMS) {
		err_at(p, PRIMO_ENOSPC, nm.line, nm.col, "too many MPs (at most 32)", "", "");
		return;
	}
	mp_space_t space = MP_SPACE_TASK;
	if (tok_is(&p->t, "joint") || tok_is(&p->t, "task")) {
		space = tok_is(&p->t, "joint") ? MP_SPACE_JOINT : MP_SPACE_TASK;
		next(p);
	}
	if (p->t.kind != TK_NL && p->t.kind != TK_EOF) {
		expected(p, "'task', 'joint' or the end of the line");
		return;
	}
	int i = n->n_prims++;
	mp_prim_t *m = &n->prim[i];
	memset(m, 0, sizeof *m);
	name_into(m->name, &nm);
	m->space = space;
	m->tf.rf = m->tf.anc = MP_FRAME_BF;
	m->tf.ffc = MP_FRAME_NONE;
	m->trans = n->n_trans;
	m->line = (uint16_t)(line > 65535u ? 65535u : line);
	p->cur = i;
	p->name_col[i] = nm.col;
	p->dof_seen[i] = 0;
	p->frame_seen[i] = false;
	p->set_seen[i] = false;
}

static bool in_mp(parser_t *p, const char *what)
{
	if (p->cur >= 0)
		return true;
	err_tok(p, PRIMO_EINVAL, &p->t, "", what);
	return false;
}

static int frame_word(parser_t *p, bool ffc)
{
	static const char *const F[] = { "none", "HF", "WF", "BF", "EF" };
	if (p->t.kind == TK_ID) {
		int f = find_word(&p->t, F, 5);
		if (f > 0 && !(ffc && f == MP_FRAME_HF))
			return f;
		if (f == 0 && ffc)
			return f;
		err_tok(p, PRIMO_EINVAL, &p->t, "unknown frame ",
			ffc ? " (expected none, WF, BF or EF)" : " (expected HF, WF, BF or EF)");
		return -1;
	}
	expected(p, ffc ? "a frame: none, WF, BF or EF" : "a frame: HF, WF, BF or EF");
	return -1;
}

/* frame [rf=F] [anc=F] [ffc=F] [at X Y Z RX RY RZ] */
static void st_frame(parser_t *p)
{
	if (!in_mp(p, " must follow an 'mp NAME' line"))
		return;
	mp_prim_t *m = &p->net->prim[p->cur];
	tok_t kw = p->t;
	if (m->space == MP_SPACE_JOINT) {
		err_tok(p, PRIMO_EINVAL, &kw, "", " in a joint-space MP (a joint MP has no task frame)");
		return;
	}
	if (p->frame_seen[p->cur]) {
		err_tok(p, PRIMO_EINVAL, &kw, "duplicate ", " of this MP");
		return;
	}
	p->frame_seen[p->cur] = true;
	next(p);
	bool seen[4] = { false, false, false, false };
	bool anc_given = false;
	for (uint32_t guard = 0; guard < 8 && !p->rc; guard++) {
		if (p->t.kind == TK_NL || p->t.kind == TK_EOF)
			break;
		static const char *const K[] = { "rf", "anc", "ffc", "at" };
		int k = find_word(&p->t, K, 4);
		if (k < 0) {
			expected(p, "rf=, anc=, ffc=, 'at' or the end of the line");
			return;
		}
		if (seen[k]) {
			err_tok(p, PRIMO_EINVAL, &p->t, "duplicate ", " in this frame");
			return;
		}
		seen[k] = true;
		next(p);
		if (k == 3) {
			for (int d = 0; d < 6; d++) {
				double v = 0.0;
				if (!number(p, &v, d < 3 ? "6 numbers after 'at': x y z (mm) rx ry rz (deg)"
						    : "6 numbers after 'at': x y z (mm) rx ry rz (deg)"))
					return;
				m->tf.theta[d] = d < 3 ? v / 1000.0 : v * PI / 180.0;
			}
			continue;
		}
		if (p->t.kind != TK_ASSIGN) {
			expected(p, "'='");
			return;
		}
		next(p);
		int f = frame_word(p, k == 2);
		if (f < 0)
			return;
		next(p);
		if (k == 0)
			m->tf.rf = (mp_frame_t)f;
		else if (k == 1)
			m->tf.anc = (mp_frame_t)f;
		else
			m->tf.ffc = (mp_frame_t)f;
		anc_given = anc_given || k == 1;
	}
	if (!anc_given)
		m->tf.anc = m->tf.rf;
	end_of_statement(p);
}

/* a positive value of an option */
static bool positive(parser_t *p, double *out, double scale, const char *what)
{
	tok_t at = p->t;
	double v = 0.0;
	if (!number(p, &v, what))
		return false;
	if (!(v > 0.0)) {
		err_at(p, PRIMO_ERANGE, at.line, at.col, what, " must be > 0", "");
		return false;
	}
	*out = v * scale;
	return true;
}

/* one level: pose (V|hold) [v= a= j=] | velocity V | force V gain=G | distance V gain=G */
static bool level(parser_t *p, mp_setpoint_t *sp, int dof, mp_space_t space)
{
	static const char *const C[] = { "pose", "velocity", "force", "distance" };
	bool rot = space == MP_SPACE_JOINT || dof >= 3;
	double lin = rot ? PI / 180.0 : 1.0 / 1000.0; /* file unit -> SI */
	memset(sp, 0, sizeof *sp);
	int c = p->t.kind == TK_ID ? find_word(&p->t, C, 4) : -1;
	if (c < 0) {
		if (p->t.kind == TK_ID)
			err_tok(p, PRIMO_EINVAL, &p->t, "unknown controller ",
				" (expected pose, velocity, force or distance)");
		else
			expected(p, "a controller: pose, velocity, force or distance");
		return false;
	}
	tok_t kw = p->t;
	if (space == MP_SPACE_JOINT && c >= MP_CTRL_FORCE) {
		err_tok(p, PRIMO_EINVAL, &kw, "", " control needs a task frame (not in a joint-space MP)");
		return false;
	}
	if (c == MP_CTRL_DISTANCE && dof >= 3) {
		err_tok(p, PRIMO_EINVAL, &kw, "", " control is for x, y or z (a length)");
		return false;
	}
	sp->ctrl = (mp_ctrl_t)c;
	next(p);
	if (c == MP_CTRL_POSE && tok_is(&p->t, "hold")) {
		sp->hold = true;
		next(p);
	} else {
		double v = 0.0;
		const char *what = c == MP_CTRL_POSE ? "a target position or 'hold'"
				   : c == MP_CTRL_VELOCITY ? "a velocity"
				   : c == MP_CTRL_FORCE ? "a force (N) or torque (N m)"
							: "a distance (mm)";
		tok_t at = p->t;
		if (!number(p, &v, what))
			return false;
		if (c == MP_CTRL_DISTANCE && !(v > 0.0)) {
			err_at(p, PRIMO_ERANGE, at.line, at.col, "a distance must be > 0", "", "");
			return false;
		}
		sp->target = c == MP_CTRL_FORCE ? v : v * lin;
	}
	bool seen[4] = { false, false, false, false };
	for (uint32_t guard = 0; guard < 8 && !p->rc; guard++) {
		static const char *const O[] = { "v", "a", "j", "gain" };
		int o = p->t.kind == TK_ID ? find_word(&p->t, O, 4) : -1;
		if (o < 0)
			break;
		tok_t at = p->t;
		if (c == MP_CTRL_VELOCITY) {
			err_tok(p, PRIMO_EINVAL, &at, "option ", " is not one of velocity (it has none)");
			return false;
		}
		if (c == MP_CTRL_POSE ? o == 3 : o != 3) {
			err_tok(p, PRIMO_EINVAL, &at, "option ",
				c == MP_CTRL_POSE ? " is not one of pose (expected v=, a=, j=)"
						  : " is not one of this controller (expected gain=)");
			return false;
		}
		if (seen[o]) {
			err_tok(p, PRIMO_EINVAL, &at, "duplicate option ", "");
			return false;
		}
		seen[o] = true;
		next(p);
		if (p->t.kind != TK_ASSIGN) {
			expected(p, "'='");
			return false;
		}
		next(p);
		const char *what = o == 0 ? "the velocity limit v" : o == 1 ? "the acceleration limit a"
				   : o == 2 ? "the jerk limit j" : "the gain";
		double *dst = o == 0 ? &sp->v_max : o == 1 ? &sp->a_max : o == 2 ? &sp->j_max : &sp->gain;
		double scale = o == 3 ? (c == MP_CTRL_FORCE ? lin : 1.0) : lin;
		if (!positive(p, dst, scale, what))
			return false;
	}
	if ((c == MP_CTRL_FORCE || c == MP_CTRL_DISTANCE) && !seen[3]) {
		expected(p, "gain= (the admittance gain of this controller)");
		return false;
	}
	return !p->rc;
}

/* DOF LEVEL {else LEVEL} */
static void st_dof(parser_t *p, int dof, bool joint_name)
{
	mp_net_t *n = p->net;
	mp_prim_t *m = &n->prim[p->cur];
	tok_t kw = p->t;
	if (joint_name != (m->space == MP_SPACE_JOINT)) {
		err_tok(p, PRIMO_EINVAL, &kw, "",
			m->space == MP_SPACE_JOINT ? " is a task-space DOF; this MP is in joint space (expected q1..q6)"
						   : " is a joint; this MP is in task space (expected x y z rx ry rz)");
		return;
	}
	if (p->dof_seen[p->cur] & (1u << dof)) {
		err_tok(p, PRIMO_EINVAL, &kw, "duplicate DOF ", " in this MP");
		return;
	}
	p->dof_seen[p->cur] = (uint8_t)(p->dof_seen[p->cur] | (1u << dof));
	next(p);
	mp_dof_t *d = &m->dof[dof];
	d->first = n->n_sp;
	d->n = 0;
	for (uint32_t l = 0; l <= MP_MAX_LEVELS && !p->rc; l++) {
		if (l == MP_MAX_LEVELS) {
			err_tok(p, PRIMO_ENOSPC, &p->t, "too many levels at ", " (at most 4 per DOF)");
			return;
		}
		if (n->n_sp >= MP_MAX_SETPOINTS) {
			err_at(p, PRIMO_ENOSPC, p->t.line, p->t.col, "too many set-points in the file (at most 256 levels)",
			       "", "");
			return;
		}
		mp_setpoint_t *sp = &n->sp[n->n_sp];
		if (!level(p, sp, dof, m->space))
			return;
		n->n_sp++;
		d->n++;
		if (tok_is(&p->t, "else")) {
			if (sp->ctrl == MP_CTRL_POSE) {
				err_tok(p, PRIMO_EINVAL, &p->t, "",
					" after pose: pose is always available, a later level would never be used");
				return;
			}
			next(p);
			continue;
		}
		if (sp->ctrl != MP_CTRL_POSE)
			expected(p, "'else' and a lower level (the last level of a DOF is pose, the backup)");
		break;
	}
	end_of_statement(p);
}

/* set doN=0|1 ... */
static void st_set(parser_t *p)
{
	if (!in_mp(p, " must follow an 'mp NAME' line"))
		return;
	mp_prim_t *m = &p->net->prim[p->cur];
	next(p);
	uint32_t count = 0;
	for (uint32_t guard = 0; guard <= MP_MAX_OUTPUTS && !p->rc; guard++) {
		if (p->t.kind == TK_NL || p->t.kind == TK_EOF)
			break;
		static const char *const D[MP_MAX_OUTPUTS] = { "do1", "do2", "do3", "do4", "do5", "do6", "do7", "do8" };
		int o = p->t.kind == TK_ID ? find_word(&p->t, D, MP_MAX_OUTPUTS) : -1;
		if (o < 0) {
			if (p->t.kind == TK_ID)
				err_tok(p, PRIMO_EINVAL, &p->t, "unknown output ", " (expected do1..do8)");
			else
				expected(p, "an output do1..do8");
			return;
		}
		if (m->do_mask & (1u << o)) {
			err_tok(p, PRIMO_EINVAL, &p->t, "duplicate output ", "");
			return;
		}
		next(p);
		if (p->t.kind != TK_ASSIGN) {
			expected(p, "'='");
			return;
		}
		next(p);
		if (p->t.kind != TK_NUM || !(p->t.num == 0.0 || p->t.num == 1.0)) {
			expected(p, "0 or 1");
			return;
		}
		m->do_mask = (uint8_t)(m->do_mask | (1u << o));
		if (p->t.num == 1.0)
			m->do_value = (uint8_t)(m->do_value | (1u << o));
		next(p);
		count++;
	}
	if (!p->rc && count == 0)
		expected(p, "an output: do1=0|1 ...");
	end_of_statement(p);
}

/* when EXPR -> NAME */
static void st_when(parser_t *p)
{
	if (!in_mp(p, " must follow an 'mp NAME' line"))
		return;
	mp_net_t *n = p->net;
	mp_prim_t *m = &n->prim[p->cur];
	uint32_t line = p->t.line;
	next(p);
	if (n->n_trans >= MP_MAX_TRANS) {
		err_at(p, PRIMO_ENOSPC, line, 1, "too many transitions (at most 128)", "", "");
		return;
	}
	p->expr_first = n->n_nodes;
	p->sdepth = p->smax = 0;
	p->depth = 0;
	tok_t at = p->t;
	if (p->t.kind == TK_ARROW || p->t.kind == TK_NL || p->t.kind == TK_EOF) {
		expected(p, "a condition after 'when'");
		return;
	}
	int ty = expr_or(p);
	if (p->rc)
		return;
	if (p->t.kind != TK_ARROW) {
		expected(p, "an operator or '->' and the next MP");
		return;
	}
	if (!want_type(p, &at, ty, TY_BOOL))
		return;
	next(p);
	mp_transition_t *tr = &n->trans[n->n_trans];
	if (!mp_name(p, &p->next[n->n_trans]))
		return;
	tr->prog = p->expr_first;
	tr->prog_len = (uint16_t)(n->n_nodes - p->expr_first);
	tr->next = -1;
	tr->line = (uint16_t)(line > 65535u ? 65535u : line);
	n->n_trans++;
	m->n_trans++;
	end_of_statement(p);
}

static void statement(parser_t *p)
{
	tok_t *t = &p->t;
	if (t->kind == TK_NL)
		return;
	if (t->kind != TK_ID) {
		expected(p, "a statement: mp, start, frame, a DOF, set or when");
		return;
	}
	if (tok_is(t, "mp")) {
		st_mp(p);
	} else if (tok_is(t, "start")) {
		if (p->has_start) {
			err_tok(p, PRIMO_EINVAL, t, "duplicate ", " (the net has one start)");
			return;
		}
		next(p);
		p->has_start = mp_name(p, &p->start);
		end_of_statement(p);
	} else if (tok_is(t, "frame")) {
		st_frame(p);
	} else if (tok_is(t, "set")) {
		st_set(p);
	} else if (tok_is(t, "when")) {
		st_when(p);
	} else {
		int d = find_word(t, DOF_TASK, MP_DOFS);
		int j = find_word(t, DOF_JOINT, MP_DOFS);
		if ((d >= 0 || j >= 0) && in_mp(p, " must follow an 'mp NAME' line")) {
			st_dof(p, d >= 0 ? d : j, j >= 0);
			return;
		}
		if (d < 0 && j < 0)
			err_tok(p, PRIMO_EINVAL, t, "unknown statement ",
				" (expected mp, start, frame, x y z rx ry rz, q1..q6, set or when)");
	}
}

/* ---- the net's checks ---- */

int mp_find(const mp_net_t *net, const char *name)
{
	for (uint16_t i = 0; i < net->n_prims && i < MP_MAX_PRIMS; i++) {
		uint32_t k = 0;
		while (k < MP_NAME_MAX && name[k] && net->prim[i].name[k] == name[k])
			k++;
		if (k < MP_NAME_MAX && name[k] == '\0' && net->prim[i].name[k] == '\0')
			return i;
	}
	return -1;
}

static int resolve(parser_t *p, const ref_t *r)
{
	const mp_net_t *n = p->net;
	if (str_eq(r->s, r->len, "success"))
		return MP_NEXT_SUCCESS;
	if (str_eq(r->s, r->len, "error"))
		return MP_NEXT_ERROR;
	for (uint16_t i = 0; i < n->n_prims; i++)
		if (str_eq(r->s, r->len, n->prim[i].name))
			return i;
	tok_t t = { TK_ID, r->s, r->len, r->line, r->col, 0.0 };
	err_tok(p, PRIMO_EINVAL, &t, "unknown MP ", " (expected an MP of this file, success or error)");
	return -1;
}

static void check_net(parser_t *p)
{
	mp_net_t *n = p->net;
	if (n->n_prims == 0) {
		err_at(p, PRIMO_EINVAL, p->line, 1, "the file defines no MP (expected 'mp NAME')", "", "");
		return;
	}
	n->start = 0;
	if (p->has_start) {
		int s = resolve(p, &p->start);
		if (s < 0 && !p->rc) {
			tok_t t = { TK_ID, p->start.s, p->start.len, p->start.line, p->start.col, 0.0 };
			err_tok(p, PRIMO_EINVAL, &t, "start ", " is a terminal state (expected an MP)");
		}
		if (p->rc)
			return;
		n->start = (int16_t)s;
	}
	for (uint16_t i = 0; i < n->n_trans && !p->rc; i++) {
		int s = resolve(p, &p->next[i]);
		n->trans[i].next = (int16_t)s;
	}
	if (p->rc)
		return;
	/* reachable from the start: at most n_prims rounds of relaxation */
	bool reach[MP_MAX_PRIMS] = { false };
	bool ends[MP_MAX_PRIMS] = { false };
	reach[n->start] = true;
	for (uint16_t round = 0; round <= n->n_prims; round++) {
		bool changed = false;
		for (uint16_t i = 0; i < n->n_prims; i++) {
			const mp_prim_t *m = &n->prim[i];
			for (uint16_t k = 0; k < m->n_trans; k++) {
				int to = n->trans[m->trans + k].next;
				if (to < 0) {
					if (!ends[i])
						changed = true;
					ends[i] = true;
				} else {
					if (reach[i] && !reach[to])
						changed = reach[to] = true;
					if (ends[to] && !ends[i])
						changed = ends[i] = true;
				}
			}
		}
		if (!changed)
			break;
	}
	/* the most specific cause first: an MP without transitions, then one
	 * nothing leads to, then a cycle without an exit */
	for (int pass = 0; pass < 3 && !p->rc; pass++) {
		for (uint16_t i = 0; i < n->n_prims && !p->rc; i++) {
			const mp_prim_t *m = &n->prim[i];
			if (pass == 0 && m->n_trans == 0)
				err_at(p, PRIMO_EINVAL, m->line, p->name_col[i], "MP '", m->name,
				       "' has no transition (expected 'when CONDITION -> NEXT')");
			else if (pass == 1 && !reach[i])
				err_at(p, PRIMO_EINVAL, m->line, p->name_col[i], "MP '", m->name,
				       "' is unreachable: no transition leads to it from the start");
			else if (pass == 2 && !ends[i])
				err_at(p, PRIMO_EINVAL, m->line, p->name_col[i], "MP '", m->name,
				       "' has no path to success or error");
		}
	}
}

/* every DOF not written holds its position */
static void default_dofs(parser_t *p)
{
	mp_net_t *n = p->net;
	for (uint16_t i = 0; i < n->n_prims && !p->rc; i++) {
		for (int d = 0; d < MP_DOFS; d++) {
			if (p->dof_seen[i] & (1u << d))
				continue;
			if (n->n_sp >= MP_MAX_SETPOINTS) {
				err_at(p, PRIMO_ENOSPC, n->prim[i].line, 1,
				       "too many set-points in the file (at most 256 levels, each DOF not written takes one)",
				       "", "");
				return;
			}
			mp_setpoint_t *sp = &n->sp[n->n_sp];
			memset(sp, 0, sizeof *sp);
			sp->ctrl = MP_CTRL_POSE;
			sp->hold = true;
			n->prim[i].dof[d].first = n->n_sp++;
			n->prim[i].dof[d].n = 1;
		}
	}
}

int mp_parse(const char *text, size_t len, mp_net_t *net, mp_parse_err_t *err)
{
	static const parser_t zero;
	parser_t p = zero;
	memset(net, 0, sizeof *net);
	net->start = -1;
	if (err) {
		err->line = err->col = 0;
		err->msg[0] = '\0';
	}
	p.text = text ? text : "";
	p.len = text ? len : 0;
	p.line = 1;
	p.net = net;
	p.err = err;
	p.cur = -1;
	check_line(&p);
	next(&p);
	/* every statement consumes at least one token; tokens <= len + 1 */
	for (size_t guard = 0; guard <= p.len + 1u && !p.rc; guard++) {
		if (p.t.kind == TK_EOF)
			break;
		statement(&p);
		if (p.rc)
			break;
		if (p.t.kind == TK_NL)
			next(&p);
	}
	if (!p.rc)
		check_net(&p);
	if (!p.rc)
		default_dofs(&p);
	if (p.rc) {
		memset(net, 0, sizeof *net);
		net->start = -1;
		return p.rc;
	}
	return 0;
}
