//! The modified Bouc-Wen MR damper (Spencer et al. 1997) at the paper's test conditions
//! (2.5 Hz, 1.5 cm, 0 / 0.75 / 1.5 / 2.25 V): against an independent integration of the
//! model written here in the paper's units (N, cm), its loops' properties (dissipative,
//! growing with the voltage), the energy balance, and the clipped-optimal law.

use plumb_sim::{dopri45_with, rk4, Dopri45Options, MrDamper, Rhs};

const VOLTS: [f64; 4] = [0.0, 0.75, 1.5, 2.25];

/// The published model in N, cm, s, V, written out independently of the library.
struct PaperModel {
    v: f64,
}

impl PaperModel {
    const C0A: f64 = 21.0;
    const C0B: f64 = 3.50;
    const K0: f64 = 46.9;
    const C1A: f64 = 283.0;
    const C1B: f64 = 2.95;
    const K1: f64 = 5.00;
    const X0: f64 = 14.3;
    const ALA: f64 = 140.0;
    const ALB: f64 = 695.0;
    const GAM: f64 = 363.0;
    const BET: f64 = 363.0;
    const A: f64 = 301.0;
    const ETA: f64 = 190.0;

    /// x in cm, x' in cm/s; state [y (cm), z (cm), u (V)]; returns (rates, F in N).
    fn eval(&self, s: &[f64], x: f64, xd: f64) -> ([f64; 3], f64) {
        let u = s[2];
        let alpha = Self::ALA + Self::ALB * u;
        let c0 = Self::C0A + Self::C0B * u;
        let c1 = Self::C1A + Self::C1B * u;
        let yd = (alpha * s[1] + c0 * xd + Self::K0 * (x - s[0])) / (c0 + c1);
        let r = xd - yd;
        let z = s[1];
        let zd = -Self::GAM * r.abs() * z * z.abs() - Self::BET * r * z * z + Self::A * r;
        let f = c1 * yd + Self::K1 * (x - Self::X0);
        ([yd, zd, -Self::ETA * (u - self.v)], f)
    }
}

const FREQ: f64 = 2.5;
const AMP_CM: f64 = 1.5;

fn motion_cm(t: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * FREQ;
    (AMP_CM * (w * t).sin(), AMP_CM * w * (w * t).cos())
}

impl Rhs for PaperModel {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let (d, v) = motion_cm(t);
        dx.copy_from_slice(&self.eval(x, d, v).0);
    }
}

#[test]
fn matches_the_paper_model_in_its_own_units() {
    let damper = MrDamper::spencer_1997();
    let (cycles, spc) = (3, 200);
    for v in VOLTS {
        let h = damper
            .sinusoid_response(FREQ, AMP_CM / 100.0, v, cycles, spc)
            .unwrap();
        // Fixed-step RK4 at 1e-6 s (about 100 steps per Bouc-Wen transition).
        let t = h.t.clone();
        let mut model = PaperModel { v };
        let mut force = vec![0.0; t.len()];
        rk4(&mut model, &[0.0, 0.0, v], &t, 2000, None, |m, k, t, s| {
            let (x, xd) = motion_cm(t);
            force[k] = m.eval(s, x, xd).1;
        })
        .unwrap();
        let f = h.signal("force").unwrap();
        let peak = f.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let diff = f
            .iter()
            .zip(&force)
            .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
        println!("{v} V: peak force {peak:.1} N, max |library - paper units RK4| = {diff:.2e} N");
        assert!(diff < 1e-6 * peak, "{v} V: {diff} N");
    }
}

/// Force-displacement and force-velocity features over the last (steady) cycle.
struct Loop {
    peak_force: f64,
    /// Force at the largest velocity.
    force_at_peak_velocity: f64,
    /// Dissipated energy per cycle: the loop area, integral of F dx (J).
    work: f64,
}

fn last_cycle(v: f64) -> Loop {
    let (cycles, spc) = (4, 2000);
    let h = MrDamper::spencer_1997()
        .sinusoid_response(FREQ, AMP_CM / 100.0, v, cycles, spc)
        .unwrap();
    let (x, xd, f) = (
        h.signal("displacement").unwrap(),
        h.signal("velocity").unwrap(),
        h.signal("force").unwrap(),
    );
    let k0 = (cycles - 1) * spc;
    let mut work = 0.0;
    let mut peak_force = 0.0_f64;
    let (mut vmax, mut f_at) = (0.0, 0.0);
    for k in k0..h.len() {
        peak_force = peak_force.max(f[k].abs());
        if xd[k] > vmax {
            vmax = xd[k];
            f_at = f[k];
        }
        if k > k0 {
            work += 0.5 * (f[k] + f[k - 1]) * (x[k] - x[k - 1]);
        }
    }
    Loop {
        peak_force,
        force_at_peak_velocity: f_at,
        work,
    }
}

#[test]
fn loops_at_the_paper_test_conditions() {
    let loops: Vec<Loop> = VOLTS.iter().map(|&v| last_cycle(v)).collect();
    for (v, l) in VOLTS.iter().zip(&loops) {
        println!(
            "{v} V: peak force {:.0} N, force at peak velocity {:.0} N, energy per cycle {:.2} J",
            l.peak_force, l.force_at_peak_velocity, l.work
        );
        // The damper dissipates: the force-displacement loop encloses positive work.
        assert!(l.work > 0.0);
    }
    for w in loops.windows(2) {
        // More voltage, more force and more dissipation.
        assert!(w[1].peak_force > w[0].peak_force);
        assert!(w[1].force_at_peak_velocity > w[0].force_at_peak_velocity);
        assert!(w[1].work > w[0].work);
    }
    println!(
        "peak force 2.25 V / 0 V: {:.2}",
        loops[3].peak_force / loops[0].peak_force
    );
}

/// The damper's states plus the work done on it and the energy it dissipates.
struct WithEnergy {
    damper: MrDamper,
    v: f64,
}

impl WithEnergy {
    fn motion(t: f64) -> (f64, f64) {
        let (x, xd) = motion_cm(t);
        (x / 100.0, xd / 100.0)
    }
}

impl Rhs for WithEnergy {
    fn dim(&self) -> usize {
        5
    }
    fn rhs(&mut self, t: f64, s: &[f64], ds: &mut [f64]) {
        let (x, xd) = Self::motion(t);
        let st = [s[0], s[1], s[2]];
        let (r, f) = self.damper.rates(&st, x, xd, self.v);
        ds[..3].copy_from_slice(&r);
        // Work done on the damper and its dissipation (module documentation of mr_damper):
        // c0 s^2 + c1 y'^2 + (alpha / A)(gamma |s| |z|^3 + beta s z |z|^2), n = 2.
        let d = &self.damper;
        let (alpha, c0, c1) = d.coefficients(st[2]);
        let yd = r[0];
        let sl = xd - yd;
        let z = st[1];
        ds[3] = f * xd;
        ds[4] = c0 * sl * sl
            + c1 * yd * yd
            + alpha / d.a * (d.gamma * sl.abs() * z.abs().powi(3) + d.beta * sl * z.powi(3));
    }
}

#[test]
fn energy_balance_at_constant_voltage() {
    for v in VOLTS {
        let damper = MrDamper::spencer_1997();
        let t: Vec<f64> = (0..=800).map(|k| k as f64 * 0.005).collect(); // 4 s, 10 cycles
        let mut rhs = WithEnergy {
            damper: damper.clone(),
            v,
        };
        let mut opts = Dopri45Options::default();
        opts.rtol = 1e-10;
        opts.atol = 1e-14;
        opts.max_steps = 10_000_000;
        let stored = |s: &[f64], x: f64| {
            let (alpha, _, _) = damper.coefficients(s[2]);
            0.5 * damper.k0 * (x - s[0]).powi(2)
                + 0.5 * damper.k1 * (x - damper.x0).powi(2)
                + 0.5 * alpha * s[1] * s[1] / damper.a
        };
        let e0 = stored(&[0.0, 0.0, v], 0.0);
        let (mut worst, mut w_end) = (0.0_f64, 0.0);
        dopri45_with(
            &mut rhs,
            &[0.0, 0.0, v, 0.0, 0.0],
            &t,
            &opts,
            |_, _, t, s| {
                let (x, _) = WithEnergy::motion(t);
                let resid = s[3] - (s[4] + stored(s, x) - e0);
                worst = worst.max(resid.abs());
                w_end = s[3];
                assert!(s[4] >= -1e-9, "dissipation is non-negative");
            },
        )
        .unwrap();
        println!("{v} V: work input {w_end:.3} J over 10 cycles, max |input - dissipated - stored change| = {worst:.2e} J");
        assert!(worst < 1e-9 * w_end, "{v} V: {worst}");
    }
}

#[test]
fn clipped_optimal_law() {
    let d = MrDamper::spencer_1997();
    // Desired force larger in magnitude and of the same sign as the measured one: full voltage.
    assert_eq!(d.clipped_optimal(2.0, 1.0), d.v_max);
    assert_eq!(d.clipped_optimal(-2.0, -1.0), d.v_max);
    // Smaller or of the opposite sign: zero.
    assert_eq!(d.clipped_optimal(0.5, 1.0), 0.0);
    assert_eq!(d.clipped_optimal(-1.0, 1.0), 0.0);
    assert_eq!(d.clipped_optimal(1.0, 0.0), 0.0);
}

#[test]
fn bad_parameters_are_typed_errors() {
    let mut d = MrDamper::spencer_1997();
    d.eta = -1.0;
    assert!(d.validate().is_err());
    let d = MrDamper::spencer_1997();
    assert!(d.sinusoid_response(2.5, 0.015, 3.0, 1, 100).is_err());
    assert!(d.sinusoid_response(f64::NAN, 0.015, 1.0, 1, 100).is_err());
    // Scaling scales the force and nothing else.
    let h1 = d.sinusoid_response(2.5, 0.015, 1.0, 1, 50).unwrap();
    let h2 = d
        .clone()
        .scaled(10.0)
        .sinusoid_response(2.5, 0.015, 1.0, 1, 50)
        .unwrap();
    let (f1, f2) = (h1.signal("force").unwrap(), h2.signal("force").unwrap());
    for (a, b) in f1.iter().zip(f2) {
        assert!((10.0 * a - b).abs() <= 1e-6 * b.abs().max(1.0), "{a} {b}");
    }
}
