//! The sampled-data loop: the continuous building between samples, exactly; a digital
//! controller ([`plumb_lti::DigitalController`]) at its own sample time; zero-order-hold
//! controls; a computational delay of whole samples.
//!
//! With the controller's sample time T and the excitation's step `dt`, one must be an integer
//! multiple of the other: the loop runs on the step `h = min(T, dt)` (the excitation resampled
//! linearly, which keeps a piecewise-linear record exact), `r = T / h` steps per controller
//! sample. Over each step the plant
//! `x' = A x + B1 w + B2 u` has w linear and u constant, so (plumb-lti `c2d_foh` on the inputs
//! [w; u], Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998,
//! sec. 6.3)
//!
//! ```text
//!   x[j+1] = Phi x[j] + G0w w[j] + G1w w[j+1] + (G0u + G1u) u[j]
//! ```
//!
//! is exact. At each sample instant `t_k = k T` the controller reads
//! `y_k = C2 x(t_k) + D21 w(t_k) + D22 u(t_k-)`: the direct feed of the controls (the
//! acceleration sensors' D22) sees the control held over the previous interval, because the
//! new control is computed from this very reading. It computes
//! `v_k = Cd xk_k + Dd y_k`, `xk_(k+1) = Ad xk_k + Bd y_k`, and `v_k` is applied (held)
//! from `t_(k + delay_samples)` to the next sample instant; before that the control is zero.
//!
//! Recorded at every step `h`: the physical outputs and the controls held over `[t_j, t_j + h)`,
//! optionally the measurements `C2 x + D21 w + D22 u` with that control, and the rates of
//! [`SampledLoop::with_rates`], `map x'` with `x' = A x + B1 w + B2 u` (the right derivative:
//! the control held over the step). As T shrinks the
//! loop converges to the continuous one ([`crate::ClosedLoop`] with the continuous controller)
//! at first order in T (the hold delays the control by T/2 on average).

use std::collections::VecDeque;

use faer::Mat;
use plumb_dense::norm_inf;
use plumb_lti::{DigitalController, StateSpace};

use crate::dense::Divergence;
use crate::inputs::{check_dt, resample_linear};
use crate::interconnect::{Disturbance, Loop};
use crate::matvec::matvec;
use crate::rates::Rates;
use crate::{Histories, SimError};

/// Relative tolerance of the integer ratio between the sample time and the excitation step.
const RATIO_TOL: f64 = 1e-9;

/// Options of [`SampledLoop::simulate`].
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct SampledOptions {
    /// Initial plant state [q; q'] (controller states start at zero), default zero.
    pub x0: Option<Vec<f64>>,
    /// Also record the measurements y (default false).
    pub record_measurements: bool,
    /// Divergence rule: `Growth(g)` bounds the plant state by `g (|x0| + N (|G0w| + |G1w|)
    /// max|w|)` over the N steps (default `Growth(1e6)`), `Bound(b)` by b.
    pub divergence: Divergence,
}

/// A plant, its physical outputs and a digital controller, as a sampled-data loop.
#[derive(Debug, Clone)]
pub struct SampledLoop {
    lp: Loop,
    controller: DigitalController,
    control_unit: String,
    rates: Option<Rates>,
}

/// Column-major contiguous copy of a block row `[M1 M2 ...]` (all with the same rows).
fn block_row(blocks: &[&Mat<f64>]) -> Vec<f64> {
    let mut out = Vec::new();
    for m in blocks {
        for j in 0..m.ncols() {
            out.extend((0..m.nrows()).map(|i| m[(i, j)]));
        }
    }
    out
}

impl SampledLoop {
    /// Closes `plant` (generalised plant: last `nmeas` outputs y, last `ncon` inputs u) with
    /// the digital `controller` and attaches `physical` (inputs [ground acceleration; u], the
    /// plant's state), as [`crate::ClosedLoop::new`]. The ground acceleration is w channel 0.
    pub fn new(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: &DigitalController,
    ) -> Result<Self, SimError> {
        check_dt(controller.sample_time_s, "controller sample_time_s")?;
        // The loop's checks of shapes and signal names, on the discrete matrices.
        let shape = StateSpace::new(
            controller.a.clone(),
            controller.b.clone(),
            controller.c.clone(),
            controller.d.clone(),
        )?;
        let lp = Loop::new(plant, nmeas, ncon, physical, Some(&shape), 0)?;
        Ok(Self {
            lp,
            controller: controller.clone(),
            control_unit: String::new(),
            rates: None,
        })
    }

    /// Records the rates `map x'` (`map`: one row per rate over the plant state, e.g.
    /// plumb-structure's story drifts) named `names`, in `unit`, at every step: `x'` is the
    /// plant's state derivative with every input acting and the control held over the step.
    pub fn with_rates(
        mut self,
        map: Mat<f64>,
        names: Vec<String>,
        unit: &str,
    ) -> Result<Self, SimError> {
        self.rates = Some(Rates::new(map, names, unit, self.lp.nx())?);
        Ok(self)
    }

    /// Sets the unit of the controls (e.g. "MN").
    pub fn with_control_unit(mut self, unit: &str) -> Self {
        self.control_unit = unit.to_string();
        self
    }

    /// The step of the loop and the steps per controller sample for an excitation step `dt`:
    /// `(h, r, refine)` with `h = dt / refine`.
    fn grid(&self, dt: f64) -> Result<(f64, usize, usize), SimError> {
        let t = self.controller.sample_time_s;
        let integer = |x: f64| {
            let n = x.round();
            (n >= 1.0 && (x - n).abs() <= RATIO_TOL * x).then_some(n as usize)
        };
        if let Some(r) = integer(t / dt) {
            return Ok((dt, r, 1));
        }
        if let Some(m) = integer(dt / t) {
            return Ok((dt / m as f64, 1, m));
        }
        Err(SimError::InvalidOption {
            what: "sample_time_s",
            detail: format!(
                "the controller's sample time {t} s and the excitation step {dt} s must be integer multiples of one another"
            ),
        })
    }

    /// Simulates the sampled-data loop under `excitation`: histories of the physical outputs
    /// and the controls (and y on request), named, with units, at the step `min(T, dt)`.
    /// `final_state` is [x; xk].
    pub fn simulate(
        &self,
        excitation: &Disturbance,
        opts: &SampledOptions,
    ) -> Result<Histories, SimError> {
        let lp = &self.lp;
        let p = &lp.p;
        let k = &self.controller;
        let (nx, nk, nw, nu, ny) = (lp.nx(), k.nstates(), p.nw(), p.nu(), p.ny());
        let np = lp.phys_names.len();
        let (h, r, refine) = self.grid(excitation.dt)?;
        let w: Vec<Vec<f64>> = lp
            .w_samples(excitation)?
            .iter()
            .map(|c| resample_linear(c, refine))
            .collect();
        let steps = w[0].len() - 1;

        // Plant over one step: inputs [w; u], w linear, u held.
        let bwu = Mat::from_fn(nx, nw + nu, |i, j| {
            if j < nw {
                p.b1[(i, j)]
            } else {
                p.b2[(i, j - nw)]
            }
        });
        let sys = StateSpace::new(p.a.clone(), bwu, Mat::zeros(0, nx), Mat::zeros(0, nw + nu))?;
        let foh = sys.c2d_foh(h)?;
        let sub = |m: &Mat<f64>, c0, nc| m.as_ref().subcols(c0, nc).to_owned();
        let (g0w, g1w) = (sub(&foh.gamma0, 0, nw), sub(&foh.gamma1, 0, nw));
        let gu = &sub(&foh.gamma0, nw, nu) + &sub(&foh.gamma1, nw, nu);
        let step = block_row(&[&foh.phi, &g0w, &g1w, &gu]);
        // Measurements [C2 D21 D22] on [x; w; u]; controller [Cd Dd; Ad Bd] on [xk; y].
        let meas = block_row(&[&p.c2, &p.d21, &p.d22]);
        let cd_dd = Mat::from_fn(nu + nk, nk + ny, |i, j| match (i < nu, j < nk) {
            (true, true) => k.c[(i, j)],
            (true, false) => k.d[(i, j - nk)],
            (false, true) => k.a[(i - nu, j)],
            (false, false) => k.b[(i - nu, j - nk)],
        });
        let ctrl = block_row(&[&cd_dd]);
        // Physical outputs [Cp  D_ground e_g'  D_force] on [x; w; u].
        let dgw = Mat::from_fn(np, nw, |i, j| {
            if j == lp.ground_channel {
                lp.d_ground[i]
            } else {
                0.0
            }
        });
        let phys = block_row(&[&lp.c_phys, &dgw, &lp.d_force]);
        // Rates map [A B1 B2] on [x; w; u].
        let nr = self.rates.as_ref().map_or(0, |r| r.names.len());
        let rate = self.rates.as_ref().map(|r| {
            let m = |b: &Mat<f64>| plumb_dense::mul(&r.map, b, faer::Par::Seq);
            block_row(&[&m(&p.a), &m(&p.b1), &m(&p.b2)])
        });

        let mut x = vec![0.0; nx];
        if let Some(x0) = &opts.x0 {
            if x0.len() != nx || x0.iter().any(|v| !v.is_finite()) {
                return Err(SimError::InitialState {
                    expected: nx,
                    detail: format!("{} entries given for the plant state, all finite", x0.len()),
                });
            }
            x.copy_from_slice(x0);
        }
        let x0_norm = x.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let w_max = w
            .iter()
            .flat_map(|c| c.iter())
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        let bound = match opts.divergence {
            Divergence::Bound(b) => b,
            Divergence::Growth(g) => {
                let reference = x0_norm + steps as f64 * (norm_inf(&g0w) + norm_inf(&g1w)) * w_max;
                if reference == 0.0 {
                    f64::INFINITY
                } else {
                    g * reference
                }
            }
        };

        let nym = if opts.record_measurements { ny } else { 0 };
        let nrec = np + nu + nym + nr;
        let mut signals: Vec<Vec<f64>> = (0..nrec).map(|_| Vec::with_capacity(steps + 1)).collect();
        let mut xk = vec![0.0; nk];
        let mut u = vec![0.0; nu];
        let mut queue: VecDeque<Vec<f64>> = (0..k.delay_samples).map(|_| vec![0.0; nu]).collect();
        let mut v_step = vec![0.0; nx + 2 * nw + nu];
        let mut v_out = vec![0.0; nx + nw + nu];
        let mut v_ctrl = vec![0.0; nk + ny];
        let mut y = vec![0.0; ny];
        let mut uk = vec![0.0; nu + nk];
        let mut out = vec![0.0; np.max(ny).max(nr)];
        let mut next = vec![0.0; nx];
        for j in 0..=steps {
            // [x; w_j; u] with the control held over the previous interval
            v_out[..nx].copy_from_slice(&x);
            for c in 0..nw {
                v_out[nx + c] = w[c][j];
            }
            if j % r == 0 {
                v_out[nx + nw..].copy_from_slice(&u);
                matvec(&mut y, &meas, &v_out);
                v_ctrl[..nk].copy_from_slice(&xk);
                v_ctrl[nk..].copy_from_slice(&y);
                matvec(&mut uk, &ctrl, &v_ctrl);
                xk.copy_from_slice(&uk[nu..]);
                queue.push_back(uk[..nu].to_vec());
                u = queue
                    .pop_front()
                    .expect("the queue holds delay + 1 controls");
            }
            v_out[nx + nw..].copy_from_slice(&u);
            matvec(&mut out[..np], &phys, &v_out);
            for i in 0..np {
                signals[i].push(out[i]);
            }
            for i in 0..nu {
                signals[np + i].push(u[i]);
            }
            if opts.record_measurements {
                matvec(&mut out[..ny], &meas, &v_out);
                for i in 0..ny {
                    signals[np + nu + i].push(out[i]);
                }
            }
            if let Some(rate) = &rate {
                matvec(&mut out[..nr], rate, &v_out);
                for i in 0..nr {
                    signals[np + nu + nym + i].push(out[i]);
                }
            }
            if j == steps {
                break;
            }
            v_step[..nx].copy_from_slice(&x);
            for c in 0..nw {
                v_step[nx + c] = w[c][j];
                v_step[nx + nw + c] = w[c][j + 1];
            }
            v_step[nx + 2 * nw..].copy_from_slice(&u);
            matvec(&mut next, &step, &v_step);
            x.copy_from_slice(&next);
            let norm = x.iter().fold(0.0_f64, |a, v| {
                if v.is_nan() {
                    f64::INFINITY
                } else {
                    a.max(v.abs())
                }
            });
            if !(norm <= bound) {
                return Err(SimError::Diverged {
                    time: (j + 1) as f64 * h,
                    norm,
                    bound,
                });
            }
        }
        let mut names = lp.phys_names.clone();
        names.extend(lp.u_names.iter().cloned());
        let mut units = lp.phys_units.clone();
        units.extend(std::iter::repeat_n(self.control_unit.clone(), nu));
        if opts.record_measurements {
            names.extend(lp.y_names.iter().cloned());
            units.extend(std::iter::repeat_n(String::new(), ny));
        }
        if let Some(r) = &self.rates {
            names.extend(r.names.iter().cloned());
            units.extend(r.units.iter().cloned());
        }
        let mut final_state = x;
        final_state.extend_from_slice(&xk);
        Ok(Histories {
            t: (0..=steps).map(|j| j as f64 * h).collect(),
            names,
            units,
            signals,
            final_state,
            report: None,
        })
    }
}
