#include "text.h"

#include <math.h>

void text_init(text_buf_t *b, char *s, size_t cap)
{
	b->s = s;
	b->cap = cap;
	b->n = 0;
	if (cap)
		s[0] = '\0';
}

void text_strn(text_buf_t *b, const char *s, size_t n)
{
	for (size_t i = 0; i < n && s[i]; i++) {
		if (b->n + 1 >= b->cap)
			break;
		b->s[b->n++] = s[i];
	}
	if (b->cap)
		b->s[b->n] = '\0';
}

void text_str(text_buf_t *b, const char *s)
{
	text_strn(b, s, (size_t)-1);
}

void text_u32(text_buf_t *b, uint32_t v)
{
	char d[11];
	int n = 0;
	do {
		d[n++] = (char)('0' + (v % 10u));
		v /= 10u;
	} while (v && n < 10);
	char r[11];
	for (int i = 0; i < n; i++)
		r[i] = d[n - 1 - i];
	r[n] = '\0';
	text_str(b, r);
}

enum text_num text_parse_number(const char *s, size_t len, double *out)
{
	bool range = false;
	size_t i = 0;
	bool neg = false;
	if (i < len && (s[i] == '+' || s[i] == '-'))
		neg = s[i++] == '-';
	double mant = 0.0;
	int digits = 0, sig = 0, exp10 = 0;
	while (i < len && s[i] >= '0' && s[i] <= '9') {
		if (sig < 30) {
			mant = mant * 10.0 + (double)(s[i] - '0');
			if (mant > 0)
				sig++;
		} else {
			exp10++;
		}
		digits++;
		i++;
	}
	if (i < len && s[i] == '.') {
		i++;
		while (i < len && s[i] >= '0' && s[i] <= '9') {
			if (sig < 30) {
				mant = mant * 10.0 + (double)(s[i] - '0');
				exp10--;
				if (mant > 0)
					sig++;
			}
			digits++;
			i++;
		}
	}
	if (digits == 0)
		return TEXT_NUM_SYNTAX;
	if (i < len && (s[i] == 'e' || s[i] == 'E')) {
		i++;
		bool eneg = false;
		if (i < len && (s[i] == '+' || s[i] == '-'))
			eneg = s[i++] == '-';
		int e = 0, ed = 0;
		while (i < len && s[i] >= '0' && s[i] <= '9') {
			if (e < 10000)
				e = e * 10 + (s[i] - '0');
			ed++;
			i++;
		}
		if (ed == 0)
			return TEXT_NUM_SYNTAX;
		if (e > 400)
			range = true;
		else
			exp10 += eneg ? -e : e;
	}
	if (i != len)
		return TEXT_NUM_SYNTAX;
	if (range && mant != 0.0)
		return TEXT_NUM_RANGE;
	double v = mant;
	if (exp10 != 0 && mant != 0.0)
		v = mant * pow(10.0, (double)exp10);
	if (!isfinite(v))
		return TEXT_NUM_RANGE;
	*out = neg ? -v : v;
	return TEXT_NUM_OK;
}

bool text_parse_double(const char *s, size_t len, double *out)
{
	return text_parse_number(s, len, out) == TEXT_NUM_OK;
}
