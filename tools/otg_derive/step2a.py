#!/usr/bin/env python3
"""Derivation of the OTG's closed-form step-2 family A (firmware/otg/otg_step2.c,
step2a_closed()): time-optimal pulse (vb, ab) -> (vp, 0), cruise at vp,
time-optimal pulse (vp, 0) -> (vt, at), of total duration tau. On a piece of
the vp axis the pulses keep their shape: triangular (peak u) or clamped at a
limit L; the position equation becomes a polynomial. Prints the coefficients
as C expressions (the `cc` helper writes powers as products).

Not part of the build; needs sympy (see arc3.py).
"""
import sympy as sp
j,ab,at,vb,vt,dp,tau = sp.symbols('j ab at vb vt dp tau', real=True)
u1,u2,vp,L1,L2,J1,J2 = sp.symbols('u1 u2 vp L1 L2 J1 J2', real=True)
def integ(state, t, J):
    p,v,a = state
    return (p + v*t + a*t**2/2 + J*t**3/6, v + a*t + J*t**2/2, a + J*t)
def pulse(state, as_, ae, ap, J, t2):
    s = integ(state, (ap-as_)/J, J); s = integ(s, t2, 0); s = integ(s, (ap-ae)/J, -J)
    return s, (ap-as_)/J + t2 + (ap-ae)/J
res = {}
import re
def cc(e):
    t = sp.ccode(e)
    for _ in range(3):
        t = re.sub(r'pow\(([A-Za-z0-9_]+), (\d)\)', lambda m: '(' + '*'.join([m.group(1)]*int(m.group(2))) + ')', t)
    return t

# TT in u1
vpe = vb + (u1**2 - ab**2/2)/J1
st, T1 = pulse((0, vb, ab), ab, 0, u1, J1, 0)
st2, T2 = pulse((st[0], vpe, 0), 0, at, u2, J2, 0)
P = sp.expand((st2[0] + vpe*(tau - T1 - T2) - dp)*6*J1**2*J2**2)
u2sq = sp.expand(J2*(vt - vpe) + at**2/2)
Pr = sp.Poly(P, u2); A=0; B=0
for (k,), c in Pr.terms():
    q, r = divmod(k, 2); term = c*u2sq**q
    if r == 0: A += term
    else: B += term
A = sp.Poly(sp.expand(A*J1**2), u1); B = sp.Poly(sp.expand(B*J1**2), u1)
# check polynomial (no denominators)
print('/* TT: A deg', A.degree(), 'B deg', B.degree(), '*/')
res['ttA'] = [sp.factor(A.coeff_monomial(u1**k)) for k in range(A.degree()+1)]
res['ttB'] = [sp.factor(B.coeff_monomial(u1**k)) for k in range(B.degree()+1)]
res['ttU2'] = [sp.factor(sp.Poly(u2sq, u1).coeff_monomial(u1**k)) for k in range(3)]
# CT in u2
vpe2 = vt - (u2**2 - at**2/2)/J2
t21 = (vpe2 - vb - (L1**2 - ab**2/2)/J1)/L1
st, T1 = pulse((0, vb, ab), ab, 0, L1, J1, t21)
st2, T2 = pulse((st[0], vpe2, 0), 0, at, u2, J2, 0)
P = sp.Poly(sp.expand((st2[0] + vpe2*(tau - T1 - T2) - dp)*24*L1*J1**2*J2**3), u2)
res['ct'] = [sp.factor(P.coeff_monomial(u2**k)) for k in range(P.degree()+1)]
# TC in u1
t22 = (vt - vpe - (L2**2 - at**2/2)/J2)/L2
st, T1 = pulse((0, vb, ab), ab, 0, u1, J1, 0)
st2, T2 = pulse((st[0], vpe, 0), 0, at, L2, J2, t22)
P = sp.Poly(sp.expand((st2[0] + vpe*(tau - T1 - T2) - dp)*24*L2*J2**2*J1**3), u1)
res['tc'] = [sp.factor(P.coeff_monomial(u1**k)) for k in range(P.degree()+1)]
# CC in vp
t21 = (vp - vb - (L1**2 - ab**2/2)/J1)/L1
t22 = (vt - vp - (L2**2 - at**2/2)/J2)/L2
st, T1 = pulse((0, vb, ab), ab, 0, L1, J1, t21)
st2, T2 = pulse((st[0], vp, 0), 0, at, L2, J2, t22)
P = sp.Poly(sp.expand((st2[0] + vp*(tau - T1 - T2) - dp)*24*L1*L2*J1**2*J2**2), vp)
res['cc'] = [sp.factor(P.coeff_monomial(vp**k)) for k in range(P.degree()+1)]
for name, cs in res.items():
    for c in cs:
        if name!='ttU2': assert sp.denom(sp.together(c)).free_symbols == set(), (name, c)
    rep, red = sp.cse([sp.expand(c) for c in cs], symbols=sp.numbered_symbols('w'))
    print('/* %s */ {' % name)
    for s_, e in rep:
        print('\tconst double %s = %s;' % (s_, cc(e)))
    for k, e in enumerate(red):
        print('\t%s[%d] = %s;' % (name, k, cc(e)))
    print('}')

# --- both triangular, as solved by Newton in s2a_tt_root(): f and f' ----
u1s, u2s = sp.symbols('u1s u2s', real=True)
s1_, T1_ = pulse((0, vb, ab), ab, 0, u1s, J1, 0)
s2_, T2_ = pulse((0, vp, 0), 0, at, u2s, J2, 0)
D1_ = sp.expand(s1_[0]); E2_ = sp.expand(s2_[0] - vp*T2_)   # E2: pulse 2 relative to vp
assert sp.diff(E2_, vp) == 0
f_ = D1_ + E2_ + vp*(tau - T1_) - dp
df_ = sp.diff(f_, vp) + sp.diff(f_, u1s)*J1/(2*u1s) - sp.diff(f_, u2s)*J2/(2*u2s)
df_ = sp.simplify(df_.subs(vb, vp - (u1s**2 - ab**2/2)/J1))
print('/* TT: D1 =', cc(sp.factor(D1_)), '*/')
print('/* TT: E2 =', cc(sp.factor(E2_)), '*/')
print("/* TT: f' =", cc(df_), '*/')
