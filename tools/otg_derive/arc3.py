#!/usr/bin/env python3
"""Derivation of the OTG's closed-form 3-arc families (firmware/otg/otg_step1.c,
arc3_closed()): prints the polynomial coefficients as C expressions.

Not part of the build; a development aid. Needs sympy (not a project
dependency): python3 -m venv /tmp/sym && /tmp/sym/bin/pip install sympy &&
/tmp/sym/bin/python tools/otg_derive/arc3.py

Frame: arcs a0 -> a1 (jerk +j), [plateau tp1 at a1 = amax], a1 -> a2
(jerk -j), [plateau tp2 at a2 = amin], a2 -> at (jerk +j), from velocity v0
to vt over the displacement dp. The velocity equation eliminates one
unknown; the position equation leaves a polynomial in the other.
"""
import sympy as sp
j,a0,at,v0,vt,dp,amax,amin = sp.symbols('j a0 at v0 vt dp amax amin', real=True)
a1,a2,tp1,tp2,x = sp.symbols('a1 a2 tp1 tp2 x', real=True)
def integ(state, t, J):
    p,v,a = state
    return (p + v*t + a*t**2/2 + J*t**3/6, v + a*t + J*t**2/2, a + J*t)
def profile(A1, A2, TP1, TP2):
    s = (0, v0, a0)
    s = integ(s, (A1-a0)/j, j); s = integ(s, TP1, 0)
    s = integ(s, (A1-A2)/j, -j); s = integ(s, TP2, 0)
    s = integ(s, (at-A2)/j, j)
    return [sp.expand(e) for e in s]
dv = vt - v0
X0 = j*dv + (a0**2-at**2)/2
out = {}
# N
P = sp.expand((profile(a1,a2,0,0)[0] - dp)*6*j**2)
Pr = sp.Poly(P, a1); A = 0; B = 0
for (k,), c in Pr.terms():
    q, r = divmod(k, 2); term = c*(X0 + a2**2)**q
    if r == 0: A += term
    else: B += term
A = sp.Poly(sp.expand(A), a2); B = sp.Poly(sp.expand(B), a2)
Q = sp.Poly(sp.expand(A.as_expr()**2 - (X0 + a2**2)*B.as_expr()**2), a2)
out['nA'] = [A.coeff_monomial(a2**k) for k in range(4)]
out['nB'] = [B.coeff_monomial(a2**k) for k in range(3)]
out['nQ'] = [Q.coeff_monomial(a2**k) for k in range(5)]
# P1 (a1 = amax): unknown a2
tp1e = sp.solve(sp.Eq(profile(amax,a2,tp1,0)[1], vt), tp1)[0]
p1 = sp.Poly(sp.expand((profile(amax,a2,tp1e,0)[0] - dp)*24*j**2*amax), a2)
out['p1'] = [p1.coeff_monomial(a2**k) for k in range(5)]
# P2 (a2 = amin): unknown a1
tp2e = sp.solve(sp.Eq(profile(a1,amin,0,tp2)[1], vt), tp2)[0]
p2 = sp.Poly(sp.expand((profile(a1,amin,0,tp2e)[0] - dp)*24*j**2*amin), a1)
out['p2'] = [p2.coeff_monomial(a1**k) for k in range(5)]
# P12: unknown tp2
tp1e2 = sp.solve(sp.Eq(profile(amax,amin,tp1,tp2)[1], vt), tp1)[0]
p12 = sp.Poly(sp.expand((profile(amax,amin,tp1e2,tp2)[0] - dp)*24*j**2*amax), tp2)
out['p12'] = [p12.coeff_monomial(tp2**k) for k in range(3)]
print('/* tp1 (P1) =', sp.simplify(tp1e), '*/')
print('/* tp2 (P2) =', sp.simplify(tp2e), '*/')
print('/* tp1 (P12) =', sp.simplify(tp1e2), '*/')
for name, cs in out.items():
    exprs = [sp.factor_terms(sp.expand(c)) for c in cs]
    rep, red = sp.cse(exprs, symbols=sp.numbered_symbols('w'))
    print('/* %s */' % name)
    for s_, e in rep:
        print('const double %s = %s;' % (s_, sp.ccode(e)))
    for k, e in enumerate(red):
        print('%s[%d] = %s;' % (name, k, sp.ccode(e)))
