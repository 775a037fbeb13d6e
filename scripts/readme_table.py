"""Prints the README's summary table from a `ddwmr reproduce` metrics.json (ensemble medians
when the file has an ensemble, else the single run's values).

    ddwmr reproduce --out /tmp/r && python scripts/readme_table.py /tmp/r/metrics.json
"""

from __future__ import annotations

import json
import sys


def fmt(x: float) -> str:
    return f"{x:.2g}"  # two significant figures: more would be noise (see sensitivity.py)


def main(path: str) -> int:
    runs = json.load(open(path))["runs"]
    print("| scenario | controller | pos RMS | pos max | heading max | ω RMS r/l | v RMS r/l | f_sw r/l [Hz] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in runs:
        m = {k: v["median"] for k, v in r["ensemble"].items()} if "ensemble" in r else r["metrics"]
        print(
            f"| {r['scenario']} | {r['controller']} | {fmt(m['pos_err_rms'])} | {fmt(m['pos_err_max'])} "
            f"| {fmt(m['heading_err_max'])} | {fmt(m['omega_err_rms_r'])} / {fmt(m['omega_err_rms_l'])} "
            f"| {fmt(m['v_err_rms_r'])} / {fmt(m['v_err_rms_l'])} "
            f"| {m['switch_freq_r']:.0f} / {m['switch_freq_l']:.0f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1]))
