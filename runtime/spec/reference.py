#!/usr/bin/env python3
"""gairl's activation arithmetic, written from runtime/FORMAT.md section 12 alone.

Python standard library only. Every f32 operation is done in f64 and rounded to f32: for
one + - * / of two f32 values that gives the correctly rounded f32 result (f64 has more
than 2 * 24 + 2 bits), so this is binary32 arithmetic, bit for bit.

Usage: lines on stdin, `FUNC HEX [HEX ...]` (f32 bit patterns); one line out per line in,
the result's bit patterns in hex. FUNC is tanh, expf, log1pf, sigmoid, softplus, relu,
softmax or a reward form (form-d, form-d-minus-one, form-log-d, form-neg-log-one-minus-d).
`tests/tests/spec_reference.rs` pipes a sweep
through it and compares with gairl-core.
"""
import math
import struct
import sys

F32_OVERFLOW = 2.0**128 - 2.0**103  # at or above: rounds to infinity


def f32(x):
    """Rounds a Python float to the nearest binary32 value (ties to even)."""
    if math.isnan(x) or math.isinf(x):
        return x
    if abs(x) >= F32_OVERFLOW:
        return math.copysign(math.inf, x)
    return struct.unpack("<f", struct.pack("<f", x))[0]


def bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


def from_bits(b):
    return struct.unpack("<f", struct.pack("<I", b & 0xFFFFFFFF))[0]


def add(a, b):
    return f32(a + b)


def sub(a, b):
    return f32(a - b)


def mul(a, b):
    return f32(a * b)


def div(a, b):
    if b == 0.0:
        if a == 0.0 or math.isnan(a):
            return math.nan
        neg = (math.copysign(1.0, a) < 0) != (math.copysign(1.0, b) < 0)
        return -math.inf if neg else math.inf
    return f32(a / b)


# ---------------------------------------------------------------- tanh (section 12)
LOG2E = from_bits(0x3FB8AA3B)
LN2_HI = from_bits(0x3F317200)
LN2_LO = from_bits(0x35BFBE8E)
ROUND = from_bits(0x4B400000)
SAT = from_bits(0x4111999A)
C3, C4, C5, C6 = (from_bits(b) for b in (0x3E2AAAAB, 0x3D2AAAAB, 0x3C088889, 0x3AB60B61))
C7 = 5040.0


def tanh(x):
    ax = from_bits(bits(x) & 0x7FFFFFFF)
    y = mul(2.0, ax if ax < SAT else SAT)
    shifted = add(mul(y, LOG2E), ROUND)
    kf = sub(shifted, ROUND)
    r = sub(sub(y, mul(kf, LN2_HI)), mul(kf, LN2_LO))
    poly = add(0.5, mul(r, add(C3, mul(r, add(C4, mul(r, add(C5, mul(r, add(C6, div(r, C7))))))))))
    p = add(r, mul(mul(r, r), poly))
    k = (bits(shifted) - bits(ROUND)) & 0xFFFFFFFF
    scale = from_bits(((k + 127) << 23) & 0xFFFFFFFF)
    e = add(sub(scale, 1.0), mul(scale, p))
    t = div(e, add(e, 2.0))
    t = t if ax < SAT else 1.0
    if math.isnan(x):
        return x
    return from_bits(bits(t) | (bits(x) & 0x80000000))


# ---------------------------------------------------------------- expf (libm 0.2.16)
EXP_LN2_HI = from_bits(0x3F317200)
EXP_LN2_LO = from_bits(0x35BFBE8E)
INV_LN2 = from_bits(0x3FB8AA3B)
P1 = from_bits(0x3E2AAA8F)
P2 = from_bits(0xBB355215)


def scalbnf(x, n):
    """libm's generic scalbn for f32: prescale out-of-range exponents, then one product."""
    if n > 127:
        x = mul(x, 2.0**127)
        n -= 127
        if n > 127:
            x = mul(x, 2.0**127)
            n -= 127
            n = min(n, 127)
    elif n < -126:
        m = 2.0**-102  # 2^-126 * 2^24
        x = mul(x, m)
        n += 102
        if n < -126:
            x = mul(x, m)
            n += 102
            n = max(n, -126)
    return mul(x, from_bits((127 + n) << 23))


def expf(x):
    hx = bits(x)
    sign = hx >> 31
    hx &= 0x7FFFFFFF
    if hx >= 0x42AEAC50:
        if hx > 0x7F800000:
            return x
        if hx >= 0x42B17218 and not sign:
            return mul(x, 2.0**127)
        if sign and hx >= 0x42CFF1B5:
            return 0.0
    if hx > 0x3EB17218:
        if hx > 0x3F851592:
            k = int(add(mul(INV_LN2, x), -0.5 if sign else 0.5))  # truncates toward zero
        else:
            k = 1 - sign - sign
        kf = float(k)
        hi = sub(x, mul(kf, EXP_LN2_HI))
        lo = mul(kf, EXP_LN2_LO)
        x = sub(hi, lo)
    elif hx > 0x39000000:
        k, hi, lo = 0, x, 0.0
    else:
        return add(1.0, x)
    xx = mul(x, x)
    c = sub(x, mul(xx, add(P1, mul(xx, P2))))
    y = add(1.0, add(sub(div(mul(x, c), sub(2.0, c)), lo), hi))
    return y if k == 0 else scalbnf(y, k)


# ---------------------------------------------------------------- log1pf (libm 0.2.16)
L_LN2_HI = from_bits(0x3F317180)
L_LN2_LO = from_bits(0x3717F7D1)
LG1, LG2, LG3, LG4 = (from_bits(b) for b in (0x3F2AAAAA, 0x3ECCCE13, 0x3E91E9EE, 0x3E789E26))


def log1pf(x):
    ix = bits(x)
    k, c, f = 1, 0.0, 0.0
    if ix < 0x3ED413D0 or ix >> 31:
        if ix >= 0xBF800000:  # x <= -1
            return -math.inf if x == -1.0 else math.nan
        if ((ix << 1) & 0xFFFFFFFF) < ((0x33800000 << 1) & 0xFFFFFFFF):  # |x| < 2^-24
            return x
        if ix <= 0xBE95F619:
            k, c, f = 0, 0.0, x
    elif ix >= 0x7F800000:
        return x
    if k > 0:
        u = add(1.0, x)
        iu = bits(u) + (0x3F800000 - 0x3F3504F3)
        k = (iu >> 23) - 0x7F
        if k < 25:
            c = sub(1.0, sub(u, x)) if k >= 2 else sub(x, sub(u, 1.0))
            c = div(c, u)
        else:
            c = 0.0
        f = sub(from_bits((iu & 0x007FFFFF) + 0x3F3504F3), 1.0)
    s = div(f, add(2.0, f))
    z = mul(s, s)
    w = mul(z, z)
    t1 = mul(w, add(LG2, mul(w, LG4)))
    t2 = mul(z, add(LG1, mul(w, LG3)))
    r = add(t2, t1)
    hfsq = mul(mul(0.5, f), f)
    dk = float(k)
    v = add(mul(s, add(hfsq, r)), add(mul(dk, L_LN2_LO), c))
    return add(add(sub(v, hfsq), f), mul(dk, L_LN2_HI))


# ---------------------------------------------------------------- the rest of section 12
def sigmoid(x):
    if x >= 0.0:
        return div(1.0, add(1.0, expf(-x)))
    e = expf(x)
    return div(e, add(1.0, e))


def softplus(x):
    pos = x if x > 0.0 else 0.0
    return add(pos, log1pf(expf(-from_bits(bits(x) & 0x7FFFFFFF))))


# The reward forms of a logit (FORMAT.md section 6 and 12).
FORMS = {
    "form-d": sigmoid,
    "form-d-minus-one": lambda z: -sigmoid(-z),
    "form-log-d": lambda z: -softplus(-z),
    "form-neg-log-one-minus-d": softplus,
}


def relu(x):
    return 0.0 if x <= 0.0 else x


def softmax(z):
    m = z[0]
    for v in z[1:]:
        if v > m:
            m = v
    e = [expf(sub(v, m)) for v in z]
    s = 0.0
    for v in e:
        s = add(s, v)
    return [div(v, s) for v in e]


FUNCS = {
    "tanh": tanh,
    "expf": expf,
    "log1pf": log1pf,
    "sigmoid": sigmoid,
    "softplus": softplus,
    "relu": relu,
    **FORMS,
}


def main():
    out = []
    for line in sys.stdin:
        name, *args = line.split()
        xs = [from_bits(int(a, 16)) for a in args]
        ys = softmax(xs) if name == "softmax" else [FUNCS[name](xs[0])]
        out.append(" ".join("%08x" % bits(y) for y in ys))
    sys.stdout.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
