//! The plant's non-ideal power stage against an independent integration of the switched circuit,
//! in Rust so that `cargo test` (and cargo-mutants, which cannot see the Python suite) checks the
//! diode stage's values and not only that it runs.
//!
//! The reference uses none of the plant's code. It is written from the circuit: the output node
//! by Kirchhoff's current law (i = (v_o − v_C)/ESR + v_o/R + i_a), the switch node by the
//! conducting device, the motor by eq. 10–11 (coupled) or eq. 12 (design). Each topology is
//! integrated by classical RK4 with 128 substeps a tick (|λ|·h ≤ 5e-3 here, so the local error is
//! below 1e-14 of the state a substep); an event function that is ≤ 0 at the end of a substep is
//! located by 64 bisections of that substep, each a single RK4 step from its start. The diodes' state machine
//! is the textbook one: switch on, the channel conducts both ways; off with i > 0 the freewheeling
//! diode conducts until i falls to 0; off with i < 0 the body diode until i rises to 0; off with
//! i = 0 both block until v_o falls below −V_F or rises above E + V_F,body (a diode already
//! forward-biased at i = 0 conducts at once). A fractional u is a PWM pulse on for u·dt at the
//! start of the tick in the diode stage, the average u·E in the synchronous one.
//!
//! 2,000 random plants (each wheel its own state, random components 0–3× the prototype's, some
//! synchronous, no ESR or no drops; a quarter with a faster converter, L and C down to 0.3× and
//! 0.1×; both plant models; 50, 20 and 10 kHz; scaled loads and supplies), 4 ticks of random
//! switch states each, drawn so that the converter crosses the conduction boundary both ways, including event functions that dip below 0 and come back inside
//! one tick (which the plant's no-event bound must not certify). Criterion per case and state:
//! |plant − reference| ≤ 1e-10 × the largest magnitude of that state in the case, counted from
//! 1 mA / 1 mV / 1 mrad/s (and 1 mrad/s·dt for the wheel-angle increment); and the plant's
//! blocking and unblocking counters equal the events the reference located. Measured worst
//! (2026-12-23): 9e-12 for i, 4e-12 for v_C, 3e-12 for i_a, 2e-14 for ω and 2e-14 for Δθ. Twice
//! the substeps cut it eightfold (measured on an earlier case set: 7e-12 to 9e-13 for i; RK4's
//! error goes as h⁴), so the limit is the reference's. `cargo test --release -p ddwmr-core --test power_stage_reference -- --nocapture`
//! prints them.

use ddwmr_core::plant::{Plant, PowerStage, Rectifier};
use ddwmr_core::{Params, PlantModel, Pose};

/// One wheel's circuit and motor, R and E as in effect (scaled).
#[derive(Debug, Clone, Copy)]
struct Wheel {
    l: f64,
    c: f64,
    r: f64,
    e: f64,
    ra: f64,
    la: f64,
    ke: f64,
    km: f64,
    b: f64,
    j: f64,
    k: f64,
    tau: f64,
    coupled: bool,
    /// The tick, s.
    dt: f64,
}

/// Which devices conduct. `Sync(u)`: the synchronous stage's averaged switch.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Topo {
    On,
    Freewheel,
    Reverse,
    Blocked,
    Sync(f64),
}

/// State [i, v_C, i_a, ω, θ] (θ integrates ω, so the tick's angle increment comes with it).
type Y = [f64; 5];

fn output_voltage(w: &Wheel, st: &PowerStage, y: &Y) -> f64 {
    let ia = if w.coupled { y[2] } else { 0.0 };
    if st.esr == 0.0 {
        y[1]
    } else {
        (y[0] - ia + y[1] / st.esr) / (1.0 / st.esr + 1.0 / w.r)
    }
}

fn rhs(w: &Wheel, st: &PowerStage, t: Topo, y: &Y) -> Y {
    let (i, vc, om) = (y[0], y[1], y[3]);
    let ia = if w.coupled { y[2] } else { 0.0 };
    let vo = output_voltage(w, st, y);
    // Current into the capacitor branch.
    let ic = if st.esr == 0.0 { i - ia - vo / w.r } else { (vo - vc) / st.esr };
    // Switch node v_sw = e_sw − r_sw·i of the conducting device.
    let (e_sw, r_sw) = match t {
        Topo::On => (w.e, st.r_on),
        Topo::Freewheel => (-st.v_f, st.r_d),
        Topo::Reverse => (w.e + st.v_f_body, st.r_d_body),
        Topo::Blocked => (0.0, 0.0),
        Topo::Sync(u) => (u * w.e, st.r_on),
    };
    let di = if t == Topo::Blocked { 0.0 } else { (e_sw - (r_sw + st.dcr) * i - vo) / w.l };
    let (dia, dom) = if w.coupled {
        ((vo - w.ra * ia - w.ke * om) / w.la, (w.km * ia - w.b * om) / w.j)
    } else {
        (0.0, (w.k * vo - om) / w.tau)
    };
    [di, ic / w.c, dia, dom, om]
}

fn axpy(y: &Y, h: f64, k: &Y) -> Y {
    core::array::from_fn(|n| y[n] + h * k[n])
}

fn rk4(w: &Wheel, st: &PowerStage, t: Topo, y: &Y, h: f64) -> Y {
    let k1 = rhs(w, st, t, y);
    let k2 = rhs(w, st, t, &axpy(y, h / 2.0, &k1));
    let k3 = rhs(w, st, t, &axpy(y, h / 2.0, &k2));
    let k4 = rhs(w, st, t, &axpy(y, h, &k3));
    core::array::from_fn(|n| y[n] + h / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n]))
}

/// The event functions that end topology `t` (each > 0 while it holds) and what each leads to.
fn exits(w: &Wheel, st: &PowerStage, t: Topo, y: &Y) -> [(f64, Topo); 2] {
    let none = (f64::INFINITY, Topo::Blocked);
    match t {
        Topo::Freewheel => [(y[0], Topo::Blocked), none],
        Topo::Reverse => [(-y[0], Topo::Blocked), none],
        Topo::Blocked => {
            let vo = output_voltage(w, st, y);
            [(vo + st.v_f, Topo::Freewheel), (w.e + st.v_f_body - vo, Topo::Reverse)]
        }
        Topo::On | Topo::Sync(_) => [none, none],
    }
}

/// Switch off at state `y`: the device that conducts (at i = 0 a forward-biased diode at once).
fn off_topology(w: &Wheel, st: &PowerStage, y: &Y) -> Topo {
    if y[0] > 0.0 {
        return Topo::Freewheel;
    }
    if y[0] < 0.0 {
        return Topo::Reverse;
    }
    let vo = output_voltage(w, st, y);
    if vo + st.v_f <= 0.0 {
        Topo::Freewheel
    } else if w.e + st.v_f_body - vo <= 0.0 {
        Topo::Reverse
    } else {
        Topo::Blocked
    }
}

const SUBSTEPS: usize = 128;

/// Topology `t` from time `t0` (state `y`) to `t1`, or to its first event: the end time, the
/// state there and the topology the event leads to. `entered`: a conduction interval starting at
/// i = 0, whose event function starts at 0 (its first substep must end with the current flowing).
fn segment(
    w: &Wheel,
    st: &PowerStage,
    t: Topo,
    t0: f64,
    t1: f64,
    mut y: Y,
    entered: bool,
) -> (f64, Y, Option<Topo>) {
    let n = (((t1 - t0) / (w.dt / SUBSTEPS as f64)).ceil() as usize).max(1);
    let h = (t1 - t0) / n as f64;
    for m in 0..n {
        let y1 = rk4(w, st, t, &y, h);
        let g = exits(w, st, t, &y1);
        if g.iter().any(|e| e.0 <= 0.0) {
            assert!(!(entered && m == 0), "reference: a conduction ends in the substep it starts");
            // Earliest zero among the exits that crossed, each by bisection of this substep.
            let mut best: Option<(f64, Topo)> = None;
            for (e, (gk, next)) in g.iter().enumerate() {
                if *gk > 0.0 {
                    continue;
                }
                assert!(exits(w, st, t, &y)[e].0 > 0.0, "reference: no bracket");
                let (mut lo, mut hi) = (0.0, h);
                for _ in 0..64 {
                    let mid = 0.5 * (lo + hi);
                    if exits(w, st, t, &rk4(w, st, t, &y, mid))[e].0 > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                if best.is_none_or(|(b, _)| hi < b) {
                    best = Some((hi, *next));
                }
            }
            let (tau, next) = best.unwrap();
            return (t0 + m as f64 * h + tau, rk4(w, st, t, &y, tau), Some(next));
        }
        y = y1;
    }
    (t1, y, None)
}

/// Events of one reference tick.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct Events {
    blocking: u64,
    unblocking: u64,
}

/// One tick with switch state `u` from `y` (θ reset to 0, so the end θ is the increment).
fn reference_tick(w: &Wheel, st: &PowerStage, y: &Y, u: f64) -> (Y, Events) {
    let dt = w.dt;
    let mut y = *y;
    y[4] = 0.0;
    let mut ev = Events::default();
    if st.rectifier == Rectifier::Synchronous {
        return (segment(w, st, Topo::Sync(u), 0.0, dt, y, false).1, ev);
    }
    let mut t = 0.0;
    if u > 0.0 {
        let on_end = if u >= 1.0 { dt } else { u * dt };
        y = segment(w, st, Topo::On, 0.0, on_end, y, false).1;
        t = on_end;
    }
    if t >= dt {
        return (y, ev);
    }
    let mut topo = off_topology(w, st, &y);
    let mut entered = y[0] == 0.0 && topo != Topo::Blocked;
    ev.unblocking += u64::from(entered);
    for _ in 0..10 {
        let (t_end, y_end, hit) = segment(w, st, topo, t, dt, y, entered);
        t = t_end;
        y = y_end;
        let Some(next) = hit else { return (y, ev) };
        // Every diode event happens at i = 0.
        y[0] = 0.0;
        if next == Topo::Blocked {
            ev.blocking += 1;
            topo = off_topology(w, st, &y);
            entered = topo != Topo::Blocked;
        } else {
            topo = next;
            entered = true;
        }
        ev.unblocking += u64::from(entered);
    }
    panic!("reference: more than 10 diode events in a tick");
}

/// xorshift64: reproducible cases without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn pick(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

/// A random stage: each component 0–3× the prototype's; some synchronous, some without ESR or
/// without the freewheeling diode's drop.
fn random_stage(rng: &mut Rng) -> PowerStage {
    let p = PowerStage::prototype();
    let mut f = |x: f64| x * rng.range(0.0, 3.0);
    let mut st = PowerStage {
        rectifier: Rectifier::Diode,
        r_on: f(p.r_on),
        v_f: f(p.v_f),
        r_d: f(p.r_d),
        dcr: f(p.dcr),
        esr: f(p.esr),
        v_f_body: f(p.v_f_body),
        r_d_body: f(p.r_d_body),
    };
    match rng.pick(10) {
        0 | 1 => st.rectifier = Rectifier::Synchronous,
        2 => st.esr = 0.0,
        3 => st.v_f = 0.0,
        4 => st = p,
        _ => {}
    }
    st
}

/// v_C for which the output v_o (switch off, i = 0) is `vo`.
fn vc_for(w: &Wheel, st: &PowerStage, vo: f64, ia: f64) -> f64 {
    let ia = if w.coupled { ia } else { 0.0 };
    // KCL with i = 0: (v_o − v_C)/ESR + v_o/R + i_a = 0.
    vo + st.esr * (vo / w.r + ia)
}

/// A start state of one of the kinds that cross the conduction boundary within a few ticks.
fn random_state(rng: &mut Rng, w: &Wheel, st: &PowerStage, dt: f64) -> Y {
    let ia = rng.range(-4.0, 4.0);
    let om = rng.range(-40.0, 40.0);
    match rng.pick(8) {
        // Freewheeling current that reaches 0 within about a tick.
        0 => {
            let vo = rng.range(0.0, 20.0);
            let i = rng.range(0.0, 1.5) * (vo + st.v_f) / w.l * dt;
            [i, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
        // Body-diode current returning to 0.
        1 => {
            let vo = rng.range(0.0, 20.0);
            let i = -rng.range(0.0, 1.5) * (w.e + st.v_f_body - vo) / w.l * dt;
            [i, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
        // Blocked, a motor current pulls the output down towards −V_F.
        2 => {
            let ia = rng.range(0.5, 4.0);
            let vo = -st.v_f + rng.range(-0.02, 0.3);
            [0.0, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
        // Blocked, a regenerating motor pushes the output up towards E + V_F,body.
        3 => {
            let ia = -rng.range(0.5, 4.0);
            let vo = w.e + st.v_f_body - rng.range(-0.02, 0.3);
            [0.0, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
        // A freewheeling current that dips towards 0 and may come back within one tick: i′ small
        // and negative (v_o just above −V_F), i″ > 0 (the motor draws the capacitor down).
        4 => {
            let ia = rng.range(2.0, 4.0);
            let vo = -st.v_f + rng.range(0.0, 0.4);
            let i = rng.range(0.0, 1.5e-4);
            [i, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
        // Blocked with v_o just above −V_F and falling slowly while the armature current drops
        // fast (v_o″ > 0): the diode's event function dips and may come back within one tick.
        5 => {
            let ia = rng.range(0.0, 0.3);
            let vo = -st.v_f + rng.range(0.0, 3e-3);
            let om = (vo - w.ra * ia + rng.range(10.0, 30.0)) / w.ke;
            [0.0, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
        // Continuous conduction, far from any boundary.
        6 => [rng.range(-1.0, 3.0), rng.range(0.0, 28.0), ia, om, 0.0],
        // Blocked anywhere in between.
        _ => {
            let vo = rng.range(-0.5, 30.0);
            [0.0, vc_for(w, st, vo, ia), ia, om, 0.0]
        }
    }
}

fn wheel_of(p: &Params, model: PlantModel, dt: f64, j: usize, r_scale: f64, e_scale: f64) -> Wheel {
    let (m, bk) = (&p.motor[j], &p.buck[j]);
    Wheel {
        l: bk.l,
        c: bk.c,
        r: bk.r * r_scale,
        e: bk.e * e_scale,
        ra: m.ra,
        la: m.la,
        ke: m.ke,
        km: m.km,
        b: m.b,
        j: m.j,
        k: m.k,
        tau: m.tau,
        coupled: model == PlantModel::Coupled,
        dt,
    }
}

#[test]
fn diode_and_parasitic_stages_match_an_independent_integration() {
    const TICKS: usize = 4;
    const FLOOR: [f64; 5] = [1e-3, 1e-3, 1e-3, 1e-3, 0.0];
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let paper = Params::default();
    let mut worst = [0.0f64; 5];
    let mut total = Events::default();
    let mut dips_back = 0;
    // Event polynomials the plant classified on its grid (grazes; their results are checked too).
    let mut degenerate = 0;
    // Switch-off ticks without an event, and how many of them the plant located all the same.
    let (mut quiet, mut needless) = (0u64, 0u64);
    for case in 0..2000 {
        let model = if rng.pick(5) == 0 { PlantModel::Design } else { PlantModel::Coupled };
        let rate = [50_000.0, 50_000.0, 20_000.0, 10_000.0][rng.pick(4)];
        let dt = 1.0 / rate;
        let st = random_stage(&mut rng);
        // A quarter of the plants with a faster converter: L and C down to 0.3× and 0.1× (the
        // exact steps then need squarings of the matrix exponential).
        let mut params = paper;
        if rng.pick(4) == 0 {
            for b in &mut params.buck {
                b.l *= rng.range(0.3, 1.5);
                b.c *= rng.range(0.1, 1.5);
            }
        }
        let r_scale = [1.0, 1.0, 0.09, rng.range(0.05, 2.0)][rng.pick(4)];
        let e_scale = [1.0, 1.0, rng.range(0.5, 1.2)][rng.pick(3)];
        let mut plant = Plant::with_power_stage(model, params, st, rate, Pose::default()).unwrap();
        plant.reserve_load_scale(r_scale);
        plant.set_scales([r_scale; 2], [e_scale; 2]);
        let w = [0, 1].map(|j| wheel_of(&params, model, dt, j, r_scale, e_scale));
        let mut y = [0, 1].map(|j| random_state(&mut rng, &w[j], &st, dt));
        if model == PlantModel::Design {
            y[0][2] = 0.0;
            y[1][2] = 0.0;
        }
        plant
            .set_state([y[0][0], y[1][0]], [y[0][1], y[1][1]], [y[0][2], y[1][2]], [y[0][3], y[1][3]])
            .unwrap();
        let mut peak = [FLOOR; 2];
        let mut trace = Vec::with_capacity(TICKS);
        let mut events = [Events::default(); 2];
        // Per wheel: ticks the plant must locate (a PWM pulse, or switch off with an event) and
        // switch-off ticks without an event (which its no-event bound should mostly certify).
        let mut must_locate = [0u64; 2];
        let mut off_quiet = [0u64; 2];
        for _ in 0..TICKS {
            let u = [0, 1].map(|_| match rng.pick(10) {
                0..=4 => 0.0,
                5 | 6 => 1.0,
                _ => rng.next(),
            });
            plant.step(u);
            let s = plant.state();
            let got: [Y; 2] =
                [0, 1].map(|j| [s.i[j], s.vc[j], s.ia[j], s.omega[j], plant.wheel_increments()[j]]);
            for j in 0..2 {
                let before = y[j];
                let (next, ev) = reference_tick(&w[j], &st, &y[j], u[j]);
                events[j].blocking += ev.blocking;
                events[j].unblocking += ev.unblocking;
                let evented = ev != Events::default();
                must_locate[j] += u64::from((u[j] > 0.0 && u[j] < 1.0) || (u[j] == 0.0 && evented));
                off_quiet[j] += u64::from(u[j] == 0.0 && !evented);
                // A blocking and an unblocking in one tick that ends conducting the same way.
                if ev.blocking > 0
                    && ev.unblocking > 0
                    && off_topology(&w[j], &st, &before) == off_topology(&w[j], &st, &next)
                {
                    dips_back += 1;
                }
                y[j] = next;
                peak[j][4] = peak[j][4].max(1e-3 * dt);
                for n in 0..5 {
                    peak[j][n] = peak[j][n].max(next[n].abs());
                }
            }
            trace.push((got, y));
        }
        for (got, want) in &trace {
            for j in 0..2 {
                for n in 0..5 {
                    let err = (got[j][n] - want[j][n]).abs() / peak[j][n];
                    worst[n] = worst[n].max(err);
                    assert!(
                        err <= 1e-10,
                        "case {case} wheel {j} state {n}: plant {} reference {} ({model:?}, {rate} Hz, \
                         R×{r_scale}, E×{e_scale}, {st:?})",
                        got[j][n],
                        want[j][n]
                    );
                }
            }
        }
        if let Some(stats) = plant.power_stage_stats() {
            for j in 0..2 {
                let w = stats.wheel[j];
                assert_eq!(w.truncated, 0, "case {case} wheel {j}");
                degenerate += w.degenerate;
                assert_eq!(
                    (w.blocking, w.unblocking),
                    (events[j].blocking, events[j].unblocking),
                    "case {case} wheel {j}: the plant's diode events differ from the reference's"
                );
                assert!(
                    w.located >= must_locate[j],
                    "case {case} wheel {j}: {} < {}",
                    w.located,
                    must_locate[j]
                );
                needless += w.located - must_locate[j];
                quiet += off_quiet[j];
            }
        } else {
            assert_eq!(events, [Events::default(); 2]);
        }
        total.blocking += events[0].blocking + events[1].blocking;
        total.unblocking += events[0].unblocking + events[1].unblocking;
    }
    println!("worst relative errors [i, v_C, i_a, ω, Δθ]: {:?}; {total:?}; {dips_back} dips back, {degenerate} degenerate, {needless} of {quiet} quiet ticks located", worst.map(|e| format!("{e:.1e}")));
    // The cases really cross the boundary, both ways and within single ticks, and reach the
    // plant's grid for grazing event functions (whose results the loop above checked too).
    assert!(total.blocking > 1000 && total.unblocking > 200, "{total:?}");
    assert!(dips_back > 40 && degenerate > 0, "{dips_back} {degenerate}");
    // The no-event bound is what keeps the diode stage cheap: even these near-boundary cases
    // are certified at least 85 % of the time they have no event (measured: 92 %).
    assert!(needless * 100 <= quiet * 15, "{needless} of {quiet} quiet ticks located");
}
