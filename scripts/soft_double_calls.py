"""Calls to software double-precision routines in the code reachable from a function of an ELF.

On a Cortex-M4F or M33 (single-precision FPU) every `f64` operation the compiler cannot do on
the FPU is a call into compiler-builtins: `__aeabi_dadd`, `__aeabi_dmul`, `__aeabi_d2f`, …, and
the conversions into double `__aeabi_f2d`, `__aeabi_i2d`, `__aeabi_ui2d`, `__aeabi_l2d`,
`__aeabi_ul2d`. This script disassembles an ELF (`arm-none-eabi-objdump -d`), follows every
direct call and tail call (`bl`, `b`/`b.w` to another function) from the named roots, and counts
the call sites of those routines in every function reached (without descending into the
routines themselves). An indirect call (`blx rN`, `bx rN` other than `bx lr`) in reached code is
reported too: a call the walk cannot follow.

    python3 scripts/soft_double_calls.py ELF ROOT [ROOT ...]
        prints, per root: soft-double call sites, reached functions, their code bytes, and the
        routines called with their counts; exit status 0
    ... --require-zero ROOT   exit status 1 if that root reaches any soft-double call site or
        an indirect call (scripts/firmware.sh: the f32 controller's step must reach none)
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass, field

FUNC = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
INSN = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)(?:\s+(.*))?$")
TARGET = re.compile(r"<([^>+]+)(\+0x[0-9a-f]+)?>")
# Software double precision: every __aeabi_d* routine and the conversions *into* double.
SOFT_DOUBLE = re.compile(
    r"^(__aeabi_d\w*|__aeabi_(f|i|ui|l|ul)2d|__(add|sub|mul|div)df3|__(extendsfdf2|truncdfsf2)"
    r"|__fix(uns)?df\w+|__float(un)?\w+df|__(eq|ne|lt|le|gt|ge|un|c)df2)$"
)
# A branch: b, bl, blx or bx, optionally conditional (in or out of an IT block), optionally .w/.n.
BRANCH = re.compile(r"^(bl|blx|bx|b)(?:eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?(?:\.w|\.n)?$")


@dataclass
class Function:
    name: str
    start: int
    end: int = 0
    calls: list[str] = field(default_factory=list)  # direct call / tail-call targets
    indirect: int = 0


def disassemble(elf: str, objdump: str) -> dict[str, Function]:
    text = subprocess.run([objdump, "-d", "--no-show-raw-insn", elf], check=True, capture_output=True, text=True).stdout
    return parse(text)


def parse(text: str) -> dict[str, Function]:
    """The functions of `objdump -d --no-show-raw-insn` output, with their calls."""
    funcs: dict[str, Function] = {}
    cur: Function | None = None
    for line in text.splitlines():
        m = FUNC.match(line)
        if m:
            cur = Function(m.group(2), int(m.group(1), 16))
            funcs[cur.name] = cur
            continue
        m = INSN.match(line)
        if not m or cur is None:
            continue
        addr, op, args = int(m.group(1), 16), m.group(2), m.group(3) or ""
        cur.end = max(cur.end, addr + 2)
        b = BRANCH.match(op)
        if not b:
            continue
        t = TARGET.search(args)
        if b.group(1) == "bx" or (b.group(1) == "blx" and not t):
            if args.strip() != "lr":
                cur.indirect += 1
        elif t and not t.group(2) and t.group(1) != cur.name:  # to another function's entry
            cur.calls.append(t.group(1))
    return funcs


def reach(funcs: dict[str, Function], root: str) -> tuple[list[str], Counter[str], int]:
    """(reached functions, soft-double call sites by routine, indirect calls)."""
    if root not in funcs:
        raise SystemExit(f"no function {root!r} in the ELF")
    seen: list[str] = []
    todo = [root]
    soft: Counter[str] = Counter()
    indirect = 0
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.append(name)
        f = funcs[name]
        indirect += f.indirect
        for callee in f.calls:
            if SOFT_DOUBLE.match(callee):
                soft[callee] += 1
            elif callee in funcs:
                todo.append(callee)
    return seen, soft, indirect


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("elf")
    ap.add_argument("roots", nargs="+")
    ap.add_argument("--require-zero", action="append", default=[], metavar="ROOT")
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    args = ap.parse_args(argv)
    funcs = disassemble(args.elf, args.objdump)
    failed = []
    for root in dict.fromkeys([*args.roots, *args.require_zero]):
        seen, soft, indirect = reach(funcs, root)
        size = sum(funcs[n].end - funcs[n].start for n in seen)
        routines = ", ".join(f"{k} x{v}" for k, v in sorted(soft.items())) or "none"
        print(
            f"{root}: soft_double_calls={sum(soft.values())} indirect_calls={indirect} "
            f"functions={len(seen)} code_bytes={size} routines: {routines}"
        )
        if root in args.require_zero and (soft or indirect):
            failed.append(root)
    for root in failed:
        print(f"FAIL: {root} reaches software double-precision code or an indirect call", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
