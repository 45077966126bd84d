/*
 * Small text helpers of the firmware (no stdio, no stdlib): a bounded
 * string builder and a decimal number parser.
 */
#ifndef APP_TEXT_H
#define APP_TEXT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct text_buf {
	char *s;
	size_t cap; /* bytes of s, NUL included */
	size_t n;   /* characters written */
} text_buf_t;

void text_init(text_buf_t *b, char *s, size_t cap);
void text_str(text_buf_t *b, const char *s);
void text_strn(text_buf_t *b, const char *s, size_t n);
void text_u32(text_buf_t *b, uint32_t v);

enum text_num {
	TEXT_NUM_OK = 0,
	TEXT_NUM_SYNTAX, /* not a decimal number */
	TEXT_NUM_RANGE   /* a number, beyond what a double holds (1e999, 2e308) */
};

/* s[0..len) is exactly one decimal number: [+-]digits[.digits][(e|E)[+-]digits]
 * (or a leading/trailing '.'), at most 30 significant digits counted, the
 * exponent within +-400 (0 with any exponent is 0). Writes it to *out
 * (finite) only when TEXT_NUM_OK. */
enum text_num text_parse_number(const char *s, size_t len, double *out);

/* text_parse_number() == TEXT_NUM_OK */
bool text_parse_double(const char *s, size_t len, double *out);

#endif /* APP_TEXT_H */
