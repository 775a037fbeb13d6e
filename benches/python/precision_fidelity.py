"""Closed-loop fidelity of the single-precision controller (docs/model.md §10).

For each of the paper's six runs (built-in scenario x controller, 50 kHz, 16.8 s): one run of the
f32 controller (k = 0), and f64 ensembles of 5 (what `ddwmr reproduce` runs) and of 20 members
(starts k*1e-9 m along x). Prints, per metric the f32 value falls outside the 5-run range
widened by 10 % of each end (report.F32_WIDEN), that range, the 20-run range and whether the
f32 value is inside the widened 20-run range; then the totals.

    python benches/python/precision_fidelity.py [--members N]   (default N = 20; ~1 min)
"""

from __future__ import annotations

import argparse
import dataclasses

from ddwmr import experiment as ex
from ddwmr import scenario_file as sf
from ddwmr.report import METRICS, ensemble_summary, f32_inside


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=20, help="members of the larger f64 ensemble (default 20)")
    args = ap.parse_args()
    total = inside5 = inside_n = 0
    for scenario in sf.BUILTIN_SCENARIOS:
        built = sf.builtin(scenario)
        single = dataclasses.replace(built, options={**built.options, "precision": "f32"})
        for controller in sf.CONTROLLERS:
            f64 = [ex.outcome_of(built, controller, None, dx).metrics for dx in ex.ensemble_offsets(args.members)]
            f32 = ex.outcome_of(single, controller)
            block = {"metrics": f32.metrics, "faults": [] if f32.fault is None else [f32.fault.as_dict()]}
            small = {"ensemble": ensemble_summary(f64[:5]), "f32": block}
            large = {"ensemble": ensemble_summary(f64), "f32": block}
            in5, in_n = f32_inside(small), f32_inside(large)
            for info in METRICS:
                total += 1
                inside5 += bool(in5[info.key])
                inside_n += bool(in_n[info.key])
                if not in5[info.key]:
                    e5, en = small["ensemble"][info.key], large["ensemble"][info.key]
                    print(
                        f"{scenario:<13} {controller:<9} {info.key:<16} f32 {f32.metrics[info.key]:.4g}; "
                        f"f64 5 runs {e5['min']:.4g}-{e5['max']:.4g}; {args.members} runs "
                        f"{en['min']:.4g}-{en['max']:.4g}: {'inside' if in_n[info.key] else 'OUTSIDE'} the widened "
                        f"{args.members}-run range"
                    )
    print(f"inside the widened f64 range: {inside5} of {total} (5 runs), {inside_n} of {total} ({args.members} runs)")


if __name__ == "__main__":
    main()
