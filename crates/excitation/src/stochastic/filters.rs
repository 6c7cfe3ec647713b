//! Kanai-Tajimi and Clough-Penzien filtered white noise.
//!
//! Both are linear filters of white noise w(t) of two-sided intensity S0
//! (E[w(t) w(s)] = 2 pi S0 delta(t - s)), in state-space form x' = A x + B w, a = C x:
//!
//! - Kanai-Tajimi: x = [x_f, x_f'], x_f'' + 2 zg wg x_f' + wg^2 x_f = -w, a = x_f'' + w =
//!   -(2 zg wg x_f' + wg^2 x_f); H(s) = (2 zg wg s + wg^2) / (s^2 + 2 zg wg s + wg^2).
//! - Clough-Penzien: adds y'' + 2 zf wf y' + wf^2 y = a_KT and a = y''; H_CP(s) = H_KT(s)
//!   s^2 / (s^2 + 2 zf wf s + wf^2).
//!
//! No direct feed-through: the output is a finite-variance process, sampled without aliasing
//! trouble beyond the ~omega^-2 (KT) tail.
//!
//! Integration:
//! - [`Integration::Exact`]: the exact discrete-time equivalent of the continuous process at
//!   the samples (Van Loan 1978, *IEEE Trans. Autom. Control* 23(3), 395-404):
//!   x[k+1] = Phi x[k] + q[k], q ~ N(0, Qd), Phi = e^{A dt}, Qd = int_0^dt e^{A s} B W B' e^{A' s} ds,
//!   W = 2 pi S0, both from one exponential of [[-A, B W B'], [0, A']] dt. The sampled sequence
//!   has exactly the statistics of the continuous process at t = k dt, so its spectrum is the
//!   target S(omega) aliased: sum_m S(omega + 2 pi m / dt).
//! - [`Integration::FineStep`]: classical RK4 on `substeps` sub-steps per dt with the white noise
//!   held constant over each sub-step at variance 2 pi S0 / h, h = dt / substeps (its spectrum is
//!   S0 sinc^2(omega h / 2), flat to 0.1 % below omega = 0.11 / h). A second, independent
//!   algorithm, used in the tests to cross-check the exact one.
//!
//! The initial state is drawn from the stationary distribution N(0, P), A P + P A' + B W B' = 0
//! ([`InitialState::Stationary`], default) or is zero ([`InitialState::Rest`]).

// index loops over the 2- and 4-state vectors read as the equations they implement
#![allow(clippy::needless_range_loop)]

use faer::{mat, Mat, Par};
use plumb_dense::{mul, self_adjoint_eigen, Llt};

use super::{Envelope, Spectrum, TimeGrid};
use crate::error::{check, non_negative, positive, ParameterError};
use crate::record::Record;
use crate::rng::{domain, normal, stream};

/// Kanai-Tajimi site parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KanaiTajimi {
    /// Ground (soil) frequency wg, rad/s.
    pub omega_g: f64,
    /// Ground damping ratio zeta_g.
    pub zeta_g: f64,
    /// Two-sided bedrock white-noise intensity S0, (m/s^2)^2 s/rad.
    pub s0: f64,
}

impl KanaiTajimi {
    /// Firm soil as proposed by Kanai and used by Housner and Jennings: wg = 15.6 rad/s,
    /// zeta_g = 0.6.
    pub fn firm_soil(s0: f64) -> KanaiTajimi {
        KanaiTajimi {
            omega_g: 15.6,
            zeta_g: 0.6,
            s0,
        }
    }

    /// Checks wg > 0, zeta_g > 0, S0 >= 0.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("omega_g", self.omega_g)?;
        positive("zeta_g", self.zeta_g)?;
        non_negative("S0", self.s0)
    }

    /// Closed-form stationary variance of the ground acceleration,
    /// pi S0 wg (1 + 4 zg^2) / (2 zg), (m/s^2)^2.
    pub fn variance(&self) -> f64 {
        std::f64::consts::PI * self.s0 * self.omega_g * (1.0 + 4.0 * self.zeta_g.powi(2))
            / (2.0 * self.zeta_g)
    }

    /// The S0 that gives the stationary ground acceleration the standard deviation `sigma`.
    pub fn s0_for_std(omega_g: f64, zeta_g: f64, sigma: f64) -> f64 {
        let unit = KanaiTajimi {
            omega_g,
            zeta_g,
            s0: 1.0,
        };
        sigma * sigma / unit.variance()
    }

    fn filter(&self) -> Filter {
        let (w, z) = (self.omega_g, self.zeta_g);
        Filter {
            n: 2,
            a: mat![[0.0, 1.0], [-w * w, -2.0 * z * w]],
            b: vec![0.0, -1.0],
            c: vec![-w * w, -2.0 * z * w],
        }
    }
}

impl Spectrum for KanaiTajimi {
    fn psd(&self, omega: f64) -> f64 {
        let (w2, z) = (self.omega_g * self.omega_g, self.zeta_g);
        let o2 = omega * omega;
        let d = 4.0 * z * z * w2 * o2;
        self.s0 * (w2 * w2 + d) / ((w2 - o2).powi(2) + d)
    }
}

/// Clough-Penzien site parameters: Kanai-Tajimi plus a second (high-pass) filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloughPenzien {
    /// Ground frequency wg, rad/s.
    pub omega_g: f64,
    /// Ground damping ratio zeta_g.
    pub zeta_g: f64,
    /// High-pass filter frequency wf, rad/s (typically wf ~ 0.1 wg).
    pub omega_f: f64,
    /// High-pass damping ratio zeta_f.
    pub zeta_f: f64,
    /// Two-sided bedrock white-noise intensity S0, (m/s^2)^2 s/rad.
    pub s0: f64,
}

impl CloughPenzien {
    /// Firm soil: wg = 15.6 rad/s, zeta_g = 0.6, wf = 1.56 rad/s, zeta_f = 0.6
    /// (wf = wg / 10, zeta_f = zeta_g, as in Der Kiureghian & Neuenhofer 1992).
    pub fn firm_soil(s0: f64) -> CloughPenzien {
        CloughPenzien {
            omega_g: 15.6,
            zeta_g: 0.6,
            omega_f: 1.56,
            zeta_f: 0.6,
            s0,
        }
    }

    /// The Kanai-Tajimi part.
    pub fn kanai_tajimi(&self) -> KanaiTajimi {
        KanaiTajimi {
            omega_g: self.omega_g,
            zeta_g: self.zeta_g,
            s0: self.s0,
        }
    }

    /// Checks wg, zeta_g, wf, zeta_f > 0 and S0 >= 0.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.kanai_tajimi().validate()?;
        positive("omega_f", self.omega_f)?;
        positive("zeta_f", self.zeta_f)
    }

    /// Stationary variance of the ground acceleration, C P C' with P the solution of the
    /// Lyapunov equation A P + P A' + 2 pi S0 B B' = 0 of the 4-state filter.
    pub fn variance(&self) -> Result<f64, ParameterError> {
        self.validate()?;
        self.filter().stationary_output_variance(self.s0)
    }

    fn filter(&self) -> Filter {
        let (w, z, wf, zf) = (self.omega_g, self.zeta_g, self.omega_f, self.zeta_f);
        let c = vec![-w * w, -2.0 * z * w, -wf * wf, -2.0 * zf * wf];
        Filter {
            n: 4,
            a: mat![
                [0.0, 1.0, 0.0, 0.0],
                [-w * w, -2.0 * z * w, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [c[0], c[1], c[2], c[3]],
            ],
            b: vec![0.0, -1.0, 0.0, 0.0],
            c,
        }
    }
}

impl Spectrum for CloughPenzien {
    fn psd(&self, omega: f64) -> f64 {
        let (wf2, zf) = (self.omega_f * self.omega_f, self.zeta_f);
        let o2 = omega * omega;
        let hp = o2 * o2 / ((wf2 - o2).powi(2) + 4.0 * zf * zf * wf2 * o2);
        self.kanai_tajimi().psd(omega) * hp
    }
}

/// How the filter equations are integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integration {
    /// Exact discrete equivalent (Van Loan): the samples have the continuous process's law.
    #[default]
    Exact,
    /// RK4 on `substeps` sub-steps per sample with held white noise (substeps >= 1; 10-20 is
    /// typical; h wg should stay below ~0.1).
    FineStep { substeps: usize },
}

/// Initial state of the filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InitialState {
    /// Drawn from the stationary distribution: the output is stationary from t = 0.
    #[default]
    Stationary,
    /// At rest: the output starts at zero and reaches stationarity after a few 1/(zeta w).
    Rest,
}

/// Options of [`kanai_tajimi_with`] and [`clough_penzien_with`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct FilteredNoiseOptions {
    /// Integration scheme (default exact).
    pub integration: Integration,
    /// Initial state (default stationary).
    pub initial: InitialState,
    /// Amplitude envelope applied to the stationary output (default none).
    pub envelope: Envelope,
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl FilteredNoiseOptions {
    /// Sets [`integration`](Self::integration).
    #[must_use]
    pub fn with_integration(mut self, integration: Integration) -> Self {
        self.integration = integration;
        self
    }

    /// Sets [`initial`](Self::initial).
    #[must_use]
    pub fn with_initial(mut self, initial: InitialState) -> Self {
        self.initial = initial;
        self
    }

    /// Sets [`envelope`](Self::envelope).
    #[must_use]
    pub fn with_envelope(mut self, envelope: Envelope) -> Self {
        self.envelope = envelope;
        self
    }
}

/// [`kanai_tajimi_with`] with the default [`FilteredNoiseOptions`]: exact integration, a
/// stationary start, no envelope.
pub fn kanai_tajimi(kt: &KanaiTajimi, grid: TimeGrid, seed: u64) -> Result<Record, ParameterError> {
    kanai_tajimi_with(kt, grid, &FilteredNoiseOptions::default(), seed)
}

/// Kanai-Tajimi ground acceleration on `grid`, reproducible from `seed`.
pub fn kanai_tajimi_with(
    kt: &KanaiTajimi,
    grid: TimeGrid,
    opts: &FilteredNoiseOptions,
    seed: u64,
) -> Result<Record, ParameterError> {
    kt.validate()?;
    let a = kt.filter().simulate(kt.s0, grid, opts, seed)?;
    Ok(Record {
        name: format!("kanai-tajimi-seed{seed}"),
        dt: grid.dt,
        accel_mps2: a,
        source: None,
    })
}

/// [`clough_penzien_with`] with the default [`FilteredNoiseOptions`]: exact integration, a
/// stationary start, no envelope.
pub fn clough_penzien(
    cp: &CloughPenzien,
    grid: TimeGrid,
    seed: u64,
) -> Result<Record, ParameterError> {
    clough_penzien_with(cp, grid, &FilteredNoiseOptions::default(), seed)
}

/// Clough-Penzien ground acceleration on `grid`, reproducible from `seed`.
pub fn clough_penzien_with(
    cp: &CloughPenzien,
    grid: TimeGrid,
    opts: &FilteredNoiseOptions,
    seed: u64,
) -> Result<Record, ParameterError> {
    cp.validate()?;
    let a = cp.filter().simulate(cp.s0, grid, opts, seed)?;
    Ok(Record {
        name: format!("clough-penzien-seed{seed}"),
        dt: grid.dt,
        accel_mps2: a,
        source: None,
    })
}

/// x' = A x + B w, a = C x.
struct Filter {
    n: usize,
    a: Mat<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

/// `y = M x` for the filters' 2- and 4-vectors (a faer product would cost more in set-up than
/// the 16 multiplications).
fn matvec(m: &Mat<f64>, x: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)] * x[j]).sum())
        .collect()
}

/// A factor L with `L L' = P` for a covariance P: the Cholesky factor when P is positive
/// definite, else (S0 = 0, or a step so short that Qd is singular to working precision) the
/// symmetric square root `U sqrt(max(lambda, 0))` from the eigendecomposition.
fn covariance_factor(p: &Mat<f64>) -> Mat<f64> {
    let par = Par::Seq;
    if let Ok(llt) = Llt::new(p, "covariance", par) {
        return llt.l().to_owned();
    }
    match self_adjoint_eigen(p, par) {
        Ok((lam, u)) => Mat::from_fn(p.nrows(), p.ncols(), |i, j| {
            u[(i, j)] * lam[j].max(0.0).sqrt()
        }),
        Err(_) => Mat::zeros(p.nrows(), p.ncols()),
    }
}

/// The Van Loan pair (Phi, Qd) of the filter driven by noise of covariance `q`: from
/// `exp([[-A, Q], [0, A']] dt) = [[., F12], [0, F22]]`, `Phi = F22'` and `Qd = Phi F12`.
fn van_loan(a: &Mat<f64>, q: &Mat<f64>, dt: f64) -> Result<(Mat<f64>, Mat<f64>), ParameterError> {
    let n = a.nrows();
    let mut big = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            big[(i, j)] = -a[(i, j)] * dt;
            big[(i, n + j)] = q[(i, j)] * dt;
            big[(n + i, n + j)] = a[(j, i)] * dt;
        }
    }
    let e = plumb_lti::expm(big.as_ref()).map_err(|_| ParameterError {
        name: "dt",
        value: dt,
        requirement: "the filter's transition matrix e^(A dt) must be computable",
    })?;
    let phi = e.as_ref().submatrix(n, n, n, n).transpose().to_owned();
    let qd = mul(&phi, e.as_ref().submatrix(0, n, n, n), Par::Seq);
    Ok((phi, qd))
}

impl Filter {
    fn noise_cov(&self, s0: f64) -> Mat<f64> {
        let w = std::f64::consts::TAU * s0;
        Mat::from_fn(self.n, self.n, |i, j| self.b[i] * w * self.b[j])
    }

    fn stationary_cov(&self, s0: f64) -> Result<Mat<f64>, ParameterError> {
        plumb_riccati::lyap(self.a.as_ref(), self.noise_cov(s0).as_ref()).map_err(|_| {
            ParameterError {
                name: "filter",
                value: f64::NAN,
                requirement: "stationary covariance not computable (filter not stable)",
            }
        })
    }

    fn stationary_output_variance(&self, s0: f64) -> Result<f64, ParameterError> {
        let p = self.stationary_cov(s0)?;
        let pc = matvec(&p, &self.c);
        Ok(self.c.iter().zip(&pc).map(|(u, v)| u * v).sum())
    }

    fn output(&self, x: &[f64]) -> f64 {
        self.c.iter().zip(x).map(|(c, x)| c * x).sum()
    }

    fn simulate(
        &self,
        s0: f64,
        grid: TimeGrid,
        opts: &FilteredNoiseOptions,
        seed: u64,
    ) -> Result<Vec<f64>, ParameterError> {
        grid.validate()?;
        opts.envelope.validate()?;
        let n = self.n;
        let dt = grid.dt;
        let mut rng = stream(seed, domain::WHITE_NOISE, 0);
        let mut x = vec![0.0; n];
        if opts.initial == InitialState::Stationary {
            let l = covariance_factor(&self.stationary_cov(s0)?);
            let z: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
            x = matvec(&l, &z);
        }
        let mut out = Vec::with_capacity(grid.n);
        out.push(self.output(&x));
        match opts.integration {
            Integration::Exact => {
                let (phi, qd) = van_loan(&self.a, &self.noise_cov(s0), dt)?;
                let l = covariance_factor(&qd);
                let mut z = vec![0.0; n];
                for _ in 1..grid.n {
                    for v in z.iter_mut() {
                        *v = normal(&mut rng);
                    }
                    let px = matvec(&phi, &x);
                    let lz = matvec(&l, &z);
                    for i in 0..n {
                        x[i] = px[i] + lz[i];
                    }
                    out.push(self.output(&x));
                }
            }
            Integration::FineStep { substeps } => {
                check(
                    "substeps",
                    substeps as f64,
                    substeps >= 1,
                    "must be at least 1",
                )?;
                let h = dt / substeps as f64;
                let std = (std::f64::consts::TAU * s0 / h).sqrt();
                let f = |x: &[f64], w: f64| -> Vec<f64> {
                    let mut d = matvec(&self.a, x);
                    for i in 0..n {
                        d[i] += self.b[i] * w;
                    }
                    d
                };
                let mut tmp = vec![0.0; n];
                for _ in 1..grid.n {
                    for _ in 0..substeps {
                        let w = std * normal(&mut rng);
                        let k1 = f(&x, w);
                        for i in 0..n {
                            tmp[i] = x[i] + 0.5 * h * k1[i];
                        }
                        let k2 = f(&tmp, w);
                        for i in 0..n {
                            tmp[i] = x[i] + 0.5 * h * k2[i];
                        }
                        let k3 = f(&tmp, w);
                        for i in 0..n {
                            tmp[i] = x[i] + h * k3[i];
                        }
                        let k4 = f(&tmp, w);
                        for i in 0..n {
                            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                        }
                    }
                    out.push(self.output(&x));
                }
            }
        }
        if opts.envelope != Envelope::None {
            for (k, a) in out.iter_mut().enumerate() {
                *a *= opts.envelope.value(k as f64 * dt);
            }
        }
        if let Some(v) = out.iter().find(|v| !v.is_finite()) {
            return Err(ParameterError {
                name: "generated sample",
                value: *v,
                requirement: "non-finite: the fine-step scheme is unstable for this dt; \
                              use more substeps or Integration::Exact",
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Van Loan pair (Phi, Qd) and the continuous Lyapunov solution P must satisfy the
    /// discrete Lyapunov equation P = Phi P Phi' + Qd: two independent routes to the same law.
    #[test]
    fn van_loan_discretisation_preserves_the_stationary_covariance() {
        let cp = CloughPenzien::firm_soil(0.3);
        let f = cp.filter();
        let n = f.n;
        for dt in [0.001, 0.01, 0.05, 0.2] {
            let (phi, qd) = van_loan(&f.a, &f.noise_cov(cp.s0), dt).unwrap();
            // Phi against exp(A dt) computed directly
            let a_dt = Mat::from_fn(n, n, |i, j| f.a[(i, j)] * dt);
            let phi2 = plumb_lti::expm(a_dt.as_ref()).unwrap();
            let p = f.stationary_cov(cp.s0).unwrap();
            let ppp = mul(mul(&phi, &p, Par::Seq), phi.transpose(), Par::Seq);
            let scale = plumb_dense::max_abs(&p);
            let mut res = 0.0f64;
            let mut dphi = 0.0f64;
            for j in 0..n {
                for i in 0..n {
                    res = res.max((ppp[(i, j)] + qd[(i, j)] - p[(i, j)]).abs());
                    dphi = dphi.max((phi[(i, j)] - phi2[(i, j)]).abs());
                }
            }
            assert!(res < 1e-10 * scale, "dt {dt}: residual {res} vs {scale}");
            assert!(dphi < 1e-12, "dt {dt}: Phi differs by {dphi}");
        }
    }
}
