//! The Buck converter's power stage with real components: MOSFET on-resistance, a freewheeling
//! diode (forward drop and resistance) or a synchronous low-side switch, the MOSFET's body diode,
//! the inductor's DC resistance (DCR) and the output capacitor's equivalent series resistance
//! (ESR). See `docs/power-stage.md` for the circuit, the derivation and the presets' sources.
//!
//! # Circuit, states and output
//! Per wheel: supply E → high-side MOSFET → switch node → inductor L (with DCR R_L) → output node.
//! At the output node: the capacitor C in series with its ESR R_C, the load resistor R and the
//! motor's armature (coupled model). A freewheeling diode (anode at ground, cathode at the switch
//! node) or, in the synchronous stage, a low-side MOSFET closes the inductor's path when the
//! high-side switch is off.
//!
//! States (unchanged order): x = [i, v_C, i_a, ω] — inductor current i (A, positive from the switch
//! node to the output), capacitor voltage v_C (V, the voltage across C alone), armature current
//! i_a (A, positive into the motor) and wheel speed ω (rad/s). The **output voltage** v_o (what
//! the load and the motor see and what the controller measures) is algebraic:
//!
//! v_o = k·v_C + k·R_C·(i − i_a),   k = R/(R + R_C)   (design model: i_a = 0),
//!
//! so v_o = v_C when R_C = 0. Every topology is affine in x with held inputs w = [E, 1] (the 1
//! carries the diodes' forward drops), so one augmented matrix exponential discretises it exactly.
//!
//! # Topologies
//! | topology | switch node v_sw | valid while |
//! |---|---|---|
//! | `On` (u = 1) | E − R_on·i | always (channel conducts both ways; see below) |
//! | `Freewheel` (u = 0, diode) | −V_F − R_D·i | i > 0 |
//! | `Blocked` (u = 0, diode) | (floats: i ≡ 0) | −V_F ≤ v_o ≤ E + V_F,body |
//! | `Reverse` (u = 0, diode) | E + V_F,body − R_D,body·i | i < 0 (body diode returns current to E) |
//! | synchronous, u ∈ [0, 1] | u·E − R_on·i | always (both switches have R_on; u averages) |
//!
//! and L di/dt = v_sw − R_L·i − v_o in each. Neglected (documented limits): the freewheeling
//! diode conducting in parallel with the on MOSFET (needs R_on·i > E + V_F, ~640 A for the
//! prototype), the body diode in parallel with a conducting channel (|i|·R_on > V_F,body, ~18 A),
//! dead time, switching transitions, reverse recovery and component temperature drift.

use nalgebra::{Matrix4, Matrix4x2, RowVector2, RowVector4, Vector4};

use super::wheel::PlantModel;
use crate::error::{non_negative, Result};
use crate::params::{Buck, Motor};

/// What carries the inductor current while the high-side switch is off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rectifier {
    /// A low-side MOSFET driven in antiphase (synchronous rectification): the current may reverse,
    /// the converter never leaves continuous conduction. With all resistances 0 this is the ideal
    /// converter of eq. 26–27. A fractional u is an averaged switch.
    #[default]
    Synchronous,
    /// A freewheeling diode (MOSFET + diode, the usual build): the current cannot reverse through
    /// it, so at light load the converter enters discontinuous conduction. A fractional u is a
    /// PWM pulse: on for u·dt at the start of the tick, off for the rest.
    Diode,
}

/// Non-ideal components of both converters (one set for both: they are the same build). All
/// values SI and ≥ 0; see the module documentation for the circuit and sign conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerStage {
    /// Synchronous low-side switch or freewheeling diode.
    pub rectifier: Rectifier,
    /// MOSFET on-resistance R_on, Ω (the high-side switch; also the low-side one when synchronous).
    pub r_on: f64,
    /// Freewheeling diode's forward drop V_F (threshold of its piecewise-linear model), V.
    pub v_f: f64,
    /// Freewheeling diode's forward resistance R_D, Ω (drop V_F + R_D·i while conducting).
    pub r_d: f64,
    /// Inductor DC resistance R_L (DCR), Ω.
    pub dcr: f64,
    /// Output capacitor's equivalent series resistance R_C (ESR), Ω.
    pub esr: f64,
    /// Forward drop of the high-side MOSFET's body diode, V (diode stage, reverse current only).
    pub v_f_body: f64,
    /// Forward resistance of the body diode, Ω.
    pub r_d_body: f64,
}

impl Default for PowerStage {
    fn default() -> Self {
        Self::ideal()
    }
}

/// Names used in errors (they are also the Python field and TOML key names).
pub(crate) const NAMES: [&str; 7] = [
    "power_stage.R_on",
    "power_stage.V_F",
    "power_stage.R_D",
    "power_stage.DCR",
    "power_stage.ESR",
    "power_stage.V_F_body",
    "power_stage.R_D_body",
];

impl PowerStage {
    /// Today's converter: synchronous, ideal switches, no parasitics (eq. 26–27 exactly).
    pub const fn ideal() -> Self {
        Self {
            rectifier: Rectifier::Synchronous,
            r_on: 0.0,
            v_f: 0.0,
            r_d: 0.0,
            dcr: 0.0,
            esr: 0.0,
            v_f_body: 0.0,
            r_d_body: 0.0,
        }
    }

    /// A diode Buck like the paper's (L ≈ 10 mH, C = 220 µF, E = 28 V, a few amps). The paper
    /// gives none of these values; each is an assumption (sources in `docs/power-stage.md`):
    /// - R_on = 44 mΩ: 100 V N-MOSFET of the IRF540N class, maximum R_DS(on) at V_GS = 10 V, 25 °C;
    /// - V_F = 0.326 V, R_D = 66.4 mΩ: 40 V / 3 A Schottky of the 1N5822 class, the line through
    ///   its maximum forward voltages 0.525 V at 3 A and 0.95 V at 9.4 A (25 °C);
    /// - DCR = 0.2 Ω: estimate for a 10 mH choke rated a few amps (≈ 290 turns of ~1.2 mm wire);
    /// - ESR = 0.1 Ω: a 220 µF / 50 V low-impedance aluminium electrolytic at kHz frequencies;
    /// - body diode 0.8 V + 25 mΩ: a silicon p-n knee, sloped to the IRF540N's maximum
    ///   V_SD = 1.2 V at 16 A.
    pub const fn prototype() -> Self {
        Self {
            rectifier: Rectifier::Diode,
            r_on: 0.044,
            v_f: 0.326,
            r_d: 0.0664,
            dcr: 0.2,
            esr: 0.1,
            v_f_body: 0.8,
            r_d_body: 0.025,
        }
    }

    /// A validated power stage: every value finite and ≥ 0 (the error names it).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rectifier: Rectifier,
        r_on: f64,
        v_f: f64,
        r_d: f64,
        dcr: f64,
        esr: f64,
        v_f_body: f64,
        r_d_body: f64,
    ) -> Result<Self> {
        Self { rectifier, r_on, v_f, r_d, dcr, esr, v_f_body, r_d_body }.validated()
    }

    /// A synchronous stage with the values in [`NAMES`] order, unchecked (the plant's own
    /// what-if checks build these from validated values).
    pub(crate) const fn new_unchecked(v: [f64; 7]) -> Self {
        Self {
            rectifier: Rectifier::Synchronous,
            r_on: v[0],
            v_f: v[1],
            r_d: v[2],
            dcr: v[3],
            esr: v[4],
            v_f_body: v[5],
            r_d_body: v[6],
        }
    }

    /// This stage, validated (see [`new`](Self::new)).
    pub fn validated(self) -> Result<Self> {
        let v = [self.r_on, self.v_f, self.r_d, self.dcr, self.esr, self.v_f_body, self.r_d_body];
        for (name, x) in NAMES.iter().zip(v) {
            non_negative(name, x)?;
        }
        Ok(self)
    }

    /// Whether this is [`ideal`](Self::ideal) in effect: synchronous with R_on = DCR = ESR = 0 (the
    /// diode values are then unused). The plant then runs today's code, bit for bit.
    pub fn is_ideal(&self) -> bool {
        self.rectifier == Rectifier::Synchronous && self.r_on == 0.0 && self.dcr == 0.0 && self.esr == 0.0
    }
}

/// A circuit configuration of the diode stage (index into per-topology tables).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topology {
    /// High-side MOSFET on.
    On = 0,
    /// Switch off, freewheeling diode conducting (i > 0).
    Freewheel = 1,
    /// Switch off, both diodes blocking: i ≡ 0 (discontinuous conduction).
    Blocked = 2,
    /// Switch off, body diode conducting (i < 0).
    Reverse = 3,
}

/// Number of [`Topology`] variants.
pub const TOPOLOGIES: usize = 4;

impl Topology {
    /// All topologies in index order.
    pub const ALL: [Topology; TOPOLOGIES] =
        [Topology::On, Topology::Freewheel, Topology::Blocked, Topology::Reverse];

    /// The switch-off topology a current `i` (A) is in at the start of an interval: the diode
    /// carries a positive current, the body diode a negative one, none carries zero.
    #[inline]
    pub fn off_for(i: f64) -> Self {
        if i > 0.0 {
            Topology::Freewheel
        } else if i < 0.0 {
            Topology::Reverse
        } else {
            Topology::Blocked
        }
    }
}

/// Output-node coefficients: v_o = k·v_C + kr·(i − i_a), with k = R/(R + R_C), kr = k·R_C.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// k = R/(R + R_C).
    pub k: f64,
    /// kr = R·R_C/(R + R_C) (R ∥ R_C), Ω.
    pub kr: f64,
}

impl Output {
    /// For load `r_load` (Ω) and ESR `esr` (Ω).
    pub fn new(r_load: f64, esr: f64) -> Self {
        let k = r_load / (r_load + esr);
        Self { k, kr: k * esr }
    }

    /// v_o from the states (V).
    #[inline]
    pub fn voltage(&self, i: f64, v_c: f64, i_a: f64) -> f64 {
        self.k * v_c + self.kr * (i - i_a)
    }
}

/// Continuous-time ẋ = A·x + B·w of one wheel in topology `t`, w = [E, 1] held, for load
/// `r_load` (Ω). Written from the circuit (module documentation): the inductor row from
/// L di/dt = v_sw − R_L·i − v_o, the capacitor row from C dv_C/dt = i − i_a − v_o/R, the motor
/// rows from eq. 10–11 (coupled) or eq. 12 (design) driven by v_o.
#[rustfmt::skip]
pub fn continuous(
    model: PlantModel,
    buck: &Buck,
    motor: &Motor,
    r_load: f64,
    stage: &PowerStage,
    t: Topology,
) -> (Matrix4<f64>, Matrix4x2<f64>) {
    let (l, c) = (buck.l, buck.c);
    let o = Output::new(r_load, stage.esr);
    let (k, kr) = (o.k, o.kr);
    // Switch-node resistance and the input coefficients of [E, 1] in v_sw.
    let (r_sw, e_coef, one_coef) = match t {
        Topology::On => (stage.r_on, 1.0, 0.0),
        Topology::Freewheel => (stage.r_d, 0.0, -stage.v_f),
        Topology::Reverse => (stage.r_d_body, 1.0, stage.v_f_body),
        Topology::Blocked => (0.0, 0.0, 0.0),
    };
    // With i ≡ 0 the inductor row and the current's column vanish.
    let live = if t == Topology::Blocked { 0.0 } else { 1.0 };
    let r_i = (r_sw + stage.dcr + kr) / l;
    let rs = r_load + stage.esr;
    let a = match model {
        PlantModel::Coupled => Matrix4::new(
            -r_i * live, -k / l * live, kr / l * live, 0.0,
            k / c * live, -1.0 / (rs * c), -k / c, 0.0,
            kr / motor.la * live, k / motor.la, -(motor.ra + kr) / motor.la, -motor.ke / motor.la,
            0.0, 0.0, motor.km / motor.j, -motor.b / motor.j,
        ),
        PlantModel::Design => Matrix4::new(
            -r_i * live, -k / l * live, 0.0, 0.0,
            k / c * live, -1.0 / (rs * c), 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
            motor.phi() * kr * live, motor.phi() * k, 0.0, -motor.zeta(),
        ),
    };
    let b = Matrix4x2::new(
        e_coef / l * live, one_coef / l * live,
        0.0, 0.0,
        0.0, 0.0,
        0.0, 0.0,
    );
    (a, b)
}

/// Continuous (A, B) of the synchronous stage: w = E·u in B's single column (the two switches
/// have the same R_on, so u only scales the input and a fraction is the exact average).
pub fn synchronous(
    model: PlantModel,
    buck: &Buck,
    motor: &Motor,
    r_load: f64,
    stage: &PowerStage,
) -> (Matrix4<f64>, Vector4<f64>) {
    let (a, b) = continuous(model, buck, motor, r_load, stage, Topology::On);
    (a, b.column(0).into_owned())
}

/// An affine event function g = c·x + c_w·w of the states and the held inputs w = [E, 1]; the
/// diode stage changes topology where g falls through 0 (g > 0 while the topology is valid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventFn {
    /// Coefficients of [i, v_C, i_a, ω].
    pub c: RowVector4<f64>,
    /// Coefficients of [E, 1].
    pub cw: RowVector2<f64>,
}

impl EventFn {
    /// g at state `x`, inputs `w`.
    #[inline]
    pub fn eval(&self, x: &Vector4<f64>, w: &nalgebra::Vector2<f64>) -> f64 {
        (self.c * x)[0] + (self.cw * w)[0]
    }
}

/// Which event ends a topology and what follows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Freewheel → Blocked: the diode current falls to 0 (g = i).
    DiodeOff = 0,
    /// Reverse → Blocked: the body-diode current rises to 0 (g = −i).
    BodyDiodeOff = 1,
    /// Blocked → Freewheel: the output falls to −V_F, the diode turns on (g = v_o + V_F).
    DiodeOn = 2,
    /// Blocked → Reverse: the output rises to E + V_F,body, the body diode turns on
    /// (g = E + V_F,body − v_o).
    BodyDiodeOn = 3,
}

/// Number of [`Exit`] variants.
pub const EXITS: usize = 4;

impl Exit {
    /// All exits in index order.
    pub const ALL: [Exit; EXITS] = [Exit::DiodeOff, Exit::BodyDiodeOff, Exit::DiodeOn, Exit::BodyDiodeOn];

    /// The topology this exit leaves.
    pub const fn from(self) -> Topology {
        match self {
            Exit::DiodeOff => Topology::Freewheel,
            Exit::BodyDiodeOff => Topology::Reverse,
            Exit::DiodeOn | Exit::BodyDiodeOn => Topology::Blocked,
        }
    }

    /// The topology it enters.
    pub const fn to(self) -> Topology {
        match self {
            Exit::DiodeOff | Exit::BodyDiodeOff => Topology::Blocked,
            Exit::DiodeOn => Topology::Freewheel,
            Exit::BodyDiodeOn => Topology::Reverse,
        }
    }

    /// Its event function for load `r_load` (Ω). In the blocked state (i = 0) the switch node
    /// floats at v_o, so the freewheeling diode (anode at ground) is forward-biased once
    /// v_o < −V_F and the body diode (cathode at E) once v_o > E + V_F,body.
    pub fn function(self, model: PlantModel, r_load: f64, stage: &PowerStage) -> EventFn {
        let o = Output::new(r_load, stage.esr);
        // v_o with i = 0; the design model has no armature current.
        let kr_a = if model == PlantModel::Coupled { o.kr } else { 0.0 };
        let (c, cw) = match self {
            Exit::DiodeOff => (RowVector4::new(1.0, 0.0, 0.0, 0.0), RowVector2::zeros()),
            Exit::BodyDiodeOff => (RowVector4::new(-1.0, 0.0, 0.0, 0.0), RowVector2::zeros()),
            Exit::DiodeOn => (RowVector4::new(0.0, o.k, -kr_a, 0.0), RowVector2::new(0.0, stage.v_f)),
            Exit::BodyDiodeOn => {
                (RowVector4::new(0.0, -o.k, kr_a, 0.0), RowVector2::new(1.0, stage.v_f_body))
            }
        };
        EventFn { c, cw }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use nalgebra::Vector2;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn validation_names_the_parameter_and_the_value() {
        assert!(PowerStage::prototype().validated().is_ok());
        assert!(PowerStage::ideal().validated().is_ok());
        let e = PowerStage::new(Rectifier::Diode, 0.1, -0.3, 0.0, 0.0, 0.0, 0.0, 0.0).unwrap_err();
        assert_eq!((e.param, e.value, e.reason), ("power_stage.V_F", -0.3, crate::Reason::Negative));
        let e = PowerStage { esr: f64::NAN, ..PowerStage::prototype() }.validated().unwrap_err();
        assert_eq!((e.param, e.reason), ("power_stage.ESR", crate::Reason::NotFinite));
        let e = PowerStage { r_d_body: f64::INFINITY, ..PowerStage::ideal() }.validated().unwrap_err();
        assert_eq!(e.param, "power_stage.R_D_body");
        assert!(PowerStage::ideal().is_ideal());
        assert!(!PowerStage::prototype().is_ideal());
        assert!(!PowerStage { dcr: 1e-3, ..PowerStage::ideal() }.is_ideal());
        assert!(!PowerStage { rectifier: Rectifier::Diode, ..PowerStage::ideal() }.is_ideal());
        // Diode values do not matter to a synchronous stage.
        assert!(PowerStage { v_f: 0.7, ..PowerStage::ideal() }.is_ideal());
    }

    /// Hand-computed entries for round numbers: L = 0.01, C = 1e-4, R = 9, R_C = 1 (k = 0.9,
    /// kr = 0.9), R_on = 0.5, R_D = 0.25, R_L = 0.1, V_F = 0.4, V_Fb = 0.8, R_Db = 0.2.
    #[test]
    fn matrices_by_hand() {
        let buck = Buck { l: 0.01, c: 1e-4, r: 9.0, e: 20.0 };
        let motor = Params::default().motor[0];
        let st = PowerStage {
            rectifier: Rectifier::Diode,
            r_on: 0.5,
            v_f: 0.4,
            r_d: 0.25,
            dcr: 0.1,
            esr: 1.0,
            v_f_body: 0.8,
            r_d_body: 0.2,
        };
        let o = Output::new(9.0, 1.0);
        assert!(close(o.k, 0.9) && close(o.kr, 0.9));
        // v_o = 0.9·10 + 0.9·(2 − 0.5).
        assert!(close(o.voltage(2.0, 10.0, 0.5), 10.35));
        let (a, b) = continuous(PlantModel::Coupled, &buck, &motor, 9.0, &st, Topology::On);
        // L di/dt = E − (0.5 + 0.1 + 0.9) i − 0.9 v_C + 0.9 i_a
        assert!(close(a[(0, 0)], -150.0) && close(a[(0, 1)], -90.0) && close(a[(0, 2)], 90.0));
        assert_eq!(a[(0, 3)], 0.0);
        assert!(close(b[(0, 0)], 100.0) && b[(0, 1)] == 0.0);
        // C dv_C/dt = 0.9 i − 0.9 i_a − v_C/10
        assert!(close(a[(1, 0)], 9000.0) && close(a[(1, 1)], -1000.0) && close(a[(1, 2)], -9000.0));
        // L_a di_a/dt = 0.9 v_C + 0.9 i − (R_a + 0.9) i_a − k_e ω
        assert!(close(a[(2, 0)], 0.9 / motor.la) && close(a[(2, 1)], 0.9 / motor.la));
        assert!(close(a[(2, 2)], -(motor.ra + 0.9) / motor.la) && close(a[(2, 3)], -motor.ke / motor.la));
        assert!(close(a[(3, 2)], motor.km / motor.j) && close(a[(3, 3)], -motor.b / motor.j));
        let (a, b) = continuous(PlantModel::Coupled, &buck, &motor, 9.0, &st, Topology::Freewheel);
        // L di/dt = −0.4 − (0.25 + 0.1 + 0.9) i − …
        assert!(close(a[(0, 0)], -125.0) && b[(0, 0)] == 0.0 && close(b[(0, 1)], -40.0));
        let (a, b) = continuous(PlantModel::Coupled, &buck, &motor, 9.0, &st, Topology::Reverse);
        // L di/dt = E + 0.8 − (0.2 + 0.1 + 0.9) i − …
        assert!(close(a[(0, 0)], -120.0) && close(b[(0, 0)], 100.0) && close(b[(0, 1)], 80.0));
        let (a, b) = continuous(PlantModel::Coupled, &buck, &motor, 9.0, &st, Topology::Blocked);
        assert_eq!(a.row(0).iter().chain(a.column(0).iter()).fold(0.0, |m: f64, v| m.max(v.abs())), 0.0);
        assert_eq!(b, Matrix4x2::zeros());
        assert!(close(a[(1, 1)], -1000.0) && close(a[(2, 1)], 0.9 / motor.la));
        // Design model: ω̇ = φ (0.9 v_C + 0.9 i) − ζ ω, no armature row.
        let (a, _) = continuous(PlantModel::Design, &buck, &motor, 9.0, &st, Topology::On);
        assert!(close(a[(3, 1)], 0.9 * motor.phi()) && close(a[(3, 0)], 0.9 * motor.phi()));
        assert_eq!(a.row(2).iter().fold(0.0, |m: f64, v| m.max(v.abs())), 0.0);
        assert!(close(a[(1, 0)], 9000.0) && a[(1, 2)] == 0.0);
        // The converter's rows are the coupled model's: L di/dt = E − 1.5 i − 0.9 v_C,
        // C dv_C/dt = 0.9 i − v_C/10; and ω̇ = … − ζ ω.
        assert!(close(a[(0, 0)], -150.0) && close(a[(0, 1)], -90.0) && a[(0, 2)] == 0.0);
        assert!(close(a[(1, 1)], -1000.0) && close(a[(3, 3)], -motor.zeta()) && a[(3, 2)] == 0.0);
        let (a, _) = continuous(PlantModel::Design, &buck, &motor, 9.0, &st, Topology::Blocked);
        assert!(a[(0, 0)] == 0.0 && a[(1, 0)] == 0.0 && a[(3, 0)] == 0.0);
        assert!(close(a[(1, 1)], -1000.0) && close(a[(3, 1)], 0.9 * motor.phi()));
    }

    #[test]
    fn zero_parasitics_give_the_ideal_converter() {
        let p = Params::default();
        for model in [PlantModel::Coupled, PlantModel::Design] {
            for r in [100.0, 9.0] {
                let (a0, b0) = super::super::wheel::continuous(model, &p.buck[0], &p.motor[0], r);
                let (a, b) = synchronous(model, &p.buck[0], &p.motor[0], r, &PowerStage::ideal());
                assert_eq!(a.map(f64::abs), a0.map(f64::abs), "{model:?}");
                assert_eq!(b, b0);
            }
        }
    }

    #[test]
    fn event_functions_by_hand() {
        let st = PowerStage { esr: 1.0, v_f: 0.4, v_f_body: 0.8, ..PowerStage::prototype() };
        let w = Vector2::new(20.0, 1.0);
        let x = Vector4::new(0.0, 10.0, 2.0, 5.0);
        // v_o = 0.9·10 − 0.9·2 = 7.2 with i = 0
        let f = |e: Exit| e.function(PlantModel::Coupled, 9.0, &st).eval(&x, &w);
        assert!(close(f(Exit::DiodeOn), 7.6));
        assert!(close(f(Exit::BodyDiodeOn), 20.0 + 0.8 - 7.2));
        assert_eq!(f(Exit::DiodeOff), 0.0);
        let x = Vector4::new(-0.3, 10.0, 2.0, 5.0);
        assert!(close(Exit::BodyDiodeOff.function(PlantModel::Coupled, 9.0, &st).eval(&x, &w), 0.3));
        assert!(close(Exit::DiodeOn.function(PlantModel::Design, 9.0, &st).eval(&x, &w), 9.4));
        for e in Exit::ALL {
            assert_ne!(e.from(), e.to());
        }
        assert_eq!(Topology::off_for(1e-300), Topology::Freewheel);
        assert_eq!(Topology::off_for(-0.0), Topology::Blocked);
        assert_eq!(Topology::off_for(-2.0), Topology::Reverse);
    }
}
