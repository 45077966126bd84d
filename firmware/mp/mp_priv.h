/* firmware/mp — private: the postfix instructions of a compiled condition. */
#ifndef MP_PRIV_H
#define MP_PRIV_H

#include "mp/mp.h"

enum mp_op {
	MP_OP_CONST = 0, /* push k */
	MP_OP_SIG,       /* push signal arg times k (its file unit) */
	MP_OP_FILT,      /* pop the filter's input, push filter idx's output */
	MP_OP_NEG, MP_OP_ABS, MP_OP_NOT,
	MP_OP_ADD, MP_OP_SUB, MP_OP_MUL, MP_OP_DIV,
	MP_OP_LT, MP_OP_LE, MP_OP_GT, MP_OP_GE, MP_OP_EQ, MP_OP_NE,
	MP_OP_AND, MP_OP_OR
};

/* Runs node[0..n) on the current filter outputs of st. Values are doubles;
 * booleans are 1, 0 and NaN (unknown). Returns the value on top. */
double mp_run(const mp_net_t *net, const mp_state_t *st, const mp_signals_t *sig,
	      uint16_t prog, uint16_t n, uint64_t *unavail);

/* signal s of sig in the expression's units (NaN if unavailable) */
double mp_sig_value(const mp_state_t *st, const mp_signals_t *sig, uint8_t s, double k);

#endif /* MP_PRIV_H */
