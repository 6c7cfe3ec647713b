//! Tustin (bilinear) discretisation, the discrete frequency response, and the digital
//! controller a real-time implementation needs.
//!
//! Tustin with `alpha = 2 / T`, or with prewarping at `w0`, `alpha = w0 / tan(w0 T / 2)`
//! (Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998,
//! sec. 6.3.3; Astrom and Wittenmark, *Computer-Controlled Systems*, 3rd ed., 1997, sec. 8.2),
//! maps `s = alpha (z - 1) / (z + 1)`: `H(z) = G(alpha (z - 1) / (z + 1))`, the left
//! half-plane onto the unit disc, and `H(e^{j w T}) = G(j alpha tan(w T / 2))` (exact at `w0`
//! when prewarped). With `R = (alpha I - A)^-1`, the realization (MATLAB's `c2d(..., 'tustin')`)
//!
//! ```text
//!   Ad = (alpha I + A) R,  Bd = sqrt(2 alpha) R B,  Cd = sqrt(2 alpha) C R,  Dd = D + C R B
//! ```
//!
//! has that transfer matrix: `zI - Ad = (z + 1) R (sI - A)` gives
//! `Cd (zI - Ad)^-1 Bd = 2 alpha / (z + 1) C (sI - A)^-1 R B`, and adding `C R B` gives
//! `C (sI - A)^-1 [(sI - A) + 2 alpha / (z + 1)] R B = C (sI - A)^-1 B`.

use faer::{c64, Mat};

use plumb_dense::{inverse_checked, mul, DenseError, Parallelism, INVERSE_MIN_RCOND};

use crate::discretise::check_dt;
use crate::freq::check_frequency;
use crate::{Discrete, LtiError, StateSpace};

/// How a continuous controller is turned into a discrete one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Discretisation {
    /// Zero-order hold ([`StateSpace::c2d_zoh`]).
    Zoh,
    /// Tustin (bilinear), optionally prewarped at a frequency in rad/s.
    #[default]
    Tustin,
    /// Tustin prewarped at this frequency (rad/s): exact response there.
    TustinPrewarp(f64),
}

impl Discretisation {
    /// The method's name in files and configs: `"zoh"` or `"tustin"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Zoh => "zoh",
            Self::Tustin | Self::TustinPrewarp(_) => "tustin",
        }
    }

    /// The prewarping frequency, if any (rad/s).
    pub fn prewarp_rad_s(&self) -> Option<f64> {
        match self {
            Self::TustinPrewarp(w) => Some(*w),
            _ => None,
        }
    }
}

/// A discrete controller as a real-time implementation runs it: every `sample_time_s` it reads
/// the measurements `y[k]`, and
///
/// ```text
///   u[k] = c xk[k] + d y[k],    xk[k+1] = a xk[k] + b y[k],
/// ```
///
/// with `u[k]` applied `delay_samples` samples later and held constant until the next one
/// (u = K y, positive feedback, in the plant's units, as the continuous controller).
#[derive(Debug, Clone, PartialEq)]
pub struct DigitalController {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    /// Sample time (s).
    pub sample_time_s: f64,
    /// The discretisation used.
    pub method: Discretisation,
    /// Whole samples between reading `y[k]` and applying `u[k]` (0: applied at once).
    pub delay_samples: usize,
    /// The continuous controller's input (measurement) names.
    pub input_names: Vec<String>,
    /// The continuous controller's output (control) names.
    pub output_names: Vec<String>,
}

impl DigitalController {
    /// Discretises the continuous controller `k` at `sample_time_s` by `method`. Errors: a
    /// sample time that is not finite and positive, a prewarping frequency outside
    /// `(0, pi / T)`, a controller pole at `s = alpha` (Tustin).
    pub fn new(
        k: &StateSpace,
        sample_time_s: f64,
        method: Discretisation,
        delay_samples: usize,
    ) -> Result<Self, LtiError> {
        let d = match method {
            Discretisation::Zoh => k.c2d_zoh(sample_time_s),
            Discretisation::Tustin => k.c2d_tustin(sample_time_s, None),
            Discretisation::TustinPrewarp(w) => k.c2d_tustin(sample_time_s, Some(w)),
        }
        .map_err(|e| match e {
            LtiError::InvalidArgument {
                what: "dt",
                value,
                expected,
            } => LtiError::InvalidArgument {
                what: "sample_time_s",
                value,
                expected,
            },
            e => e,
        })?;
        Ok(Self {
            a: d.a,
            b: d.b,
            c: d.c,
            d: d.d,
            sample_time_s,
            method,
            delay_samples,
            input_names: k.input_names.clone(),
            output_names: k.output_names.clone(),
        })
    }

    /// Number of controller states.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// The discrete system `(a, b, c, d)` at the sample time.
    pub fn discrete(&self) -> Discrete {
        Discrete {
            a: self.a.clone(),
            b: self.b.clone(),
            c: self.c.clone(),
            d: self.d.clone(),
            dt: self.sample_time_s,
        }
    }
}

/// The inverse of a bilinear map's shifted matrix, a singular one the typed `Singular` error
/// naming the pole that makes it so.
fn bilinear_inverse(
    m: &Mat<f64>,
    what: &'static str,
    par: faer::Par,
) -> Result<Mat<f64>, LtiError> {
    inverse_checked(m, what, par).map_err(|e| match e {
        DenseError::Singular { rcond, .. } => LtiError::Singular {
            what,
            rcond,
            threshold: INVERSE_MIN_RCOND,
        },
        e => e.into(),
    })
}

impl StateSpace {
    /// Tustin (bilinear) discretisation at `dt`, prewarped at `prewarp` rad/s when given
    /// (python-control's `sample_system(sys, dt, 'tustin', prewarp_frequency=...)`); see the
    /// module documentation.
    pub fn c2d_tustin(&self, dt: f64, prewarp: Option<f64>) -> Result<Discrete, LtiError> {
        check_dt(dt)?;
        let alpha = match prewarp {
            None => 2.0 / dt,
            Some(w) => {
                if !(w.is_finite() && w > 0.0 && w * dt < std::f64::consts::PI) {
                    return Err(LtiError::InvalidArgument {
                        what: "prewarp frequency",
                        value: w,
                        expected: "a frequency in (0, pi / dt) rad/s (below the Nyquist frequency)",
                    });
                }
                w / (0.5 * w * dt).tan()
            }
        };
        let n = self.nstates();
        let (m, p) = (self.ninputs(), self.noutputs());
        let shifted = Mat::from_fn(n, n, |i, j| {
            let v = -self.a[(i, j)];
            if i == j {
                v + alpha
            } else {
                v
            }
        });
        let par = Parallelism::Auto.par(n);
        let what = "alpha I - A (a pole at s = 2 / dt, or at the prewarped alpha)";
        let r = bilinear_inverse(&shifted, what, par)?;
        let rb = mul(&r, &self.b, par);
        let g = (2.0 * alpha).sqrt();
        let plus = Mat::from_fn(n, n, |i, j| {
            let v = self.a[(i, j)];
            if i == j {
                v + alpha
            } else {
                v
            }
        });
        let a = mul(&plus, &r, par);
        let b = &rb * faer::Scale(g);
        let c = &mul(&self.c, &r, par) * faer::Scale(g);
        let d = &self.d + &mul(&self.c, &rb, par);
        debug_assert_eq!((d.nrows(), d.ncols()), (p, m));
        Ok(Discrete { a, b, c, d, dt })
    }
}

impl Discrete {
    /// The inverse of [`StateSpace::c2d_tustin`] without prewarping (MATLAB's
    /// `d2c(sys, 'tustin')`): the continuous system `G` with `G(alpha (z - 1) / (z + 1)) = H(z)`,
    /// `alpha = 2 / dt`, so that `G(j alpha tan(w dt / 2)) = H(e^{j w dt})`: the unit circle maps
    /// onto the imaginary axis, the disc onto the left half-plane, and H-infinity norms and
    /// stability carry over exactly (the w-plane of the bilinear-transform method). With
    /// `S = (A + I)^-1`,
    ///
    /// ```text
    ///   Ac = alpha (A - I) S,  Bc = sqrt(2 alpha) S B,  Cc = sqrt(2 alpha) C S,  Dc = D - C S B
    /// ```
    ///
    /// (solving the module's realization for A, B, C, D: `alpha I - Ac = 2 alpha S`). Errors: a
    /// pole at `z = -1` (no finite continuous equivalent).
    pub fn d2c_tustin(&self) -> Result<StateSpace, LtiError> {
        check_dt(self.dt)?;
        let alpha = 2.0 / self.dt;
        let n = self.a.nrows();
        let plus = Mat::from_fn(n, n, |i, j| self.a[(i, j)] + if i == j { 1.0 } else { 0.0 });
        let par = Parallelism::Auto.par(n);
        let what = "A + I (a pole at z = -1)";
        let s = bilinear_inverse(&plus, what, par)?;
        let minus = Mat::from_fn(n, n, |i, j| self.a[(i, j)] - if i == j { 1.0 } else { 0.0 });
        let g = (2.0 * alpha).sqrt();
        let sb = mul(&s, &self.b, par);
        let a = &mul(&minus, &s, par) * faer::Scale(alpha);
        let b = &sb * faer::Scale(g);
        let c = &mul(&self.c, &s, par) * faer::Scale(g);
        let d = &self.d - &mul(&self.c, &sb, par);
        StateSpace::new(a, b, c, d)
    }

    /// The transfer matrix `H(z) = C (z I - A)^-1 B + D` at a complex point z.
    pub fn eval_z(&self, z: c64) -> Result<Mat<c64>, LtiError> {
        StateSpace::new(
            self.a.clone(),
            self.b.clone(),
            self.c.clone(),
            self.d.clone(),
        )?
        .eval_s(z)
    }

    /// The frequency response `H(e^{j w dt})` at `w` rad/s.
    pub fn freqresp(&self, w: f64) -> Result<Mat<c64>, LtiError> {
        check_frequency(w)?;
        self.eval_z(c64::new((w * self.dt).cos(), (w * self.dt).sin()))
    }
}
