#!/usr/bin/env python3
"""Splits a firmware ELF's code between what `load` needs and what a control step needs.

Usage: code_split.py ELF [NM] [OBJDUMP]

Builds the static call graph from the disassembly (every direct branch or call to another
function symbol) and prints, in bytes of code (`t`/`T`/`W` symbols, `llvm-nm -S` sizes):
  load:   functions reachable from `load_model` and `make_runners` only,
  step:   functions reachable from `control_step` only,
  shared: reachable from both (memcpy, core helpers, ...),
  other:  everything else (start-up, semihosting, printing, stack painting, main).
Indirect calls are not followed (the probe makes none on the measured paths).
"""
import re
import subprocess
import sys

elf = sys.argv[1]
nm = sys.argv[2] if len(sys.argv) > 2 else "llvm-nm"
objdump = sys.argv[3] if len(sys.argv) > 3 else "llvm-objdump"

sizes = {}
for line in subprocess.run([nm, "-S", elf], capture_output=True, text=True, check=True).stdout.splitlines():
    p = line.split()
    if len(p) == 4 and p[2] in "tTwW" and not p[3].startswith("$"):
        sizes[p[3]] = sizes.get(p[3], 0) + int(p[1], 16)

edges = {}
cur = None
head = re.compile(r"^[0-9a-f]+ <(.+)>:$")
branch = re.compile(r"\s(?:bl|blx|b|b\.w|b\.n|beq|bne|bcs|bcc|bhs|blo|bmi|bpl|bhi|bls|bge|blt|bgt|ble|cbz|cbnz|j|jal|tail|call|beqz|bnez)\b[^<]*<([^>+]+)(\+0x[0-9a-f]+)?>")
dis = subprocess.run([objdump, "-d", "--no-show-raw-insn", elf], capture_output=True, text=True, check=True).stdout
for line in dis.splitlines():
    m = head.match(line)
    if m:
        name = m.group(1)
        if name in sizes:
            cur = name
            edges.setdefault(cur, set())
        continue
    m = branch.search(line)
    # A branch into the middle of another function is a literal word decoded as an
    # instruction (code only calls or tail-calls a function's start): not an edge.
    if m and cur and m.group(1) in sizes and m.group(1) != cur and not m.group(2):
        edges[cur].add(m.group(1))


def closure(roots):
    seen, todo = set(), [r for r in roots]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(edges.get(f, ()))
    return seen


def find(pattern):
    return [s for s in sizes if re.search(pattern, s)]


load = closure(find(r"load_model|make_runners"))
step = closure(find(r"control_step"))
shared = load & step
groups = {
    "load": load - shared,
    "step": step - shared,
    "shared": shared,
    "other": set(sizes) - load - step,
}
for k, fs in groups.items():
    print(f"{k:6} {sum(sizes[f] for f in fs):6d} bytes in {len(fs)} functions")
print(f"all    {sum(sizes.values()):6d} bytes")
if "-v" in sys.argv:
    for k, fs in groups.items():
        for f in sorted(fs, key=lambda f: -sizes[f])[:12]:
            print(f"  {k:6} {sizes[f]:6d} {f}")
