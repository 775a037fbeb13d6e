//! Criterion benchmark of one full closed-loop step (both wheels, all levels, plant, pose) on the
//! paper's nominal 16.8 s run at 50 kHz. The loop restarts at t = 0 when the run ends: stepping on
//! past the trajectory lets the resting states decay into subnormal floats, whose arithmetic is
//! many times slower on x86 and would measure that instead of the step. (The core now keeps its
//! states out of the subnormal range; `closed_loop_step_at_rest` measures the step at rest.)
//! `closed_loop_step_f32` is the same with the single-precision controller (the plant stays
//! `f64`; docs/model.md §10): on x86 both scalars are hardware, so it shows what the seam's
//! conversions and the compensated sums cost, not the Cortex-M4F's gain (docs/firmware.md).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use ddwmr_core::reference::Precision;
use ddwmr_core::{ControllerKind, Scenario, SimConfig, Simulation};

fn closed_loop_step(c: &mut Criterion) {
    steps::<f64>(c, "closed_loop_step");
}

fn closed_loop_step_f32(c: &mut Criterion) {
    steps::<f32>(c, "closed_loop_step_f32");
}

fn steps<R: Precision>(c: &mut Criterion, group: &str) {
    for (name, kind) in [("switched", ControllerKind::Switched), ("average", ControllerKind::Average)] {
        let cfg = SimConfig::paper(kind, 50_000.0);
        let mut sim =
            Simulation::<R>::with_precision(cfg, &Scenario::nominal()).expect("paper configuration is valid");
        let end = sim.ticks_for(16.8);
        c.bench_function(&format!("{group}/{name}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    if sim.tick() >= end {
                        sim.reset();
                    }
                    let chunk = left.min(end - sim.tick());
                    let start = Instant::now();
                    for _ in 0..chunk {
                        black_box(&sim.step());
                    }
                    total += start.elapsed();
                    left -= chunk;
                }
                total
            })
        });
    }
}

/// The same step with the robot at rest long after the trajectory ended (t ≥ 30 s): what a
/// controller idling on its setpoint costs. Before the states were kept out of the subnormal
/// range this was ~15× slower than the step in motion; it must now cost the same.
fn closed_loop_step_at_rest(c: &mut Criterion) {
    for (name, kind) in [("switched", ControllerKind::Switched), ("average", ControllerKind::Average)] {
        let cfg = SimConfig::paper(kind, 50_000.0);
        let mut sim = Simulation::new(cfg, &Scenario::nominal()).expect("paper configuration is valid");
        for _ in 0..sim.ticks_for(30.0) {
            sim.step();
        }
        c.bench_function(&format!("closed_loop_step_at_rest/{name}"), |b| {
            b.iter(|| black_box(&sim.step()).pose.x)
        });
    }
}

criterion_group!(benches, closed_loop_step, closed_loop_step_f32, closed_loop_step_at_rest);
criterion_main!(benches);
