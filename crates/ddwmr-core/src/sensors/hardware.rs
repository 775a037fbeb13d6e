//! The hardware half of the measurement chain, simulated: encoder counters, ADC converters with
//! their noise, and the sample and actuation latencies. From the plant's true state it produces
//! the [`RawSample`] a board's drivers would read.

use super::adc::Coded;
use super::delay::DelayLine;
use super::encoder::Counters;
use super::noise::Gaussian;
use super::{RawSample, SensorConfig};
use crate::error::Result;
use crate::io::Command;
use crate::plant::PlantState;
use crate::pose::Trig;
use crate::wheels::PerWheel;

/// The robot's sensor electronics and latencies. Allocation-free; constant work per
/// [`sense`](Self::sense) and [`actuate`](Self::actuate).
#[derive(Debug, Clone, PartialEq)]
pub struct Hardware {
    counters: Option<Counters>,
    /// Voltage and current converters (`None`: the value itself).
    adc: [Option<Coded>; 2],
    /// Whether any channel adds noise (the generator then runs once per tick).
    noisy: bool,
    noise: Gaussian,
    seed: u64,
    /// The sample delay line, used only with a delay.
    samples: Option<DelayLine<RawSample>>,
    /// The actuation delay line, used only with a delay.
    commands: Option<DelayLine<Command>>,
}

impl Hardware {
    /// The hardware of `cfg` (validated here) with the noise of `seed`.
    pub fn new(cfg: &SensorConfig, seed: u64) -> Result<Self> {
        let cfg = cfg.validated()?;
        let adc = [cfg.adc_v, cfg.adc_i].map(|a| a.map(|a| Coded::new(&a)));
        Ok(Self {
            counters: cfg.encoder.as_ref().map(Counters::new),
            noisy: adc.iter().flatten().any(|a| a.noise > 0.0),
            adc,
            noise: Gaussian::new(seed),
            seed,
            samples: (cfg.sample_delay > 0).then(|| DelayLine::new(cfg.sample_delay, RawSample::default())),
            commands: (cfg.actuation_delay > 0).then(|| DelayLine::new(cfg.actuation_delay, Command::SAFE)),
        })
    }

    /// Back to the start: the noise restarts from the seed, every command in flight is the safe
    /// state, and until the first sample comes through the delay the software receives the
    /// reading of the rest state `rest` (heading `trig`, wheel angles `theta`) without noise,
    /// which is returned.
    pub fn reset(&mut self, rest: &PlantState, trig: Trig, theta: [f64; 2]) -> RawSample {
        self.noise = Gaussian::new(self.seed);
        let raw = self.convert(rest, trig, theta, [0.0; 2], [0.0; 4]);
        if let Some(s) = self.samples.as_mut() {
            s.fill(raw);
        }
        if let Some(c) = self.commands.as_mut() {
            c.fill(Command::SAFE);
        }
        raw
    }

    /// The counter registers of the wheel angles `theta` (rad), if there is an encoder.
    pub fn counts(&self, theta: [f64; 2]) -> Option<[i32; 2]> {
        self.counters.map(|c| c.counts(theta))
    }

    /// Samples the true state `st` at t_k (heading trigonometry `trig`, wheel angles `theta`,
    /// their exact increments `dtheta` since the last sample, rad) and returns the raw sample the
    /// software receives on this tick (that of `sample_delay` ticks ago). Once per tick.
    #[inline]
    pub fn sense(&mut self, st: &PlantState, trig: Trig, theta: [f64; 2], dtheta: [f64; 2]) -> RawSample {
        let n = if self.noisy { self.noise.quad() } else { [0.0; 4] };
        let raw = self.convert(st, trig, theta, dtheta, n);
        match self.samples.as_mut() {
            None => raw,
            Some(line) => line.push(raw),
        }
    }

    /// What the sensors read from `st` with the standard normal samples `n` (voltages: n₀, n₁;
    /// currents: n₂, n₃).
    #[inline(always)]
    fn convert(
        &self,
        st: &PlantState,
        trig: Trig,
        theta: [f64; 2],
        dtheta: [f64; 2],
        n: [f64; 4],
    ) -> RawSample {
        let read = |c: usize, x: [f64; 2], n: [f64; 2]| match &self.adc[c & 1] {
            None => x,
            Some(a) => a.code(PerWheel(x), PerWheel(n)).0,
        };
        RawSample {
            counts: self.counters.map_or([0; 2], |c| c.counts(theta)),
            dtheta,
            v: read(0, st.v, [n[0], n[1]]),
            i: read(1, st.i, [n[2], n[3]]),
            pose: st.pose,
            trig,
            omega: st.omega,
        }
    }

    /// The command to apply on this tick, given the one chosen now (`actuation_delay` ticks
    /// later it is applied).
    #[inline]
    pub fn actuate(&mut self, cmd: Command) -> Command {
        match self.commands.as_mut() {
            None => cmd,
            Some(line) => line.push(cmd),
        }
    }
}
