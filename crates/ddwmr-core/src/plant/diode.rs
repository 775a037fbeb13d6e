//! One tick of a wheel with the diode stage: exact in discontinuous conduction.
//!
//! With u held the wheel is piecewise affine: one of the [`Topology`]s until an event function
//! ([`Exit`]) falls through 0, then the next. A tick is advanced in segments:
//!
//! - **u = 1**: the MOSFET carries the current both ways, no event can occur: one exact ZOH step.
//! - **u = 0, no event**: one exact ZOH step of the topology the tick starts in (chosen by the
//!   sign of i), accepted when a bound proves that no event function reaches 0 inside the tick
//!   ([`PairedTopologies::certified`]); the common case, a few dozen flops more than the step.
//!   Both wheels take this path together ([`step_both`]): one paired table per pair of
//!   topologies, so it is the ideal stage's step plus the bound.
//! - **otherwise** (an event, or one that cannot be excluded; or 0 < u < 1, a PWM pulse on for
//!   u·dt then off): segment by segment, each from the Taylor series of its topology
//!   ([`Series`]), its event polynomials searched by [`first_root`] for the earliest crossing,
//!   the state and the wheel-angle integral taken at that instant, the current set to exactly 0
//!   when a diode blocks. Δθ of the tick is the sum of the segments' exact integrals.
//!
//! At most [`MAX_DIODE_EVENTS`] diode events per tick are located (bounded work). Why that is
//! enough: the off-state topologies alternate conducting ↔ blocked. A conduction interval that
//! starts inside a tick starts at i = 0 with di/dt = 0 (the diode turns on exactly when its
//! voltage reaches the threshold, where the inductor voltage vanishes), so its current grows
//! like ½·i″·δ² and can only return to 0 after the output voltage's slope has reversed, which
//! takes a fraction of the converter's natural period (π√(LC) ≈ 4.7 ms for the paper's values,
//! 235 ticks at 50 kHz). So a tick sees at most conducting → blocked → conducting (2 events)
//! unless the event functions graze 0; the third is spare. A further event is not located: it
//! is counted in [`WheelStats::truncated`] and the tick ends in the topology reached (the
//! current clamped to the diode's direction). The tests check the counter stays 0.

use nalgebra::{Matrix4, Matrix4x2, RowVector2, RowVector4, SMatrix, Vector2, Vector4};

use super::expm::{expm, norm1, squarings_for};
use super::power_stage::{continuous, EventFn, Exit, PowerStage, Topology, EXITS, TOPOLOGIES};
use super::taylor::{degree_for, Series, MAX_DEGREE};
use super::wheel::{Discretisation, PairedDiscretisation, PlantModel};
use super::zero_crossing::first_root;
use crate::params::{Buck, Motor};
use crate::wheels::PerWheel;

/// Diode events located per tick per wheel (see the module documentation for why this suffices).
pub const MAX_DIODE_EVENTS: usize = 3;

/// Segments per tick: a PWM pulse's on-phase, one per located event, the last one.
const SEGMENTS: usize = MAX_DIODE_EVENTS + 2;

/// Exact ZOH of an affine topology over one tick: x⁺ = Φx + Γw and Δθ = ψ_ω·x + υ_ω·w with
/// w = [E, 1] held (the constant input carries the diodes' forward drops).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AffineDiscretisation {
    /// Φ = e^{A·dt}.
    pub phi: Matrix4<f64>,
    /// Γ = ∫₀^dt e^{Aτ}dτ·B (columns: E, 1).
    pub gamma: Matrix4x2<f64>,
    /// ω row of Ψ = ∫₀^dt e^{Aτ}dτ.
    pub psi_w: RowVector4<f64>,
    /// ω row of Υ = ∫₀^dt ∫₀^τ e^{As}ds dτ·B.
    pub ups_w: RowVector2<f64>,
}

/// The 10×10 augmented matrix M·dt: rows [A 0 B; I 0 0; 0 0 0] with B's two input columns.
pub fn augmented(a: &Matrix4<f64>, b: &Matrix4x2<f64>, dt: f64) -> SMatrix<f64, 10, 10> {
    let mut m = SMatrix::<f64, 10, 10>::zeros();
    for r in 0..4 {
        for c in 0..4 {
            m[(r, c)] = a[(r, c)] * dt;
        }
        m[(r, 8)] = b[(r, 0)] * dt;
        m[(r, 9)] = b[(r, 1)] * dt;
        m[(4 + r, r)] = dt;
    }
    m
}

impl AffineDiscretisation {
    /// From one matrix exponential of [`augmented`], with `squarings` ≥ what its norm needs.
    pub fn compute(a: &Matrix4<f64>, b: &Matrix4x2<f64>, dt: f64, squarings: u32) -> Self {
        let f = expm(&augmented(a, b, dt), squarings);
        Self {
            phi: f.fixed_view::<4, 4>(0, 0).into_owned(),
            gamma: f.fixed_view::<4, 2>(0, 8).into_owned(),
            psi_w: f.fixed_view::<1, 4>(7, 0).into_owned(),
            ups_w: f.fixed_view::<1, 2>(7, 8).into_owned(),
        }
    }

    /// Advances `x` one tick with held inputs `w`; returns the wheel-angle increment (rad).
    #[inline(always)]
    pub fn step(&self, x: &mut Vector4<f64>, w: &Vector2<f64>) -> f64 {
        let dtheta = (self.psi_w * *x)[0] + (self.ups_w * w)[0];
        *x = self.phi * *x + self.gamma * w;
        dtheta
    }
}

/// One topology's continuous matrices (for the series) and its exact one-tick step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopologyTables {
    /// A of ẋ = A·x + B·w.
    pub a: Matrix4<f64>,
    /// B (columns: E, 1).
    pub b: Matrix4x2<f64>,
    /// Exact ZOH over one tick.
    pub disc: AffineDiscretisation,
}

/// Everything one wheel's diode stage needs at one load, computed at configuration time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelTables {
    /// Per [`Topology`].
    pub topo: [TopologyTables; TOPOLOGIES],
    /// Event function per [`Exit`].
    pub exits: [EventFn; EXITS],
    /// Per exit: weights ω_j with Σ_j ω_j·|Δx_j| ≥ the deepest the event function can dip
    /// below the chord between its values at the tick's ends (see
    /// [`PairedTopologies::certified`]).
    pub dip: [RowVector4<f64>; EXITS],
    /// Balanced norm ρ = max over topologies of ‖D⁻¹AD‖₁·dt (sets the series degree).
    pub rho: f64,
}

/// Osborne balancing of A (fixed sweeps): d with D⁻¹AD's off-diagonal row and column sums equal,
/// so that norms of the scaled matrix bound the dynamics without unit-mixing slack.
fn balance(a: &Matrix4<f64>) -> [f64; 4] {
    let mut d = [1.0f64; 4];
    let mut m = *a;
    for _ in 0..8 {
        for i in 0..4 {
            let (mut r, mut c) = (0.0, 0.0);
            for j in 0..4 {
                if j != i {
                    r += m[(i, j)].abs();
                    c += m[(j, i)].abs();
                }
            }
            if r > 0.0 && c > 0.0 && r.is_finite() && c.is_finite() {
                let f = crate::math::sqrt(r / c);
                d[i] *= f;
                for j in 0..4 {
                    m[(i, j)] /= f;
                    m[(j, i)] *= f;
                }
            }
        }
    }
    d
}

/// ‖D⁻¹AD‖₁ for the diagonal `d`.
fn balanced_norm(a: &Matrix4<f64>, d: &[f64; 4]) -> f64 {
    let mut best = 0.0f64;
    for c in 0..4 {
        let mut s = 0.0;
        for r in 0..4 {
            s += (a[(r, c)] * d[c] / d[r]).abs();
        }
        best = best.max(s);
    }
    best
}

impl WheelTables {
    /// Squarings the exact steps of every topology need at load `r_load`.
    pub fn squarings_needed(
        model: PlantModel,
        buck: &Buck,
        motor: &Motor,
        r_load: f64,
        stage: &PowerStage,
        dt: f64,
    ) -> u32 {
        let mut s = 0;
        for t in Topology::ALL {
            let (a, b) = continuous(model, buck, motor, r_load, stage, t);
            s = s.max(squarings_for(norm1(&augmented(&a, &b, dt))));
        }
        s
    }

    /// The tables at load `r_load` (Ω), with at least `squarings` squarings.
    pub fn new(
        model: PlantModel,
        buck: &Buck,
        motor: &Motor,
        r_load: f64,
        stage: &PowerStage,
        dt: f64,
        squarings: u32,
    ) -> Self {
        let s = squarings.max(Self::squarings_needed(model, buck, motor, r_load, stage, dt));
        let topo = Topology::ALL.map(|t| {
            let (a, b) = continuous(model, buck, motor, r_load, stage, t);
            TopologyTables { a, b, disc: AffineDiscretisation::compute(&a, &b, dt, s) }
        });
        let exits = Exit::ALL.map(|e| e.function(model, r_load, stage));
        let d = balance(&topo[Topology::On as usize].a);
        let mut rho = 0.0f64;
        for t in &topo {
            rho = rho.max(balanced_norm(&t.a, &d) * dt);
        }
        let dip = Exit::ALL.map(|e| {
            let t = &topo[e.from() as usize];
            let r = balanced_norm(&t.a, &d) * dt;
            // ‖D⁻¹ẋ(τ)‖ ≤ e^{r}‖D⁻¹ẋ(0)‖ and ẋ(0) = S⁻¹Δx/dt with ‖S − I‖ ≤ σ (S = ∫e^{Aτ}/dt).
            let sigma = if r > 0.0 { (libm::expm1(r) - r) / r } else { 0.0 };
            if !(sigma < 1.0) {
                return RowVector4::repeat(f64::INFINITY);
            }
            let ca = exits[e as usize].c * t.a; // g″ = (c·A)·ẋ
            let mut nc = 0.0f64;
            for j in 0..4 {
                nc = nc.max((ca[j] * d[j]).abs());
            }
            // |g″| ≤ nc·e^r/(1 − σ)·‖D⁻¹Δx‖₁/dt; dip ≤ |g″|max·dt²/8. 1 % margin for rounding.
            let k = 1.01 * nc * libm::exp(r) / (1.0 - sigma) * dt / 8.0;
            RowVector4::from_fn(|_, j| k / d[j])
        });
        Self { topo, exits, dip, rho }
    }

    /// The tick from `x` in segments, with supply `e` (V): the switch on over [0, `on_time`),
    /// off after, diode events located. Returns Δθ (rad).
    #[inline(never)]
    pub fn located(
        &self,
        degree: usize,
        dt: f64,
        x: &mut Vector4<f64>,
        e: f64,
        on_time: f64,
        stats: &mut WheelStats,
    ) -> f64 {
        stats.located += 1;
        let w = &Vector2::new(e, 1.0);
        let mut dtheta = 0.0;
        let mut now = 0.0;
        let mut topo = if on_time > 0.0 { Topology::On } else { Topology::off_for(x[0]) };
        // Conduction entered at i = 0 inside this tick (its event polynomial starts at a zero).
        let mut entered = false;
        let mut events = 0;
        let mut buf = [0.0; MAX_DEGREE + 1];
        let mut series = Series::new(&self.topo[0].a, &self.topo[0].b, x, w, 1);
        for _ in 0..SEGMENTS {
            if now >= dt {
                break;
            }
            let end = if topo == Topology::On { on_time } else { dt };
            let span = end - now;
            let tt = &self.topo[topo as usize];
            series.rebuild(&tt.a, &tt.b, x, w, degree);
            let mut hit: Option<(f64, Exit)> = None;
            for exit in Exit::ALL {
                if exit.from() != topo {
                    continue;
                }
                let len = series.event_poly(&self.exits[exit as usize], w, span, &mut buf);
                // At a conduction entry g = ±i starts at exactly 0 with g′ ≥ 0 (0 when entered at
                // a located instant): search g/τ (g′ > 0) or g/τ² instead, whose first zero is the
                // current's return to 0.
                // Elsewhere search g/τᵏ, k its leading zeros: 0 unless g starts at exactly 0, a
                // state on the threshold, crossed at τ = 0 only if g falls from there (g/τᵏ has
                // the same zeros on (0, 1]; none if g ≡ 0, e.g. a zero-drop diode at rest). Else
                // a state moving away from the threshold would turn the diode on and off at
                // τ = 0 until the event budget ran out.
                let shift = match (entered, exit) {
                    (true, Exit::DiodeOff | Exit::BodyDiodeOff) => {
                        if buf[1] > 0.0 {
                            1
                        } else {
                            2
                        }
                    }
                    _ => leading_zeros(buf.get(..len).unwrap_or(&[])),
                };
                // `get`: shift ≤ len always; no slicing panic in the step either way.
                let l = first_root(buf.get(shift..len).unwrap_or(&[]));
                stats.degenerate += u64::from(l.degenerate);
                if let Some(s) = l.s {
                    if hit.is_none_or(|(h, _)| s < h) {
                        hit = Some((s, exit));
                    }
                }
            }
            match hit {
                Some((s, exit)) if events < MAX_DIODE_EVENTS => {
                    // f64::clamp without its assertion (it panics on NaN bounds): the same
                    // value for every input, NaN included.
                    let t = s * span;
                    let tau = if t < 0.0 {
                        0.0
                    } else if t > span {
                        span
                    } else {
                        t
                    };
                    dtheta += series.integral(3, tau);
                    *x = series.state(tau);
                    now += tau;
                    // Every diode event happens at i = 0: blocking sets it, unblocking starts there.
                    x[0] = 0.0;
                    if exit.to() == Topology::Blocked {
                        stats.blocking += 1;
                    } else {
                        stats.unblocking += 1;
                    }
                    entered = exit.to() != Topology::Blocked;
                    topo = exit.to();
                    events += 1;
                }
                _ => {
                    dtheta += series.integral(3, span);
                    *x = series.state(span);
                    now = end;
                    if hit.is_some() {
                        // One event more than located: end the tick in this topology, the current
                        // kept in the direction its diode conducts.
                        stats.truncated += 1;
                        if (topo == Topology::Freewheel && x[0] < 0.0)
                            || (topo == Topology::Reverse && x[0] > 0.0)
                        {
                            x[0] = 0.0;
                        }
                        now = dt;
                    }
                    if topo == Topology::On {
                        topo = Topology::off_for(x[0]);
                        entered = false;
                    }
                }
            }
        }
        dtheta
    }
}

/// How many of `b`'s coefficients come before its first non-zero one (`b.len()` if none), with
/// the same work for every value.
#[inline]
fn leading_zeros(b: &[f64]) -> usize {
    b.iter().enumerate().rev().fold(b.len(), |k, (j, &c)| if c != 0.0 { j } else { k })
}

/// Degree of the series for tables with balanced norm `rho` (`None`: more than
/// [`MAX_DEGREE`] would be needed).
pub fn degree_needed(rho: f64) -> Option<usize> {
    degree_for(rho)
}

/// Counters of one wheel's diode stage (see [`PowerStageStats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WheelStats {
    /// Diode turn-offs (current reached 0: entries into discontinuous conduction).
    pub blocking: u64,
    /// Diode turn-ons out of the blocked state (the output pulled past a diode's threshold).
    pub unblocking: u64,
    /// Ticks advanced in located segments (an event, one not excluded, or a PWM pulse).
    pub located: u64,
    /// Event polynomials in the degenerate (grazing) case of [`first_root`].
    pub degenerate: u64,
    /// Ticks with more diode events than [`MAX_DIODE_EVENTS`].
    pub truncated: u64,
}

/// What the diode stage did since construction or reset, per wheel (0 = right, 1 = left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PowerStageStats {
    /// Per wheel.
    pub wheel: [WheelStats; 2],
}

/// One exit's no-event test for one wheel: g = c·x + k and the dip weights (an always-passing
/// test for a topology without that exit: c = 0, k = f64::MAX, weights 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Check {
    c: [f64; 4],
    k: f64,
    dip: [f64; 4],
}

/// Both wheels' exact one-tick steps for every pair of topologies (index 4·t_right + t_left),
/// at the present load and supply: the supply is folded into the input column (Γ·[E, 1] and
/// υ_ω·[E, 1], stepped with w = 1). A no-event tick of both wheels is then the ideal stage's
/// paired step of the selected table, whatever topology each wheel is in, and the no-event
/// bound of both wheels is a few lane-wise operations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairedTopologies {
    pairs: [PairedDiscretisation; TOPOLOGIES * TOPOLOGIES],
    /// Per wheel and topology: its first and second exit's test.
    checks: [[[Check; 2]; TOPOLOGIES]; 2],
}

/// The exits of each topology, first and second (`None`: none).
const fn exits_of(t: Topology) -> [Option<Exit>; 2] {
    match t {
        Topology::On => [None, None],
        Topology::Freewheel => [Some(Exit::DiodeOff), None],
        Topology::Reverse => [Some(Exit::BodyDiodeOff), None],
        Topology::Blocked => [Some(Exit::DiodeOn), Some(Exit::BodyDiodeOn)],
    }
}

impl PairedTopologies {
    /// Fills wheel `j`'s lane of every pair from its tables `t` at supply `e` (V).
    pub fn set(&mut self, j: usize, t: &WheelTables, e: f64) {
        let j = j & 1;
        let w = Vector2::new(e, 1.0);
        let eff = t.topo.map(|tt| Discretisation {
            phi: tt.disc.phi,
            gamma: tt.disc.gamma * w,
            psi_w: tt.disc.psi_w,
            ups_w: (tt.disc.ups_w * w)[0],
        });
        for k in 0..TOPOLOGIES * TOPOLOGIES {
            let own = if j == 0 { k / TOPOLOGIES } else { k % TOPOLOGIES };
            self.pairs[k].set(j, &eff[own]);
        }
        for topo in Topology::ALL {
            for (n, exit) in exits_of(topo).into_iter().enumerate() {
                self.checks[j][topo as usize][n] = match exit {
                    Some(x) => {
                        let f = &t.exits[x as usize];
                        Check {
                            c: core::array::from_fn(|s| f.c[s]),
                            k: (f.cw * w)[0],
                            dip: core::array::from_fn(|s| t.dip[x as usize][s]),
                        }
                    }
                    None => Check { c: [0.0; 4], k: f64::MAX, dip: [0.0; 4] },
                };
            }
        }
    }

    /// The tables of the right wheel in `right` and the left in `left`.
    #[inline(always)]
    pub fn get(&self, right: Topology, left: Topology) -> &PairedDiscretisation {
        &self.pairs[Self::index(right, left)]
    }

    /// Both wheels one tick in the topologies `right` and `left` (no events): `x[s]` is state
    /// s of both wheels; returns both Δθ (rad).
    #[inline(always)]
    pub fn step(&self, right: Topology, left: Topology, x: &mut [PerWheel; 4]) -> PerWheel {
        self.get(right, left).step(x, PerWheel::splat(1.0))
    }

    #[inline(always)]
    fn index(right: Topology, left: Topology) -> usize {
        (right as usize * TOPOLOGIES + left as usize) & (TOPOLOGIES * TOPOLOGIES - 1)
    }

    /// Whether no event of wheel `j`'s topology `t` can occur in a tick that went from `x0` to
    /// `x1` in it (`x[s]` is state s of both wheels): each exit's g > dip at both ends, where
    /// dip bounds how far g can fall below the chord between them (|g″|·dt²/8, |g″| bounded
    /// through the balanced norm from Δx = x1 − x0). Non-finite values fail.
    #[inline]
    pub fn certified(&self, j: usize, t: Topology, x0: &[PerWheel; 4], x1: &[PerWheel; 4]) -> bool {
        let j = j & 1;
        let a: [f64; 4] = core::array::from_fn(|s| x0[s].0[j]);
        let b: [f64; 4] = core::array::from_fn(|s| x1[s].0[j]);
        let dx: [f64; 4] = core::array::from_fn(|s| (b[s] - a[s]).abs());
        let dot = |c: &[f64; 4], x: &[f64; 4]| c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3] * x[3];
        let [first, second] = &self.checks[j][t as usize];
        let test = |chk: &Check| {
            let dip = dot(&chk.dip, &dx);
            dot(&chk.c, &a) + chk.k > dip && dot(&chk.c, &b) + chk.k > dip
        };
        match t {
            Topology::On => true,
            // g = ±i: the dot products reduce to the current (the common case, kept short).
            Topology::Freewheel => {
                let dip = dot(&first.dip, &dx);
                a[0] > dip && b[0] > dip
            }
            Topology::Reverse => {
                let dip = dot(&first.dip, &dx);
                -a[0] > dip && -b[0] > dip
            }
            Topology::Blocked => test(first) && test(second),
        }
    }
}

/// Both wheels one tick with switch states `u` (each in [0, 1], caller-clamped) and supplies
/// `e` (V): the exact step of each wheel's topology (u = 1: on; u = 0: by the sign of its
/// current) from the pair's table, kept for a wheel that is on or whose event functions
/// provably stay positive; any other wheel (an event, one not excluded, a PWM pulse) is redone
/// from its start in located segments ([`WheelTables::located`]). `x[s]` is state s of both
/// wheels; returns both Δθ (rad).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn step_both(
    pairs: &PairedTopologies,
    tables: &[WheelTables; 2],
    degree: usize,
    dt: f64,
    x: &mut [PerWheel; 4],
    u: PerWheel,
    e: [f64; 2],
    stats: &mut PowerStageStats,
) -> [f64; 2] {
    let topo = |j: usize| if u.0[j] >= 1.0 { Topology::On } else { Topology::off_for(x[0].0[j]) };
    let t = [topo(0), topo(1)];
    let x0 = *x;
    let mut dtheta = pairs.step(t[0], t[1], x).0;
    for j in 0..2 {
        let uj = u.0[j];
        if uj >= 1.0 || (uj <= 0.0 && pairs.certified(j, t[j], &x0, x)) {
            continue;
        }
        let mut xj = Vector4::new(x0[0].0[j], x0[1].0[j], x0[2].0[j], x0[3].0[j]);
        let on_time = if uj > 0.0 { uj * dt } else { 0.0 };
        dtheta[j] = tables[j].located(degree, dt, &mut xj, e[j], on_time, &mut stats.wheel[j]);
        for s in 0..4 {
            x[s].0[j] = xj[s];
        }
    }
    dtheta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::plant::power_stage::Rectifier;

    fn tables(stage: &PowerStage, dt: f64) -> WheelTables {
        let p = Params::default();
        WheelTables::new(PlantModel::Coupled, &p.buck[0], &p.motor[0], p.buck[0].r, stage, dt, 0)
    }

    /// One wheel's tick through [`step_both`], run in both lanes (which must agree).
    trait OneWheel {
        fn step(
            &self,
            degree: usize,
            dt: f64,
            x: &mut Vector4<f64>,
            u: f64,
            e: f64,
            stats: &mut WheelStats,
        ) -> f64;
    }

    impl OneWheel for WheelTables {
        fn step(
            &self,
            degree: usize,
            dt: f64,
            x: &mut Vector4<f64>,
            u: f64,
            e: f64,
            stats: &mut WheelStats,
        ) -> f64 {
            let mut pairs = PairedTopologies::default();
            pairs.set(0, self, e);
            pairs.set(1, self, e);
            let mut both: [PerWheel; 4] = core::array::from_fn(|s| PerWheel::splat(x[s]));
            let mut st = PowerStageStats { wheel: [*stats; 2] };
            let d = step_both(
                &pairs,
                &[*self, *self],
                degree,
                dt,
                &mut both,
                PerWheel::splat(u),
                [e; 2],
                &mut st,
            );
            assert_eq!(d[0], d[1]);
            assert_eq!(st.wheel[0], st.wheel[1]);
            for s in 0..4 {
                assert_eq!(both[s].0[0], both[s].0[1]);
                x[s] = both[s].0[0];
            }
            *stats = st.wheel[0];
            d[0]
        }
    }

    #[test]
    fn squarings_by_hand() {
        // C = 1 µF at 10 kHz: the column of the inductor current in A·dt holds k/C·dt = 100,
        // the rest of the augmented matrix under 2: ‖M‖₁ ∈ [64, 128), 8 squarings bring it to ½.
        let p = Params::default();
        let buck = Buck { c: 1e-6, ..p.buck[0] };
        let st = PowerStage::prototype();
        let n = WheelTables::squarings_needed(PlantModel::Coupled, &buck, &p.motor[0], buck.r, &st, 1e-4);
        assert_eq!(n, 8);
        // The prototype at 50 kHz needs none.
        let n = WheelTables::squarings_needed(PlantModel::Coupled, &p.buck[0], &p.motor[0], 100.0, &st, 2e-5);
        assert_eq!(n, 0);
    }

    #[test]
    fn balancing_by_hand() {
        // [0 100; 1 0] in the first block: d = [10, 1] makes it [0 10; 10 0]. Row 2 has no
        // off-diagonal entry (nothing to balance it against), nor has column 3.
        let mut a = Matrix4::zeros();
        a[(0, 1)] = 100.0;
        a[(1, 0)] = 1.0;
        a[(3, 2)] = 5.0;
        let d = [10.0, 1.0, 1.0, 1.0];
        assert_eq!(balance(&a), d);
        assert_eq!(balanced_norm(&a, &d), 10.0);
        assert_eq!(balanced_norm(&a, &[1.0; 4]), 100.0);
        // The diagonal counts in the norm's column sums, not in the balancing.
        a[(1, 1)] = -3.0;
        assert_eq!(balance(&a), d);
        assert_eq!(balanced_norm(&a, &d), 13.0);
        // Column 1 of D⁻¹AD for d = [1, 2, 1, 1]: 100·2/1 and the diagonal's 3.
        assert_eq!(balanced_norm(&a, &[1.0, 2.0, 1.0, 1.0]), 203.0);
    }

    #[test]
    fn affine_discretisation_of_a_scalar_system_by_hand() {
        // ẋ0 = −2x0 + 3·1 + 0.5·E, ẋ3 = x0: x0(h) = c + (x0 − c)e^{−2h} with c = (3 + 0.5E)/2.
        let mut a = Matrix4::zeros();
        a[(0, 0)] = -2.0;
        a[(3, 0)] = 1.0;
        let mut b = Matrix4x2::zeros();
        b[(0, 0)] = 0.5;
        b[(0, 1)] = 3.0;
        let h = 0.1;
        let d = AffineDiscretisation::compute(&a, &b, h, squarings_for(norm1(&augmented(&a, &b, h))));
        let (e, x0) = (4.0, 1.0);
        let c = (3.0 + 0.5 * e) / 2.0;
        let mut x = Vector4::new(x0, 0.0, 0.0, 0.0);
        let dth = d.step(&mut x, &Vector2::new(e, 1.0));
        let g = (-2.0 * h).exp();
        assert!((x[0] - (c + (x0 - c) * g)).abs() < 1e-15);
        // x3(h) = ∫x0 = c·h + (x0 − c)(1 − g)/2; Δθ = ∫x3 = c·h²/2 + (x0 − c)(h/2 − (1 − g)/4).
        assert!((x[3] - (c * h + (x0 - c) * (1.0 - g) / 2.0)).abs() < 1e-15);
        assert!((dth - (c * h * h / 2.0 + (x0 - c) * (h / 2.0 - (1.0 - g) / 4.0))).abs() < 1e-16);
    }

    #[test]
    fn freewheeling_current_reaches_zero_at_the_located_instant() {
        // From i = 5 mA, v_C = 10 V the diode current falls at ≈ (10.33 + …)/L ≈ 1000 A/s: it
        // reaches 0 after ≈ 5 µs, inside a 20 µs tick. The located instant must put the series'
        // current at 0 and the tick must end blocked, with the same state as two exact steps.
        let st = PowerStage::prototype();
        let dt = 2e-5;
        let t = tables(&st, dt);
        let deg = degree_needed(t.rho).unwrap();
        let x0 = Vector4::new(5e-3, 10.0, 1.0, 10.0);
        let w = Vector2::new(28.0, 1.0);
        let fw = &t.topo[Topology::Freewheel as usize];
        let series = Series::new(&fw.a, &fw.b, &x0, &w, deg);
        let mut buf = [0.0; MAX_DEGREE + 1];
        let n = series.event_poly(&t.exits[Exit::DiodeOff as usize], &w, dt, &mut buf);
        let s = first_root(&buf[..n]).s.unwrap();
        let tau = s * dt;
        assert!(series.state(tau)[0].abs() < 1e-17, "{}", series.state(tau)[0]);
        assert!(tau > 4e-6 && tau < 6e-6, "{tau}");
        let mut stats = WheelStats::default();
        let mut x = x0;
        let dth = t.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
        assert_eq!((stats.blocking, stats.located, stats.degenerate, stats.truncated), (1, 1, 0, 0));
        assert_eq!(x[0], 0.0);
        // The same tick split by hand: freewheel up to τ, blocked for the rest, both exact.
        let xa = series.state(tau);
        let mut xb = Vector4::new(0.0, xa[1], xa[2], xa[3]);
        let bl = &t.topo[Topology::Blocked as usize];
        let sb = Series::new(&bl.a, &bl.b, &xb, &w, deg);
        let dth_hand = series.integral(3, tau) + sb.integral(3, dt - tau);
        xb = sb.state(dt - tau);
        assert!((x - xb).abs().max() < 1e-13, "{x} {xb}");
        assert!((dth - dth_hand).abs() < 1e-18);
        // The next tick stays blocked (v_o = 10 V is far above −V_F): certified, no search.
        let mut y = x;
        t.step(deg, dt, &mut y, 0.0, 28.0, &mut stats);
        assert_eq!((stats.located, y[0]), (1, 0.0));
    }

    #[test]
    fn no_event_ticks_are_the_exact_step() {
        let st = PowerStage::prototype();
        let dt = 2e-5;
        let t = tables(&st, dt);
        let deg = degree_needed(t.rho).unwrap();
        let mut stats = WheelStats::default();
        for (x0, u) in [
            (Vector4::new(1.5, 10.0, 1.4, 8.0), 0.0),  // CCM freewheeling
            (Vector4::new(1.5, 10.0, 1.4, 8.0), 1.0),  // on
            (Vector4::new(-0.5, 10.0, 1.4, 8.0), 0.0), // body diode, far from 0
            (Vector4::new(0.0, 10.0, 1.4, 8.0), 0.0),  // blocked
        ] {
            let mut x = x0;
            let d = t.step(deg, dt, &mut x, u, 28.0, &mut stats);
            let mut y = x0;
            let topo = if u >= 1.0 { Topology::On } else { Topology::off_for(x0[0]) };
            let d2 = t.topo[topo as usize].disc.step(&mut y, &Vector2::new(28.0, 1.0));
            assert_eq!((x, d), (y, d2));
        }
        assert_eq!(stats, WheelStats::default());
    }

    #[test]
    fn output_pulled_below_minus_vf_turns_the_diode_on() {
        // Blocked (i = 0), the motor spinning backwards drives the output negative: v_o crosses
        // −V_F inside the tick, the diode conducts from i = 0 with di/dt = 0, the current grows.
        let st = PowerStage::prototype();
        let dt = 2e-5;
        let t = tables(&st, dt);
        let deg = degree_needed(t.rho).unwrap();
        let w = Vector2::new(28.0, 1.0);
        let bl = &t.topo[Topology::Blocked as usize];
        // v_o ≈ −0.30 V (ESR drop of a 3 A motor current) and the capacitor pulled down at
        // ~1.4e4 V/s.
        let x0 = Vector4::new(0.0, 0.0, 3.0, -40.0);
        let g0 = t.exits[Exit::DiodeOn as usize].eval(&x0, &w);
        assert!(g0 > 0.0 && g0 < 0.1, "{g0}");
        let mut stats = WheelStats::default();
        let mut x = x0;
        t.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
        assert_eq!((stats.unblocking, stats.blocking, stats.truncated, stats.degenerate), (1, 0, 0, 0));
        assert!(x[0] > 0.0, "{x}");
        // Hand split: blocked until v_o + V_F = 0, then freewheeling from i = 0.
        let sb = Series::new(&bl.a, &bl.b, &x0, &w, deg);
        let mut buf = [0.0; MAX_DEGREE + 1];
        let n = sb.event_poly(&t.exits[Exit::DiodeOn as usize], &w, dt, &mut buf);
        let tau = first_root(&buf[..n]).s.unwrap() * dt;
        let xa = sb.state(tau);
        assert!(t.exits[Exit::DiodeOn as usize].eval(&xa, &w).abs() < 1e-14);
        let fw = &t.topo[Topology::Freewheel as usize];
        let sf = Series::new(&fw.a, &fw.b, &Vector4::new(0.0, xa[1], xa[2], xa[3]), &w, deg);
        let xb = sf.state(dt - tau);
        assert!((x - xb).abs().max() < 1e-13, "{x} {xb}");
        // di/dt at the entry is 0 to rounding: the first derivative of i in the new topology.
        let di0 = (fw.a * Vector4::new(0.0, xa[1], xa[2], xa[3]) + fw.b * w)[0];
        assert!(di0.abs() < 1e-9, "{di0}");
    }

    #[test]
    fn pwm_pulse_is_on_then_off() {
        let st = PowerStage::prototype();
        let dt = 2e-5;
        let t = tables(&st, dt);
        let deg = degree_needed(t.rho).unwrap();
        let w = Vector2::new(28.0, 1.0);
        let x0 = Vector4::new(0.8, 10.0, 0.7, 8.0);
        let mut stats = WheelStats::default();
        let mut x = x0;
        let d = t.step(deg, dt, &mut x, 0.25, 28.0, &mut stats);
        let on = &t.topo[Topology::On as usize];
        let s1 = Series::new(&on.a, &on.b, &x0, &w, deg);
        let xa = s1.state(0.25 * dt);
        let fw = &t.topo[Topology::Freewheel as usize];
        let s2 = Series::new(&fw.a, &fw.b, &xa, &w, deg);
        assert!((x - s2.state(0.75 * dt)).abs().max() < 1e-15);
        assert!((d - s1.integral(3, 0.25 * dt) - s2.integral(3, 0.75 * dt)).abs() < 1e-18);
    }

    /// The test stage of the threshold tests: L = 2⁻⁷ H and dyadic thresholds, so that a state
    /// on a threshold gives an event function of exactly 0 and an inductor voltage of exactly 0.
    fn on_threshold_tables(dt: f64) -> (WheelTables, usize) {
        let p = Params::default();
        let buck = Buck { l: 0.0078125, ..p.buck[0] };
        let base = PowerStage { esr: 0.0, v_f: 0.5, v_f_body: 0.75, ..PowerStage::prototype() };
        let t = WheelTables::new(PlantModel::Coupled, &buck, &p.motor[0], buck.r, &base, dt, 0);
        let deg = degree_needed(t.rho).unwrap();
        (t, deg)
    }

    #[test]
    fn a_state_on_a_threshold_moving_away_stays_blocked() {
        // Blocked exactly at a diode's threshold with the output moving away from it: the event
        // function starts at 0 and rises, so no diode turns on; the tick is the blocked
        // topology's. (Before, the diode was turned on at τ = 0, its current's first non-zero
        // derivative pointed the wrong way, it was turned off at τ = 0, and so on until the
        // event budget was spent: 1 blocking, 2 unblockings, 1 truncation, the tick integrated
        // in the conducting topology, 22 nV and 1.3 µV off on v_C here.)
        let dt = 2e-5;
        let (t, deg) = on_threshold_tables(dt);
        let w = Vector2::new(28.0, 1.0);
        // Freewheeling diode: v_o = −V_F and rising (C dv/dt = V_F/R). Body diode: v_o = E + V_F,body
        // and falling.
        for (x0, exit) in [
            (Vector4::new(0.0, -0.5, 0.0, 0.0), Exit::DiodeOn),
            (Vector4::new(0.0, 28.75, 0.0, 0.0), Exit::BodyDiodeOn),
        ] {
            assert_eq!(t.exits[exit as usize].eval(&x0, &w), 0.0, "{exit:?} on its threshold");
            let mut stats = WheelStats::default();
            let mut x = x0;
            t.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
            assert_eq!(stats, WheelStats { located: 1, ..WheelStats::default() }, "{exit:?}");
            let mut z = x0;
            t.topo[Topology::Blocked as usize].disc.step(&mut z, &w);
            assert_eq!(x[0], 0.0);
            assert!((x - z).abs().max() < 1e-13 && t.exits[exit as usize].eval(&x, &w) > 0.0, "{x} {z}");
        }
    }

    /// One switch-off tick from `x0` of the threshold tests' stage with the event functions of
    /// `forced` made unconditional (g ≡ −1), which must chatter: three events at τ = 0, the
    /// fourth not located, the tick truncated. Returns the state after it and the exact tick of
    /// `conducting` from `x0`.
    fn forced_chatter(
        x0: Vector4<f64>,
        forced: &[Exit],
        conducting: Topology,
    ) -> (Vector4<f64>, Vector4<f64>) {
        let dt = 2e-5;
        let (t, deg) = on_threshold_tables(dt);
        let mut f = t;
        for &exit in forced {
            f.exits[exit as usize] = EventFn { c: RowVector4::zeros(), cw: RowVector2::new(0.0, -1.0) };
        }
        let mut stats = WheelStats::default();
        let mut x = x0;
        f.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
        let want = WheelStats { blocking: 1, unblocking: 2, located: 1, degenerate: 0, truncated: 1 };
        assert_eq!(stats, want, "{conducting:?}");
        let mut y = x0;
        t.topo[conducting as usize].disc.step(&mut y, &Vector2::new(28.0, 1.0));
        (x, y)
    }

    #[test]
    fn the_event_budget_holds_against_event_functions_that_contradict_the_dynamics() {
        // Bounded work whatever the event functions say: the diode's turn-on made unconditional
        // at a state whose conduction current would flow the wrong way (the threshold states
        // above). It turns on at τ = 0, its current turns it off at τ = 0, and so on; the tick
        // ends in the topology reached, counted, the current clamped to its diode's direction.
        for (x0, exit, conducting) in [
            (Vector4::new(0.0, -0.5, 0.0, 0.0), Exit::DiodeOn, Topology::Freewheel),
            (Vector4::new(0.0, 28.75, 0.0, 0.0), Exit::BodyDiodeOn, Topology::Reverse),
        ] {
            let (x, y) = forced_chatter(x0, &[exit], conducting);
            assert_eq!(x[0], 0.0);
            // The rest is the conducting topology's tick (its series to rounding), whose current
            // ends the wrong way (hence the clamp).
            let wrong_way = if conducting == Topology::Freewheel { y[0] < 0.0 } else { y[0] > 0.0 };
            assert!(wrong_way && (x - y).remove_row(0).abs().max() < 1e-13, "{x} {y}");
        }
    }

    #[test]
    fn a_truncated_tick_keeps_a_current_that_ends_the_right_way() {
        // Both events of a diode made unconditional, at a state whose conduction current grows
        // the way its diode conducts (the output pulled through the threshold by the motor
        // current): the tick ends truncated in the conducting topology, and its current, the
        // right way, is kept as it is.
        for (x0, on, off, conducting) in [
            (Vector4::new(0.0, -0.5, 1.0, 0.0), Exit::DiodeOn, Exit::DiodeOff, Topology::Freewheel),
            (Vector4::new(0.0, 28.75, -1.0, 0.0), Exit::BodyDiodeOn, Exit::BodyDiodeOff, Topology::Reverse),
        ] {
            let (x, y) = forced_chatter(x0, &[on, off], conducting);
            let right_way = if conducting == Topology::Freewheel { y[0] > 0.0 } else { y[0] < 0.0 };
            assert!(right_way && (x - y).abs().max() < 1e-13, "{x} {y}");
        }
    }

    #[test]
    fn a_state_on_a_threshold_moving_into_it_turns_the_diode_on_at_once() {
        // The same threshold, the output falling through it (a motor current of 1 A discharges C
        // faster than the load charges it): the diode turns on at τ = 0 and conducts all tick.
        let dt = 2e-5;
        let (t, deg) = on_threshold_tables(dt);
        let w = Vector2::new(28.0, 1.0);
        let x0 = Vector4::new(0.0, -0.5, 1.0, 0.0);
        let mut stats = WheelStats::default();
        let mut x = x0;
        t.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
        assert_eq!(stats, WheelStats { located: 1, unblocking: 1, ..WheelStats::default() });
        let mut y = x0;
        t.topo[Topology::Freewheel as usize].disc.step(&mut y, &w);
        assert!(x[0] > 0.0 && (x - y).abs().max() < 1e-13, "{x} {y}");
    }

    #[test]
    fn a_zero_drop_diode_stage_at_rest_stays_at_rest_without_events() {
        // V_F = 0: at rest the blocked state sits on the freewheeling diode's threshold with
        // nothing moving, g ≡ 0: not an event (it was one blocking, two unblockings and a
        // truncation a tick).
        let st = PowerStage { rectifier: Rectifier::Diode, v_f: 0.0, ..PowerStage::prototype() };
        let dt = 2e-5;
        let t = tables(&st, dt);
        let deg = degree_needed(t.rho).unwrap();
        let mut stats = WheelStats::default();
        let mut x = Vector4::zeros();
        for _ in 0..10 {
            t.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
        }
        assert_eq!(x, Vector4::zeros());
        // Each tick is located (g = 0 is not above the no-event bound, 0 for a state that does
        // not move) and finds no event.
        let want = WheelStats { located: 10, ..WheelStats::default() };
        assert_eq!(stats, want);
    }

    #[test]
    fn the_no_event_bound_counts_the_change_of_every_state() {
        // Freewheeling with i = I at both ends of a tick in which one state moved by δ (ends
        // built by hand: the bound is a function of them alone): certified iff I stays above
        // the dip bound ω_s·|δ|, whichever state moved, in either wheel's lane.
        let dt = 2e-5;
        let t = tables(&PowerStage::prototype(), dt);
        let mut pairs = PairedTopologies::default();
        pairs.set(0, &t, 28.0);
        pairs.set(1, &t, 28.0);
        let dip = t.dip[Exit::DiodeOff as usize];
        let i0 = 0.25;
        for j in 0..2 {
            for s in 0..4 {
                assert!(dip[s] > 0.0, "{dip:?}");
                for (share, want) in [(0.5, true), (2.0, false)] {
                    let x0: [PerWheel; 4] =
                        core::array::from_fn(|k| PerWheel::splat(if k == 0 { i0 } else { 0.0 }));
                    let mut x1 = x0;
                    // Upwards for the current, so that it ends at I or above.
                    x1[s].0[j] += share * i0 / dip[s];
                    let got = pairs.certified(j, Topology::Freewheel, &x0, &x1);
                    assert_eq!(got, want, "wheel {j}, state {s}, dip {share}·I");
                }
            }
        }
    }

    #[test]
    fn leading_zeros_by_hand() {
        assert_eq!(leading_zeros(&[1.0, 0.0]), 0);
        assert_eq!(leading_zeros(&[0.0, -0.0, 3.0, 0.0, 2.0]), 2);
        assert_eq!(leading_zeros(&[0.0, f64::NAN]), 1);
        assert_eq!(leading_zeros(&[0.0, 0.0, 0.0]), 3);
        assert_eq!(leading_zeros(&[]), 0);
    }

    #[test]
    fn synchronous_or_zero_drop_diode_is_still_consistent() {
        // A diode stage without drops or resistances still blocks at i = 0 (an ideal diode).
        let st = PowerStage { rectifier: Rectifier::Diode, ..PowerStage::ideal() };
        let dt = 2e-5;
        let t = tables(&st, dt);
        let deg = degree_needed(t.rho).unwrap();
        let mut stats = WheelStats::default();
        let mut x = Vector4::new(2e-3, 10.0, 0.0, 0.0);
        t.step(deg, dt, &mut x, 0.0, 28.0, &mut stats);
        assert_eq!((x[0], stats.blocking), (0.0, 1));
    }
}
