//! Closed loops with a nonlinear device law between the controller and the structure,
//! integrated with adaptive Dormand-Prince 5(4) ([`crate::dopri45`]).
//!
//! Force laws, per control channel j (desired force `ud` = controller output):
//! - `Linear`: `u = ud` (a check against the exact linear closed loop).
//! - `Saturated`: `u = clamp(ud, -cap_j, cap_j)` (actuator force capacity).
//! - `ClippedOptimal`: an ideal variable damper driven by clipped-optimal control (Dyke,
//!   Spencer, Sain, Carlson, "Modeling and control of magnetorheological dampers for seismic
//!   response reduction", Smart Mater. Struct. 5 (1996) 565-575, eq. 9): the device delivers
//!   the desired force (up to its capacity) only when that force opposes the relative velocity
//!   across it, `ud_j v_j < 0`, else zero; so it only dissipates (`u_j v_j <= 0`). The on/off
//!   decision is taken at every sample of the excitation (a sampled controller, as in Dyke et
//!   al.'s implementation) and held over the interval: the right-hand side is then smooth
//!   between samples and DP45 needs no event location; the device may hold on for less than
//!   one sample after the relative velocity changes sign.
//!
//! With the plant's D22 and the controller's Dk both acting, the applied force solves the
//! loop `u = law(Ck xk + Dk (C2 x + D21 w + D22 u))`, found by fixed-point iteration (a
//! contraction when `|Dk D22| < 1`, the clipping laws being 1-Lipschitz where continuous); a
//! failure to converge is reported as [`SimError::AlgebraicLoop`].

use faer::Mat;
use plumb_dense::{mul, Parallelism};
use plumb_lti::StateSpace;

use crate::closed_loop::{loop_inverse, loop_x0, windowed_w};
use crate::inputs::{resample_linear, SampledInputs};
use crate::interconnect::{Excitation, Loop};
use crate::ode::{dopri45, Dopri45Options, OdeStats, Rhs};
use crate::{Histories, SimError};

/// How the applied control force follows the controller's desired force.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceLaw {
    /// Applied = desired.
    Linear,
    /// Applied = desired clipped to `+-capacity[j]` (control units, one per control).
    Saturated { capacity: Vec<f64> },
    /// Ideal variable damper under clipped-optimal control: applied = desired (clipped to
    /// `+-max_force[j]`) when `desired_j * v_j < 0`, else 0, with `v = relative_velocity * x`
    /// the velocity across each device (`relative_velocity`: ncon x nstates of the plant; see
    /// [`inter_story_velocity`]).
    ClippedOptimal {
        max_force: Vec<f64>,
        relative_velocity: Mat<f64>,
    },
}

/// The relative-velocity map of inter-story devices for the state `[q; q']` of `nfloors`
/// floors: device i in story `stories[i]` (1-based) sees `q'_s - q'_(s-1)`, `q'_0 = 0`.
pub fn inter_story_velocity(nfloors: usize, stories: &[usize]) -> Result<Mat<f64>, SimError> {
    inter_story_map(nfloors, stories, nfloors)
}

/// The relative-displacement (drift) map of inter-story devices, as
/// [`inter_story_velocity`]: device i sees `q_s - q_(s-1)`, `q_0 = 0`.
pub fn inter_story_drift(nfloors: usize, stories: &[usize]) -> Result<Mat<f64>, SimError> {
    inter_story_map(nfloors, stories, 0)
}

/// Rows `e_s - e_(s-1)` placed at column offset `base` of a `2 nfloors`-state vector.
fn inter_story_map(nfloors: usize, stories: &[usize], base: usize) -> Result<Mat<f64>, SimError> {
    let mut v = Mat::zeros(stories.len(), 2 * nfloors);
    for (i, &s) in stories.iter().enumerate() {
        if s == 0 || s > nfloors {
            return Err(SimError::Index {
                what: "story (1-based)",
                index: s,
                available: nfloors,
            });
        }
        v[(i, base + s - 1)] = 1.0;
        if s > 1 {
            v[(i, base + s - 2)] = -1.0;
        }
    }
    Ok(v)
}

/// Options of [`NonlinearClosedLoop::simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearOptions {
    /// Relative tolerance of DP45 (default 1e-8).
    pub rtol: f64,
    /// Absolute tolerance of DP45 (default 1e-12, in the state's units).
    pub atol: f64,
    /// Output at `dt / refine` (inputs stay linear between the original samples).
    pub refine: usize,
    /// Simulate only `t0 <= t <= t1` of the excitation.
    pub window: Option<(f64, f64)>,
    /// Initial plant state (controller states start at zero).
    pub x0: Option<Vec<f64>>,
    /// DP45 step budget.
    pub max_steps: usize,
    /// Divergence bound on `|[x; xk]|_inf`; default `1e6 (|x0| + T |[B1; Bk D21]|_inf max|w|)`.
    pub divergence_bound: Option<f64>,
    /// Parallelism of the dense products of the set-up (default [`Parallelism::Auto`]).
    pub parallelism: Parallelism,
}

impl Default for NonlinearOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-12,
            refine: 1,
            window: None,
            x0: None,
            max_steps: 5_000_000,
            divergence_bound: None,
            parallelism: Parallelism::Auto,
        }
    }
}

/// Result of a nonlinear closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearRun {
    /// Physical outputs, applied controls (the plant's control names) and desired controls
    /// (`"<name> desired"`).
    pub histories: Histories,
    /// DP45 work counters.
    pub stats: OdeStats,
}

/// Plant + controller + device law, integrated with DP45.
#[derive(Debug, Clone)]
pub struct NonlinearClosedLoop {
    lp: Loop,
    law: ForceLaw,
    /// (I - Dk D22)^-1 for the linear law; `None` if not needed.
    e: Option<Mat<f64>>,
    /// Whether Dk D22 = 0 (the loop is explicit).
    explicit: bool,
    control_unit: String,
}

impl NonlinearClosedLoop {
    /// As [`crate::ClosedLoop::new`], with the device law between controller and plant.
    pub fn new(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: Option<&StateSpace>,
        law: ForceLaw,
    ) -> Result<Self, SimError> {
        let lp = Loop::new(plant, nmeas, ncon, physical, controller, 0)?;
        let nu = lp.p.nu();
        let check_caps = |c: &[f64], what: &'static str| -> Result<(), SimError> {
            if c.len() != nu {
                return Err(SimError::InvalidOption {
                    what,
                    detail: format!("{} values for {nu} controls", c.len()),
                });
            }
            if let Some(i) = c.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(SimError::InvalidOption {
                    what,
                    detail: format!("control {i}: {} is not finite and positive", c[i]),
                });
            }
            Ok(())
        };
        match &law {
            ForceLaw::Linear => {}
            ForceLaw::Saturated { capacity } => check_caps(capacity, "capacity")?,
            ForceLaw::ClippedOptimal {
                max_force,
                relative_velocity,
            } => {
                check_caps(max_force, "max_force")?;
                if relative_velocity.nrows() != nu || relative_velocity.ncols() != lp.nx() {
                    return Err(SimError::InvalidOption {
                        what: "relative_velocity",
                        detail: format!(
                            "{}x{}, expected ncon x nstates = {nu}x{}",
                            relative_velocity.nrows(),
                            relative_velocity.ncols(),
                            lp.nx()
                        ),
                    });
                }
            }
        }
        let dkd22 = mul(&lp.k.d, &lp.p.d22, Parallelism::Auto.par(lp.p.nu()));
        let explicit = (0..dkd22.ncols()).all(|j| (0..dkd22.nrows()).all(|i| dkd22[(i, j)] == 0.0));
        let e = match law {
            ForceLaw::Linear => Some(loop_inverse(&lp.k.d, &lp.p.d22)?),
            _ => None,
        };
        Ok(Self {
            lp,
            law,
            e,
            explicit,
            control_unit: String::new(),
        })
    }

    /// Sets the unit of the controls (e.g. "MN").
    pub fn with_control_unit(mut self, unit: &str) -> Self {
        self.control_unit = unit.to_string();
        self
    }

    /// Simulates under `excitation` with DP45; outputs at the excitation's samples (or
    /// `dt / refine`); inputs linear between samples, DP45 steps ending at every sample.
    pub fn simulate(
        &self,
        excitation: &Excitation,
        opts: &NonlinearOptions,
    ) -> Result<NonlinearRun, SimError> {
        let (w_win, k0, k1) = windowed_w(&self.lp, excitation, opts.window)?;
        let dt = excitation.dt;
        let factor = opts.refine.max(1);
        let t0 = k0 as f64 * dt;
        let inputs = SampledInputs::new(&w_win, dt, t0)?;
        let n_out = (k1 - k0) * factor + 1;
        let dt_out = dt / factor as f64;
        let t_out: Vec<f64> = (0..n_out).map(|k| t0 + k as f64 * dt_out).collect();
        // Outputs use the linearly resampled w exactly at the output times.
        let w_out: Vec<Vec<f64>> = w_win.iter().map(|c| resample_linear(c, factor)).collect();

        let (nx, nk, nu) = (self.lp.nx(), self.lp.nk(), self.lp.p.nu());
        let x0 = loop_x0(&self.lp, opts.x0.as_deref())?.unwrap_or_else(|| vec![0.0; nx + nk]);
        let bound = match opts.divergence_bound {
            Some(b) => b,
            None => {
                let par = opts.parallelism.par(nx + nk);
                let bk_d21 = mul(&self.lp.k.b, &self.lp.p.d21, par);
                let row_sum =
                    |m: &Mat<f64>, i: usize| (0..m.ncols()).map(|j| m[(i, j)].abs()).sum::<f64>();
                let bnorm = (0..nx)
                    .map(|i| row_sum(&self.lp.p.b1, i))
                    .chain((0..nk).map(|i| row_sum(&bk_d21, i)))
                    .fold(0.0, f64::max);
                let wmax = w_win.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
                let x0n = x0.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                let tspan = (k1 - k0) as f64 * dt;
                let r = x0n + tspan * bnorm * wmax;
                if r == 0.0 {
                    f64::INFINITY
                } else {
                    1e6 * r
                }
            }
        };

        let np = self.lp.phys_names.len();
        let nsig = np + 2 * nu;
        let mut signals: Vec<Vec<f64>> = (0..nsig).map(|_| vec![0.0; n_out]).collect();
        let mut rhs = NlRhs::new(self, inputs);
        let dopts = Dopri45Options {
            rtol: opts.rtol,
            atol: opts.atol,
            max_steps: opts.max_steps,
            divergence_bound: Some(bound),
            ..Default::default()
        };
        let mut wk = vec![0.0; w_out.len()];
        let mut phys = vec![0.0; np];
        let mut final_state = x0.clone();
        let stats = dopri45(&mut rhs, &x0, &t_out, &dopts, |r, k, _t, z| {
            for (o, c) in wk.iter_mut().zip(&w_out) {
                *o = c[k];
            }
            r.controls(z, &wk);
            self.physical(z, &wk, &r.ua, &mut phys);
            for i in 0..np {
                signals[i][k] = phys[i];
            }
            for j in 0..nu {
                signals[np + j][k] = r.ua[j];
                signals[np + nu + j][k] = r.ud[j];
            }
            if k + 1 == n_out {
                final_state.copy_from_slice(z);
            }
        })?;
        if let Some(e) = rhs.failure.take() {
            return Err(e);
        }
        let mut names = self.lp.phys_names.clone();
        names.extend(self.lp.u_names.iter().cloned());
        names.extend(self.lp.u_names.iter().map(|n| format!("{n} desired")));
        let mut units = self.lp.phys_units.clone();
        units.extend(std::iter::repeat_n(self.control_unit.clone(), 2 * nu));
        Ok(NonlinearRun {
            histories: Histories {
                t: t_out,
                names,
                units,
                signals,
                final_state,
            },
            stats,
        })
    }

    fn physical(&self, z: &[f64], w: &[f64], u: &[f64], out: &mut [f64]) {
        let nx = self.lp.nx();
        let wg = w[self.lp.ground_channel];
        for (i, o) in out.iter_mut().enumerate() {
            let mut s = self.lp.d_ground[i] * wg;
            for j in 0..nx {
                s += self.lp.c_phys[(i, j)] * z[j];
            }
            for (j, uj) in u.iter().enumerate() {
                s += self.lp.d_force[(i, j)] * uj;
            }
            *o = s;
        }
    }
}

/// `out = a x` (+= when `acc`).
fn gemv(a: &Mat<f64>, x: &[f64], out: &mut [f64], acc: bool) {
    if !acc {
        out.fill(0.0);
    }
    for (j, &xj) in x.iter().enumerate().take(a.ncols()) {
        if xj != 0.0 {
            let col = a.col(j);
            for (i, o) in out.iter_mut().enumerate() {
                *o += col[i] * xj;
            }
        }
    }
}

struct NlRhs<'a> {
    cl: &'a NonlinearClosedLoop,
    inputs: SampledInputs,
    w: Vec<f64>,
    y0: Vec<f64>,
    y: Vec<f64>,
    ud: Vec<f64>,
    ua: Vec<f64>,
    tmp: Vec<f64>,
    vrel: Vec<f64>,
    old: Vec<f64>,
    /// Clipped-optimal: device on (follows the desired force) in the current sample interval.
    on: Vec<bool>,
    failure: Option<SimError>,
}

impl<'a> NlRhs<'a> {
    fn new(cl: &'a NonlinearClosedLoop, inputs: SampledInputs) -> Self {
        let (nu, ny) = (cl.lp.p.nu(), cl.lp.p.ny());
        Self {
            cl,
            w: vec![0.0; inputs.nchannels()],
            inputs,
            y0: vec![0.0; ny],
            y: vec![0.0; ny],
            ud: vec![0.0; nu],
            ua: vec![0.0; nu],
            tmp: vec![0.0; nu.max(ny)],
            vrel: vec![0.0; nu],
            old: vec![0.0; nu],
            on: vec![false; nu],
            failure: None,
        }
    }

    fn apply_law(law: &ForceLaw, ud: &[f64], on: &[bool], ua: &mut [f64]) {
        match law {
            ForceLaw::Linear => ua.copy_from_slice(ud),
            ForceLaw::Saturated { capacity } => {
                for j in 0..ua.len() {
                    ua[j] = ud[j].clamp(-capacity[j], capacity[j]);
                }
            }
            ForceLaw::ClippedOptimal { max_force, .. } => {
                for j in 0..ua.len() {
                    ua[j] = if on[j] {
                        ud[j].clamp(-max_force[j], max_force[j])
                    } else {
                        0.0
                    };
                }
            }
        }
    }

    /// Fills y, ud, ua at state z = [x; xk] and w.
    fn controls(&mut self, z: &[f64], w: &[f64]) {
        let cl = self.cl;
        let (p, k) = (&cl.lp.p, &cl.lp.k);
        let nx = cl.lp.nx();
        let (x, xk) = z.split_at(nx);
        // y0 = C2 x + D21 w
        gemv(&p.c2, x, &mut self.y0, false);
        gemv(&p.d21, w, &mut self.y0, true);
        if let ForceLaw::ClippedOptimal {
            relative_velocity, ..
        } = &cl.law
        {
            gemv(relative_velocity, x, &mut self.vrel, false);
        }
        let nu = self.ud.len();
        // base = Ck xk + Dk y0
        let mut base = std::mem::take(&mut self.tmp);
        base.truncate(nu);
        base.resize(nu, 0.0);
        gemv(&k.c, xk, &mut base, false);
        gemv(&k.d, &self.y0, &mut base, true);
        if let Some(e) = &cl.e {
            gemv(e, &base, &mut self.ud, false);
            self.ua.copy_from_slice(&self.ud);
        } else if cl.explicit {
            self.ud.copy_from_slice(&base);
            Self::apply_law(&cl.law, &self.ud, &self.on, &mut self.ua);
        } else {
            // Fixed point u = law(base + Dk D22 u), warm-started from the last applied force.
            let mut converged = false;
            for _ in 0..200 {
                // ud = base + Dk D22 ua, with base = Ck xk + Dk y0.
                gemv(&p.d22, &self.ua, &mut self.y, false);
                self.ud.copy_from_slice(&base);
                gemv(&k.d, &self.y, &mut self.ud, true);
                self.old.copy_from_slice(&self.ua);
                Self::apply_law(&cl.law, &self.ud, &self.on, &mut self.ua);
                let diff = self
                    .old
                    .iter()
                    .zip(&self.ua)
                    .fold(0.0_f64, |a, (o, n)| a.max((o - n).abs()));
                let scale = self.ua.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                if diff <= 1e-14 * scale || diff == 0.0 {
                    converged = true;
                    break;
                }
            }
            if !converged && self.failure.is_none() {
                self.failure = Some(SimError::AlgebraicLoop {
                    detail: "fixed-point iteration u = law(Ck xk + Dk (C2 x + D21 w + D22 u)) did not converge in 200 iterations (|Dk D22| >= 1 or a discontinuous law)".into(),
                });
            }
        }
        self.tmp = base;
        // y = y0 + D22 ua
        self.y.copy_from_slice(&self.y0);
        gemv(&p.d22, &self.ua, &mut self.y, true);
    }
}

impl Rhs for NlRhs<'_> {
    fn dim(&self) -> usize {
        self.cl.lp.nx() + self.cl.lp.nk()
    }

    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let mut w = std::mem::take(&mut self.w);
        self.inputs.eval(t, &mut w);
        self.controls(z, &w);
        let cl = self.cl;
        let (p, k) = (&cl.lp.p, &cl.lp.k);
        let nx = cl.lp.nx();
        let (x, xk) = z.split_at(nx);
        let (dx, dxk) = dz.split_at_mut(nx);
        gemv(&p.a, x, dx, false);
        gemv(&p.b1, &w, dx, true);
        gemv(&p.b2, &self.ua, dx, true);
        gemv(&k.a, xk, dxk, false);
        gemv(&k.b, &self.y, dxk, true);
        self.w = w;
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.inputs.next_sample_after(t)
    }

    fn breakpoint(&mut self, t: f64, z: &[f64]) -> bool {
        if !matches!(self.cl.law, ForceLaw::ClippedOptimal { .. }) {
            return false;
        }
        // The sampled clipped-optimal decision: on where the desired force (with the
        // current applied force in the D22 loop) opposes the relative velocity.
        let mut w = std::mem::take(&mut self.w);
        self.inputs.eval(t, &mut w);
        self.w = w;
        let w = self.w.clone();
        let mut changed = false;
        for _ in 0..self.on.len() + 1 {
            self.controls(z, &w);
            let mut again = false;
            for j in 0..self.on.len() {
                let on = self.ud[j] * self.vrel[j] < 0.0;
                if on != self.on[j] {
                    self.on[j] = on;
                    again = true;
                    changed = true;
                }
            }
            if !again {
                break;
            }
        }
        changed
    }
}
