//! Link-time proof that the core cannot panic: the panic handler calls a function that exists
//! nowhere, so if any panic path (an index check, an `unwrap`, an overflow check, a division…)
//! survives optimisation in the code below, `arm-none-eabi-ld` fails with
//! "undefined reference to `ddwmr_panic_path_survived_optimisation`". Built by
//! `scripts/firmware.sh` for thumbv7em (Cortex-M4F); it is never run.
//!
//! Covered: every constructor the firmware uses (they return errors instead of panicking) and
//! every per-tick step: the controller (both hierarchies, with and without supplied sin/cos),
//! the plant (including load and supply changes), the I/O-seam task, the simulation, and the
//! record hash; and the single-precision controller, task and simulation (`f32`) the same way. Inputs go through `black_box`, so nothing is constant-folded away.

#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;
use ddwmr_core::pose::Trig;
use ddwmr_core::reference::{TaskReference, TickReference};
use ddwmr_core::trajectory::{ReferenceRobot, Trajectory, PAPER_SEGMENTS};
use ddwmr_core::{
    ControlTask, Controller, ControllerKind, Measurement, Plant, PlantIo, Pose, RecordHash, Scenario,
    SimConfig, Simulation, Watchdog,
};

extern "C" {
    /// Deliberately defined nowhere.
    fn ddwmr_panic_path_survived_optimisation() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: never called when the proof holds; if it could be, the link fails first.
    unsafe { ddwmr_panic_path_survived_optimisation() }
}

/// A configuration the optimiser cannot see: every field passes through `black_box`.
fn config() -> SimConfig {
    let kind = if black_box(0u32) == 0 { ControllerKind::Switched } else { ControllerKind::Average };
    black_box(SimConfig::paper(kind, black_box(50_000.0)))
}

fn scenario() -> Scenario {
    let name = ddwmr_core::scenario::BUILTIN[black_box(0usize) % ddwmr_core::scenario::BUILTIN.len()];
    black_box(Scenario::builtin(name).unwrap_or_else(Scenario::nominal))
}

#[entry]
fn main() -> ! {
    let (cfg, mut sc) = (config(), scenario());
    let mut errors = 0u32;
    // A user-supplied trajectory is validated too.
    if let Ok(t) = Trajectory::new(black_box(&PAPER_SEGMENTS[..black_box(8usize).min(PAPER_SEGMENTS.len())]))
    {
        sc.trajectory = t;
    }
    let ctrl = Controller::new(&cfg.controller);
    let plant = Plant::new(cfg.plant, cfg.truth, cfg.controller.rate_hz, cfg.initial_pose);
    let io = PlantIo::new(&cfg, &sc);
    let wd = Watchdog::new(black_box(1_000_000));
    let sim = Simulation::new(cfg, &sc);
    let (Ok(mut ctrl), Ok(mut plant), Ok(io), Ok(wd), Ok(mut sim)) = (ctrl, plant, io, wd, sim) else {
        loop {
            errors = black_box(errors.wrapping_add(1));
        }
    };
    let Ok(mut task) = ControlTask::new(&cfg.controller, &sc.trajectory, wd, io.clone()) else {
        loop {
            errors = black_box(errors.wrapping_add(1));
        }
    };
    // Single precision: its constructors and steps, on the same inputs.
    let ctrl32 = Controller::<f32>::with_precision(&cfg.controller);
    let task32 = ControlTask::<_, f32>::with_precision(&cfg.controller, &sc.trajectory, wd, io);
    let sim32 = Simulation::<f32>::with_precision(cfg, &sc);
    let (Ok(mut ctrl32), Ok(mut task32), Ok(mut sim32)) = (ctrl32, task32, sim32) else {
        loop {
            errors = black_box(errors.wrapping_add(1));
        }
    };
    let mut reference32 = TickReference::<f32>::new(&sc.trajectory, black_box(2e-5));
    let mut reference = ReferenceRobot::new(&sc.trajectory);
    let mut hash = RecordHash::new();
    let mut k = 0u64;
    loop {
        let m: Measurement = black_box(Measurement::from(&plant.state()));
        let trig: Trig = black_box(plant.heading_trig());
        let u = if black_box(k).is_multiple_of(2) {
            ctrl.update_with_trig(&m, trig, &reference.pose, reference.trig, &reference.now).u
        } else {
            ctrl.update(&m, &black_box(Pose::default()), &reference.now).u
        };
        if black_box(k) % 1000 == 999 {
            plant.set_scales(black_box([0.5, 1.0]), black_box([1.0, 0.65]));
            plant.reserve_load_scale(black_box(0.09));
        }
        let m32 = m.cast::<f32>();
        let u32_ = if black_box(k).is_multiple_of(3) {
            ctrl32
                .update_with_trig(
                    &m32,
                    trig.cast(),
                    &reference32.pose(),
                    reference32.trig(),
                    &reference32.now(),
                )
                .u
        } else {
            ctrl32.update(&m32, &black_box(Pose::<f64>::default()).cast(), &reference32.now()).u
        };
        black_box(u32_);
        reference32.advance(black_box(k + 1));
        task32.step(black_box(k * 20_000));
        hash.push(&task32.record());
        hash.push(&sim32.step());
        plant.step(black_box(u));
        reference.advance(&sc.trajectory, black_box(1e-3), black_box(2e-5));
        task.step(black_box(k * 20_000));
        hash.push(&task.record());
        hash.push(&sim.step());
        if black_box(k) == u64::MAX {
            sim.reset();
            ctrl.reset();
            sim32.reset();
            ctrl32.reset();
            task32.reset();
            reference32.reset();
            plant.reset(black_box(Pose::default()));
        }
        black_box(hash.finish());
        // The proof's own check: with this feature a bounds check the optimiser cannot remove
        // is added, and the link must fail (scripts/firmware.sh expects it to).
        #[cfg(feature = "negative-control")]
        {
            let table = [1u32, 2, 3];
            black_box(table[black_box(k as usize % 7)]);
        }
        k = k.wrapping_add(1);
    }
}
