//! `ControlTask::reset`: after it, a task over a fresh plant runs exactly as a new task does.

use ddwmr_core::{ControlTask, ControllerKind, PlantIo, RecordHash, Scenario, SimConfig, Watchdog};

fn stream(task: &mut ControlTask<PlantIo>, ticks: u64) -> u64 {
    let mut h = RecordHash::new();
    for k in 0..ticks {
        task.step(k * 20_000);
        h.push(&task.record());
    }
    h.finish()
}

#[test]
fn reset_task_over_a_fresh_plant_is_a_new_task() {
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let scenario = Scenario::load_steps();
        let cfg = SimConfig::paper(kind, 50_000.0);
        let new = || {
            let io = PlantIo::new(&cfg, &scenario).unwrap();
            ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(1_000_000).unwrap(), io)
                .unwrap()
        };
        let mut used = new();
        stream(&mut used, 30_000);
        used.enter_safe_state();
        assert!(used.safe_cause().is_some());
        used.reset();
        *used.io_mut() = PlantIo::new(&cfg, &scenario).unwrap();
        assert_eq!((used.tick(), used.safe_cause(), used.held()), (0, None, 0));
        let mut fresh = new();
        // 200 000 ticks: past the load step at 3 s.
        assert_eq!(stream(&mut used, 200_000), stream(&mut fresh, 200_000), "{kind:?}");
    }
}
