//! Golden record hashes (`tests/golden/record_hashes.json` at the repository root): the
//! fingerprint ([`RecordHash`]) of every field of every tick of the paper's six runs. The same
//! file is checked against the Python wheel (`tests/test_record_hashes.py`), the C API
//! (`crates/ddwmr-ffi/tests/c_api.rs`) and the Cortex-M firmware under QEMU
//! (`scripts/firmware.sh`); equal hashes everywhere mean the same bits everywhere.
//!
//! Run with and without `std` (`cargo test -p ddwmr-core --no-default-features`): the float
//! maths are the libm crate either way, so both must match the one file.
//!
//! `runs_f32` holds the same runs with the single-precision controller and reference robot
//! (`ControlTask<PlantIo, f32>`, `Simulation<f32>`): `hash` is the task's record stream (what the
//! Cortex-M4F and M33 firmware and the C API run), `simulation_hash` the simulation's, whose
//! records carry the `f64` reference pose instead of the controller's own (every other field is
//! the task's, tick for tick: checked here).
//!
//! To regenerate the file after a deliberate change of the closed loop's results:
//! `DDWMR_BLESS=1 cargo test --release -p ddwmr-core --test golden` (then commit it and say why).

use ddwmr_core::{
    ControlTask, ControllerKind, PlantIo, Record, RecordHash, Scenario, SimConfig, Simulation, Watchdog,
};
use serde_json::{json, Value};

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/golden/record_hashes.json");
/// 2 s (what the Cortex-M4F and M33 firmware runs), 3.5 s (the Cortex-M7's: past the first
/// load/supply step at 3 s) and the whole 16.8 s trajectory.
const TICKS: [u64; 3] = [100_000, 175_000, 840_000];
const RATE_HZ: f64 = 50_000.0;

fn kinds() -> [(ControllerKind, &'static str); 2] {
    [(ControllerKind::Switched, "switched"), (ControllerKind::Average, "average")]
}

/// The hashes of the simulation's record stream after each of `checkpoints` ticks (increasing).
fn simulation_hashes(kind: ControllerKind, scenario: &Scenario, checkpoints: &[u64]) -> Vec<u64> {
    let mut sim = Simulation::new(SimConfig::paper(kind, RATE_HZ), scenario).unwrap();
    let mut h = RecordHash::new();
    let mut out = Vec::new();
    for &n in checkpoints {
        while sim.tick() < n {
            h.push(&sim.step());
        }
        out.push(h.finish());
    }
    out
}

fn task(kind: ControllerKind, scenario: &Scenario) -> ControlTask<PlantIo> {
    let cfg = SimConfig::paper(kind, RATE_HZ);
    let io = PlantIo::new(&cfg, scenario).unwrap();
    ControlTask::new(&cfg.controller, &scenario.trajectory, Watchdog::new(1_000_000).unwrap(), io).unwrap()
}

fn golden() -> Vec<Value> {
    let text = std::fs::read_to_string(FILE).unwrap_or_else(|e| panic!("{FILE}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap();
    v["runs"].as_array().expect("a \"runs\" array").clone()
}

fn golden_f32() -> Vec<Value> {
    let text = std::fs::read_to_string(FILE).unwrap_or_else(|e| panic!("{FILE}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap();
    v["runs_f32"].as_array().expect("a \"runs_f32\" array").clone()
}

fn entry<'a>(runs: &'a [Value], scenario: &str, controller: &str, ticks: u64) -> &'a Value {
    let e = runs
        .iter()
        .find(|r| r["scenario"] == scenario && r["controller"] == controller && r["ticks"] == ticks)
        .unwrap_or_else(|| panic!("no golden entry for {scenario}/{controller}/{ticks}"));
    assert_eq!(e["rate_hz"].as_f64(), Some(RATE_HZ));
    e
}

fn hex(v: &Value) -> u64 {
    u64::from_str_radix(v.as_str().unwrap(), 16).unwrap()
}

fn lookup(runs: &[Value], scenario: &str, controller: &str, ticks: u64) -> u64 {
    hex(&entry(runs, scenario, controller, ticks)["hash"])
}

/// The single-precision task and simulation of one run, in lockstep: every field of every
/// record is the same but the reference pose (the task's own f32 one, the simulation's f64
/// one), which agree to within `tol`. Returns (task hash, simulation hash) at each checkpoint.
fn single_precision_hashes(
    kind: ControllerKind,
    scenario: &Scenario,
    checkpoints: &[u64],
) -> Vec<(u64, u64)> {
    let cfg = SimConfig::paper(kind, RATE_HZ);
    let mut sim = Simulation::<f32>::with_precision(cfg, scenario).unwrap();
    let io = PlantIo::new(&cfg, scenario).unwrap();
    let wd = Watchdog::new(1_000_000).unwrap();
    let mut t =
        ControlTask::<PlantIo, f32>::with_precision(&cfg.controller, &scenario.trajectory, wd, io).unwrap();
    let (mut ht, mut hs) = (RecordHash::new(), RecordHash::new());
    let mut out = Vec::new();
    let mut worst = 0.0f64;
    for k in 0..*checkpoints.last().unwrap() {
        let r = sim.step();
        t.step(k * 20_000);
        let q = t.record();
        let (a, b) = (r.pose_ref, q.pose_ref);
        worst = worst.max((a.x - b.x).abs().max((a.y - b.y).abs()).max((a.phi - b.phi).abs()));
        assert_eq!(Record { pose_ref: a, ..q }, r, "tick {k}: the records differ beyond the reference pose");
        ht.push(&q);
        hs.push(&r);
        if checkpoints.contains(&(k + 1)) {
            out.push((ht.finish(), hs.finish()));
        }
    }
    // The f32 reference robot against the f64 one over the run (m and rad).
    assert!(worst < 2e-6, "{kind:?}: the f32 reference pose is {worst:e} from the f64 one");
    out
}

fn computed_f32() -> Vec<(&'static str, &'static str, u64, (u64, u64))> {
    let mut computed = Vec::new();
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).unwrap();
        for (kind, ctrl) in kinds() {
            for (n, h) in TICKS.iter().zip(single_precision_hashes(kind, &scenario, &TICKS)) {
                computed.push((name, ctrl, *n, h));
            }
        }
    }
    computed
}

#[test]
fn simulation_matches_the_golden_hashes() {
    let mut computed = Vec::new();
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).unwrap();
        for (kind, ctrl) in kinds() {
            for (n, h) in TICKS.iter().zip(simulation_hashes(kind, &scenario, &TICKS)) {
                computed.push((name, ctrl, *n, h));
            }
        }
    }
    if std::env::var_os("DDWMR_BLESS").is_some() {
        // One run per line (scenario, controller, rate, ticks, hash) so diffs stay readable.
        let runs: Vec<String> = computed
            .iter()
            .map(|(s, c, n, h)| {
                format!(
                    r#"    {{"scenario": "{s}", "controller": "{c}", "rate_hz": {RATE_HZ}, "ticks": {n}, "hash": "{h:016x}"}}"#
                )
            })
            .collect();
        let runs_f32: Vec<String> = computed_f32()
            .iter()
            .map(|(s, c, n, (h, hs))| {
                format!(
                    r#"    {{"scenario": "{s}", "controller": "{c}", "rate_hz": {RATE_HZ}, "ticks": {n}, "hash": "{h:016x}", "simulation_hash": "{hs:016x}"}}"#
                )
            })
            .collect();
        let about = "RecordHash (FNV-1a over 64-bit words of every Record field, crates/ddwmr-core/src/hash.rs) \
                     of the paper's six closed-loop runs (SimConfig::paper, built-in scenarios) from t = 0 over \
                     `ticks` base ticks. Checked by crates/ddwmr-core/tests/golden.rs (host, with and without \
                     std), tests/test_record_hashes.py (the wheel), crates/ddwmr-ffi/tests/c_api.rs (C) and \
                     scripts/firmware.sh (Cortex-M4F, M7 and M33 under QEMU). runs_f32: the same runs with the \
                     single-precision controller and reference robot; hash = ControlTask<PlantIo, f32>::record \
                     (the C API's and the M4F/M33 firmware's stream), simulation_hash = Simulation<f32>::step \
                     (the wheel's; its records carry the f64 reference pose).";
        let doc = format!(
            "{{\n  \"about\": {},\n  \"regenerate\": {},\n  \"runs\": [\n{}\n  ],\n  \"runs_f32\": [\n{}\n  ]\n}}\n",
            json!(about),
            json!("DDWMR_BLESS=1 cargo test --release -p ddwmr-core --test golden"),
            runs.join(",\n"),
            runs_f32.join(",\n")
        );
        serde_json::from_str::<Value>(&doc).expect("valid JSON");
        std::fs::write(FILE, doc).unwrap();
        return;
    }
    let runs = golden();
    assert_eq!(runs.len(), computed.len(), "one entry per run and tick count");
    for (s, c, n, h) in computed {
        assert_eq!(format!("{h:016x}"), format!("{:016x}", lookup(&runs, s, c, n)), "{s}/{c} over {n} ticks");
    }
}

#[test]
fn single_precision_matches_the_golden_hashes() {
    if std::env::var_os("DDWMR_BLESS").is_some() {
        return; // written by simulation_matches_the_golden_hashes
    }
    let runs = golden_f32();
    let computed = computed_f32();
    assert_eq!(runs.len(), computed.len(), "one entry per run and tick count");
    for (s, c, n, (h, hs)) in computed {
        let e = entry(&runs, s, c, n);
        assert_eq!(format!("{h:016x}"), format!("{:016x}", hex(&e["hash"])), "task: {s}/{c} over {n} ticks");
        let want = hex(&e["simulation_hash"]);
        assert_eq!(format!("{hs:016x}"), format!("{want:016x}"), "simulation: {s}/{c} over {n} ticks");
    }
    // Not the double-precision runs (a mix-up of the two tables would pass otherwise).
    let f64_runs = golden();
    assert!(runs.iter().all(|r| !f64_runs.iter().any(|q| q["hash"] == r["hash"])));
}

/// The bit-for-bit claim of `ControlTask` over `PlantIo` (runtime/task.rs): its record stream,
/// built by `ControlTask::record`, is `Simulation::step`'s, tick for tick for the first ticks
/// (a readable diff if not) and by hash over whole runs.
#[test]
fn control_task_record_stream_is_the_simulation_s() {
    for name in ddwmr_core::scenario::BUILTIN {
        let scenario = Scenario::builtin(name).unwrap();
        for (kind, ctrl) in kinds() {
            let mut sim = Simulation::new(SimConfig::paper(kind, RATE_HZ), &scenario).unwrap();
            let mut t = task(kind, &scenario);
            let (mut hs, mut ht) = (RecordHash::new(), RecordHash::new());
            for k in 0..TICKS[2] {
                let r = sim.step();
                t.step(k * 20_000);
                let q = t.record();
                if k < 5_000 {
                    assert_eq!(q, r, "{name}/{ctrl} tick {k}");
                }
                hs.push(&r);
                ht.push(&q);
                if TICKS.contains(&(k + 1)) {
                    assert_eq!(ht, hs, "{name}/{ctrl} over {} ticks", k + 1);
                }
            }
        }
    }
}

/// The three scenarios agree until their first event (3 s): at 2 s the load and supply runs
/// must hash as the nominal one, at 3.5 s and over the whole run they must not.
#[test]
fn golden_scenarios_differ_only_after_their_first_event() {
    let runs = golden();
    for (_, c) in kinds() {
        let nominal = TICKS.map(|n| lookup(&runs, "nominal", c, n));
        for s in ["load-steps", "supply-steps"] {
            assert_eq!(lookup(&runs, s, c, TICKS[0]), nominal[0], "{s}/{c} before its first event");
            assert_ne!(lookup(&runs, s, c, TICKS[1]), nominal[1], "{s}/{c} half a second after it");
            assert_ne!(lookup(&runs, s, c, TICKS[2]), nominal[2], "{s}/{c} over the whole run");
        }
    }
}

/// `.ci/run` builds this test with `DDWMR_EXPECT_STD=0` and `--no-default-features`: if feature
/// unification turned `std` back on, the libm-only path would silently go untested.
#[test]
fn std_feature_is_what_the_build_asked_for() {
    let with_std = cfg!(feature = "std");
    match option_env!("DDWMR_EXPECT_STD") {
        Some("0") => assert!(!with_std, "built with std although DDWMR_EXPECT_STD=0"),
        Some("1") => assert!(with_std, "built without std although DDWMR_EXPECT_STD=1"),
        Some(other) => panic!("DDWMR_EXPECT_STD={other}: expected 0 or 1"),
        None => {}
    }
}

/// The prototype hardware's golden runs (`tests/golden/prototype_hashes.json`): the nominal
/// scenario over 2 s with the prototype's sensors (noise seed 1), alone ("sensors", what the
/// C API's closed loop runs: its plant has the ideal stage) and with the prototype's power stage
/// ("all", what the firmware runs). The records then carry what the controller saw, so the hash
/// covers the decoded measurements too. Checked here (the `Simulation` and `ControlTask` over
/// `PlantIo`), by scripts/c_api.sh (C, raw samples through `ddwmr_controller_step_raw`) and by
/// scripts/firmware.sh (Cortex-M under QEMU). Regenerate as the file above (a deliberate change
/// of the chain's results, such as its noise generator).
const PROTOTYPE_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/golden/prototype_hashes.json");
const PROTOTYPE_TICKS: u64 = 100_000;
const PROTOTYPE_SEED: u64 = 1;

fn prototype_config(kind: ControllerKind, hardware: &str) -> SimConfig {
    let stage =
        if hardware == "all" { ddwmr_core::PowerStage::prototype() } else { ddwmr_core::PowerStage::ideal() };
    SimConfig {
        sensors: ddwmr_core::SensorConfig::prototype(),
        power_stage: stage,
        seed: PROTOTYPE_SEED,
        ..SimConfig::paper(kind, RATE_HZ)
    }
}

#[test]
fn prototype_runs_match_the_golden_hashes() {
    let scenario = Scenario::nominal();
    let mut computed = Vec::new();
    for hardware in ["sensors", "all"] {
        for (kind, ctrl) in kinds() {
            let cfg = prototype_config(kind, hardware);
            let mut sim = Simulation::new(cfg, &scenario).unwrap();
            let io = PlantIo::new(&cfg, &scenario).unwrap();
            let wd = Watchdog::new(1_000_000).unwrap();
            let mut task = ControlTask::new(&cfg.controller, &scenario.trajectory, wd, io).unwrap();
            let (mut hs, mut ht) = (RecordHash::new(), RecordHash::new());
            for k in 0..PROTOTYPE_TICKS {
                let r = sim.step();
                assert!(r.measured.is_some());
                hs.push(&r);
                task.step(k * 20_000);
                ht.push(&task.record());
            }
            assert_eq!(hs.finish(), ht.finish(), "{hardware}/{ctrl}: ControlTask over PlantIo");
            computed.push((hardware, ctrl, hs.finish()));
        }
    }
    let line = |(hw, c, h): &(&str, &str, u64)| {
        format!(
            r#"    {{"hardware": "{hw}", "scenario": "nominal", "controller": "{c}", "rate_hz": {RATE_HZ}, "seed": {PROTOTYPE_SEED}, "ticks": {PROTOTYPE_TICKS}, "hash": "{h:016x}"}}"#
        )
    };
    if std::env::var_os("DDWMR_BLESS").is_some() {
        let about = "RecordHash of the nominal scenario with the prototype's sensors (SensorConfig::prototype, \
                     noise seed `seed`), alone (hardware \"sensors\") or with PowerStage::prototype (\"all\"); \
                     the records include what the controller saw. Checked by crates/ddwmr-core/tests/golden.rs, \
                     scripts/c_api.sh (\"sensors\": raw samples through the C API) and scripts/firmware.sh \
                     (\"all\", under QEMU).";
        let runs: Vec<String> = computed.iter().map(line).collect();
        let doc = format!(
            "{{\n  \"about\": {},\n  \"regenerate\": {},\n  \"runs\": [\n{}\n  ]\n}}\n",
            json!(about),
            json!("DDWMR_BLESS=1 cargo test --release -p ddwmr-core --test golden"),
            runs.join(",\n")
        );
        std::fs::write(PROTOTYPE_FILE, doc).unwrap();
        return;
    }
    let text = std::fs::read_to_string(PROTOTYPE_FILE).unwrap_or_else(|e| panic!("{PROTOTYPE_FILE}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), computed.len());
    for (hw, c, h) in &computed {
        let e = runs
            .iter()
            .find(|r| r["hardware"] == *hw && r["controller"] == *c)
            .unwrap_or_else(|| panic!("no golden entry for {hw}/{c}"));
        assert_eq!(e["hash"].as_str().unwrap(), format!("{h:016x}"), "{hw}/{c}");
    }
}
