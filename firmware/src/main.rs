//! The ddwmr closed loop as Cortex-M firmware, run under QEMU by `scripts/firmware.sh`.
//!
//! The controller runs in the SysTick interrupt, one base tick (20 µs of the 50 kHz loop) per
//! interrupt, as a [`ControlTask`] talking to the world through the core's `Sensors`/`Actuators`
//! seam. Here the world is the simulated plant ([`PlantIo`]); on a board the same task runs
//! over the user's ADC/encoder/PWM drivers instead (see `docs/firmware.md`).
//!
//! It reports over semihosting, one line per fact (the script parses them):
//! - `hash SCENARIO CONTROLLER RATE_HZ TICKS HEX`: the [`RecordHash`] of every field of every
//!   tick of the run, built by the core's [`ControlTask::record`] (the host and the Python wheel
//!   hash `Simulation::step`'s records with the same function; they must agree);
//! - `hash-prototype all nominal CONTROLLER RATE_HZ TICKS HEX`: the same for the prototype
//!   hardware (its sensors through the core's measurement chain, its power stage);
//! - `run …`, `run-prototype …`, `levels …`, `stack …`, `sizes …`: instruction counts and memory.
//!
//! Instructions are counted with SysTick: under `qemu -icount shift=0` the emulated core runs
//! one instruction per virtual nanosecond, so the SysTick counter (fed by the board's 25 MHz or
//! 20 MHz clock) moves once per 40 or 50 instructions; [`meter`] measures that ratio at start-up.
//!
//! - `board …`: the whole task as a board runs it (watchdog, the seam's conversions,
//!   controller, reference robot), its plant stepped outside the measurement.
//!
//! Semihosting command-line words select a mode: `ticks=N` (ticks per run, default 100 000 =
//! 2 s; 175 000 = 3.5 s reaches past the first load/supply step at 3 s), `period=N` (timer
//! period in instructions, default 80 000), `f32` (the single-precision controller and
//! reference robot instead of the double-precision ones; the plant is `f64` either way),
//! `scenario=NAME` (only that built-in scenario's runs; default all three),
//! `config-error` (build a task with rate_hz = 0: must print the error and exit non-zero),
//! `panic` (must exit non-zero). A panic, a configuration error, a hard fault or a timer overrun
//! ends QEMU with exit code 1.
//!
//! The controller's step and the board task's step are the functions
//! `ddwmr_controller_step_{f64,f32}` and `ddwmr_board_task_step_{f64,f32}` (never inlined, not
//! mangled), so that `scripts/firmware.sh` can disassemble exactly the code it times.

#![no_std]
#![no_main]

mod meter;
mod report;
mod stack;

use core::cell::RefCell;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicBool, Ordering};

use cortex_m::interrupt::{free, Mutex};
use cortex_m::peripheral::{SCB, SYST};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use ddwmr_core::pose::{Pose, Trig};
use ddwmr_core::reference::{Precision, TaskReference};
use ddwmr_core::runtime::task::Outcome;
use ddwmr_core::trajectory::RefSample;
use ddwmr_core::{
    Actuators, Command, ConfigError, ControlTask, Controller, ControllerKind, Measurement, Plant, PlantIo,
    PowerStage, RecordHash, Scenario, SensorConfig, Sensors, SimConfig, Watchdog,
};

use meter::{Calibration, Meter, Stats};
use report::{fail, println};

/// Base rate of the loop, Hz.
const RATE_HZ: f64 = 50_000.0;
/// Base period in ns (the time the watchdog sees per tick).
const PERIOD_NS: u64 = 20_000;
/// SysTick period in instructions. QEMU's core runs one instruction per virtual ns, so a real
/// 50 kHz interrupt would leave 20 000 instructions per tick: enough for the M7 (about 1 000) but
/// not for the cores that compute double precision in software (about 31 000). The emulated timer
/// fires every 80 000 instructions instead; each interrupt still runs exactly one 20 µs tick. On a
/// board the reload is core_clock / rate (docs/firmware.md).
const PERIOD_INSNS: u32 = 80_000;
/// Watchdog timeout: 50 ticks without a valid measurement latch the safe state.
const WATCHDOG_NS: u64 = 1_000_000;
/// Ticks of the thread-mode run that times the controller and the plant separately.
const LEVEL_TICKS: u64 = 25_000;
/// Ticks per closed-loop run unless `ticks=N` says otherwise (2 s at 50 kHz).
const DEFAULT_TICKS: u64 = 100_000;

/// The closed loop of either precision (the handler steps whichever it is given).
// Both variants are ~53 KB (they differ by the controller's 416 bytes) and there is no heap.
#[allow(clippy::large_enum_variant)]
enum Task {
    Double(ControlTask<PlantIo>),
    Single(ControlTask<PlantIo, f32>),
}

impl Task {
    #[inline(always)]
    fn tick(&self) -> u64 {
        match self {
            Task::Double(t) => t.tick(),
            Task::Single(t) => t.tick(),
        }
    }

    fn safe(&self) -> bool {
        match self {
            Task::Double(t) => t.safe_cause().is_some(),
            Task::Single(t) => t.safe_cause().is_some(),
        }
    }
}

/// The task of precision `R` in a [`Task`].
trait Wrap: Precision {
    fn wrap(t: ControlTask<PlantIo, Self>) -> Task;
}

impl Wrap for f64 {
    fn wrap(t: ControlTask<PlantIo, f64>) -> Task {
        Task::Double(t)
    }
}

impl Wrap for f32 {
    fn wrap(t: ControlTask<PlantIo, f32>) -> Task {
        Task::Single(t)
    }
}

/// A closed-loop run handed to the SysTick handler.
struct Run {
    task: Task,
    hash: RecordHash,
    left: u64,
    meter: Meter,
    /// Instructions of `ControlTask::step` (read sensors, control, write actuators).
    step: Stats,
    /// Instructions of `ControlTask::record` + `RecordHash::push`.
    record: Stats,
    overruns: u32,
}

/// The run the handler steps (a reference, so that the static is zero and lives in .bss; the run
/// itself lives in `main`'s `RUN_MEM`).
static RUN: Mutex<RefCell<Option<&'static mut Run>>> = Mutex::new(RefCell::new(None));
static DONE: AtomicBool = AtomicBool::new(false);

/// The control loop: one tick per interrupt.
#[exception]
fn SysTick() {
    free(|cs| {
        let mut slot = RUN.borrow(cs).borrow_mut();
        let Some(run) = slot.as_mut() else { return };
        if run.left == 0 {
            return;
        }
        let now_ns = run.task.tick() * PERIOD_NS;
        // Each arm times the step alone (the match is outside the readings).
        let (a, b, c) = match &mut run.task {
            Task::Double(t) => {
                let a = run.meter.now();
                t.step(now_ns);
                let b = run.meter.now();
                run.hash.push(&t.record());
                (a, b, run.meter.now())
            }
            Task::Single(t) => {
                let a = run.meter.now();
                t.step(now_ns);
                let b = run.meter.now();
                run.hash.push(&t.record());
                (a, b, run.meter.now())
            }
        };
        run.step.add(run.meter.insns(a, b));
        run.record.add(run.meter.insns(b, c));
        if SCB::is_pendst_pending() {
            run.overruns += 1;
        }
        run.left -= 1;
        if run.left == 0 {
            DONE.store(true, Ordering::Release);
        }
    });
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    fail(format_args!("hard fault at pc {:#010x}", ef.pc()))
}

#[entry]
fn main() -> ! {
    // Storage for the run (uninitialised, so in .bss); cortex-m-rt hands it over as &'static mut.
    static mut RUN_MEM: MaybeUninit<Run> = MaybeUninit::uninit();
    stack::paint_below_sp();
    let mut mem = Memory::Empty(RUN_MEM);
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail(format_args!("peripherals taken")));
    let cal = Calibration::measure(&mut cp.SYST);
    let cmd = report::Cmdline::read();
    if cmd.has("panic") {
        // A bug in the firmware must end the run with a failure, not hang it.
        let ticks: [u64; 0] = [];
        let i = core::hint::black_box(0usize);
        println(format_args!("indexing an empty table: {}", ticks[i]));
    }
    if cmd.has("config-error") {
        let mut cfg = SimConfig::paper(ControllerKind::Switched, 0.0);
        cfg.controller.rate_hz = core::hint::black_box(0.0);
        let _ = build(&cfg, &Scenario::nominal()).unwrap_or_else(|e| config_error(e));
        fail(format_args!("rate_hz = 0 was accepted"));
    }
    let ticks = cmd.value("ticks").unwrap_or(DEFAULT_TICKS);
    let period = cmd.value("period").map_or(PERIOD_INSNS, |p| p.clamp(1_000, 100_000_000) as u32);
    let single = cmd.has("f32");
    println(format_args!(
        "ddwmr-firmware insns_per_count={} meter_overhead={} rate_hz={} period_insns={} ticks={} precision={}",
        cal.insns_per_count,
        cal.overhead,
        RATE_HZ,
        period,
        ticks,
        if single { "f32" } else { "f64" }
    ));
    println(format_args!(
        "sizes task={} controller={} plant={} plant_io={} board_task={}",
        if single {
            core::mem::size_of::<ControlTask<PlantIo, f32>>()
        } else {
            core::mem::size_of::<ControlTask<PlantIo>>()
        },
        if single { core::mem::size_of::<Controller<f32>>() } else { core::mem::size_of::<Controller>() },
        core::mem::size_of::<Plant>(),
        core::mem::size_of::<PlantIo>(),
        if single {
            core::mem::size_of::<ControlTask<Slot, f32>>()
        } else {
            core::mem::size_of::<ControlTask<Slot>>()
        },
    ));

    let only = cmd.text("scenario");
    if let Some(name) = only {
        if Scenario::builtin(name).is_none() {
            fail(format_args!("no scenario {name}"));
        }
    }
    let mut isr_stack = 0;
    for name in ddwmr_core::scenario::BUILTIN.into_iter().filter(|n| only.is_none_or(|o| o == *n)) {
        let scenario = Scenario::builtin(name).unwrap_or_else(|| fail(format_args!("no scenario {name}")));
        for kind in [ControllerKind::Switched, ControllerKind::Average] {
            let run = (name, &scenario, kind);
            if single {
                closed_loop::<f32>(&mut cp.SYST, &cal, period, &mut mem, run, ticks, &mut isr_stack, false);
            } else {
                closed_loop::<f64>(&mut cp.SYST, &cal, period, &mut mem, run, ticks, &mut isr_stack, false);
            }
        }
    }
    // The prototype hardware (its sensors through the core's measurement chain, its power
    // stage): tests/golden/prototype_hashes.json, hardware "all". The chain and the diode stage
    // cost more than a tick of the ideal loop in software double precision: a longer timer.
    // The double-precision controller's golden runs, so not in the single-precision build.
    let nominal = Scenario::nominal();
    for kind in [ControllerKind::Switched, ControllerKind::Average].into_iter().filter(|_| !single) {
        let p = period.saturating_mul(PROTOTYPE_PERIOD_FACTOR);
        let run = ("nominal", &nominal, kind);
        closed_loop::<f64>(&mut cp.SYST, &cal, p, &mut mem, run, PROTOTYPE_TICKS, &mut isr_stack, true);
    }
    let free_running = Meter::free_running(&mut cp.SYST, &cal);
    for kind in [ControllerKind::Switched, ControllerKind::Average] {
        let l = if single { levels::<f32>(&free_running, kind) } else { levels::<f64>(&free_running, kind) };
        let o = cal.overhead;
        println(format_args!(
            "levels {} controller_mean={:.1} controller_max={} plant_mean={:.1} plant_max={} \
             new_controller={} new_plant={} ticks={LEVEL_TICKS}",
            controller_name(kind),
            l.ctrl.mean(o),
            l.ctrl.max,
            l.plant.mean(o),
            l.plant.max,
            l.new_ctrl,
            l.new_plant,
        ));
        println(format_args!(
            "board {} task_mean={:.1} task_max={} new_task={} ticks={LEVEL_TICKS}",
            controller_name(kind),
            l.board.mean(o),
            l.board.max,
            l.new_board,
        ));
    }
    println(format_args!(
        "stack high_water={} isr={} painted={}",
        stack::high_water(),
        isr_stack,
        stack::painted()
    ));
    println(format_args!("done"));
    report::exit_success()
}

/// The golden prototype runs' length (2 s) and noise seed (tests/golden/prototype_hashes.json).
const PROTOTYPE_TICKS: u64 = 100_000;
const PROTOTYPE_SEED: u64 = 1;
/// Timer period of the prototype runs, in multiples of the ideal runs'.
const PROTOTYPE_PERIOD_FACTOR: u32 = 4;

/// The paper's configuration with the prototype's sensors (seed [`PROTOTYPE_SEED`]) and power
/// stage.
fn prototype_config(kind: ControllerKind) -> SimConfig {
    SimConfig {
        sensors: SensorConfig::prototype(),
        power_stage: PowerStage::prototype(),
        seed: PROTOTYPE_SEED,
        ..SimConfig::paper(kind, RATE_HZ)
    }
}

fn controller_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Switched => "switched",
        ControllerKind::Average => "average",
    }
}

fn watchdog() -> Watchdog {
    Watchdog::new(WATCHDOG_NS).unwrap_or_else(|e| config_error(e))
}

/// The closed loop of `cfg` on `scenario`, through the I/O seam.
fn build(cfg: &SimConfig, scenario: &Scenario) -> Result<ControlTask<PlantIo>, ConfigError> {
    let io = PlantIo::new(cfg, scenario)?;
    ControlTask::new(&cfg.controller, &scenario.trajectory, watchdog(), io)
}

fn config_error(e: ConfigError) -> ! {
    fail(format_args!("configuration error: {e}"))
}

/// One closed-loop run of `kind` on `scenario` in the SysTick handler: builds it (timing `new()`),
/// runs it and prints its hash and figures. Not inlined, so that its frame (the run is built on
/// the stack before it moves to static memory) is not added to `main`'s.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn closed_loop<R: Wrap>(
    syst: &mut SYST,
    cal: &Calibration,
    period: u32,
    mem: &mut Memory,
    (name, scenario, kind): (&str, &Scenario, ControllerKind),
    ticks: u64,
    isr_stack: &mut usize,
    prototype: bool,
) {
    let cfg = if prototype { prototype_config(kind) } else { SimConfig::paper(kind, RATE_HZ) };
    let free_running = Meter::free_running(syst, cal);
    let a = free_running.now();
    let io = PlantIo::new(&cfg, scenario).unwrap_or_else(|e| config_error(e));
    let b = free_running.now();
    let task =
        ControlTask::<PlantIo, R>::with_precision(&cfg.controller, &scenario.trajectory, watchdog(), io)
            .unwrap_or_else(|e| config_error(e));
    let c = free_running.now();
    let (new_io, new_task) = (free_running.insns(a, b), free_running.insns(b, c));
    let run = run_in_interrupt(syst, cal, period, mem, R::wrap(task), ticks, isr_stack);
    let ctrl = controller_name(kind);
    let tag = if prototype { "hash-prototype all " } else { "hash " };
    println(format_args!("{tag}{name} {ctrl} {RATE_HZ} {ticks} {:016x}", run.hash.finish()));
    if prototype {
        if run.overruns > 0 {
            fail(format_args!("{} timer overruns in the prototype run", run.overruns));
        }
        println(format_args!(
            "run-prototype {name} {ctrl} loop_mean={:.1} loop_max={}",
            run.step.mean(cal.overhead),
            run.step.max
        ));
        return;
    }
    println(format_args!(
        "run {name} {ctrl} new_plant_io={new_io} new_control_task={new_task} loop_mean={:.1} \
         loop_max={} record_hash_mean={:.1} overruns={} safe={}",
        run.step.mean(cal.overhead),
        run.step.max,
        run.record.mean(cal.overhead),
        run.overruns,
        run.task.safe(),
    ));
    if run.overruns > 0 {
        fail(format_args!("{} timer overruns: the instruction counts are invalid", run.overruns));
    }
    if run.task.safe() {
        fail(format_args!("the task entered the safe state"));
    }
}

/// Where the run lives: `main`'s static storage, first uninitialised, then holding the last run.
enum Memory {
    Empty(&'static mut MaybeUninit<Run>),
    Full(&'static mut Run),
    /// Only while the handler has it.
    Lent,
}

/// Hands `task` to the SysTick handler for `ticks` ticks and waits; returns the finished run
/// (it stays in `mem`). `isr_stack` keeps the deepest stack the handler used below this
/// function's frame.
#[inline(never)]
fn run_in_interrupt<'m>(
    syst: &mut SYST,
    cal: &Calibration,
    period_insns: u32,
    mem: &'m mut Memory,
    task: Task,
    ticks: u64,
    isr_stack: &mut usize,
) -> &'m Run {
    let meter = Meter::periodic(syst, cal, period_insns);
    let new = Run {
        task,
        hash: RecordHash::new(),
        left: ticks,
        meter,
        step: Stats::default(),
        record: Stats::default(),
        overruns: 0,
    };
    let run: &'static mut Run = match core::mem::replace(mem, Memory::Lent) {
        Memory::Empty(m) => m.write(new),
        Memory::Full(r) => {
            *r = new;
            r
        }
        Memory::Lent => fail(format_args!("run storage lent twice")),
    };
    free(|cs| *RUN.borrow(cs).borrow_mut() = Some(run));
    DONE.store(false, Ordering::Release);
    let sp = stack::paint_below_sp();
    syst.enable_interrupt();
    while !DONE.load(Ordering::Acquire) {
        cortex_m::asm::wfi();
    }
    syst.disable_interrupt();
    *isr_stack = (*isr_stack).max(stack::used_below(sp));
    let run = free(|cs| RUN.borrow(cs).borrow_mut().take()).unwrap_or_else(|| fail(format_args!("run lost")));
    *mem = Memory::Full(run);
    match mem {
        Memory::Full(r) => r,
        _ => fail(format_args!("run storage lost")),
    }
}

/// What [`levels`] measured.
struct Levels {
    /// `Controller::update_with_trig` alone.
    ctrl: Stats,
    /// `Plant::step` alone.
    plant: Stats,
    /// `ControlTask::step` over a [`Slot`] (the whole task as on a board, without the plant).
    board: Stats,
    new_ctrl: u64,
    new_plant: u64,
    new_board: u64,
}

/// The I/O of a board task: the measurement the drivers would deliver, the command they
/// would apply. Here filled from and applied to the simulated plant outside the measurement.
#[derive(Clone, Copy, PartialEq)]
struct Slot {
    m: Option<Measurement>,
    trig: Option<Trig>,
    cmd: Command,
}

impl Sensors for Slot {
    #[inline]
    fn read(&mut self) -> Option<Measurement> {
        self.m.take()
    }
    #[inline]
    fn heading_trig(&self) -> Option<Trig> {
        self.trig
    }
}

impl Actuators for Slot {
    #[inline]
    fn write(&mut self, cmd: &Command) {
        self.cmd = *cmd;
    }
}

/// One controller step in double precision: the code `scripts/firmware.sh` disassembles and
/// [`levels`] times.
#[no_mangle]
#[inline(never)]
fn ddwmr_controller_step_f64(
    c: &mut Controller,
    m: &Measurement,
    trig: Trig,
    pose_ref: &Pose,
    ref_trig: Trig,
    refs: &RefSample,
) -> [f64; 2] {
    c.update_with_trig(m, trig, pose_ref, ref_trig, refs).u
}

/// One controller step in single precision (see [`ddwmr_controller_step_f64`]).
#[no_mangle]
#[inline(never)]
fn ddwmr_controller_step_f32(
    c: &mut Controller<f32>,
    m: &Measurement<f32>,
    trig: Trig<f32>,
    pose_ref: &Pose<f32>,
    ref_trig: Trig<f32>,
    refs: &RefSample<f32>,
) -> [f32; 2] {
    c.update_with_trig(m, trig, pose_ref, ref_trig, refs).u
}

/// One board-task step in double precision: read, watchdog, controller, reference robot,
/// write (see [`levels`]).
#[no_mangle]
#[inline(never)]
fn ddwmr_board_task_step_f64(t: &mut ControlTask<Slot>, now_ns: u64) -> Outcome {
    t.step(now_ns)
}

/// One board-task step in single precision (see [`ddwmr_board_task_step_f64`]).
#[no_mangle]
#[inline(never)]
fn ddwmr_board_task_step_f32(t: &mut ControlTask<Slot, f32>, now_ns: u64) -> Outcome {
    t.step(now_ns)
}

/// The timed steps of precision `R`.
trait Steps: Precision {
    fn controller_step(
        c: &mut Controller<Self>,
        m: &Measurement<Self>,
        trig: Trig<Self>,
        pose_ref: &Pose<Self>,
        ref_trig: Trig<Self>,
        refs: &RefSample<Self>,
    ) -> [Self; 2];
    fn board_step(t: &mut ControlTask<Slot, Self>, now_ns: u64) -> Outcome;
}

impl Steps for f64 {
    #[inline(always)]
    fn controller_step(
        c: &mut Controller,
        m: &Measurement,
        trig: Trig,
        pose_ref: &Pose,
        ref_trig: Trig,
        refs: &RefSample,
    ) -> [f64; 2] {
        ddwmr_controller_step_f64(c, m, trig, pose_ref, ref_trig, refs)
    }
    #[inline(always)]
    fn board_step(t: &mut ControlTask<Slot>, now_ns: u64) -> Outcome {
        ddwmr_board_task_step_f64(t, now_ns)
    }
}

impl Steps for f32 {
    #[inline(always)]
    fn controller_step(
        c: &mut Controller<f32>,
        m: &Measurement<f32>,
        trig: Trig<f32>,
        pose_ref: &Pose<f32>,
        ref_trig: Trig<f32>,
        refs: &RefSample<f32>,
    ) -> [f32; 2] {
        ddwmr_controller_step_f32(c, m, trig, pose_ref, ref_trig, refs)
    }
    #[inline(always)]
    fn board_step(t: &mut ControlTask<Slot, f32>, now_ns: u64) -> Outcome {
        ddwmr_board_task_step_f32(t, now_ns)
    }
}

/// The controller, the plant and the board task timed apart, in thread mode, on the nominal
/// scenario: the loop of `ControlTask` written out, each part between its own readings. The
/// controller gets its inputs already in its precision (the conversion is the seam's, timed
/// with the board task) and its reference from a reference robot of its precision, advanced
/// outside the readings.
#[inline(never)]
fn levels<R: Steps>(m: &Meter, kind: ControllerKind) -> Levels {
    let cfg = SimConfig::paper(kind, RATE_HZ);
    let scenario = Scenario::nominal();
    let traj = scenario.trajectory;
    let a = m.now();
    let mut ctrl = Controller::<R>::with_precision(&cfg.controller).unwrap_or_else(|e| config_error(e));
    let b = m.now();
    let mut plant =
        Plant::new(cfg.plant, cfg.truth, RATE_HZ, cfg.initial_pose).unwrap_or_else(|e| config_error(e));
    let c = m.now();
    let slot = Slot { m: None, trig: None, cmd: Command::SAFE };
    let mut board = ControlTask::<Slot, R>::with_precision(&cfg.controller, &traj, watchdog(), slot)
        .unwrap_or_else(|e| config_error(e));
    let d = m.now();
    let (new_ctrl, new_plant, new_board) = (m.insns(a, b), m.insns(b, c), m.insns(c, d));
    let mut reference = R::Reference::start(&traj, plant.dt());
    let (mut sc, mut sp) = (Stats::default(), Stats::default());
    for k in 0..LEVEL_TICKS {
        let meas = Measurement::from(&plant.state()).cast::<R>();
        let trig = plant.heading_trig().cast::<R>();
        let (pose_ref, ref_trig, refs) = (reference.pose(), reference.trig(), reference.now());
        let a = m.now();
        let u = R::controller_step(&mut ctrl, &meas, trig, &pose_ref, ref_trig, &refs);
        let b = m.now();
        plant.step(u.map(|x| x.to_f64()));
        let c = m.now();
        sc.add(m.insns(a, b));
        sp.add(m.insns(b, c));
        reference.advance(k + 1);
    }
    if ctrl.signals().fault {
        fail(format_args!("the controller faulted in the level run"));
    }
    // The board task over the same plant, restarted.
    plant.reset(cfg.initial_pose);
    let mut sb = Stats::default();
    for k in 0..LEVEL_TICKS {
        let io = board.io_mut();
        io.m = Some(Measurement::from(&plant.state()));
        io.trig = Some(plant.heading_trig());
        let a = m.now();
        R::board_step(&mut board, k * PERIOD_NS);
        let b = m.now();
        sb.add(m.insns(a, b));
        plant.step(board.io().cmd.u);
    }
    if board.safe_cause().is_some() {
        fail(format_args!("the board task entered the safe state: {:?}", board.safe_cause()));
    }
    Levels { ctrl: sc, plant: sp, board: sb, new_ctrl, new_plant, new_board }
}
