//! Builds and steps the default closed loop with `ddwmr-core` in a `#![no_std]` staticlib.
//! If any dependency links `std`, building this crate alone
//! (`cargo build -p ddwmr-nostd-check --profile nostd`, the workspace's abort profile: no_std
//! cannot unwind) fails with a duplicate `panic_impl` lang item.
#![no_std]

use ddwmr_core::{ControllerKind, PowerStage, Scenario, SensorConfig, SimConfig, Simulation};

/// Runs `ticks` steps of the switched (`average == 0`) or average hierarchy on the paper's
/// nominal scenario at 50 kHz and returns the final x position in µm, or −1 on a configuration
/// error. With `prototype != 0` the plant has the prototype's power stage and the controller its
/// measurement chain (delays, encoders, odometry, noisy ADCs from a seeded generator).
#[no_mangle]
pub extern "C" fn ddwmr_nostd_run(ticks: u32, average: u32, prototype: u32) -> i64 {
    let kind = if average == 0 { ControllerKind::Switched } else { ControllerKind::Average };
    let mut cfg = SimConfig::paper(kind, 50_000.0);
    if prototype != 0 {
        cfg.power_stage = PowerStage::prototype();
        cfg.sensors = SensorConfig::prototype();
        cfg.seed = u64::from(prototype);
    }
    let Ok(mut sim) = Simulation::new(cfg, &Scenario::nominal()) else {
        return -1;
    };
    let mut x = 0.0;
    for _ in 0..ticks {
        x = sim.step().pose.x;
    }
    (x * 1e6) as i64
}

/// [`ddwmr_nostd_run`] with the single-precision controller.
#[no_mangle]
pub extern "C" fn ddwmr_nostd_run_f32(ticks: u32, average: u32) -> i64 {
    let kind = if average == 0 { ControllerKind::Switched } else { ControllerKind::Average };
    let Ok(mut sim) =
        Simulation::<f32>::with_precision(SimConfig::paper(kind, 50_000.0), &Scenario::nominal())
    else {
        return -1;
    };
    let mut x = 0.0;
    for _ in 0..ticks {
        x = sim.step().pose.x;
    }
    (x * 1e6) as i64
}

ddwmr_core::only_without_std! {
    #[panic_handler]
    fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
        loop {}
    }
}
