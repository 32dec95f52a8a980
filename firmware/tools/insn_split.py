#!/usr/bin/env python3
"""Splits a probe's instructions per control step by function.

Usage: insn_split.py ELF EXEC_LOG [NM] [TOP]

EXEC_LOG is QEMU's `-d exec,nochain` log of the probe run with one instruction per block
(`-singlestep`, or `-accel tcg,one-insn-per-tb=on` from QEMU 8.1), as `.ci/cross.sh`'s
`count_insns` runs it, e.g.

    qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \\
      -semihosting-config enable=on,target=native -kernel ELF -singlestep \\
      -d exec,nochain -D exec.log </dev/null

Every executed block's guest address is mapped to the function symbol holding it
(`llvm-nm -S` sizes), and the blocks between the first `marker_begin`, `marker_policy` and
`marker_end` are counted per function: the same totals as `count_insns`, split.
"""
import bisect
import re
import subprocess
import sys
from collections import Counter

elf, log = sys.argv[1], sys.argv[2]
nm = sys.argv[3] if len(sys.argv) > 3 else "llvm-nm"
top = int(sys.argv[4]) if len(sys.argv) > 4 else 12

syms = []
for line in subprocess.run([nm, "-S", "-C", elf], capture_output=True, text=True, check=True).stdout.splitlines():
    p = line.split(None, 3)
    if len(p) == 4 and p[2] in "tTwW":
        syms.append((int(p[0], 16) & ~1, int(p[1], 16), re.sub(r"::h[0-9a-f]{16}$", "", p[3].strip())))
syms.sort()
starts = [s[0] for s in syms]


def function(pc):
    i = bisect.bisect_right(starts, pc) - 1
    return syms[i][2] if i >= 0 and pc < syms[i][0] + syms[i][1] else "?"


# A line per executed block: "Trace 0: 0x... [flags/guest pc/...] symbol".
trace = re.compile(r"\[[0-9a-f]+/([0-9a-f]+)/")
pcs = []
with open(log) as f:
    for line in f:
        m = trace.search(line)
        if m:
            pcs.append((int(m.group(1), 16), line.rstrip().rsplit(" ", 1)[-1]))


def first(tag, after=0):
    return next((i for i in range(after, len(pcs)) if tag in pcs[i][1]), None)


b = first("marker_begin")
p = first("marker_policy", b or 0)
e = first("marker_end", p or 0)
if None in (b, p, e):
    sys.exit("markers not found in the log")
print(f"policy {p - b}, reward {e - p}, step {e - b}")
for lo, hi, part in [(b, p, "policy"), (p, e, "reward")]:
    print(f"== {part}")
    for name, n in Counter(function(pcs[i][0]) for i in range(lo, hi)).most_common(top):
        print(f"{n:8d} {name}")
