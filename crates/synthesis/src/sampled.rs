//! H-infinity synthesis for a discrete-time plant by the bilinear-transform method.
//!
//! The Tustin map `z = (alpha + s) / (alpha - s)`, `alpha = 2 / T`, takes the unit circle onto
//! the imaginary axis and the open unit disc onto the open left half-plane, and commutes with
//! the lower LFT (a rational change of variable applied to every block): the discrete closed
//! loop of `K(z)` on `P(z)` is stable with norm `g` exactly when the w-plane closed loop of
//! `Kw(s)` on `Pw(s)` is, with `Pw = d2c_tustin(P)` and `K = c2d_tustin(Kw)`. So the discrete
//! problem's optimal level and central controller are the continuous ones of the w-plane
//! plant (M. Green and D. J. N. Limebeer, *Linear Robust Control*, 1995, the bilinear
//! transformation of discrete-time problems; the method of MATLAB mu-Tools' `dhinfsyn`). The
//! w-plane plant has `D22 = -C2 (A + I)^-1 B2 != 0` and full D blocks; [`hinfsyn`] takes both.

use faer::Mat;
use plumb_lti::{Discrete, StateSpace};

use crate::{hinfsyn, HinfOptions, HinfSolution, SynthesisError};

/// The discrete H-infinity controller of [`hinfsyn_discrete`].
#[derive(Debug, Clone)]
pub struct DiscreteHinfSolution {
    /// The level of the controller: its discrete closed loop's certified norm bound is at most
    /// `gamma (1 + norm_slack)` (the w-plane solution's `gamma`).
    pub gamma: f64,
    /// The smallest certified level found (the w-plane solution's `gamma_opt`).
    pub gamma_opt: f64,
    /// The controller `u[k] = K y[k]` (positive feedback) at the plant's sample time: the
    /// Tustin discretisation of `w_plane.controller`.
    pub controller: Discrete,
    /// The discrete closed loop w -> z, built from `controller` on the discrete plant.
    pub closed_loop: Discrete,
    /// Largest modulus of the discrete closed loop's poles (< 1: stable).
    pub closed_loop_spectral_radius: f64,
    /// The w-plane problem's solution: its closed-loop norm interval (`achieved`) is the
    /// discrete closed loop's, at the w-plane frequency `alpha tan(w T / 2)` of the discrete
    /// frequency `w` (`peak_frequency` is that w-plane frequency).
    pub w_plane: HinfSolution,
}

impl DiscreteHinfSolution {
    /// The discrete frequency (rad/s, below the Nyquist frequency `pi / T`) of the closed
    /// loop's peak: `(2 / T) atan(w_w T / 2)` of the w-plane peak `w_w`.
    pub fn peak_frequency(&self) -> f64 {
        let dt = self.controller.dt;
        2.0 / dt * (0.5 * self.w_plane.peak_frequency * dt).atan()
    }
}

/// The central H-infinity controller of the discrete-time generalised plant `p` (inputs
/// `[w; u]`, outputs `[z; y]`, the last `nmeas` outputs measured and the last `ncon` inputs
/// controlled, as [`hinfsyn`]), through its w-plane plant (module documentation). `opts` is
/// [`hinfsyn`]'s, applied to the w-plane problem (its frequencies are w-plane frequencies).
/// Errors: a plant pole at `z = -1` (no w-plane plant), and [`hinfsyn`]'s.
///
/// ```
/// use faer::mat;
/// use plumb_lti::StateSpace;
/// use plumb_synthesis::{hinfsyn, hinfsyn_discrete, HinfOptions};
///
/// // x' = x + w1 + u, z = [x; u], y = x + w2 (hinfsyn's example), sampled by ZOH
/// let p = StateSpace::new(
///     mat![[1.0]],
///     mat![[1.0, 0.0, 1.0]],
///     mat![[1.0], [0.0], [1.0]],
///     mat![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
/// )?;
/// let opts = HinfOptions::default();
/// let sol = hinfsyn_discrete(&p.c2d_zoh(0.01)?, 1, 1, &opts)?;
/// assert!(sol.closed_loop_spectral_radius < 1.0);
/// assert!(sol.w_plane.achieved.upper_bound <= sol.gamma * (1.0 + 1e-9));
/// // fast sampling approaches the continuous optimum 1 + sqrt(3)
/// let exact = 1.0 + 3f64.sqrt();
/// assert!((sol.gamma_opt / exact - 1.0).abs() < 2e-2);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn hinfsyn_discrete(
    p: &Discrete,
    nmeas: usize,
    ncon: usize,
    opts: &HinfOptions,
) -> Result<DiscreteHinfSolution, SynthesisError> {
    let pw = p.d2c_tustin()?;
    let w_plane = hinfsyn(&pw, nmeas, ncon, opts)?;
    let controller = w_plane.controller.c2d_tustin(p.dt, None)?;
    let plant = StateSpace::new(p.a.clone(), p.b.clone(), p.c.clone(), p.d.clone())?;
    let k = StateSpace::new(
        controller.a.clone(),
        controller.b.clone(),
        controller.c.clone(),
        controller.d.clone(),
    )?;
    // the LFT's algebra is the same in discrete time: only the stability region differs
    let cl = plant.lft_lower(&k, nmeas, ncon)?;
    let closed_loop_spectral_radius = spectral_radius(&cl.a)?;
    Ok(DiscreteHinfSolution {
        gamma: w_plane.gamma,
        gamma_opt: w_plane.gamma_opt,
        controller,
        closed_loop: Discrete {
            a: cl.a,
            b: cl.b,
            c: cl.c,
            d: cl.d,
            dt: p.dt,
        },
        closed_loop_spectral_radius,
        w_plane,
    })
}

fn spectral_radius(a: &Mat<f64>) -> Result<f64, SynthesisError> {
    if a.nrows() == 0 {
        return Ok(0.0);
    }
    let sys = StateSpace::new(
        a.clone(),
        Mat::zeros(a.nrows(), 0),
        Mat::zeros(0, a.nrows()),
        Mat::zeros(0, 0),
    )?;
    Ok(sys.poles()?.iter().map(|z| z.norm()).fold(0.0, f64::max))
}
