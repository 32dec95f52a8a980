#!/usr/bin/env python3
"""gairl's arithmetic, written from runtime/FORMAT.md (section 12, and the section "int8"
for version-2 files) alone.

Python standard library only. Every f32 operation is done in f64 and rounded to f32: for
one + - * / of two f32 values that gives the correctly rounded f32 result (f64 has more
than 2 * 24 + 2 bits), so this is binary32 arithmetic, bit for bit.

Usage: lines on stdin, `FUNC HEX [HEX ...]` (f32 bit patterns); one line out per line in,
the result's bit patterns in hex. FUNC is tanh, expf, log1pf, sigmoid, softplus, relu,
softmax or a reward form (form-d, form-d-minus-one, form-log-d, form-neg-log-one-minus-d).
`tests/tests/spec_reference.rs` pipes a sweep
through it and compares with gairl-core.

`reference.py replay MODEL GOLDEN RECORDS` reads a model file (FORMAT.md sections 1-7, the
sections of versions 3, 4 and 5, or an int8 one: the section "int8") and a golden file
(fixtures/README.md, version 1, 2 or 3) and evaluates the policy and the reward model on
the first RECORDS recorded observations of every episode: probabilities, greedy and
sampled actions, reward, top option and gate (version 1), or a Gaussian policy's mean,
deterministic and sampled actions from the recorded draws and, with a reward model, the
same reward, top option and gate (version 2), or an options policy's head picked by the
reward's gate, that head's probabilities, greedy and sampled actions, and the reward, top
option and gate (version 3), each compared bit for bit. It prints `N values compared, M
mismatches` and exits 1 on a mismatch or a refused file. The environments' dynamics are not part of it: the policies and rewards
are evaluated on the recorded observations.
"""
import math
import struct
import sys
import zlib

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


# ---------------------------------------------------------------- model files (sections 1-7)
class Reader:
    """postcard as section 4 uses it: u8, LEB128 varints, options, byte strings."""

    def __init__(self, data):
        self.data, self.at = data, 0

    def u8(self):
        if self.at >= len(self.data):
            raise ValueError("payload ends early")
        self.at += 1
        return self.data[self.at - 1]

    def varint(self, max_bytes):
        v = 0
        for i in range(max_bytes):
            b = self.u8()
            v |= (b & 0x7F) << (7 * i)
            if b < 0x80:
                if b == 0 and i > 0:
                    raise ValueError("non-canonical varint")
                return v
        raise ValueError("varint too long")

    def bytes(self):
        n = self.varint(5)
        if self.at + n > len(self.data):
            raise ValueError("payload ends early")
        self.at += n
        return self.data[self.at - n:self.at]

    def option(self):
        tag = self.u8()
        if tag > 1:
            raise ValueError("bad option byte")
        return tag == 1


SCHEMA_HASH = 0xB4EB08EA337796A0
# Versions 3 (the environment descriptor), 4 (continuous actions) and 5 (policy options):
# FORMAT.md's last sections.
SCHEMA_HASHES = {1: SCHEMA_HASH, 3: 0x4B74FA24637D7844, 4: 0x7751EAD63F667B87, 5: 0xCC9A0376A0C49064}


def f32s(raw):
    return list(struct.unpack("<%df" % (len(raw) // 4), raw))


def parse_head(r, version, p):
    """Versions 4 and 5: the head enum (categorical 0, gaussian 1, options 2: version 5 only)."""
    variant = r.varint(5) if version >= 4 else 0
    if variant > (2 if version == 5 else 1):
        raise ValueError("bad policy head")
    if variant == 1:
        a = r.varint(5)
        p["gaussian"] = {"action_dim": a, "low": f32s(r.bytes()), "high": f32s(r.bytes())}
    elif variant == 2:
        layout, heads = r.u8(), r.varint(5)
        if layout > 1 or heads < 2:
            raise ValueError("bad options head")
        p["options"] = {"shared": layout == 1, "heads": heads}


def parse_model(data):
    """An f32 model: version 1 (sections 1-7), 3 (the descriptor), 4 (the policy head) or 5
    (the options head)."""
    magic, version, reserved, schema, length, crc = struct.unpack("<8sHHQII", data[:28])
    if magic != b"GAIRLMDL" or reserved != 0 or SCHEMA_HASHES.get(version) != schema:
        raise ValueError("not a version-1, 3, 4 or 5 gairl model")
    payload = data[28:]
    if len(payload) != length or zlib.crc32(payload) != crc:
        raise ValueError("bad length or CRC-32")
    r = Reader(payload)
    m = {"version": version}
    if version == 1:
        m["env"] = r.u8()
    else:
        variant = r.varint(5)  # registered(tag) = 0, user(name) = 1
        if variant > 1:
            raise ValueError("bad environment descriptor")
        m["env"] = r.u8() if variant == 0 else r.bytes().decode()
    m.update(obs_dim=r.varint(5), n_actions=r.varint(5))
    r.bytes(), r.bytes(), r.varint(10), r.varint(10)  # metadata
    m["policy"] = None
    if r.option():
        h = (r.varint(5), r.varint(5))
        p = {"hidden": h, "act": r.u8(), "gaussian": None, "options": None}
        parse_head(r, version, p)
        p["w"] = f32s(r.bytes())
        m["policy"] = p
    m["reward"] = None
    if r.option():
        rw = {"window": r.varint(5), "filters": (r.varint(5), r.varint(5))}
        rw.update(conv_act=r.u8(), hidden=r.varint(5), options=r.varint(5))
        rw.update(combine=r.u8(), form=r.u8(), w=f32s(r.bytes()))
        m["reward"] = rw
    if r.at != len(payload):
        raise ValueError("trailing payload bytes")
    return m


ACTS = {0: lambda x: x, 1: tanh, 2: relu, 3: sigmoid}
FORM_BY_TAG = [FORMS[k] for k in ("form-d", "form-d-minus-one", "form-log-d", "form-neg-log-one-minus-d")]


def dense(w, at, x, out):
    """Section 7: y[j] = b[j] + x[0] W[0][j] + ..., W input-major, then the biases."""
    n_in = len(x)
    b = at + n_in * out
    y = w[b:b + out]
    for i, xi in enumerate(x):
        row = w[at + i * out:at + (i + 1) * out]
        y = [add(a, mul(xi, wij)) for a, wij in zip(y, row)]
    return y, b + out


def conv1d(w, at, x, length, cin, cout):
    """Section 7: K[k][c][o], taps k = 0, 1, 2 outer and c inner, padding skipped."""
    b = at + 3 * cin * cout
    y = []
    for t in range(length):
        acc = w[b:b + cout]
        for k in range(3):
            src = t + k - 1
            if 0 <= src < length:
                for c in range(cin):
                    xv = x[src * cin + c]
                    row = w[at + (k * cin + c) * cout:at + (k * cin + c + 1) * cout]
                    acc = [add(a, mul(xv, kv)) for a, kv in zip(acc, row)]
        y.extend(acc)
    return y, b + cout


def disc(w, at, window, rw, d, outputs):
    n, (f0, f1) = rw["window"], rw["filters"]
    act = ACTS[rw["conv_act"]]
    h, at = conv1d(w, at, window, n, d, f0)
    h = [act(v) for v in h]
    h, at = conv1d(w, at, h, n, f0, f1)
    h = [act(v) for v in h]
    h, at = dense(w, at, h, rw["hidden"])
    h = [relu(v) for v in h]
    z, at = dense(w, at, h, outputs)
    return z, at


def policy_mlp(p, obs, outputs):
    """The policy's three dense layers (hidden activation after the first two, none after
    the last): the `outputs` values and the offset after the last layer's parameters."""
    act = ACTS[p["act"]]
    h, at = dense(p["w"], 0, obs, p["hidden"][0])
    h = [act(v) for v in h]
    h, at = dense(p["w"], at, h, p["hidden"][1])
    h = [act(v) for v in h]
    return dense(p["w"], at, h, outputs)


def policy_probs(m, obs):
    z, _ = policy_mlp(m["policy"], obs, m["n_actions"])
    return softmax(z)


def gaussian_mean(m, obs):
    """Version 4: the mean network (no output activation), then the state-independent
    log_std after its parameters."""
    p = m["policy"]
    mu, at = policy_mlp(p, obs, p["gaussian"]["action_dim"])
    return mu, p["w"][at:at + len(mu)]


def head_policy(m, k):
    """Version 5: head k of an options policy as a version-1 policy, its parameters read at
    FORMAT.md's indices (separate: whole networks one after another; shared: the trunk,
    then each head's last layer)."""
    p, d, na = m["policy"], m["obs_dim"], m["n_actions"]
    (h0, h1), heads, w = p["hidden"], p["options"]["heads"], p["w"]
    p1, p3 = (d * h0 + h0) + (h0 * h1 + h1), h1 * na + na
    if p["options"]["shared"]:
        if len(w) != p1 + heads * p3:
            raise ValueError("options weight length")
        own = w[:p1] + w[p1 + k * p3:p1 + (k + 1) * p3]
    else:
        if len(w) != heads * (p1 + p3):
            raise ValueError("options weight length")
        own = w[k * (p1 + p3):(k + 1) * (p1 + p3)]
    return {"hidden": p["hidden"], "act": p["act"], "w": own}


def options_outputs(m, window, obs, u):
    """Version 5: the head k* = argmax of the gate on the window (first on ties), then its
    probabilities at obs alone, greedy and sampled actions, and k*."""
    k = greedy(gate(m, window))
    z, _ = policy_mlp(head_policy(m, k), obs, m["n_actions"])
    probs = softmax(z)
    return [bits(p) for p in probs] + [greedy(probs), sample(probs, u), k]


def clip(x, lo, hi):
    """numpy.clip's rule: lo if x < lo, else hi if x > hi, else x."""
    return lo if x < lo else (hi if x > hi else x)


def gaussian_outputs(m, obs, z):
    """The mean, the deterministic action clip(mu) and the sampled clip(mu + expf(log_std) z)."""
    g = m["policy"]["gaussian"]
    mu, log_std = gaussian_mean(m, obs)
    bounds = list(zip(g["low"], g["high"]))
    act = [clip(v, lo, hi) for v, (lo, hi) in zip(mu, bounds)]
    sampled = [clip(add(v, mul(expf(s), zi)), lo, hi)
               for v, s, zi, (lo, hi) in zip(mu, log_std, z, bounds)]
    return [bits(v) for v in mu + act + sampled]


def greedy(probs):
    best, bv = 0, -math.inf
    for i, v in enumerate(probs):
        if v > bv:
            best, bv = i, v
    return best


def sample(probs, u):
    c, last = 0.0, 0
    for i, v in enumerate(probs):
        c = add(c, v)
        if v > 0.0:
            last = i
        if u < c:
            return i
    return last


def reward_value(m, window):
    """Sections 6, 7 and 12: option logits, the gate, the combine mode, the form."""
    rw, d = m["reward"], m["obs_dim"]
    z, at = [], 0
    for _ in range(rw["options"]):
        zi, at = disc(rw["w"], at, window, rw, d, 1)
        z.append(zi[0])
    g = gate(m, window) if rw["options"] > 1 else [1.0]
    return combine(rw, z, g)


def disc_len(rw, d, out):
    """Section 7's D(out): the parameters of one discriminator with `out` outputs."""
    n, (f0, f1), hidden = rw["window"], rw["filters"], rw["hidden"]
    return (3 * d * f0 + f0) + (3 * f0 * f1 + f1) + (n * f1 * hidden + hidden) + (hidden * out + out)


def gate(m, window):
    """The gate's probabilities g (Ω > 1): the network after the Ω option discriminators."""
    rw, d = m["reward"], m["obs_dim"]
    at = rw["options"] * disc_len(rw, d, 1)
    return softmax(disc(rw["w"], at, window, rw, d, rw["options"])[0])


def combine(rw, z, g):
    """The combine mode and the reward form of option logits z and gate g."""
    form, mode = FORM_BY_TAG[rw["form"]], rw["combine"]
    top = greedy(g) if rw["options"] > 1 else 0
    if mode == 0:
        r = form(z[0])
    elif mode == 1:
        r = 0.0
        for gi, zi in zip(g, z):
            r = add(r, mul(gi, form(zi)))
    elif mode == 2:
        s = 0.0
        for gi, zi in zip(g, z):
            s = add(s, mul(gi, zi))
        r = form(s)
    else:
        r = form(z[top])
    return r, top, g


# ---------------------------------------------------------------- int8 (section "int8")
SCHEMA_HASH_V2 = 0xA4FEC59B24F51419


def i8s(raw):
    return list(struct.unpack("<%db" % len(raw), raw))


def i32s(raw):
    return list(struct.unpack("<%di" % (len(raw) // 4), raw))


def q_input(r):
    return {"inv_scale": f32s(r.bytes()), "zp": i8s(r.bytes())}


def q_hidden(r):
    names = ("in_zp", "weights", "bias", "mult", "shift", "zp", "table")
    kinds = (i8s, i8s, i32s, i32s, i8s, i8s, i8s)
    return {n: k(r.bytes()) for n, k in zip(names, kinds)}


def q_final(r):
    return {"in_zp": i8s(r.bytes()), "weights": i8s(r.bytes()), "bias": i32s(r.bytes()),
            "scale": f32s(r.bytes())}


def parse_int8(payload):
    """Version 2's payload: section 5's fields 1-7, then the int8 policy and reward."""
    r = Reader(payload)
    m = {"int8": True, "env": r.u8(), "obs_dim": r.varint(5), "n_actions": r.varint(5)}
    r.bytes(), r.bytes(), r.varint(10), r.varint(10)  # metadata
    m["policy"] = None
    if r.option():
        p = {"hidden": (r.varint(5), r.varint(5)), "act": r.u8(), "input": q_input(r)}
        p["layers"] = [q_hidden(r), q_hidden(r)]
        p["out"] = q_final(r)
        m["policy"] = p
    m["reward"] = None
    if r.option():
        rw = {"window": r.varint(5), "filters": (r.varint(5), r.varint(5))}
        rw.update(conv_act=r.u8(), hidden=r.varint(5), options=r.varint(5))
        rw.update(combine=r.u8(), form=r.u8(), input=q_input(r))
        rw["layers"] = [q_hidden(r), q_hidden(r), q_hidden(r)]
        rw["out"] = q_final(r)
        m["reward"] = rw
    if r.at != len(payload):
        raise ValueError("trailing payload bytes")
    return m


def roundf(x):
    """Halves away from zero; the conversion to an integer saturates (NaN gives 0)."""
    if math.isnan(x):
        return 0
    if math.isinf(x):
        return 2**31 - 1 if x > 0 else -(2**31)
    q = math.floor(abs(x) + 0.5)  # exact in f64 for an f32 x
    return max(-(2**31), min(2**31 - 1, -q if x < 0 else q))


def q_observe(inp, x):
    """Step 1: values quantised one by one (a window: observation after observation)."""
    d = len(inp["zp"])
    out = []
    for at, v in enumerate(x):
        i = at % d
        q = roundf(mul(v, inp["inv_scale"][i])) + inp["zp"][i]
        out.append(max(-128, min(127, q)))
    return out


def wrap32(v):
    return (v + 2**31) % 2**32 - 2**31


def q_accumulate(x, zps, w, at, acc):
    """Step 2 for rows at .. at + len(x) of `w` (len(acc) outputs each), onto acc."""
    n = len(acc)
    for i, (xi, z) in enumerate(zip(x, zps)):
        row = w[(at + i) * n:(at + i + 1) * n]
        acc = [a + (xi - z) * wij for a, wij in zip(acc, row)]
    return acc


def q_dense(layer, k, x, outs, first_out=None):
    """Network k's dense layer of a stacked tensor: int32 accumulators (wrapped)."""
    n_in = len(x)
    first_out = k * outs if first_out is None else first_out
    w = layer["weights"][first_out * n_in:(first_out + outs) * n_in]
    acc = layer["bias"][first_out:first_out + outs]
    zps = layer["in_zp"][k * n_in:(k + 1) * n_in]
    return [wrap32(a) for a in q_accumulate(x, zps, w, 0, acc)]


def q_conv(layer, k, x, length, cin, cout):
    """Network k's convolution: per step, the taps inside the window, k then c ascending."""
    w = layer["weights"][k * 3 * cin * cout:(k + 1) * 3 * cin * cout]
    zps = layer["in_zp"][k * cin:(k + 1) * cin]
    accs = []
    for t in range(length):
        acc = layer["bias"][k * cout:(k + 1) * cout]
        for tap in range(3):
            src = t + tap - 1
            if 0 <= src < length:
                acc = q_accumulate(x[src * cin:(src + 1) * cin], zps, w, tap * cin, acc)
        accs.extend(wrap32(a) for a in acc)
    return accs


def q_output(layer, k, act, accs):
    """Step 3: requantise, add the zero point, clamp (at zp for ReLU), then the table."""
    outs = len(layer["mult"]) // len(layer["zp"])
    zp = layer["zp"][k]
    floor = zp if act == 2 else -128
    table = layer["table"][256 * k:256 * (k + 1)] if act in (1, 3) else None
    y = []
    for j, a in enumerate(accs):
        o = k * outs + j % outs
        shift, mult = layer["shift"][o], layer["mult"][o]
        r = (a * mult + 2 ** (30 - shift)) >> (31 - shift)
        q = max(floor, min(127, zp + r))
        y.append(table[q + 128] if table is not None else q)
    return y


def q_dequantize(accs, scale):
    """Step 4: the int32 rounded to f32, times the f32 scale."""
    return [mul(f32(float(a)), s) for a, s in zip(accs, scale)]


def q_policy_logits(m, obs):
    p = m["policy"]
    x = q_observe(p["input"], obs)
    for layer, width in zip(p["layers"], p["hidden"]):
        x = q_output(layer, 0, p["act"], q_dense(layer, 0, x, width))
    return q_dequantize(q_dense(p["out"], 0, x, m["n_actions"]), p["out"]["scale"])


def q_disc(rw, k, xq, d, outs, first_out):
    n, (f0, f1) = rw["window"], rw["filters"]
    l1, l2, l3 = rw["layers"]
    h = q_output(l1, k, rw["conv_act"], q_conv(l1, k, xq, n, d, f0))
    h = q_output(l2, k, rw["conv_act"], q_conv(l2, k, h, n, f0, f1))
    h = q_output(l3, k, 2, q_dense(l3, k, h, rw["hidden"]))
    acc = q_dense(rw["out"], k, h, outs, first_out)
    return q_dequantize(acc, rw["out"]["scale"][first_out:first_out + outs])


def q_reward_value(m, window):
    """Step 5: option logits and gate from the int8 networks, then section 12's combine."""
    rw, d = m["reward"], m["obs_dim"]
    omega = rw["options"]
    xq = q_observe(rw["input"], window)
    z = [q_disc(rw, k, xq, d, 1, k)[0] for k in range(omega)]
    g = softmax(q_disc(rw, omega, xq, d, omega, omega)) if omega > 1 else [1.0]
    return combine(rw, z, g)


def parse_any(data):
    """A version-1 model (sections 1-7) or an int8 one (version 2)."""
    version = struct.unpack_from("<H", data, 8)[0] if len(data) >= 10 else 0
    if version != 2:
        return parse_model(data)
    magic, _, reserved, schema, length, crc = struct.unpack("<8sHHQII", data[:28])
    if magic != b"GAIRLMDL" or reserved != 0 or schema != SCHEMA_HASH_V2:
        raise ValueError("not a version-2 gairl model")
    payload = data[28:]
    if len(payload) != length or zlib.crc32(payload) != crc:
        raise ValueError("bad length or CRC-32")
    return parse_int8(payload)


def step_outputs(m, obs, u):
    """Probabilities, greedy and sampled action of one record (float or int8 policy)."""
    if m.get("int8"):
        z = q_policy_logits(m, obs)
        probs = softmax(z)
        return [bits(p) for p in probs] + [greedy(z), sample(probs, u)]
    probs = policy_probs(m, obs)
    return [bits(p) for p in probs] + [greedy(probs), sample(probs, u)]


def next_window(m, win, t, obs):
    """Step t's window of the reward (the backward window, the first state repeated:
    section 8), oldest first."""
    return [obs] * m["reward"]["window"] if t == 0 else win[1:] + [obs]


def flat(win):
    return [v for s in win for v in s]


def reward_outputs(m, win):
    """The reward, top option and gate on a window (every golden version)."""
    value = q_reward_value if m.get("int8") else reward_value
    r, top, g = value(m, flat(win))
    return [bits(r), top] + [bits(v) for v in g]


# A version-2 golden file's initial state: the environment's float64 state, by tag.
STATE_DIM = {4: 2, 5: 2}  # pendulum-v1 [theta, theta_dot], mountaincar-continuous-v0 [x, v]


def replay_gaussian(m, g, records):
    """A version-2 golden file (fixtures/README.md): per record the mean, the
    deterministic and the sampled action from the recorded observation and draws, then
    (options > 0) the reward, top option and gate as in version 1."""
    magic, _, env, d, a, options, episodes = struct.unpack("<8s6I", g[:32])
    p = m["policy"]
    reward_fits = m["reward"]["options"] == options if m["reward"] else options == 0
    if (magic != b"GAIRLGLD" or p is None or p["gaussian"] is None or env != m["env"] or d != m["obs_dim"]
            or a != p["gaussian"]["action_dim"] or not reward_fits):
        raise ValueError("golden file does not fit the model")
    at, compared, bad = 32, 0, []
    for ep in range(episodes):
        (steps,) = struct.unpack_from("<I", g, at)
        at += 4 + 8 * STATE_DIM[env]
        win = []
        for t in range(steps + 1):
            obs = list(struct.unpack_from("<%df" % d, g, at))
            z = list(struct.unpack_from("<%df" % a, g, at + 4 * d))
            want = list(struct.unpack_from("<%dI" % (3 * a), g, at + 4 * (d + a)))
            at += 4 * (d + 4 * a)
            if options:
                want += list(struct.unpack_from("<%dI" % (2 + options), g, at))
                at += 4 * (2 + options)
            if t >= records:
                continue
            got = gaussian_outputs(m, obs, z)
            if options:
                win = next_window(m, win, t, obs)
                got += reward_outputs(m, win)
            compared += len(want)
            bad += [(ep, t, i) for i, (x, y) in enumerate(zip(got, want)) if x != y]
    if at != len(g):
        raise ValueError("golden file length")
    return compared, bad


def categorical_header(m, g):
    """A version-1 or version-3 golden file's header, checked against the model: (version,
    options, episodes). Version 3 records an options policy (FORMAT.md version 5)."""
    magic, version, _env, d, na, options, episodes = struct.unpack("<8s6I", g[:32])
    if magic != b"GAIRLGLD" or version not in (1, 3) or d != m["obs_dim"] or na != m["n_actions"]:
        raise ValueError("golden file does not fit the model")
    p = m["policy"]
    if p is None or p.get("gaussian") or bool(p.get("options")) != (version == 3):
        raise ValueError("a version-1 golden file needs a categorical policy, a version-3 one an options policy")
    if version == 3 and options != p["options"]["heads"]:
        raise ValueError("golden file does not fit the model")
    return version, options, episodes


def replay_categorical(m, g, records):
    """A version-1 golden file (fixtures/README.md): per record the probabilities, greedy
    and sampled actions, then (options > 0) the reward, top option and gate; version 3
    (an options policy) has the head k* after the sampled action."""
    version, options, episodes = categorical_header(m, g)
    d, na = m["obs_dim"], m["n_actions"]
    policy_values = na + 2 + (1 if version == 3 else 0)
    at, compared, bad = 32, 0, []
    for ep in range(episodes):
        (steps,) = struct.unpack_from("<I", g, at)
        at += 4 + 8 * d
        win = []
        for t in range(steps + 1):
            obs = list(struct.unpack_from("<%df" % d, g, at))
            u, = struct.unpack_from("<f", g, at + 4 * d)
            at += 4 * (d + 1)
            want = list(struct.unpack_from("<%dI" % policy_values, g, at))
            at += 4 * policy_values
            if options:
                want += list(struct.unpack_from("<%dI" % (2 + options), g, at))
                at += 4 * (2 + options)
            if t >= records:
                continue
            if options:
                win = next_window(m, win, t, obs)
            got = options_outputs(m, flat(win), obs, u) if version == 3 else step_outputs(m, obs, u)
            if options:
                got += reward_outputs(m, win)
            compared += len(want)
            bad += [(ep, t, i) for i, (a, b) in enumerate(zip(got, want)) if a != b]
    if at != len(g):
        raise ValueError("golden file length")
    return compared, bad


def replay(model_path, golden_path, records):
    m = parse_any(open(model_path, "rb").read())
    g = open(golden_path, "rb").read()
    gaussian = g[8:12] == struct.pack("<I", 2)
    compared, bad = (replay_gaussian if gaussian else replay_categorical)(m, g, records)
    print("%d values compared, %d mismatches" % (compared, len(bad)))
    if bad:
        print("first mismatches (episode, step, value):", bad[:5])
    return 0 if compared and not bad else 1


def main():
    if len(sys.argv) == 5 and sys.argv[1] == "replay":
        try:
            sys.exit(replay(sys.argv[2], sys.argv[3], int(sys.argv[4])))
        except (ValueError, struct.error, OSError) as e:
            print("refused:", e)
            sys.exit(1)
    out = []
    for line in sys.stdin:
        name, *args = line.split()
        xs = [from_bits(int(a, 16)) for a in args]
        ys = softmax(xs) if name == "softmax" else [FUNCS[name](xs[0])]
        out.append(" ".join("%08x" % bits(y) for y in ys))
    sys.stdout.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
