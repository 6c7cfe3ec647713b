//! Magnetorheological (MR) dampers: the modified Bouc-Wen model of Spencer, Dyke, Sain &
//! Carlson, "Phenomenological model for magnetorheological dampers", J. Eng. Mech. 123(3)
//! (1997) 230-238, eqs. 10-16, and the clipped-optimal voltage law of Dyke, Spencer, Sain &
//! Carlson, "Modeling and control of magnetorheological dampers for seismic response
//! reduction", Smart Mater. Struct. 5 (1996) 565-575, eq. 9.
//!
//! With `x` the displacement across the damper, `y` the internal displacement of the model's
//! dashpot `c1`, `z` the evolutionary (Bouc-Wen) variable and `u` the filtered voltage:
//!
//! ```text
//!   F  = c1 y' + k1 (x - x0)
//!   y' = (alpha z + c0 x' + k0 (x - y)) / (c0 + c1)
//!   z' = -gamma |x' - y'| z |z|^(n-1) - beta (x' - y') |z|^n + A (x' - y')
//!   alpha = alpha_a + alpha_b u,  c1 = c1a + c1b u,  c0 = c0a + c0b u
//!   u' = -eta (u - v),  0 <= v <= V_max
//! ```
//!
//! `F` is the force that moves the damper; the damper pushes back on what moves it with `-F`.
//! Clipped-optimal control sets `v = V_max H((f_c - f) f)` with `f` the measured damper force
//! and `f_c` the desired force of a primary controller, both on the structure.
//!
//! Energy (for the balance the tests check): with `s = x' - y'` and `alpha` constant,
//! `F x' = c0 s^2 + c1 y'^2 + (alpha / A) (gamma |s| |z|^(n+1) + beta s z |z|^n)
//!        + d/dt [k0 (x - y)^2 / 2 + k1 (x - x0)^2 / 2 + alpha z^2 / (2 A)]`:
//! the work done on the damper is dissipated by the two dashpots and the Bouc-Wen element
//! (non-negative for `gamma >= |beta|`) or stored in the springs and in `z`.

use crate::ode::{dopri45_with, Dopri45Options, Rhs};
use crate::{Histories, SimError};

/// The modified Bouc-Wen MR damper, SI units (N, m, s, V).
#[derive(Debug, Clone, PartialEq)]
pub struct MrDamper {
    /// Viscous coefficient `c0 = c0a + c0b u` at large velocity (N s/m, N s/(m V)).
    pub c0a: f64,
    pub c0b: f64,
    /// Stiffness at large velocity `k0` (N/m).
    pub k0: f64,
    /// Dashpot for the roll-off at low velocity `c1 = c1a + c1b u` (N s/m, N s/(m V)).
    pub c1a: f64,
    pub c1b: f64,
    /// Accumulator stiffness `k1` (N/m) and its initial displacement `x0` (m).
    pub k1: f64,
    pub x0: f64,
    /// Bouc-Wen force coefficient `alpha = alpha_a + alpha_b u` (N/m, N/(m V)).
    pub alpha_a: f64,
    pub alpha_b: f64,
    /// Bouc-Wen shape: `gamma`, `beta` (1/m^2), `a` (dimensionless), exponent `n`.
    pub gamma: f64,
    pub beta: f64,
    pub a: f64,
    pub n: f64,
    /// Rate of the voltage filter `eta` (1/s).
    pub eta: f64,
    /// Largest command voltage (V).
    pub v_max: f64,
}

impl Default for MrDamper {
    fn default() -> Self {
        Self::spencer_1997()
    }
}

impl MrDamper {
    /// The published parameter set of Spencer et al. (1997), Table 1 (the prototype damper of
    /// their tests; also Dyke et al. 1996), converted from N, cm to N, m: c0a = 21.0 N s/cm,
    /// c0b = 3.50 N s/(cm V), k0 = 46.9 N/cm, c1a = 283 N s/cm, c1b = 2.95 N s/(cm V),
    /// k1 = 5.00 N/cm, x0 = 14.3 cm, alpha_a = 140 N/cm, alpha_b = 695 N/(cm V),
    /// gamma = beta = 363 cm^-2, A = 301, n = 2, eta = 190 s^-1; V_max = 2.25 V (the largest
    /// voltage of their tests).
    pub fn spencer_1997() -> Self {
        Self {
            c0a: 21.0e2,
            c0b: 3.50e2,
            k0: 46.9e2,
            c1a: 283.0e2,
            c1b: 2.95e2,
            k1: 5.00e2,
            x0: 14.3e-2,
            alpha_a: 140.0e2,
            alpha_b: 695.0e2,
            gamma: 363.0e4,
            beta: 363.0e4,
            a: 301.0,
            n: 2.0,
            eta: 190.0,
            v_max: 2.25,
        }
    }

    /// The same damper with every force scaled by `factor` (all of c0, c1, k0, k1, alpha; the
    /// kinematics `x0`, `gamma`, `beta`, `A`, `n`, `eta` unchanged): under the same motion and
    /// voltage the force is `factor` times larger. plumb's way to size the prototype to a
    /// building, not a published large-scale damper.
    pub fn scaled(mut self, factor: f64) -> Self {
        for c in [
            &mut self.c0a,
            &mut self.c0b,
            &mut self.k0,
            &mut self.c1a,
            &mut self.c1b,
            &mut self.k1,
            &mut self.alpha_a,
            &mut self.alpha_b,
        ] {
            *c *= factor;
        }
        self
    }

    /// Checks every parameter: finite, coefficients non-negative, `c0a + c1a > 0`, `n >= 1`,
    /// `eta > 0`, `V_max > 0`.
    pub fn validate(&self) -> Result<(), SimError> {
        let all = [
            ("c0a", self.c0a),
            ("c0b", self.c0b),
            ("k0", self.k0),
            ("c1a", self.c1a),
            ("c1b", self.c1b),
            ("k1", self.k1),
            ("x0", self.x0),
            ("alpha_a", self.alpha_a),
            ("alpha_b", self.alpha_b),
            ("gamma", self.gamma),
            ("beta", self.beta),
            ("A", self.a),
            ("n", self.n),
            ("eta", self.eta),
            ("v_max", self.v_max),
        ];
        for (what, v) in all {
            if !v.is_finite() {
                return Err(bad(what, v, "is not finite"));
            }
        }
        for (what, v) in all {
            if what != "x0" && what != "beta" && v < 0.0 {
                return Err(bad(what, v, "must be non-negative"));
            }
        }
        if self.c0a + self.c1a <= 0.0 {
            return Err(bad("c0a + c1a", self.c0a + self.c1a, "must be positive"));
        }
        if self.n < 1.0 {
            return Err(bad("n", self.n, "must be at least 1"));
        }
        for (what, v) in [("eta", self.eta), ("v_max", self.v_max)] {
            if v <= 0.0 {
                return Err(bad(what, v, "must be positive"));
            }
        }
        Ok(())
    }

    /// The coefficients `(alpha, c0, c1)` at filtered voltage `u`.
    #[inline]
    pub fn coefficients(&self, u: f64) -> (f64, f64, f64) {
        (
            self.alpha_a + self.alpha_b * u,
            self.c0a + self.c0b * u,
            self.c1a + self.c1b * u,
        )
    }

    /// `y'` at state `[y, z, u]`, displacement `x` and velocity `xd`.
    #[inline]
    pub fn internal_velocity(&self, s: &[f64; 3], x: f64, xd: f64) -> f64 {
        let (alpha, c0, c1) = self.coefficients(s[2]);
        (alpha * s[1] + c0 * xd + self.k0 * (x - s[0])) / (c0 + c1)
    }

    /// The force `F` at state `[y, z, u]`, displacement `x` (m) and velocity `xd` (m/s).
    #[inline]
    pub fn force(&self, s: &[f64; 3], x: f64, xd: f64) -> f64 {
        let (_, _, c1) = self.coefficients(s[2]);
        c1 * self.internal_velocity(s, x, xd) + self.k1 * (x - self.x0)
    }

    /// The state derivative `[y', z', u']` and the force `F` at state `[y, z, u]`,
    /// displacement `x`, velocity `xd` and command voltage `v`.
    #[inline]
    pub fn rates(&self, s: &[f64; 3], x: f64, xd: f64, v: f64) -> ([f64; 3], f64) {
        let (_, _, c1) = self.coefficients(s[2]);
        let yd = self.internal_velocity(s, x, xd);
        let sd = xd - yd;
        let z = s[1];
        let az = z.abs();
        let zn = abs_pow(az, self.n);
        // |z|^(n-1) z = |z|^n sign(z)
        let zd = -self.gamma * sd.abs() * zn * z.signum() - self.beta * sd * zn + self.a * sd;
        (
            [yd, zd, -self.eta * (s[2] - v)],
            c1 * yd + self.k1 * (x - self.x0),
        )
    }

    /// The clipped-optimal command voltage (Dyke et al. 1996, eq. 9): `V_max` when the desired
    /// force `f_c` and the measured force `f` (same sign convention) satisfy
    /// `(f_c - f) f > 0`, else 0.
    #[inline]
    pub fn clipped_optimal(&self, desired: f64, measured: f64) -> f64 {
        if (desired - measured) * measured > 0.0 {
            self.v_max
        } else {
            0.0
        }
    }
}

impl MrDamper {
    /// The damper under an imposed displacement `x = amplitude sin(2 pi f t)` at a constant
    /// voltage (the filtered voltage starts there), from rest: the test of Spencer et al.
    /// (1997), 2.5 Hz, 1.5 cm, 0 to 2.25 V. Histories `displacement` (m), `velocity` (m/s),
    /// `force` (N, the force `F` that moves the damper), `z` (m) at `samples_per_cycle`
    /// points per cycle over `cycles` cycles; DP45 at rtol 1e-9, atol 1e-12 (the Bouc-Wen
    /// transitions after each velocity reversal last about 1e-4 s).
    pub fn sinusoid_response(
        &self,
        frequency_hz: f64,
        amplitude_m: f64,
        voltage: f64,
        cycles: usize,
        samples_per_cycle: usize,
    ) -> Result<Histories, SimError> {
        self.validate()?;
        for (what, v) in [("frequency", frequency_hz), ("amplitude", amplitude_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(what, v, "must be finite and positive"));
            }
        }
        if !(voltage.is_finite() && (0.0..=self.v_max).contains(&voltage)) {
            return Err(bad("voltage", voltage, "must be in [0, v_max]"));
        }
        if cycles == 0 || samples_per_cycle < 4 {
            return Err(SimError::InvalidOption {
                what: "MR damper test",
                detail: format!(
                    "{cycles} cycles of {samples_per_cycle} samples: at least 1 cycle of 4 samples"
                ),
            });
        }
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        let n = cycles * samples_per_cycle + 1;
        let dt = 1.0 / (frequency_hz * samples_per_cycle as f64);
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let mut rhs = Imposed {
            damper: self,
            amplitude: amplitude_m,
            omega: w,
            voltage,
        };
        let mut sig = vec![vec![0.0; n]; 4];
        let opts = Dopri45Options {
            rtol: 1e-9,
            atol: 1e-12,
            h_max: Some(dt),
            max_steps: 50_000_000,
            ..Default::default()
        };
        let mut last = [0.0, 0.0, voltage];
        dopri45_with(&mut rhs, &[0.0, 0.0, voltage], &t, &opts, |r, k, t, s| {
            let (x, xd) = r.motion(t);
            let st = [s[0], s[1], s[2]];
            sig[0][k] = x;
            sig[1][k] = xd;
            sig[2][k] = r.damper.force(&st, x, xd);
            sig[3][k] = s[1];
            last = st;
        })?;
        Ok(Histories {
            t,
            names: ["displacement", "velocity", "force", "z"]
                .map(String::from)
                .to_vec(),
            units: ["m", "m/s", "N", "m"].map(String::from).to_vec(),
            signals: sig,
            final_state: last.to_vec(),
            report: None,
        })
    }
}

/// The damper's states `[y, z, u]` under a prescribed sinusoidal motion.
struct Imposed<'a> {
    damper: &'a MrDamper,
    amplitude: f64,
    omega: f64,
    voltage: f64,
}

impl Imposed<'_> {
    fn motion(&self, t: f64) -> (f64, f64) {
        let (s, c) = (self.omega * t).sin_cos();
        (self.amplitude * s, self.amplitude * self.omega * c)
    }
}

impl Rhs for Imposed<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let (d, v) = self.motion(t);
        let (r, _) = self.damper.rates(&[x[0], x[1], x[2]], d, v, self.voltage);
        dx.copy_from_slice(&r);
    }
}

fn bad(what: &str, v: f64, why: &str) -> SimError {
    SimError::InvalidOption {
        what: "MR damper",
        detail: format!("{what} = {v} {why}"),
    }
}

/// `a^n` for `a >= 0`, with the common integer exponents multiplied out.
#[inline]
pub(crate) fn abs_pow(a: f64, n: f64) -> f64 {
    if n == 2.0 {
        a * a
    } else if n == 1.0 {
        a
    } else if n == n.trunc() && n <= 32.0 {
        a.powi(n as i32)
    } else {
        a.powf(n)
    }
}
