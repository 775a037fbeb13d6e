"""Writes crates/ddwmr-core/src/sensors/noise_tables.rs: the tables of the measurement noise's
Box–Muller transform (crates/ddwmr-core/src/sensors/noise.rs), every entry correctly rounded
from 50-digit decimal arithmetic.

Usage: python3 scripts/noise_tables.py   (then cargo fmt; the core's unit tests check every
entry against libm to within one unit in the last place)
"""

from __future__ import annotations

from decimal import Decimal, getcontext
from pathlib import Path

getcontext().prec = 50
OUT = Path(__file__).resolve().parent.parent / "crates/ddwmr-core/src/sensors/noise_tables.rs"


def pi() -> Decimal:
    # Machin: pi = 16 atan(1/5) - 4 atan(1/239).
    def atan_inv(x: int) -> Decimal:
        total, term, n, x2 = Decimal(0), Decimal(1) / x, 1, x * x
        while term != 0:
            total += term / n if n % 4 == 1 else -term / n
            term /= x2
            n += 2
        return total

    return 16 * atan_inv(5) - 4 * atan_inv(239)


def sin_cos(a: Decimal) -> tuple[Decimal, Decimal]:
    s, c, term, n = Decimal(0), Decimal(0), Decimal(1), 0
    while True:
        if n % 4 == 0:
            c += term
        elif n % 4 == 1:
            s += term
        elif n % 4 == 2:
            c -= term
        else:
            s -= term
        n += 1
        term = term * a / n
        if abs(term) < Decimal(10) ** -45:
            return s, c


def f(x: Decimal) -> str:
    # float(Decimal) rounds correctly and repr round-trips; |x| below 1e-40 is the series' error
    # around an exact zero (sin π, cos π/2).
    return repr(0.0 if abs(x) < Decimal(10) ** -40 else float(x))


def main() -> None:
    tau = 2 * pi()
    trig = [sin_cos(tau * i / 256) for i in range(256)]
    logs = []
    for idx in range(256):
        k, i = idx >> 7, idx & 127
        # Upper half (k = 0): m in [1, sqrt 2), cells [1 + i/128, 1 + (i+1)/128), left ends.
        # Lower half (k = 1): m in [sqrt 2 / 2, 1), cells [1/2 + i/256, 1/2 + (i+1)/256), right
        # ends (so that the cell below 1 has c = 1 and ln c = 0). Entries no m reaches: c = 1.
        if k == 0:
            c = Decimal(1) + Decimal(i) / 128 if i <= 53 else Decimal(1)
        else:
            c = Decimal(1) / 2 + Decimal(i + 1) / 256 if i >= 53 else Decimal(1)
        logs.append((c, c.ln()))
    lines = [
        "//! Tables of the noise's Box–Muller transform ([`super::noise`]), written by",
        "//! `python3 scripts/noise_tables.py` (every entry correctly rounded from 50-digit decimal",
        "//! arithmetic; the unit tests check each against libm). Entries such as 1/√2 are the",
        "//! correctly rounded values themselves, not approximations of the named constants.",
        "#![allow(clippy::approx_constant)]",
        "",
        "/// (sin, cos) of 2π·i/256, i = 0…255.",
        "#[rustfmt::skip]",
        "pub(super) static SIN_COS: [(f64, f64); 256] = [",
    ]
    lines += [f"    ({f(s)}, {f(c)})," for s, c in trig]
    lines += [
        "];",
        "",
        "/// (c, ln c) of the logarithm's cells: index i + 128·k, k = 0 for m ∈ [1, √2) (c = 1 + i/128,",
        "/// the cell's left end), k = 1 for m ∈ [√2/2, 1) (c = 1/2 + (i + 1)/256, its right end);",
        "/// (1, 0) where no m falls.",
        "#[rustfmt::skip]",
        "pub(super) static LOG_CELLS: [(f64, f64); 256] = [",
    ]
    lines += [f"    ({f(c)}, {f(l)})," for c, l in logs]
    lines += ["];", ""]
    OUT.write_text("\n".join(lines))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
