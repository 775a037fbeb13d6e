//! Criterion benchmark of one full closed-loop step (both wheels, all levels, plant, pose).

use criterion::{criterion_group, criterion_main, Criterion};
use ddwmr_core::{ControllerKind, Scenario, SimConfig, Simulation};
use std::hint::black_box;

fn closed_loop_step(c: &mut Criterion) {
    for (name, kind) in [("switched", ControllerKind::Switched), ("average", ControllerKind::Average)] {
        let cfg = SimConfig::paper(kind, 50_000.0);
        let mut sim = Simulation::new(cfg, &Scenario::nominal()).expect("paper configuration is valid");
        // Start from a moving robot so the step is representative (t = 4 s, on the first circle).
        for _ in 0..200_000 {
            sim.step();
        }
        c.bench_function(&format!("closed_loop_step/{name}"), |b| b.iter(|| black_box(sim.step())));
    }
}

criterion_group!(benches, closed_loop_step);
criterion_main!(benches);
