//! Instruction counting with SysTick under `qemu -icount shift=0`.
//!
//! There the emulated core retires exactly one instruction per virtual nanosecond and SysTick,
//! on the core clock, decrements once per clock period: 40 instructions per count on the MPS2
//! boards (25 MHz), 50 on the AN505 (20 MHz). [`Calibration::measure`] finds that ratio with a
//! loop of known length, so counts convert to instructions whatever the board. One reading is
//! exact to ±1 count; means over many ticks are exact to a fraction of an instruction.
//! On silicon the same counter counts core cycles instead (instructions are not cycles).

use core::sync::atomic::{compiler_fence, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// Largest SysTick reload (24 bits).
const MAX_RELOAD: u32 = 0x00FF_FFFF;

/// How SysTick counts relate to instructions on this machine.
#[derive(Clone, Copy)]
pub struct Calibration {
    /// Instructions per SysTick count.
    pub insns_per_count: u32,
    /// Instructions of one reading pair (`now(); now()`) with nothing between, as a mean.
    pub overhead: f64,
}

impl Calibration {
    /// Runs a loop of 2 × 1 000 000 instructions (`subs`, `bne`) and an empty measurement 4 096
    /// times with SysTick free-running.
    pub fn measure(syst: &mut SYST) -> Self {
        let m = Meter::configure(syst, MAX_RELOAD, 1);
        let n: u32 = 1_000_000;
        let a = m.now();
        // SAFETY: a register-only countdown loop; touches no memory.
        unsafe {
            core::arch::asm!("1:", "subs {0}, #1", "bne 1b", inout(reg) n => _, options(nomem, nostack))
        };
        let b = m.now();
        let counts = m.counts(a, b);
        // Round to the nearest whole ratio: the few set-up instructions are below one count.
        let insns_per_count = (2 * n + counts / 2) / counts.max(1);
        let mut sum = 0u64;
        for _ in 0..4096 {
            let a = m.now();
            let b = m.now();
            sum += u64::from(m.counts(a, b));
        }
        let overhead = sum as f64 * f64::from(insns_per_count) / 4096.0;
        Self { insns_per_count, overhead }
    }
}

/// SysTick read as a down-counter of `reload + 1` counts per wrap.
pub struct Meter {
    modulus: u32,
    insns_per_count: u32,
}

impl Meter {
    fn configure(syst: &mut SYST, reload: u32, insns_per_count: u32) -> Self {
        syst.disable_interrupt();
        syst.disable_counter();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(reload);
        syst.clear_current();
        syst.enable_counter();
        Self { modulus: reload + 1, insns_per_count }
    }

    /// Free-running over 2²⁴ counts (0.67 × 10⁹ instructions at 40 per count), no interrupt:
    /// for intervals in thread mode.
    pub fn free_running(syst: &mut SYST, cal: &Calibration) -> Self {
        Self::configure(syst, MAX_RELOAD, cal.insns_per_count)
    }

    /// Wraps every `period_insns` instructions (the caller enables the interrupt): the control
    /// loop's timer; intervals within one period.
    pub fn periodic(syst: &mut SYST, cal: &Calibration, period_insns: u32) -> Self {
        let counts = (period_insns / cal.insns_per_count).clamp(2, MAX_RELOAD + 1);
        Self::configure(syst, counts - 1, cal.insns_per_count)
    }

    /// The counter now. The fences keep the compiler from moving memory accesses of the
    /// measured code across the reading.
    #[inline(always)]
    pub fn now(&self) -> u32 {
        compiler_fence(Ordering::SeqCst);
        let v = SYST::get_current();
        compiler_fence(Ordering::SeqCst);
        v
    }

    /// Counts from reading `a` to the later reading `b` (at most one wrap apart).
    #[inline(always)]
    pub fn counts(&self, a: u32, b: u32) -> u32 {
        if a >= b {
            a - b
        } else {
            a + self.modulus - b
        }
    }

    /// Instructions from `a` to `b`, to within one count.
    pub fn insns(&self, a: u32, b: u32) -> u64 {
        u64::from(self.counts(a, b)) * u64::from(self.insns_per_count)
    }
}

/// Mean and maximum of per-tick instruction counts.
#[derive(Default, Clone, Copy)]
pub struct Stats {
    sum: u64,
    n: u64,
    /// Largest sample, instructions (to within one count).
    pub max: u64,
}

impl Stats {
    /// Adds one sample.
    #[inline(always)]
    pub fn add(&mut self, insns: u64) {
        self.sum += insns;
        self.n += 1;
        self.max = self.max.max(insns);
    }

    /// Mean sample minus the measurement's own `overhead`.
    pub fn mean(&self, overhead: f64) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum as f64 / self.n as f64 - overhead
        }
    }
}
