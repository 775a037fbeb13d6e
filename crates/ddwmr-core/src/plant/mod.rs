//! The robot plant: two wheel drive trains (Buck converter + DC motor, see [`wheel`]) and the
//! exact-arc pose update, stepped with an exact zero-order hold of the switch states. The
//! converters' power stage ([`power_stage`]) is ideal by default; a non-ideal synchronous stage
//! changes the matrices only, a diode stage ([`diode`]) adds discontinuous conduction, located
//! exactly inside the tick ([`taylor`], [`zero_crossing`]).
//!
//! The plant is truth only: [`Plant::state`] is what an ideal sensor would read. A measurement
//! model (delays, quantisation, noise) maps a [`PlantState`] to the controller's
//! [`Measurement`](crate::Measurement) between the two.

pub mod diode;
pub mod expm;
pub mod power_stage;
pub mod taylor;
pub mod wheel;
pub mod zero_crossing;

use nalgebra::{Matrix4, Vector4};

use crate::wheels::{Lane, PerWheel};

use crate::error::{finite, positive, ConfigError, Reason, Result};
use crate::params::{Buck, Motor, Params};
use crate::pose::{Pose, PosePair, TrackedPose, Trig};
use diode::{PairedTopologies, WheelTables};
pub use diode::{PowerStageStats, WheelStats, MAX_DIODE_EVENTS};
use power_stage::Output;
pub use power_stage::{PowerStage, Rectifier, Topology};
pub use wheel::{Discretisation, PairedDiscretisation, PlantModel};

/// Plant signals at one instant. Index 0 = right, 1 = left.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// Robot pose.
    pub pose: Pose,
    /// Inductor currents i_j, A (positive from the switch node to the output).
    pub i: [f64; 2],
    /// Converter output voltages v_j, V: what the load and the motor see and the controller
    /// measures. Equal to `vc` unless the capacitor has an ESR
    /// (v = k·v_C + k·ESR·(i − i_a), k = R/(R + ESR); see [`power_stage`]).
    pub v: [f64; 2],
    /// Capacitor voltages v_C,j (across the capacitance alone), V: the converters' state.
    pub vc: [f64; 2],
    /// Armature currents i_a,j, A (0 for the design model).
    pub ia: [f64; 2],
    /// Wheel speeds ω_j, rad/s.
    pub omega: [f64; 2],
}

/// Load scales per wheel whose discretisation [`Plant::reserve_load_scale`] precomputes.
pub const PRECOMPUTED_SCALES: usize = 8;

/// Discretisations precomputed at configuration time, per wheel, by load scale.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ScaleCache {
    r_scale: [[f64; PRECOMPUTED_SCALES]; 2],
    disc: [[Discretisation; PRECOMPUTED_SCALES]; 2],
    len: [usize; 2],
}

impl ScaleCache {
    /// Slot of wheel `j`'s entry for `r_scale`: every slot is compared (constant work).
    #[inline]
    fn find(&self, j: usize, r_scale: f64) -> Option<usize> {
        let j = j & 1;
        let mut found = None;
        for k in 0..PRECOMPUTED_SCALES {
            if k < self.len[j] && self.r_scale[j][k] == r_scale {
                found = Some(k);
            }
        }
        found
    }
}

/// Both wheels and the pose; allocation-free, constant work per [`Plant::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    model: PlantModel,
    params: Params,
    dt: f64,
    squarings: u32,
    /// State s (i, v, i_a, ω) of both wheels in `x[s]`.
    x: [PerWheel; 4],
    /// The robot's pose in lane 0; lane 1 is a companion pose moved by the same instructions
    /// (the stepper's reference robot, see [`Plant::step_with`]); it starts at the origin and
    /// [`Plant::step`] leaves it there.
    poses: PosePair,
    disc: [Discretisation; 2],
    /// `disc` interleaved for the step.
    paired: PairedDiscretisation,
    cache: ScaleCache,
    /// Non-ideal components ([`PowerStage::ideal`]: today's converter, bit for bit).
    stage: PowerStage,
    /// Output-node coefficients of both wheels at the present load: v_o = k·v_C + kr·(i − i_a)
    /// ([`Output`]), k in `out[0]`, kr in `out[1]`.
    out: [PerWheel; 2],
    /// The diode stage's tables and counters; `None` for a synchronous stage.
    diode: Option<DiodeState>,
    /// Wheel angles θ_j (rad), the running sum of `dtheta`.
    theta: PerWheel,
    /// The last step's exact wheel-angle increments Δθ_j = ∫ω_j dt (rad; 0 before the first).
    dtheta: PerWheel,
    r_scale: [f64; 2],
    e_scale: [f64; 2],
    /// Supply voltage actually applied, E_j·scale_j, V.
    e_now: [f64; 2],
    /// r/2 and r/(2l) of eq. 2, precomputed.
    half_r: f64,
    r_over_2l: f64,
}

/// The diode stage's per-wheel tables at the present load, the precomputed ones per reserved
/// load (same slots as [`ScaleCache`]), and what the step did.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DiodeState {
    now: [WheelTables; 2],
    /// `now`'s exact steps for every pair of topologies at the present supply.
    pairs: PairedTopologies,
    cache: [[WheelTables; PRECOMPUTED_SCALES]; 2],
    squarings: u32,
    /// Series degree of the located segments: the largest any table needs.
    degree: usize,
    /// A table needed more than [`taylor::MAX_DEGREE`] (rejected by [`Plant::validate_reserved`];
    /// a load set at run time that needs it is stepped with the maximum).
    too_coarse: bool,
    stats: PowerStageStats,
}

impl DiodeState {
    fn note_degree(&mut self, t: &WheelTables) {
        match taylor::degree_for(t.rho) {
            Some(n) => self.degree = self.degree.max(n),
            None => {
                self.degree = taylor::MAX_DEGREE;
                self.too_coarse = true;
            }
        }
    }
}

impl Plant {
    /// A plant at rest at `pose`, stepping at `rate_hz` (dt = 1/rate_hz), with the ideal power
    /// stage (today's converter).
    pub fn new(model: PlantModel, params: Params, rate_hz: f64, pose: Pose) -> Result<Self> {
        Self::with_power_stage(model, params, PowerStage::ideal(), rate_hz, pose)
    }

    /// [`Plant::new`] with the power stage `stage` (validated: a [`ConfigError`] names a bad
    /// value; `rate_hz` is rejected with [`Reason::TickTooLong`] if the diode stage's dynamics
    /// change too much within one tick for its exact event location). A finite `initial_pose`,
    /// and tables that can be made ([`Reason::NotDiscretisable`], naming the value to blame:
    /// a converter or motor value, a power-stage component, or `rate_hz`).
    pub fn with_power_stage(
        model: PlantModel,
        params: Params,
        stage: PowerStage,
        rate_hz: f64,
        pose: Pose,
    ) -> Result<Self> {
        let params = Params::new(params.robot, params.motor, params.buck)?;
        let stage = stage.validated()?;
        let dt = 1.0 / positive("rate_hz", rate_hz)?;
        crate::params::derived("rate_hz", rate_hz, dt, "dt = 1/rate_hz", false)?;
        for (name, v) in
            [("initial_pose.x", pose.x), ("initial_pose.y", pose.y), ("initial_pose.phi", pose.phi)]
        {
            finite(name, v)?;
        }
        for j in 0..2 {
            if !wheel_discretisable(model, &params, &stage, dt, j, 1.0) {
                return Err(blame_discretisation(model, &params, &stage, rate_hz, j));
            }
        }
        let identity = Discretisation {
            phi: Matrix4::identity(),
            gamma: Vector4::zeros(),
            psi_w: nalgebra::RowVector4::zeros(),
            ups_w: 0.0,
        };
        let mut p = Self {
            model,
            params,
            dt,
            squarings: 0,
            x: [PerWheel::default(); 4],
            poses: PosePair::new(pose, Pose::default()),
            disc: [identity; 2],
            paired: PairedDiscretisation::default(),
            cache: ScaleCache {
                r_scale: [[0.0; PRECOMPUTED_SCALES]; 2],
                disc: [[identity; PRECOMPUTED_SCALES]; 2],
                len: [0; 2],
            },
            stage,
            out: [PerWheel::splat(1.0), PerWheel::splat(0.0)],
            diode: None,
            theta: PerWheel::default(),
            dtheta: PerWheel::default(),
            r_scale: [1.0; 2],
            e_scale: [1.0; 2],
            e_now: [params.buck[0].e, params.buck[1].e],
            half_r: 0.5 * params.robot.r,
            r_over_2l: params.robot.r / (2.0 * params.robot.l),
        };
        if stage.rectifier == Rectifier::Diode {
            let now: [WheelTables; 2] = core::array::from_fn(|j| p.diode_tables(j, 1.0, 0));
            let mut pairs = PairedTopologies::default();
            for j in 0..2 {
                pairs.set(j, &now[j], p.e_now[j]);
            }
            p.diode = Some(DiodeState {
                now,
                pairs,
                cache: [[now[0]; PRECOMPUTED_SCALES], [now[1]; PRECOMPUTED_SCALES]],
                squarings: 0,
                degree: taylor::MIN_DEGREE,
                too_coarse: false,
                stats: PowerStageStats::default(),
            });
        }
        p.reserve_load_scale(1.0);
        for j in 0..2 {
            p.rediscretise(j);
        }
        p.validate_reserved()?;
        Ok(p)
    }

    /// Checks what [`reserve_load_scale`](Self::reserve_load_scale) prepared: every
    /// discretisation finite, and (diode stage) the event location exact at every reserved load
    /// (else `rate_hz` is rejected with [`Reason::TickTooLong`]). [`Simulation::new`](crate::Simulation::new)
    /// calls it after reserving a scenario's loads.
    pub fn validate_reserved(&self) -> Result<()> {
        let bad = |m: &[f64]| m.iter().copied().find(|v| !v.is_finite());
        let mut first = None;
        for j in 0..2 {
            for k in 0..self.cache.len[j].min(PRECOMPUTED_SCALES) {
                let d = &self.cache.disc[j][k];
                first = first.or(bad(d.phi.as_slice())).or(bad(d.gamma.as_slice()));
                if let Some(ds) = &self.diode {
                    for t in &ds.cache[j][k].topo {
                        first = first.or(bad(t.disc.phi.as_slice())).or(bad(t.disc.gamma.as_slice()));
                    }
                }
            }
        }
        if first.is_some() {
            // Each table was checked on its own when reserved; with the squarings raised for
            // another one it still has to be finite.
            return Err(ConfigError::new("rate_hz", 1.0 / self.dt, Reason::NotDiscretisable));
        }
        if let Some(ds) = &self.diode {
            if ds.too_coarse {
                return Err(ConfigError::new("rate_hz", 1.0 / self.dt, Reason::TickTooLong));
            }
        }
        Ok(())
    }

    /// Wheel `j`'s diode-stage tables at load factor `r_scale` with at least `squarings`.
    fn diode_tables(&self, j: usize, r_scale: f64, squarings: u32) -> WheelTables {
        let j = j & 1;
        let buck = &self.params.buck[j];
        WheelTables::new(
            self.model,
            buck,
            &self.params.motor[j],
            buck.r * r_scale,
            &self.stage,
            self.dt,
            squarings,
        )
    }

    fn diode_squarings_needed(&self, j: usize, r_scale: f64) -> u32 {
        let j = j & 1;
        let buck = &self.params.buck[j];
        WheelTables::squarings_needed(
            self.model,
            buck,
            &self.params.motor[j],
            buck.r * r_scale,
            &self.stage,
            self.dt,
        )
    }

    /// Prepares for load scale `r_scale` (call at configuration time with every scale a
    /// scenario uses): precomputes both wheels' discretisations at that scale (up to
    /// [`PRECOMPUTED_SCALES`] scales per wheel), so that a change to it in the step only copies a
    /// table; and makes the rediscretisation of any other scale cost the same fixed work as the
    /// worst reserved one. The tables are what the change would compute: if this raises the
    /// number of squarings, the tables already made are recomputed with it.
    pub fn reserve_load_scale(&mut self, r_scale: f64) {
        if !(r_scale.is_finite() && r_scale > 0.0) {
            return;
        }
        let before = self.squarings;
        for j in 0..2 {
            let (a, b) = self.matrices(j, r_scale);
            self.squarings = self.squarings.max(wheel::squarings_needed(&a, &b, self.dt));
        }
        let diode_grew = self.reserve_diode_squarings(r_scale);
        for j in 0..2 {
            if self.squarings != before {
                for k in 0..self.cache.len[j].min(PRECOMPUTED_SCALES) {
                    self.cache.disc[j][k] = self.compute(j, self.cache.r_scale[j][k]);
                }
            }
            if diode_grew {
                for k in 0..self.cache.len[j].min(PRECOMPUTED_SCALES) {
                    self.cache_diode(j, k);
                }
            }
            let k = self.cache.len[j];
            if self.cache.find(j, r_scale).is_none() && k < PRECOMPUTED_SCALES {
                self.cache.r_scale[j][k] = r_scale;
                self.cache.disc[j][k] = self.compute(j, r_scale);
                self.cache.len[j] = k + 1;
                self.cache_diode(j, k);
            }
        }
    }

    /// Raises the diode tables' squarings to what `r_scale` needs; whether they grew.
    fn reserve_diode_squarings(&mut self, r_scale: f64) -> bool {
        let Some(before) = self.diode.as_ref().map(|d| d.squarings) else {
            return false;
        };
        let need = self.diode_squarings_needed(0, r_scale).max(self.diode_squarings_needed(1, r_scale));
        if let Some(d) = self.diode.as_mut() {
            d.squarings = before.max(need);
        }
        need > before
    }

    /// Fills the diode tables of wheel `j`'s cache slot `k` (if the stage has a diode).
    fn cache_diode(&mut self, j: usize, k: usize) {
        let Some(sq) = self.diode.as_ref().map(|d| d.squarings) else {
            return;
        };
        let (j, k) = (j & 1, k.min(PRECOMPUTED_SCALES - 1));
        let t = self.diode_tables(j, self.cache.r_scale[j][k], sq);
        if let Some(d) = self.diode.as_mut() {
            d.cache[j][k] = t;
            d.note_degree(&t);
        }
    }

    fn matrices(&self, j: usize, r_scale: f64) -> (Matrix4<f64>, Vector4<f64>) {
        wheel_matrices(self.model, &self.params, &self.stage, j, r_scale)
    }

    /// Wheel `j`'s discretisation at `r_scale` with the reserved squarings.
    fn compute(&self, j: usize, r_scale: f64) -> Discretisation {
        let (a, b) = self.matrices(j, r_scale);
        // Never fewer squarings than accuracy needs, even for a scale not reserved up front.
        let s = self.squarings.max(wheel::squarings_needed(&a, &b, self.dt));
        Discretisation::compute(&a, &b, self.dt, s)
    }

    fn rediscretise(&mut self, j: usize) {
        let j = j & 1;
        let r = self.r_scale[j];
        let o = Output::new(self.params.buck[j].r * r, self.stage.esr);
        (self.out[0].0[j], self.out[1].0[j]) = (o.k, o.kr);
        if self.diode.is_some() {
            let slot = self.cache.find(j, r).map(|k| k.min(PRECOMPUTED_SCALES - 1));
            let fresh = match slot {
                Some(_) => None,
                None => Some(self.diode_tables(j, r, self.diode.as_ref().map_or(0, |d| d.squarings))),
            };
            if let Some(d) = self.diode.as_mut() {
                d.now[j] = match (slot, fresh) {
                    (Some(k), _) => d.cache[j][k],
                    (None, Some(t)) => {
                        d.note_degree(&t);
                        t
                    }
                    (None, None) => d.now[j],
                };
                d.pairs.set(j, &d.now[j], self.e_now[j]);
            }
            return;
        }
        self.disc[j] = match self.cache.find(j, r) {
            Some(k) => self.cache.disc[j][k.min(PRECOMPUTED_SCALES - 1)],
            None => self.compute(j, r),
        };
        self.paired.set(j, &self.disc[j]);
    }

    /// Sets the load (R) and supply (E) of each converter as factors of the nominal values.
    /// A changed R switches that wheel to its precomputed discretisation if the scale was
    /// reserved, else recomputes it (fixed work, no allocation); E only
    /// scales the input. Non-finite or non-positive R factors are ignored (R keeps its value);
    /// a non-finite or negative E factor is treated as 0 (supply lost).
    pub fn set_scales(&mut self, r_scale: [f64; 2], e_scale: [f64; 2]) {
        for j in 0..2 {
            let r = r_scale[j];
            if r.is_finite() && r > 0.0 && r != self.r_scale[j] {
                self.r_scale[j] = r;
                self.rediscretise(j);
            }
            let e = e_scale[j];
            self.e_scale[j] = if e.is_finite() && e > 0.0 { e } else { 0.0 };
            let e_was = self.e_now[j];
            self.e_now[j] = self.params.buck[j].e * self.e_scale[j];
            if let Some(d) = self.diode.as_mut() {
                if self.e_now[j] != e_was {
                    d.pairs.set(j, &d.now[j], self.e_now[j]);
                }
            }
        }
    }

    /// Whether wheel `j` (0 = right) can run at load factor `r_scale` (finite, > 0): its
    /// tables at that load must be discretisable (see [`Reason::NotDiscretisable`]). A
    /// configuration-time check (it computes the tables), for every R factor a scenario or a
    /// caller will set; the error names `R` with index `j` and the factor.
    pub fn check_load_scale(&self, j: usize, r_scale: f64) -> Result<()> {
        let at = |e: ConfigError| ConfigError { index: Some(j & 1), ..e };
        positive("R", r_scale).map_err(at)?;
        if wheel_discretisable(self.model, &self.params, &self.stage, self.dt, j & 1, r_scale) {
            Ok(())
        } else {
            Err(ConfigError::at("R", j & 1, r_scale, Reason::NotDiscretisable))
        }
    }

    /// Whether wheel `j` can run at supply factor `e_scale`: finite, ≥ 0, and E·factor finite.
    /// The error names `E` with index `j` and the factor.
    pub fn check_supply_scale(&self, j: usize, e_scale: f64) -> Result<()> {
        let at = |e: ConfigError| ConfigError { index: Some(j & 1), ..e };
        crate::error::non_negative("E", e_scale).map_err(at)?;
        let e = self.params.buck[j & 1].e;
        crate::params::derived("E", e_scale, e * e_scale, "E*scale", true).map_err(at)
    }

    /// [`set_scales`](Self::set_scales) for a caller at configuration time (the open-loop
    /// plant driven from Python): every R factor must be finite and > 0 and discretisable
    /// ([`check_load_scale`](Self::check_load_scale)), every E factor finite and ≥ 0 with a finite
    /// supply ([`check_supply_scale`](Self::check_supply_scale)), else
    /// nothing changes and the error names `R` or `E` with the wheel's index. The smaller R
    /// factor is reserved first, so the change costs a table copy.
    pub fn set_scales_checked(&mut self, r_scale: [f64; 2], e_scale: [f64; 2]) -> Result<()> {
        for j in 0..2 {
            self.check_load_scale(j, r_scale[j])?;
            self.check_supply_scale(j, e_scale[j])?;
        }
        self.reserve_load_scale(r_scale[0].min(r_scale[1]));
        self.set_scales(r_scale, e_scale);
        Ok(())
    }

    /// Current (R, E) factors.
    pub fn scales(&self) -> ([f64; 2], [f64; 2]) {
        (self.r_scale, self.e_scale)
    }

    /// Advances one tick with switch states `u` = [u_r, u_l] held over it. Values are clamped to
    /// [0, 1]; NaN counts as open (0). A fraction acts as an averaged switch in a synchronous
    /// stage and as a PWM pulse (on for u·dt, then off) in a diode stage. States that end below
    /// [`TINY`](crate::wheels::TINY) in magnitude are set to 0 (never subnormal at rest).
    #[inline]
    pub fn step(&mut self, u: [f64; 2]) {
        self.step_with(u, 0.0, 0.0);
    }

    /// [`step`](Self::step), moving the companion pose along an arc of length `companion_ds`
    /// (m) that turns by `companion_dphi` (rad) in the same instructions (the stepper moves the
    /// reference robot this way: one lane-wise arc update serves both).
    // Always: the closed loop instantiates its step twice (with and without the measurement
    // chain), and the inliner would otherwise leave both copies a call.
    #[inline(always)]
    pub fn step_with(&mut self, u: [f64; 2], companion_ds: f64, companion_dphi: f64) {
        let (ds, dphi) = self.advance_wheels(u);
        self.poses.advance_arcs(PerWheel::new(ds, companion_ds), PerWheel::new(dphi, companion_dphi));
    }

    /// The companion pose and the sin and cos of its heading.
    #[inline]
    pub fn companion(&self) -> TrackedPose {
        self.poses.get(1)
    }

    /// Both drive trains over one tick; returns the robot's arc (Δs in m, Δφ in rad, eq. 2).
    #[inline(always)]
    fn advance_wheels(&mut self, u: [f64; 2]) -> (f64, f64) {
        let u = PerWheel(u).map(|uj| if uj >= 0.0 { uj.min(1.0) } else { 0.0 });
        let [dr, dl] = match self.diode.as_mut() {
            None => self.paired.step(&mut self.x, PerWheel(self.e_now) * u).0,
            Some(d) => Self::step_diode(d, &mut self.x, u, self.e_now, self.dt),
        };
        // A wheel at rest decays into subnormal floats, which would make every later step slow.
        for x in &mut self.x {
            *x = x.flush_tiny();
        }
        self.dtheta = PerWheel([dr, dl]);
        self.theta += self.dtheta;
        (self.half_r * (dr + dl), self.r_over_2l * (dr - dl))
    }

    /// Both wheels of the diode stage ([`diode::step_both`]). Not inlined: the ideal stage's
    /// step stays the code it was (the diode stage's adds a call).
    #[inline(never)]
    fn step_diode(d: &mut DiodeState, x: &mut [PerWheel; 4], u: PerWheel, e: [f64; 2], dt: f64) -> [f64; 2] {
        diode::step_both(&d.pairs, &d.now, d.degree, dt, x, u, e, &mut d.stats)
    }

    /// The plant's signals now (`v` is the output voltage, `vc` the capacitor's).
    #[inline]
    pub fn state(&self) -> PlantState {
        let [i, v, ia, omega] = self.x;
        let pose = Pose::new(self.poses.x.0[0], self.poses.y.0[0], self.poses.phi.0[0]);
        let out = if self.stage.esr == 0.0 { v.0 } else { (self.out[0] * v + self.out[1] * (i - ia)).0 };
        PlantState { pose, i: i.0, v: out, vc: v.0, ia: ia.0, omega: omega.0 }
    }

    /// Wheel angles θ_j, rad: the sum of every step's exact increment Δθ_j = ∫ω_j dt since
    /// construction or reset (what an ideal encoder reads; positive forward).
    #[inline]
    pub fn wheel_angles(&self) -> [f64; 2] {
        self.theta.0
    }

    /// The last step's exact wheel-angle increments Δθ_j = ∫ω_j dt over the tick, rad (0 before
    /// the first step and after a reset): the arcs the pose moved along.
    #[inline]
    pub fn wheel_increments(&self) -> [f64; 2] {
        self.dtheta.0
    }

    /// Sets both wheels' states (index 0 = right): inductor currents `i` (A), capacitor voltages
    /// `vc` (V), armature currents `ia` (A; kept at 0 by the design model, which has none) and
    /// wheel speeds `omega` (rad/s). The pose, the loads and the counters are left alone. Every
    /// value must be finite (the error names it, e.g. `state.vc[1]`).
    pub fn set_state(&mut self, i: [f64; 2], vc: [f64; 2], ia: [f64; 2], omega: [f64; 2]) -> Result<()> {
        let names = ["state.i", "state.vc", "state.ia", "state.omega"];
        for (s, (name, v)) in names.iter().zip([i, vc, ia, omega]).enumerate() {
            for j in 0..2 {
                if finite(name, v[j]).is_err() {
                    return Err(ConfigError::at(name, j, v[j], Reason::NotFinite));
                }
            }
            self.x[s] = PerWheel(v);
        }
        if self.model == PlantModel::Design {
            self.x[2] = PerWheel::default();
        }
        Ok(())
    }

    /// sin and cos of the robot's heading, carried along with it (saves the controller a libm
    /// call per tick).
    #[inline]
    pub fn heading_trig(&self) -> Trig {
        Trig { sin: self.poses.sin.0[0], cos: self.poses.cos.0[0] }
    }

    /// Back to rest at `pose` with nominal R and E (the diode stage's counters restart).
    pub fn reset(&mut self, pose: Pose) {
        self.x = [PerWheel::default(); 4];
        self.theta = PerWheel::default();
        self.dtheta = PerWheel::default();
        self.poses = PosePair::new(pose, Pose::default());
        self.set_scales([1.0; 2], [1.0; 2]);
        if let Some(d) = self.diode.as_mut() {
            d.stats = PowerStageStats::default();
        }
    }

    /// The power stage.
    pub fn power_stage(&self) -> &PowerStage {
        &self.stage
    }

    /// What the diode stage did since construction or reset (`None` for a synchronous stage).
    pub fn power_stage_stats(&self) -> Option<PowerStageStats> {
        self.diode.as_ref().map(|d| d.stats)
    }

    /// Base step dt, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The physics being integrated.
    pub fn model(&self) -> PlantModel {
        self.model
    }

    /// The (nominal, unscaled) plant parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The current discretisation of wheel `j` (0 = right, 1 = left) of a synchronous stage (a
    /// diode stage steps with per-topology tables instead).
    pub fn discretisation(&self, j: usize) -> &Discretisation {
        &self.disc[j & 1]
    }
}

/// Continuous-time (A, B) of wheel `j` at load factor `r_scale`: the ideal converter's, or the
/// synchronous stage's with its parasitics.
fn wheel_matrices(
    model: PlantModel,
    params: &Params,
    stage: &PowerStage,
    j: usize,
    r_scale: f64,
) -> (Matrix4<f64>, Vector4<f64>) {
    let j = j & 1;
    let buck = &params.buck[j];
    if stage.is_ideal() {
        wheel::continuous(model, buck, &params.motor[j], buck.r * r_scale)
    } else {
        power_stage::synchronous(model, buck, &params.motor[j], buck.r * r_scale, stage)
    }
}

/// Whether wheel `j`'s tables at load factor `r_scale` can be made: every augmented matrix M·dt
/// within the fixed-work exponential's range ([`expm::in_range`]) and every table finite.
/// Configuration time only (it computes the tables).
fn wheel_discretisable(
    model: PlantModel,
    params: &Params,
    stage: &PowerStage,
    dt: f64,
    j: usize,
    r_scale: f64,
) -> bool {
    let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
    let (a, b) = wheel_matrices(model, params, stage, j, r_scale);
    let norm = expm::norm1(&wheel::augmented(&a, &b, dt));
    if !expm::in_range(norm) {
        return false;
    }
    let d = Discretisation::compute(&a, &b, dt, expm::squarings_for(norm));
    if !(finite(d.phi.as_slice())
        && finite(d.gamma.as_slice())
        && finite(d.psi_w.as_slice())
        && d.ups_w.is_finite())
    {
        return false;
    }
    if stage.rectifier != Rectifier::Diode {
        return true;
    }
    let buck = &params.buck[j & 1];
    let r_load = buck.r * r_scale;
    for t in Topology::ALL {
        let (a, b) = power_stage::continuous(model, buck, &params.motor[j & 1], r_load, stage, t);
        if !expm::in_range(expm::norm1(&diode::augmented(&a, &b, dt))) {
            return false;
        }
    }
    let tables = WheelTables::new(model, buck, &params.motor[j & 1], r_load, stage, dt, 0);
    tables.topo.iter().all(|t| {
        finite(t.disc.phi.as_slice())
            && finite(t.disc.gamma.as_slice())
            && finite(t.disc.psi_w.as_slice())
            && finite(t.disc.ups_w.as_slice())
    })
}

/// The error for wheel `j`, whose tables at the nominal load cannot be made: the first value
/// whose replacement makes them possible is named (a power-stage component at its ideal 0, then
/// each converter and motor value at the paper's); `rate_hz` when none is enough on its own (a
/// higher rate shortens the tick).
fn blame_discretisation(
    model: PlantModel,
    params: &Params,
    stage: &PowerStage,
    rate_hz: f64,
    j: usize,
) -> ConfigError {
    let j = j & 1;
    let dt = 1.0 / rate_hz;
    let ok = |p: &Params, s: &PowerStage| wheel_discretisable(model, p, s, dt, j, 1.0);
    let blame = |param: &'static str, value: f64| ConfigError::new(param, value, Reason::NotDiscretisable);
    let values = |s: &PowerStage| [s.r_on, s.v_f, s.r_d, s.dcr, s.esr, s.v_f_body, s.r_d_body];
    for (f, name) in power_stage::NAMES.iter().enumerate() {
        let mut v = values(stage);
        if v[f] == 0.0 {
            continue;
        }
        v[f] = 0.0;
        let s = PowerStage { rectifier: stage.rectifier, ..PowerStage::new_unchecked(v) };
        if ok(params, &s) {
            return blame(name, values(stage)[f]);
        }
    }
    let paper = Params::default();
    let buck = |b: &Buck| [b.l, b.c, b.r, b.e];
    for (f, name) in crate::params::BUCK_NAMES[j + 1].iter().enumerate() {
        let mut v = buck(&params.buck[j]);
        v[f] = buck(&paper.buck[j])[f];
        let mut p = *params;
        p.buck[j] = Buck { l: v[0], c: v[1], r: v[2], e: v[3] };
        if ok(&p, stage) {
            return blame(name, buck(&params.buck[j])[f]);
        }
    }
    let motor = |m: &Motor| [m.tau, m.k, m.ke, m.km, m.ra, m.la];
    for (f, name) in crate::params::MOTOR_NAMES[j + 1].iter().enumerate() {
        let mut v = motor(&params.motor[j]);
        v[f] = motor(&paper.motor[j])[f];
        let Ok(m) = Motor::new(v[0], v[1], v[2], v[3], v[4], v[5]) else { continue };
        let mut p = *params;
        p.motor[j] = m;
        if ok(&p, stage) {
            return blame(name, motor(&params.motor[j])[f]);
        }
    }
    blame("rate_hz", rate_hz)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> Plant {
        Plant::new(PlantModel::Coupled, Params::default(), 50_000.0, Pose::default()).unwrap()
    }

    #[test]
    fn reserved_scales_switch_to_the_tables_a_change_would_compute() {
        let mut p = plant();
        let s0 = p.squarings;
        p.reserve_load_scale(0.5);
        p.reserve_load_scale(1e-4); // R = 10 mΩ: more squarings, the tables made before are recomputed
        assert!(p.squarings > s0);
        for j in 0..2 {
            assert_eq!(p.cache.len[j], 3);
            for k in 0..3 {
                assert_eq!(p.cache.disc[j][k], p.compute(j, p.cache.r_scale[j][k]));
            }
        }
        for r in [1e-4, 0.5, 1.0, 0.3] {
            p.set_scales([r, 1.0 / r.max(0.5)], [1.0; 2]);
            for j in 0..2 {
                assert_eq!(p.disc[j], p.compute(j, p.r_scale[j]), "scale {r}, wheel {j}");
            }
        }
        // Bad scales are neither reserved nor applied.
        p.reserve_load_scale(f64::NAN);
        p.reserve_load_scale(-1.0);
        assert_eq!(p.cache.len, [3, 3]);
    }

    #[test]
    fn scales_beyond_the_precomputed_ones_are_computed_in_the_step() {
        let mut p = plant();
        for k in 0..PRECOMPUTED_SCALES + 3 {
            p.reserve_load_scale(0.1 + 0.05 * k as f64);
        }
        assert_eq!(p.cache.len, [PRECOMPUTED_SCALES; 2]);
        let last = 0.1 + 0.05 * (PRECOMPUTED_SCALES + 2) as f64;
        assert_eq!(p.cache.find(0, last), None);
        p.set_scales([last, last], [1.0; 2]);
        assert_eq!(p.disc[0], p.compute(0, last));
        assert_eq!(p.disc[1], p.compute(1, last));
    }
}
