#!/usr/bin/env python3
"""The .text of a function and of everything it calls: the call graph's closure over the
direct calls and tail calls (bl/b to the start of a function) in llvm-objdump's
disassembly, sizes from nm. Usage: text-size.py ELF FUNCTION... (demangled names, as nm -C
prints them); prints one line per function."""
import re
import subprocess
import sys

elf, roots = sys.argv[1], sys.argv[2:]
plain = subprocess.run(["nm", "-n", "-S", elf], capture_output=True, text=True, check=True)
named = subprocess.run(["nm", "-n", "-S", "-C", elf], capture_output=True, text=True, check=True)
funcs = {}  # address -> (size, name)
for a, b in zip(plain.stdout.splitlines(), named.stdout.splitlines()):
    pa, pb = a.split(maxsplit=3), b.split(maxsplit=3)
    if len(pa) == 4 and pa[2] in "tT":
        funcs[int(pa[0], 16) & ~1] = (int(pa[1], 16), pb[3])
dis = subprocess.run(
    ["llvm-objdump", "-d", "--no-show-raw-insn", elf], capture_output=True, text=True, check=True
)
calls = {a: set() for a in funcs}
current = None
branch = re.compile(r"^\s*([0-9a-f]+):\s+(bl|blx|b|b\.w)\s+0x([0-9a-f]+)")
for line in dis.stdout.splitlines():
    m = re.match(r"^([0-9a-f]+) <", line)
    if m:
        a = int(m.group(1), 16)
        current = a if a in funcs else current
        continue
    m = branch.match(line)
    if m and current is not None:
        target = int(m.group(3), 16)
        if target in funcs and target != current:
            calls[current].add(target)
by_name = {name: a for a, (_, name) in funcs.items()}
for root in roots:
    if root not in by_name:
        sys.exit(f"text-size.py: no function {root!r} in {elf}")
    seen, todo = set(), [by_name[root]]
    while todo:
        a = todo.pop()
        if a not in seen:
            seen.add(a)
            todo.extend(calls[a])
    total = sum(funcs[a][0] for a in seen)
    helpers = sum(funcs[a][0] for a in seen if funcs[a][1].startswith(("__aeabi", "compiler_builtins")))
    print(
        f"code size {funcs[by_name[root]][0]:6d} bytes  {root}; with what it calls: "
        f"{total} bytes in {len(seen)} functions ({helpers} of them compiler-builtins: soft-float, memcpy)"
    )
