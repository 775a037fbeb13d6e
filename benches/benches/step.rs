//! Criterion benchmark of one full closed-loop step (both wheels, all levels, plant, pose) on the
//! paper's nominal 16.8 s run at 50 kHz. The loop restarts at t = 0 when the run ends: stepping on
//! past the trajectory lets the resting states decay into subnormal floats, whose arithmetic is
//! many times slower on x86 and would measure that instead of the step.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use ddwmr_core::{ControllerKind, Scenario, SimConfig, Simulation};

fn closed_loop_step(c: &mut Criterion) {
    for (name, kind) in [("switched", ControllerKind::Switched), ("average", ControllerKind::Average)] {
        let cfg = SimConfig::paper(kind, 50_000.0);
        let mut sim = Simulation::new(cfg, &Scenario::nominal()).expect("paper configuration is valid");
        let end = sim.ticks_for(16.8);
        c.bench_function(&format!("closed_loop_step/{name}"), |b| {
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
                        black_box(sim.step());
                    }
                    total += start.elapsed();
                    left -= chunk;
                }
                total
            })
        });
    }
}

criterion_group!(benches, closed_loop_step);
criterion_main!(benches);
