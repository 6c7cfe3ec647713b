//! H-infinity output-feedback synthesis of a general generalised plant: the central
//! controller at a level gamma and the gamma iteration.
//!
//! # Formulas
//! After the normalisation of [`crate::normalise`] (`D12 = [0; I]`, `D21 = [0 I]`, D22 set
//! aside) the level-gamma problem is solved by the general formulas of Glover and Doyle (1988,
//! "State-space formulae for all stabilizing controllers that satisfy an H-infinity norm bound
//! and relations to risk sensitivity", Syst. Control Lett. 11) in the form of Zhou, Doyle and
//! Glover, *Robust and Optimal Control* (1996), Theorem 17.1, which allow D11 != 0 and the
//! cross terms `D12'C1`, `B1 D21'` without loop shifting. With
//! `D1. = [D11 D12]`, `D.1 = [D11; D21]`, `B = [B1 B2]`, `C = [C1; C2]`,
//!
//! ```text
//!   R  = D1.'D1. - diag(gamma^2 I, 0)          R~ = D.1 D.1' - diag(gamma^2 I, 0)
//!   X:  Ax'X + X Ax - X B R^-1 B' X + C1'(I - D1. R^-1 D1.')C1 = 0,  Ax = A - B R^-1 D1.'C1
//!   Y:  Ay Y + Y Ay' - Y C' R~^-1 C Y + B1(I - D.1' R~^-1 D.1)B1' = 0, Ay = A - B1 D.1' R~^-1 C
//!   F = -R^-1 (D1.'C1 + B'X) = [F11; F12; F2],  L = -(B1 D.1' + Y C') R~^-1 = [L11 L12 L2]
//! ```
//!
//! (the Hamiltonians H and J of ZDG eq. 17.2-17.3 written as CAREs for
//! [`plumb_riccati::care`]). A controller with `||Fl(P, K)||_inf < gamma` exists iff
//! `gamma > max(sigma_max[D1111 D1112], sigma_max[D1111' D1121'])`, X and Y exist
//! (stabilising), `X >= 0`, `Y >= 0` and `rho(X Y) < gamma^2`. The central controller (Q = 0 in
//! ZDG's parametrisation, with `D^12^-1` and `D^21^-1` cancelled out) is
//!
//! ```text
//!   Dk = D^11 = -D1121 D1111' (gamma^2 I - D1111 D1111')^-1 D1112 - D1122
//!   Z  = (I - gamma^-2 Y X)^-1
//!   Bk = -Z L2 + Z (B2 + L12) Dk
//!   Ck = F2 - Dk (C2 + F12)
//!   Ak = A + B F - Bk (C2 + F12)
//! ```
//!
//! For `D11 = 0` and no cross terms this is the DGKF (1989) central controller of
//! docs/SEED.md. The controller is mapped back through the scalings and the state balancing;
//! D22 is put back as `K = K0 (I + D22 K0)^-1` (u = K y, positive feedback; ZDG sec. 17.2).
//!
//! # Acceptance of a level
//! A level is feasible only when: the D11 bound holds; both CAREs have stabilising solutions
//! (residual checked by the solver); X and Y are positive semidefinite (min eigenvalue >=
//! -psd_tol max(max eigenvalue, min(1, gamma^2 / max eigenvalue of the other)): a solution
//! that is zero up to rounding passes); `rho(XY) / gamma^2 < 1`; and, independently of all Riccati
//! conditions, the closed loop `Fl(P, K)` of the *original* plant (plumb-lti `lft_lower`) is
//! stable and its H-infinity norm is at most `gamma (1 + norm_slack)`.
//!
//! The Riccati conditions are checked first and a level failing them is rejected before the
//! controller is built. The search itself needs only the Riccati conditions (see below), so
//! its levels stop there; a controller is built and verified only for the levels that could
//! end the search: the upper end of a bracket already within `rel_tol` (its Riccati solution
//! kept from the search), the certification steps, and, should all of those fail, the
//! levels above. During the iteration the norm condition is decided by the
//! single-level Hamiltonian test of [`crate::levelset`] (Boyd-Balakrishnan-Kabamba 1989,
//! Bruinsma-Steinbuch 1990) at the level `gamma (1 + norm_slack)`: for a stable closed loop
//! it holds iff `sigma_max(D) < gamma (1 + norm_slack)` and that Hamiltonian has no
//! imaginary-axis eigenvalue, with every near-axis candidate checked by a direct
//! `sigma_max(G(jw))` evaluation. The full norm (plumb-lti `hinf_norm`) is computed for the
//! controller that is returned (`achieved_norm`, `peak_frequency`) and for every verified
//! level that meets the Riccati conditions but fails the single-level test. A fixed `gamma`
//! and the back-off level are always fully verified.
//!
//! # What a level tells the iteration
//! By Thm 17.1 (DGKF 1989) the Riccati conditions alone decide whether a controller with
//! `||Fl(P, K)||_inf < gamma` exists: a level failing them is below the optimum, a level
//! meeting them above it. The closed-loop verification checks the computed controller, and
//! near the optimum (where `I - gamma^-2 Y X` is nearly singular and the central closed loop
//! nearly flat at gamma) its norm can exceed gamma by more than `norm_slack` at some levels
//! and not at others (relative 1e-6 to 3e-5 on the robust seed designs): verified
//! feasibility is not monotone in gamma there. So the iteration brackets the theorem's
//! optimum (lower end failing the conditions, upper end meeting them) and keeps apart the
//! certified level: a controller with verified norm N certifies the level
//! `max(gamma, N / (1 + norm_slack))` (one rule, `norm <= level (1 + norm_slack)`), and
//! gamma_opt is the lowest certified level. It is never below the optimum by more than
//! `norm_slack` (no stabilising controller has a norm below the optimum) and within
//! `rel_tol` above the bracket's lower end. Should the full norm of the final controller
//! move its certified level out of the bracket, the search is repeated from
//! `(lo, certified level)` with fully verified levels.
//!
//! # Gamma iteration
//! A bracket `lo < hi` of a tested lower level failing the Riccati conditions (or a lower
//! bound) and a tested upper level meeting them are found first. The lower bound is the
//! larger of the D11 bound and the plant's frequency-response bound ([`crate::parrott`]:
//! Parrott's theorem at the frequencies of the plant's most lightly damped poles, within
//! 0.3 % of gamma_opt on the seed's plain designs and 25 % on its robust ones); the search
//! starts 0.1 % above it and widens by growing factors 1.5, 1.5^2, 1.5^4, then 10. Without a
//! bound (or from `gamma_start`) it goes upward by factors of 10 from `gamma_start` or 1,
//! from the upper end of `bracket_hint` (one above the bound) by factors of 2, and downward
//! likewise when no level has failed yet. The bracket is then
//! narrowed in `t = ln gamma` until the certified level is within `1 + rel_tol` of lo
//! (`diagnostics.bracket` is `(lo, gamma_opt)`). Each step is a safeguarded
//! secant step (Brent 1973, *Algorithms for Minimization without Derivatives*, ch. 4, in the
//! spirit of his zero finder) on the level margin `m = gamma^2 / rho(XY) - 1`, which
//! every level whose X and Y are positive semidefinite provides, feasible or not, and which
//! is smooth where the spectral-radius condition binds at the optimum: its root `r` is
//! estimated by inverse quadratic interpolation through the three levels nearest the
//! bracket, or by the secant through two, in variables where the margin is nearly linear:
//! `u = gamma^-2` and `m / gamma^2 = 1 / rho(XY) - u` far above the optimum and across a
//! bracket whose ends both have margins; `gamma` and `(m + 1)^2` just above an optimum
//! close to a level where X blows up (on the seed designs rho(XY) grows like the inverse
//! square root of the distance to it), the two models chosen by which predicted the last
//! level better; `r` itself is tested while the estimates still move, then the level
//! `r +- ln(1 + rel_tol) / 2.2` on the side not yet closed, so that a good estimate closes
//! the bracket in two levels. Bisection is used instead when no estimate lies inside the
//! bracket (a Riccati equation fails: no margin) or when the bracket did not halve over two
//! steps while the estimates still moved (levels closing in from one side onto a settled
//! estimate are followed by its straddle, not by a bisection). Once the bracket is within `rel_tol` but its upper end's controller failed the
//! verification, certification steps alternate between the level halfway from hi to
//! `lo (1 + rel_tol)` and a bisection of the bracket, at most 8 (a `rel_tol` below the
//! verification's accuracy then leaves a wider `diagnostics.bracket`). Infeasible levels
//! whose Hamiltonian has imaginary-axis eigenvalues are recognised by plumb-riccati after a
//! few sign steps.
//!
//! # The returned controller
//! By default the controller is built at the smallest level from `backoff * gamma_opt` up to
//! `1.25 gamma_opt` whose controller is well conditioned (fast poles, margin, stability), with
//! its fast modes residualised where no level under the cap suffices: see
//! [`crate::conditioning`]. With [`Conditioning::Off`] it is the central controller at
//! `backoff * gamma_opt`.

use faer::{c64, Mat};
use plumb_dense::{
    cols, eye, hcat, inverse_checked as inv, mul, mul3, rows, scaled as scale, sigma_max,
    submatrix as block, symmetrise as sym, transposed as t, vcat, Parallelism,
};
use plumb_lti::{
    stable_abscissa, well_posed_loop, HinfNorm, LevelTest, StateSpace, UpperBoundBasis,
};
use plumb_riccati::{care_with, CareOptions};

use crate::checks::check_all;
use crate::conditioning::{
    controller_poles, pole_limit, Conditioner, Conditioning, ConditioningReport,
};
use crate::linalg::{spectral_radius, sym_eig_range};
use crate::normalise::{normalise, Normalised};
use crate::parrott::frequency_bound;
use crate::verified::{
    certify_at, full_norm, full_norm_warm, full_norm_with_poles, no_norm, Accepted, FULL_NORM_TOL,
};
use crate::verified::{LevelDiagnostics, LevelFailure};
use crate::SynthesisError;

/// Options of [`hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct HinfOptions {
    /// Synthesis at this fixed level instead of the gamma iteration (default none).
    pub gamma: Option<f64>,
    /// Relative tolerance of the gamma iteration: stop when gamma_opt (a certified level) is
    /// within `1 + rel_tol` of a level failing the Riccati conditions (default 1e-4).
    pub rel_tol: f64,
    /// A bracket `(lo, hi)` expected to hold gamma_opt, e.g. the final bracket of a similar
    /// plant in a sweep (default none): hi is tried first, then lo, and the search widens by
    /// factors of 2 from whichever end is wrong. Only a starting guess: every level is tested
    /// as usual, and a hint whose lo is below the lower bound of the module docs is
    /// ignored (the bound, usually within a fraction of a per cent of gamma_opt, is the
    /// better start).
    pub bracket_hint: Option<(f64, f64)>,
    /// Back-off factor >= 1: the lowest level of the returned controller is
    /// `backoff * gamma_opt` (default 1.0, none).
    pub backoff: f64,
    /// How the level of the returned controller is chosen (default: well-conditioned, see
    /// [`crate::conditioning`]; [`Conditioning::Off`]: `backoff * gamma_opt`).
    pub conditioning: Conditioning,
    /// Limit (rad/s) on the controller's fastest pole used by the conditioning step, instead
    /// of the default `pole_factor` times the largest modulus of the plant's poles.
    pub max_controller_pole: Option<f64>,
    /// Largest level tried by the upward search (default `1e12 * max(1, gamma_start)`).
    pub gamma_max: Option<f64>,
    /// First level tried (default: 0.1 % above the lower bound of the module docs, or 1
    /// when there is none); a given start is widened by factors of 10.
    pub gamma_start: Option<f64>,
    /// Maximum number of levels tried in total (default 200).
    pub max_iter: usize,
    /// Relative tolerance of the positive semidefiniteness test of X and Y (default 1e-8).
    pub psd_tol: f64,
    /// Accepted relative excess of the closed loop's certified norm bound over gamma (default
    /// 0: none). A level is accepted when the certified upper bound of its closed loop's
    /// H-infinity norm (plumb-lti's interval, or a structure-preserving level test at the
    /// level itself) is at most `gamma (1 + norm_slack)`, and a controller with certified
    /// bound N certifies the level `N / (1 + norm_slack)`. The structured level test needs no
    /// slack: its verdict is exact for a Hamiltonian within its backward error (a few eps
    /// ||H||), the only tolerance left; a positive value accepts controllers up to that much
    /// above their level.
    pub norm_slack: f64,
    /// Balance the plant's states before solving (default true).
    pub balance: bool,
    /// Parallelism of the dense kernels, chosen for the Hamiltonians' order 2n (default
    /// [`Parallelism::Auto`]).
    pub parallelism: Parallelism,
}

impl Default for HinfOptions {
    fn default() -> Self {
        Self {
            gamma: None,
            rel_tol: 1e-4,
            bracket_hint: None,
            backoff: 1.0,
            conditioning: Conditioning::default(),
            max_controller_pole: None,
            gamma_max: None,
            gamma_start: None,
            max_iter: 200,
            psd_tol: 1e-8,
            norm_slack: 0.0,
            balance: true,
            parallelism: Parallelism::Auto,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl HinfOptions {
    /// Sets [`gamma`](Self::gamma) to `Some(gamma)`.
    #[must_use]
    pub fn with_gamma(mut self, gamma: f64) -> Self {
        self.gamma = Some(gamma);
        self
    }

    /// Sets [`rel_tol`](Self::rel_tol).
    #[must_use]
    pub fn with_rel_tol(mut self, rel_tol: f64) -> Self {
        self.rel_tol = rel_tol;
        self
    }

    /// Sets [`bracket_hint`](Self::bracket_hint) to `Some(bracket_hint)`.
    #[must_use]
    pub fn with_bracket_hint(mut self, bracket_hint: (f64, f64)) -> Self {
        self.bracket_hint = Some(bracket_hint);
        self
    }

    /// Sets [`backoff`](Self::backoff).
    #[must_use]
    pub fn with_backoff(mut self, backoff: f64) -> Self {
        self.backoff = backoff;
        self
    }

    /// Sets [`conditioning`](Self::conditioning).
    #[must_use]
    pub fn with_conditioning(mut self, conditioning: Conditioning) -> Self {
        self.conditioning = conditioning;
        self
    }

    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

impl HinfOptions {
    /// Options for synthesis at a fixed level.
    pub fn fixed(gamma: f64) -> Self {
        Self {
            gamma: Some(gamma),
            ..Self::default()
        }
    }

    pub(crate) fn validate(&self) -> Result<(), SynthesisError> {
        let bad = |what, value, why| Err(SynthesisError::InvalidOption { what, value, why });
        if let Some(g) = self.gamma {
            if !(g.is_finite() && g > 0.0) {
                return bad("gamma", g, "must be positive and finite");
            }
        }
        if !(self.rel_tol.is_finite() && self.rel_tol > 0.0) {
            return bad("rel_tol", self.rel_tol, "must be positive");
        }
        if !(self.backoff.is_finite() && self.backoff >= 1.0) {
            return bad("backoff", self.backoff, "must be >= 1");
        }
        if let Conditioning::On(c) = &self.conditioning {
            c.validate()?;
        }
        if let Some(l) = self.max_controller_pole {
            if !(l.is_finite() && l > 0.0) {
                return bad(
                    "max_controller_pole",
                    l,
                    "must be positive and finite (rad/s)",
                );
            }
        }
        if let Some(g) = self.gamma_max {
            if !(g.is_finite() && g > 0.0) {
                return bad("gamma_max", g, "must be positive and finite");
            }
        }
        if let Some((lo, hi)) = self.bracket_hint {
            if !(lo.is_finite() && lo > 0.0) {
                return bad("bracket_hint", lo, "lower end must be positive and finite");
            }
            if !(hi.is_finite() && hi > lo) {
                return bad(
                    "bracket_hint",
                    hi,
                    "upper end must be finite and above the lower",
                );
            }
        }
        if let Some(g) = self.gamma_start {
            if !(g.is_finite() && g > 0.0) {
                return bad("gamma_start", g, "must be positive and finite");
            }
        }
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be >= 1");
        }
        if !(self.psd_tol.is_finite() && self.psd_tol >= 0.0) {
            return bad("psd_tol", self.psd_tol, "must be >= 0");
        }
        if !(self.norm_slack.is_finite() && self.norm_slack >= 0.0) {
            return bad("norm_slack", self.norm_slack, "must be >= 0");
        }
        Ok(())
    }
}

/// Diagnostics of a whole synthesis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HinfDiagnostics {
    /// Levels tried.
    pub iterations: usize,
    /// The D11 lower bound (0 when D11 = 0).
    pub d11_bound: f64,
    /// The lower bound from the plant's frequency response where the iteration started
    /// (Parrott's theorem at the frequencies of the most lightly damped poles; 0 when no
    /// frequency bounds anything, and not computed, 0, when the level is fixed or the search
    /// starts from `gamma_start`).
    pub frequency_bound: f64,
    /// Final bracket of the iteration: (highest level failing the Riccati conditions below
    /// gamma_opt, gamma_opt).
    pub bracket: (f64, f64),
    /// Every level tried, in order, with its verdict (a level of the search that was not
    /// verified counts as feasible when it meets the Riccati conditions).
    pub history: Vec<(f64, bool)>,
    pub last_feasible: Option<LevelDiagnostics>,
    pub last_infeasible: Option<LevelDiagnostics>,
    /// The diagonal state scaling used (x = diag(s) x_balanced).
    pub state_scaling: Vec<f64>,
}

/// Result of [`hinfsyn`].
#[derive(Debug, Clone)]
pub struct HinfSolution {
    /// The level the controller was built for (chosen by the conditioning step, or
    /// `backoff * gamma_opt`, or the fixed gamma), at or above the level its closed loop
    /// certifies: `achieved.upper_bound <= gamma (1 + norm_slack)`.
    pub gamma: f64,
    /// The smallest certified level found: a controller whose closed loop's certified norm
    /// bound is at most `gamma_opt (1 + norm_slack)` exists (the fixed gamma when one was
    /// given).
    pub gamma_opt: f64,
    /// The controller, u = K y (positive feedback), in the plant's units.
    pub controller: StateSpace,
    /// Largest modulus of the controller's poles (rad/s; 0 for a static controller).
    pub fastest_pole: f64,
    /// The controller itself is stable (all poles in the open left half-plane).
    pub controller_stable: bool,
    /// What the conditioning step did (level raised, modes removed, why a criterion is not
    /// met).
    pub conditioning: ConditioningReport,
    /// The closed-loop H-infinity norm, computed independently of the Riccati conditions: the
    /// attained lower bound of its certified interval (`achieved.norm`).
    pub achieved_norm: f64,
    /// The closed-loop norm's interval (plumb-lti [`HinfNorm`]): `achieved.norm` attained at
    /// `achieved.peak_frequency`, `achieved.upper_bound` certified and at most
    /// `gamma (1 + norm_slack)` (where the interval's own upper end was above the level, the
    /// level itself, certified by a structure-preserving level test), their relative gap.
    pub achieved: HinfNorm,
    /// Frequency (rad/s) of the closed-loop peak.
    pub peak_frequency: f64,
    pub closed_loop_stable: bool,
    /// The closed loop w -> z.
    pub closed_loop: StateSpace,
    /// X and Y of the accepted level (original state coordinates, normalised signals).
    pub x: Mat<f64>,
    pub y: Mat<f64>,
    pub diagnostics: HinfDiagnostics,
}

/// The D11 bound `max(sigma_max[D1111 D1112], sigma_max[D1111' D1121'])` (ZDG Thm 17.1 (i)).
pub(crate) fn d11_bound(n: &Normalised) -> Result<f64, SynthesisError> {
    let par = n.par;
    let (nw, nu, nz, ny) = (n.nw(), n.nu(), n.nz(), n.ny());
    let top = rows(&n.d11, 0, nz - nu);
    let left = cols(&n.d11, 0, nw - ny);
    Ok(sigma_max(&top, par)?.max(sigma_max(&left, par)?))
}

/// A failure while forming a level's matrices, as a rejected level.
fn ctl(e: impl Into<SynthesisError>) -> LevelFailure {
    LevelFailure::Controller(e.into().to_string())
}

/// Riccati part of a level: X, Y, F, L and the conditions.
pub(crate) struct RiccatiLevel {
    x: Mat<f64>,
    y: Mat<f64>,
    f: Mat<f64>,
    l: Mat<f64>,
}

/// How far above the lower bound (relative) the iteration's first level is.
const START_ABOVE_BOUND: f64 = 1e-3;

/// The relative Riccati residual below which a level's X and Y are not refined.
const RICCATI_REFINE_TOL: f64 = 1e-12;

fn riccati_level(
    n: &Normalised,
    gamma: f64,
    bound: f64,
    psd_tol: f64,
    d: &mut LevelDiagnostics,
) -> Result<RiccatiLevel, LevelFailure> {
    let par = n.par;
    let (nw, nz) = (n.nw(), n.nz());
    if !(gamma > bound * (1.0 + 1e-12)) {
        return Err(LevelFailure::D11Bound { bound });
    }
    let g2 = gamma * gamma;
    let d12 = n.d12();
    let d21 = n.d21();
    let d1dot = hcat(&n.d11, &d12); // nz x (nw+nu)
    let ddot1 = vcat(&n.d11, &d21); // (nz+ny) x nw
    let b = hcat(&n.b1, &n.b2);
    let c = vcat(&n.c1, &n.c2);
    let mut r = mul(t(&d1dot), &d1dot, par);
    for i in 0..nw {
        r[(i, i)] -= g2;
    }
    let mut rt = mul(&ddot1, t(&ddot1), par);
    for i in 0..nz {
        rt[(i, i)] -= g2;
    }
    let r_inv = inv(&r, "R = D1.'D1. - diag(gamma^2 I, 0)", par).map_err(ctl)?;
    let rt_inv = inv(&rt, "R~ = D.1 D.1' - diag(gamma^2 I, 0)", par).map_err(ctl)?;
    // X equation
    let ax = &n.a - mul3(&b, &r_inv, mul(t(&d1dot), &n.c1, par), par);
    let gx = sym(mul3(&b, &r_inv, t(&b), par));
    let iz = eye(nz) - mul3(&d1dot, &r_inv, t(&d1dot), par);
    let qx = sym(mul3(t(&n.c1), &iz, &n.c1, par));
    // the level's closed loop is verified on its own, so the CAREs skip their eigenvalues;
    // the level's decision (psd, rho(XY) < gamma^2, at the search's 1e-4) needs X and Y far
    // less accurately than to rounding, so Newton refinement runs only where the direct
    // solve leaves a relative residual above RICCATI_REFINE_TOL
    let care_opts = CareOptions::default()
        .with_parallelism(par.into())
        .with_closed_loop_eigenvalues(false)
        .with_refine_tol(RICCATI_REFINE_TOL);
    let cx = care_with(ax.as_ref(), gx.as_ref(), qx.as_ref(), &care_opts)
        .map_err(LevelFailure::RiccatiX)?;
    d.x_residual = Some(cx.residual);
    let x = sym(&cx.x);
    // Y equation (dual)
    let ay = &n.a - mul3(&n.b1, t(&ddot1), mul(&rt_inv, &c, par), par);
    let gy = sym(mul3(t(&c), &rt_inv, &c, par));
    let iw = eye(nw) - mul3(t(&ddot1), &rt_inv, &ddot1, par);
    let qy = sym(mul3(&n.b1, &iw, t(&n.b1), par));
    let ayt = t(&ay);
    let cy = care_with(ayt.as_ref(), gy.as_ref(), qy.as_ref(), &care_opts)
        .map_err(LevelFailure::RiccatiY)?;
    d.y_residual = Some(cy.residual);
    let y = sym(&cy.x);
    // Positive semidefiniteness
    let (xmin, xmax) = sym_eig_range(&x, par).map_err(ctl)?;
    let (ymin, ymax) = sym_eig_range(&y, par).map_err(ctl)?;
    d.min_eig_x = Some(xmin);
    d.max_eig_x = Some(xmax);
    d.min_eig_y = Some(ymin);
    d.max_eig_y = Some(ymax);
    // A negative eigenvalue is negligible below psd_tol times the larger of the matrix's
    // own largest eigenvalue and the size gamma^2 / ||other|| (capped at 1, the unit of the
    // normalised signals) at which it could move rho(XY) / gamma^2: a solution that is zero
    // up to rounding (Y = 0 exactly when w enters y without dynamics, as in python-control's
    // mixsyn example) is positive semidefinite, not a failed level.
    let floor = |own: f64, other: f64| psd_tol * own.abs().max((g2 / other.abs().max(g2)).min(1.0));
    if xmin < -floor(xmax, ymax) {
        return Err(LevelFailure::XNotPsd {
            min_eig: xmin,
            max_eig: xmax,
        });
    }
    if ymin < -floor(ymax, xmax) {
        return Err(LevelFailure::YNotPsd {
            min_eig: ymin,
            max_eig: ymax,
        });
    }
    let rho = spectral_radius(&mul(&x, &y, par), par).map_err(ctl)? / g2;
    d.rho_xy_over_gamma2 = Some(rho);
    if !(rho < 1.0) {
        return Err(LevelFailure::SpectralRadius {
            rho_over_gamma2: rho,
        });
    }
    // F = -R^-1 (D1.'C1 + B'X), L = -(B1 D.1' + Y C') R~^-1
    let f = scale(
        -1.0,
        mul(
            &r_inv,
            &(mul(t(&d1dot), &n.c1, par) + mul(t(&b), &x, par)),
            par,
        ),
    );
    let l = scale(
        -1.0,
        mul(
            &(mul(&n.b1, t(&ddot1), par) + mul(&y, t(&c), par)),
            &rt_inv,
            par,
        ),
    );
    Ok(RiccatiLevel { x, y, f, l })
}

/// (Ak, Bk, Ck, Dk).
type Realisation = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// The central controller of the normalised, balanced plant (ZDG Thm 17.1, Q = 0).
fn central_controller(
    n: &Normalised,
    gamma: f64,
    rl: &RiccatiLevel,
) -> Result<Realisation, SynthesisError> {
    let par = n.par;
    let (nw, nu, nz, ny) = (n.nw(), n.nu(), n.nz(), n.ny());
    let nst = n.a.nrows();
    let g2 = gamma * gamma;
    let (p1a, m1a) = (nz - nu, nw - ny);
    let d1111 = block(&n.d11, 0, p1a, 0, m1a);
    let d1112 = block(&n.d11, 0, p1a, m1a, ny);
    let d1121 = block(&n.d11, p1a, nu, 0, m1a);
    let d1122 = block(&n.d11, p1a, nu, m1a, ny);
    let mut g = scale(-1.0, mul(&d1111, t(&d1111), par));
    for i in 0..p1a {
        g[(i, i)] += g2;
    }
    let g_inv = inv(&g, "gamma^2 I - D1111 D1111'", par)?;
    let dk = scale(
        -1.0,
        &(mul3(&d1121, t(&d1111), mul(&g_inv, &d1112, par), par) + &d1122),
    );
    let f12 = rows(&rl.f, m1a, ny);
    let f2 = rows(&rl.f, nw, nu);
    let l12 = cols(&rl.l, p1a, nu);
    let l2 = cols(&rl.l, nz, ny);
    let zi = eye(nst) - scale(1.0 / g2, mul(&rl.y, &rl.x, par));
    let z = inv(&zi, "I - gamma^-2 Y X", par)?;
    let c2f = &n.c2 + &f12;
    let bk = mul(&z, &(mul(&(&n.b2 + &l12), &dk, par) - &l2), par);
    let ck = &f2 - mul(&dk, &c2f, par);
    let b = hcat(&n.b1, &n.b2);
    let ak = &n.a + mul(&b, &rl.f, par) - mul(&bk, &c2f, par);
    Ok((ak, bk, ck, dk))
}

/// Maps a controller of the normalised, balanced plant back to the original plant and puts
/// D22 back: returns the controller u = K y of the original plant.
pub(crate) fn denormalise_controller(
    n: &Normalised,
    ak: Mat<f64>,
    bk: Mat<f64>,
    ck: Mat<f64>,
    dk: Mat<f64>,
) -> Result<StateSpace, SynthesisError> {
    let par = n.par;
    let s = &n.state_scale;
    let nk = ak.nrows();
    // controller states estimate balanced plant states; map them to the original coordinates
    // when the dimensions match (they do for the central controller).
    let (ak, bk, ck) = if nk == s.len() {
        let ak = Mat::from_fn(nk, nk, |i, j| ak[(i, j)] * s[i] / s[j]);
        let bk = Mat::from_fn(nk, bk.ncols(), |i, j| bk[(i, j)] * s[i]);
        let ck = Mat::from_fn(ck.nrows(), nk, |i, j| ck[(i, j)] / s[j]);
        (ak, bk, ck)
    } else {
        (ak, bk, ck)
    };
    let bk = mul(&bk, &n.r21_inv, par);
    let ck = mul(&n.r12_inv, &ck, par);
    let dk = mul3(&n.r12_inv, &dk, &n.r21_inv, par);
    // D22: u = K0 (y - D22 u)  =>  u = M Ck xk + M Dk y, M = (I + Dk D22)^-1
    let nu = n.nu();
    let (ak, bk, ck, dk) = if n.d22.norm_max() > 0.0 {
        // the loop u = K0 (y - D22 u) is I - (-D22) Dk in plumb-lti's well-posedness rule
        let ill_posed = SynthesisError::IllPosed { what: "I + Dk D22" };
        well_posed_loop((-&n.d22).as_ref(), dk.as_ref(), "I + D22 Dk")
            .map_err(|_| ill_posed.clone())?;
        let mi = eye(nu) + mul(&dk, &n.d22, par);
        let m = inv(&mi, "I + Dk D22", par).map_err(|_| ill_posed)?;
        let mck = mul(&m, &ck, par);
        let mdk = mul(&m, &dk, par);
        let ak = &ak - mul3(&bk, &n.d22, &mck, par);
        let bk = mul(&bk, &(eye(n.ny()) - mul(&n.d22, &mdk, par)), par);
        (ak, bk, mck, mdk)
    } else {
        (ak, bk, ck, dk)
    };
    Ok(StateSpace::new(ak, bk, ck, dk)?)
}

/// The target gap of the interval of a level the search verifies and its level test does not
/// certify: `1e-3 rel_tol` (the search needs the level a controller certifies to a small
/// fraction of its tolerance, not to 1e-10), between [`FULL_NORM_TOL`] and 1e-7 (a tenth of
/// rel_tol moved robust-hinf's gamma_opt by 1e-5, within rel_tol but a move). Such a
/// controller's closed loop is nearly all-pass at its level, its crossings often unresolved at
/// 1e-10, and each tenfold widening is an eigenvalue problem: sync20's default design spent
/// half its instructions there. The returned controller's interval is recomputed to
/// [`FULL_NORM_TOL`] ([`attach_interval`]).
fn search_gap(opts: &HinfOptions) -> f64 {
    (1e-3 * opts.rel_tol).clamp(FULL_NORM_TOL, 1e-7)
}

/// Tries one level on the normalised plant; on success also verifies on the original plant.
///
/// With `full`, the closed-loop norm's certified interval is computed (`hinf_norm`) and its
/// upper bound compared with `gamma (1 + norm_slack)` (see [`certify_at`]); without, only the
/// closed loop's stability is checked and the returned interval is NaN: the caller verifies
/// the norm of the controller it returns (the conditioning step examines levels it may never
/// return). A level that meets the Riccati conditions and gives a stable closed loop whose
/// certified bound exceeds `gamma (1 + norm_slack)` is rejected (its failure is set) but
/// still returns its controller with the interval, which certifies the level
/// `bound / (1 + norm_slack)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn try_level(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    n: &Normalised,
    gamma: f64,
    bound: f64,
    opts: &HinfOptions,
    full: bool,
) -> (LevelDiagnostics, Option<Accepted>) {
    match riccati_only(n, gamma, bound, opts) {
        (d, Some(rl)) => verify_level(p, nmeas, ncon, n, gamma, opts, full, &rl, d, f64::INFINITY),
        (d, None) => (d, None),
    }
}

/// The Riccati part of a level alone: its diagnostics and, when the level meets the Riccati
/// conditions, its Riccati solution.
pub(crate) fn riccati_only(
    n: &Normalised,
    gamma: f64,
    bound: f64,
    opts: &HinfOptions,
) -> (LevelDiagnostics, Option<RiccatiLevel>) {
    let mut d = LevelDiagnostics {
        gamma,
        ..Default::default()
    };
    match riccati_level(n, gamma, bound, opts.psd_tol, &mut d) {
        Ok(rl) => (d, Some(rl)),
        Err(f) => {
            d.failure = Some(f);
            (d, None)
        }
    }
}

/// The verification of a level that met the Riccati conditions: the central controller, the
/// closed loop of the original plant, its stability and norm (see [`try_level`]).
#[allow(clippy::too_many_arguments)]
fn verify_level(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    n: &Normalised,
    gamma: f64,
    opts: &HinfOptions,
    full: bool,
    rl: &RiccatiLevel,
    mut d: LevelDiagnostics,
    cap: f64,
) -> (LevelDiagnostics, Option<Accepted>) {
    let k = match central_controller(n, gamma, rl)
        .and_then(|(ak, bk, ck, dk)| denormalise_controller(n, ak, bk, ck, dk))
    {
        Ok(k) => k,
        Err(e) => {
            d.failure = Some(LevelFailure::Controller(e.to_string()));
            return (d, None);
        }
    };
    let stability = p
        .lft_lower(&k, nmeas, ncon)
        .map_err(|e| e.to_string())
        .and_then(|cl| {
            let poles = cl.poles().map_err(|e| e.to_string())?;
            let max_re = poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
            Ok((cl, poles, max_re))
        });
    let (cl, poles, max_re) = match stability {
        Ok(v) => v,
        Err(e) => {
            d.failure = Some(LevelFailure::Verification(e));
            return (d, None);
        }
    };
    d.closed_loop_max_real_pole = Some(max_re);
    if !stable_abscissa(max_re, cl.a.as_ref()) {
        d.failure = Some(LevelFailure::ClosedLoopUnstable {
            max_real_pole: max_re,
        });
        return (d, None);
    }
    let level = gamma * (1.0 + opts.norm_slack);
    // a level is accepted on the structured level test at the level itself (certified
    // `||T|| < level`); the norm's interval, which the returned controller reports, is computed
    // for that controller alone. A closed loop the test does not certify gets its interval at
    // once: the controller certifies its own certified bound even when that exceeds the level
    let test = if full {
        cl.hinf_level_test_with_poles(level, &poles).ok()
    } else {
        None
    };
    let certified_below = match test {
        Some(LevelTest::Below { basis }) => Some((level, basis)),
        _ => None,
    };
    // a controller whose closed loop attains `cap` (the search's best certified level) cannot
    // certify a lower level: rejected on the witness, without an interval
    if let Some(LevelTest::Above { sigma, frequency }) = test {
        if sigma >= cap {
            d.failure = Some(LevelFailure::Verification(format!(
                "closed-loop sigma_max {sigma:.12e} at {frequency:.6e} rad/s reaches the best certified level {cap:.12e}"
            )));
            return (d, None);
        }
    }
    // unresolved at the level itself (a closed loop nearly all-pass at it): the lowest of a few
    // levels just above that the test certifies is what this controller certifies, without
    // its full interval (the search needs no more; the returned controller gets its interval)
    if matches!(test, Some(LevelTest::Unresolved { .. })) {
        for rel in UNRESOLVED_STEPS {
            let c = level * (1.0 + rel);
            // (a level at or above the best certified one certifies nothing new)
            if c >= cap {
                break;
            }
            if let Ok(LevelTest::Below { basis }) = cl.hinf_level_test_with_poles(c, &poles) {
                d.achieved_upper_bound = Some(c);
                d.failure = Some(LevelFailure::NormAboveGamma { achieved: c });
                let mut achieved = no_norm();
                achieved.upper_bound = c;
                achieved.upper_bound_basis = basis;
                let acc = accepted(n, rl, k, cl, poles, achieved, Some((c, basis)));
                return (d, Some(acc));
            }
        }
    }
    let achieved = if full && certified_below.is_none() {
        match full_norm_with_poles(&cl, &poles, search_gap(opts), cap) {
            Ok(v) if v.upper_bound.is_infinite() && cap.is_finite() => {
                // the interval reached the best certified level before certifying one below
                d.achieved_norm = Some(v.norm);
                d.failure = Some(LevelFailure::Verification(format!(
                    "closed-loop norm not certified below the best certified level {cap:.12e} (attained {:.12e})",
                    v.norm
                )));
                return (d, None);
            }
            Ok(v) => certify_at(&cl, &poles, v, level),
            Err(e) => {
                d.failure = Some(LevelFailure::Verification(e));
                return (d, None);
            }
        }
    } else {
        no_norm()
    };
    if certified_below.is_some() {
        d.achieved_upper_bound = Some(level);
    }
    if achieved.norm.is_finite() {
        d.achieved_norm = Some(achieved.norm);
        d.achieved_upper_bound = Some(achieved.upper_bound);
        if !(achieved.upper_bound <= level) {
            d.failure = Some(LevelFailure::NormAboveGamma {
                achieved: achieved.upper_bound,
            });
        }
    }
    let acc = accepted(n, rl, k, cl, poles, achieved, certified_below);
    (d, Some(acc))
}

/// The relative steps above a level at which [`verify_level`] tries to certify a controller
/// whose level test at the level itself is unresolved.
const UNRESOLVED_STEPS: [f64; 3] = [1e-8, 1e-6, 1e-4];

/// An accepted (or certifying) level's controller with its closed loop, X and Y back in the
/// plant's state coordinates.
fn accepted(
    n: &Normalised,
    rl: &RiccatiLevel,
    k: StateSpace,
    cl: StateSpace,
    poles: Vec<c64>,
    achieved: HinfNorm,
    certified_below: Option<(f64, UpperBoundBasis)>,
) -> Accepted {
    let s = &n.state_scale;
    let unscale =
        |m: &Mat<f64>| Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] / (s[i] * s[j]));
    let y_orig = Mat::from_fn(rl.y.nrows(), rl.y.ncols(), |i, j| {
        rl.y[(i, j)] * s[i] * s[j]
    });
    Accepted {
        controller: k,
        closed_loop: cl,
        achieved,
        certified_below,
        poles,
        x: unscale(&rl.x),
        y: y_orig,
    }
}

/// The level a verified closed-loop norm certifies: the smallest `c` with
/// `norm <= c (1 + norm_slack)`.
fn certified_level(norm: f64, norm_slack: f64) -> f64 {
    let c = norm / (1.0 + norm_slack);
    if c * (1.0 + norm_slack) < norm {
        c * (1.0 + 2.0 * f64::EPSILON)
    } else {
        c
    }
}

/// The full verification of the iteration's controller: computes its closed-loop norm's
/// interval where the search left it out and returns the level the controller certifies,
/// `max(gamma, certified_level(upper bound))`.
///
/// A controller whose level test already certified it at the level needs no interval to
/// certify gamma: its interval is left to be computed only if it is the one returned
/// ([`attach_interval`] in `hinfsyn`, or the conditioning step's `finish`). With the
/// conditioning step on, the returned controller is usually another level's, and the interval
/// of the gamma_opt controller was 15 % of a seed design's instructions (callgrind, design
/// hinf: 9.96 M of 66.3 M).
fn finish_level(acc: &mut Accepted, gamma: f64, opts: &HinfOptions) -> Result<f64, LevelFailure> {
    if acc.achieved.norm.is_nan() {
        if let Some((c, _)) = acc.certified_below {
            return Ok(gamma.max(certified_level(c, opts.norm_slack)));
        }
        attach_interval(acc, gamma * (1.0 + opts.norm_slack))
            .map_err(LevelFailure::Verification)?;
    }
    Ok(gamma.max(certified_level(acc.achieved.upper_bound, opts.norm_slack)))
}

/// Computes the closed-loop norm's interval of an accepted controller to [`FULL_NORM_TOL`]
/// where it is missing or coarser (the search's [`search_gap`]), its upper bound lowered to
/// `level` where a level test already certified the norm below it (or, failing that, where one
/// at `level` now does: [`certify_at`]); a coarser interval computed before keeps what it
/// certified (the tighter of the two ends on each side: both are certified).
pub(crate) fn attach_interval(acc: &mut Accepted, level: f64) -> Result<(), String> {
    let earlier = acc.achieved;
    if earlier.norm.is_finite() && !(earlier.target_gap > FULL_NORM_TOL) {
        return Ok(());
    }
    // warm-started from the coarser interval: its peak seeds the lower bound and its certified
    // upper end is not tested again (design hinf's returned interval: see benches/results)
    let mut hn = if earlier.norm.is_finite() {
        full_norm_warm(&acc.closed_loop, &acc.poles, &earlier)?
    } else {
        full_norm(&acc.closed_loop, &acc.poles)?
    };
    if earlier.norm.is_finite() {
        if earlier.upper_bound < hn.upper_bound {
            hn.upper_bound = earlier.upper_bound;
            hn.upper_bound_basis = earlier.upper_bound_basis;
        }
        if earlier.norm > hn.norm {
            hn.norm = earlier.norm;
            hn.lower_bound = earlier.norm;
            hn.peak_frequency = earlier.peak_frequency;
        }
        hn.rel_gap = hn.upper_bound / hn.norm - 1.0;
    }
    match acc.certified_below {
        Some((c, basis)) if c <= level && hn.upper_bound > c && hn.norm <= c => {
            hn.upper_bound = c;
            hn.upper_bound_basis = basis;
            hn.rel_gap = c / hn.norm - 1.0;
        }
        _ => hn = certify_at(&acc.closed_loop, &acc.poles, hn, level),
    }
    acc.achieved = hn;
    Ok(())
}

/// Gamma iteration with the single-level test, then the full norm of the final controller
/// only. gamma_opt becomes the level that norm certifies; should that leave the bracket
/// (the full norm disagrees with the single-level test by more than `rel_tol`), the level
/// is recorded as infeasible and the search continues upward from it with fully verified
/// levels (search by growing factors, then log bisection to `rel_tol`), so no controller
/// whose verified norm exceeds `gamma_opt (1 + norm_slack)` is returned.
fn iterate_verified(
    bound: f64,
    opts: &HinfOptions,
    gamma_max_opt: Option<f64>,
    levels: &Levels,
) -> Result<Iteration<Accepted>, SynthesisError> {
    let mut it = iterate(bound, opts, levels.search())?;
    let gamma_max = gamma_max_opt.unwrap_or(f64::INFINITY);
    let fail_at = |it: &mut Iteration<Accepted>, g: f64, f: LevelFailure| {
        let mut d = it
            .diagnostics
            .last_feasible
            .take()
            .filter(|d| d.gamma == g)
            .unwrap_or(LevelDiagnostics {
                gamma: g,
                ..Default::default()
            });
        if let LevelFailure::NormAboveGamma { achieved } = f {
            d.achieved_upper_bound = Some(achieved);
        }
        d.failure = Some(f);
        it.diagnostics.iterations += 1;
        it.diagnostics.history.push((g, false));
        it.diagnostics.last_infeasible = Some(d);
    };
    let lo = it.diagnostics.bracket.0;
    // the level to restart from: the certified one, or a step above a failed verification
    let restart = match finish_level(&mut it.best, it.gamma_opt, opts) {
        Ok(c) if c == it.gamma_opt || c <= lo * (1.0 + opts.rel_tol) => {
            if let Some(d) = it.diagnostics.last_feasible.as_mut() {
                // (the interval where it was computed; the certified level otherwise)
                if d.gamma == it.gamma_opt && it.best.achieved.norm.is_finite() {
                    d.achieved_norm = Some(it.best.achieved.norm);
                    d.achieved_upper_bound = Some(it.best.achieved.upper_bound);
                } else if d.gamma == it.gamma_opt {
                    d.achieved_upper_bound = it.best.certified_below.map(|(c, _)| c);
                }
            }
            it.gamma_opt = c;
            it.diagnostics.bracket.1 = c;
            return Ok(it);
        }
        Ok(c) => {
            let (g, achieved) = (it.gamma_opt, it.best.achieved.upper_bound);
            fail_at(&mut it, g, LevelFailure::NormAboveGamma { achieved });
            c
        }
        Err(f) => {
            let g = it.gamma_opt;
            fail_at(&mut it, g, f);
            g * (1.0 + 2.0 * opts.rel_tol)
        }
    };
    // the same search from the bracket (lo, restart) with fully verified levels
    let full = HinfOptions {
        bracket_hint: Some((lo, restart.min(gamma_max).max(lo * (1.0 + opts.rel_tol)))),
        max_iter: opts
            .max_iter
            .saturating_sub(it.diagnostics.iterations)
            .max(1),
        ..opts.clone()
    };
    let mut again = iterate(bound, &full, levels.search())?;
    let first = it.diagnostics;
    let d = &mut again.diagnostics;
    d.iterations += first.iterations;
    d.history.splice(0..0, first.history);
    d.last_feasible = d.last_feasible.take().or(first.last_feasible);
    d.last_infeasible = d.last_infeasible.take().or(first.last_infeasible);
    Ok(again)
}

/// The levels of one plant for the gamma iteration.
struct Levels<'a> {
    p: &'a StateSpace,
    nmeas: usize,
    ncon: usize,
    n: &'a Normalised,
    bound: f64,
    opts: &'a HinfOptions,
}

impl Levels<'_> {
    /// The level test of [`iterate`]: the Riccati part alone, or verified, reusing the
    /// Riccati solution of the last level that met the conditions (the upper end of the
    /// bracket, which is the level verified next). A verified level gets the full closed-loop
    /// norm, not the single-level test: it is a level the search may end on, whose full norm
    /// is then needed anyway.
    fn search(&self) -> impl FnMut(f64, bool, f64) -> (LevelDiagnostics, Option<Accepted>) + '_ {
        let mut last: Option<(f64, RiccatiLevel, LevelDiagnostics)> = None;
        let (p, n, opts) = (self.p, self.n, self.opts);
        let full = true;
        move |g, verify, cap| {
            if verify {
                if let Some((_, rl, d)) = last.as_ref().filter(|l| l.0 == g) {
                    return verify_level(
                        p,
                        self.nmeas,
                        self.ncon,
                        n,
                        g,
                        opts,
                        full,
                        rl,
                        d.clone(),
                        cap,
                    );
                }
                return match riccati_only(n, g, self.bound, opts) {
                    (d, Some(rl)) => {
                        verify_level(p, self.nmeas, self.ncon, n, g, opts, full, &rl, d, cap)
                    }
                    (d, None) => (d, None),
                };
            }
            let (d, rl) = riccati_only(n, g, self.bound, opts);
            if let Some(rl) = rl {
                last = Some((g, rl, d.clone()));
            }
            (d, None)
        }
    }
}

/// The outcome of a gamma iteration over any level test.
pub(crate) struct Iteration<T> {
    pub gamma_opt: f64,
    pub best: T,
    pub diagnostics: HinfDiagnostics,
}

/// The level margin `gamma^2 / rho(XY) - 1` of a level whose X and Y were found positive
/// semidefinite: positive when the spectral-radius condition holds (whatever the closed-loop
/// verification then says), negative when it fails. Near an optimum where X or Y grows
/// without bound at a level just below it (rho(XY) ~ c / (gamma - gamma_x)), the margin is
/// nearly linear in gamma; for large gamma it grows like gamma^2, a convex shape on which
/// secant steps from above stay above the root. NaN for a level that failed before rho(XY)
/// was computed.
fn level_margin(d: &LevelDiagnostics) -> f64 {
    match d.rho_xy_over_gamma2 {
        Some(r) if r > 0.0 => {
            let m = 1.0 / r - 1.0;
            if m.is_finite() {
                m
            } else {
                f64::NAN
            }
        }
        _ => f64::NAN,
    }
}

/// The level meets the conditions of ZDG Thm 17.1 (accepted, or X and Y stabilising and
/// positive semidefinite with `rho(XY) < gamma^2`): by the theorem it is above gamma_opt,
/// whatever the closed-loop verification of its computed controller says.
fn meets_conditions(d: &LevelDiagnostics) -> bool {
    d.feasible() || matches!(d.rho_xy_over_gamma2, Some(r) if r < 1.0)
}

/// A tested level in log scale: `t = ln gamma`, its margin (NaN when none) and whether it
/// meets the conditions of the theorem.
#[derive(Clone, Copy)]
struct Point {
    t: f64,
    margin: f64,
    meets: bool,
}

/// The variables `(x, y)` in which the level margin `m` of [`level_margin`] is nearly linear,
/// `y` increasing with `x` and zero at the margin's root.
#[derive(Clone, Copy)]
enum Model {
    /// `x = -gamma^-2`, `y = m gamma^-2 = 1 / rho(XY) - gamma^-2`: linear where rho(XY) is
    /// nearly constant (gamma far above the optimum) and near a simple root.
    Far,
    /// `x = gamma`, `y = (m + 1)^2 - 1 = (gamma^2 / rho(XY))^2 - 1`: linear where rho(XY) grows
    /// like `(gamma - gamma_x)^(-1/2)` towards a level `gamma_x` just below the optimum at
    /// which X or Y blows up (a pair of Hamiltonian eigenvalues meeting on the imaginary axis;
    /// measured on the seed designs).
    Near,
}

impl Model {
    fn coords(self, p: &Point) -> (f64, f64) {
        match self {
            Self::Far => {
                let u = (-2.0 * p.t).exp();
                (-u, p.margin * u)
            }
            Self::Near => (p.t.exp(), (p.margin + 1.0).powi(2) - 1.0),
        }
    }

    /// The margin of a point `(x, y)` (-1 where the model's `y` is below its range).
    fn margin(self, x: f64, y: f64) -> f64 {
        match self {
            Self::Far => y / -x,
            Self::Near => (y + 1.0).max(0.0).sqrt() - 1.0,
        }
    }

    /// `t = ln gamma` of an `x` (NaN outside the domain).
    fn to_t(self, x: f64) -> f64 {
        let g = match self {
            Self::Far if x < 0.0 => (-x).sqrt().recip(),
            Self::Near => x,
            Self::Far => f64::NAN,
        };
        if g > 0.0 && g.is_finite() {
            g.ln()
        } else {
            f64::NAN
        }
    }
}

/// Certification steps of [`Search::certify`] before the search stops with the best
/// certified level.
const MAX_CERTIFY_STEPS: usize = 8;

/// The bracketing root search of the gamma iteration on `t = ln gamma` (see the module docs):
/// the bracket `(lo, hi)` always has a tested lower end that fails the conditions of the
/// theorem (or the D11 bound) and a tested upper end that meets them, so gamma_opt lies in
/// it whatever the closed-loop verification of individual levels says; the certified level
/// (a verified controller) is kept by [`iterate`].
struct Search {
    /// Half the log width the last two levels are placed apart around an estimated root:
    /// `ln(1 + rel_tol) / 2.2`, so that the two close the bracket to `1 + rel_tol`.
    straddle: f64,
    lo: Point,
    hi: Point,
    /// Every level tested, in order.
    points: Vec<Point>,
    /// Bracket widths before the last steps (safeguard: a step that does not halve the
    /// bracket over two steps is followed by a bisection).
    widths: Vec<f64>,
    /// The root estimate of the previous step (NaN before the first).
    last_estimate: f64,
    /// The next certification step tests the level window above hi (else it bisects).
    window_next: bool,
    /// Certification steps taken.
    certify_steps: usize,
}

impl Search {
    fn new(rel_tol: f64, lo: Point, hi: Point, points: Vec<Point>) -> Self {
        Self {
            straddle: (1.0 + rel_tol).ln() / 2.2,
            lo,
            hi,
            points,
            widths: Vec::new(),
            last_estimate: f64::NAN,
            window_next: true,
            certify_steps: 0,
        }
    }

    /// The root of the margin estimated from the levels that have one, returned in `t`.
    /// Interpolation across the bracket when both ends have margins ([`Model::Far`], which
    /// is also the right shape there, the interval being short). From above only (a lower
    /// end without X or Y says nothing of the margin): the far model undershoots where the
    /// margin bends down towards a blow-up of X or Y and the near model overshoots where it
    /// grows like gamma^2, so the estimate of the model that predicted the last level better
    /// ([`Search::better_model`]) is used, or the level between the two estimates. NaN when
    /// there is no estimate.
    fn estimate(&self) -> f64 {
        let (a, b) = (self.lo.t, self.hi.t);
        let far = self.root(Model::Far);
        if self.lo.margin.is_finite() {
            return far;
        }
        let near = self.root(Model::Near);
        if !(near > a && near < b) {
            return far;
        }
        let far = if far > a && far < near { far } else { a };
        match self.better_model() {
            Some(Model::Far) if far > a => far,
            Some(Model::Near) => near,
            _ => 0.5 * (far + near),
        }
    }

    /// The tested levels that have margins, nearest the bracket (distance in t) first, one
    /// per level.
    fn nearest_with_margins(&self) -> Vec<Point> {
        let mut pts: Vec<Point> = self
            .points
            .iter()
            .copied()
            .filter(|p| p.margin.is_finite())
            .collect();
        let dist = |p: &Point| (self.lo.t - p.t).max(p.t - self.hi.t).max(0.0);
        pts.sort_by(|p, q| dist(p).total_cmp(&dist(q)));
        pts.dedup_by(|p, q| p.t == q.t);
        pts
    }

    /// Of the two models, the one whose secant through the second and third levels nearest
    /// the bracket predicted the margin of the nearest better (None with fewer than three
    /// levels with margins).
    fn better_model(&self) -> Option<Model> {
        let pts = self.nearest_with_margins();
        if pts.len() < 3 {
            return None;
        }
        let error = |m: Model| {
            let (p0, p1, p2) = (m.coords(&pts[0]), m.coords(&pts[1]), m.coords(&pts[2]));
            let y = p1.1 + (p2.1 - p1.1) * (p0.0 - p1.0) / (p2.0 - p1.0);
            (m.margin(p0.0, y) - pts[0].margin).abs()
        };
        let (ef, en) = (error(Model::Far), error(Model::Near));
        if ef.is_finite() && !(en < ef) {
            Some(Model::Far)
        } else if en.is_finite() {
            Some(Model::Near)
        } else {
            None
        }
    }

    /// The root of the margin in one [`Model`]: inverse quadratic interpolation through the
    /// three levels nearest the bracket (Brent 1973, ch. 4) where the margin increases with
    /// gamma through them and the root falls inside the bracket, else the secant through the
    /// two nearest (an interpolation between the bracket ends when both have margins, an
    /// extrapolation from one side otherwise). NaN when fewer than two levels have margins.
    fn root(&self, model: Model) -> f64 {
        let (a, b) = (self.lo.t, self.hi.t);
        let xy: Vec<(f64, f64)> = self
            .nearest_with_margins()
            .iter()
            .map(|p| model.coords(p))
            .collect();
        let increasing = |x: (f64, f64), y: (f64, f64)| (y.1 - x.1) * (y.0 - x.0) > 0.0;
        if xy.len() >= 3 {
            let (p, q, r) = (xy[0], xy[1], xy[2]);
            if increasing(p, q) && increasing(q, r) && increasing(p, r) {
                let l = |x: (f64, f64), y: (f64, f64), z: (f64, f64)| {
                    x.0 * y.1 * z.1 / ((x.1 - y.1) * (x.1 - z.1))
                };
                let t = model.to_t(l(p, q, r) + l(q, p, r) + l(r, p, q));
                if t > a && t < b {
                    return t;
                }
            }
        }
        if xy.len() >= 2 && increasing(xy[0], xy[1]) {
            let (p, q) = (xy[0], xy[1]);
            return model.to_t(p.0 - p.1 * (q.0 - p.0) / (q.1 - p.1));
        }
        f64::NAN
    }

    /// The next level to test, in `t`. An estimated root r inside the bracket is tested
    /// directly while the estimates still move; once two successive estimates agree to
    /// within ten straddles, the levels `r + straddle` and `r - straddle` are tested instead
    /// (the side not yet closed, else that of the longer part of the bracket, first), which
    /// close the bracket in two steps when the estimate is good. Bisection when there is no
    /// estimate inside the bracket, when the estimate sits at an end that has no margin, or
    /// when the bracket did not halve over the last two steps and the estimate moved.
    fn next(&mut self) -> f64 {
        let (a, b) = (self.lo.t, self.hi.t);
        let w = b - a;
        let stalled = self.widths.len() >= 2 && w > 0.5 * self.widths[self.widths.len() - 2];
        self.widths.push(w);
        let r = self.estimate();
        let previous = std::mem::replace(&mut self.last_estimate, r);
        let h = self.straddle;
        // an estimate at an end without a margin repeats a level that said nothing new
        let uninformed = (r - h <= a && !self.lo.margin.is_finite())
            || (r + h >= b && !self.hi.margin.is_finite());
        // a settled estimate is straddled even when the bracket stalled: it stalls when the
        // levels close in from one side, which the straddle ends
        let settled = (r - previous).abs() <= 10.0 * self.straddle;
        if (stalled && !settled) || uninformed || !(r > a && r < b) {
            self.widths.clear();
            return 0.5 * (a + b);
        }
        let t = if (r - previous).abs() > 10.0 * h {
            r
        } else if r - h <= a || (r + h < b && b - r > r - a) {
            r + h
        } else {
            r - h
        };
        // keep the level strictly inside the bracket
        let margin = 0.25 * h.min(0.25 * w);
        t.clamp(a + margin, b - margin)
    }

    /// The next level once the bracket is within `tol` but the certified level `cert` is not
    /// (the upper end meets the conditions, its controller failed the verification): in
    /// turn, the level halfway between hi and `lo + tol` (the lowest half of the window that
    /// closes the search, where a controller is better conditioned than at hi) and a
    /// bisection of the bracket (which, raising lo or lowering hi, opens a new window). A
    /// bracket wider than `tol / 2` is bisected first. The search gives up after
    /// [`MAX_CERTIFY_STEPS`] (a `rel_tol` below the accuracy of the verification near the
    /// optimum), returning the best certified level with its wider bracket.
    fn certify(&mut self, cert: f64, tol: f64) -> f64 {
        self.certify_steps += 1;
        let (a, b) = (self.lo.t, self.hi.t);
        let window = self.window_next && b - a <= 0.5 * tol;
        self.window_next = !window;
        if window {
            (0.5 * (b + a + tol)).min(0.5 * (b + cert))
        } else {
            0.5 * (a + b)
        }
    }

    /// Records a tested level and moves the bracket end it replaces (a level outside the
    /// bracket moves neither).
    fn record(&mut self, p: Point) {
        self.points.push(p);
        if p.t <= self.lo.t || p.t >= self.hi.t {
            return;
        }
        if p.meets {
            self.hi = p;
        } else {
            self.lo = p;
        }
    }
}

/// The largest relative distance above the bracket's upper end at which [`iterate`] tries a
/// level when the certification steps gave up (beyond it, the levels tried on the way up).
const MAX_WALK: f64 = 1e-2;

/// Generic gamma iteration (see the module docs); `level(gamma, verify, cap)` returns the
/// diagnostics and, with `verify`, the accepted result, when feasible or when rejected only
/// for a verified norm above the level (`LevelFailure::NormAboveGamma`, the full norm): that
/// result certifies the level `achieved / (1 + norm_slack)`. Without `verify` a level may
/// stop at the Riccati conditions (no result): the search needs no more, and only the levels
/// that could end it (the upper end of a closed bracket, the certification steps, and the
/// levels above when none certified) are verified. `bound` is a lower bound on the optimum
/// (0 when none is known), the lower end until a level has been tested. `cap` is the best
/// certified level so far in norm units (`gamma (1 + norm_slack)`; infinite before one): a
/// verified level whose controller cannot certify below it may be rejected without its
/// norm's interval (it would not be kept).
pub(crate) fn iterate<T>(
    bound: f64,
    opts: &HinfOptions,
    mut level: impl FnMut(f64, bool, f64) -> (LevelDiagnostics, Option<T>),
) -> Result<Iteration<T>, SynthesisError> {
    let mut diag = HinfDiagnostics {
        d11_bound: bound,
        ..Default::default()
    };
    let mut points = Vec::new();
    // tests one level and records it in the diagnostics; the certified level and the result
    // when there is one
    let mut test =
        |g: f64, verify: bool, cert: f64, diag: &mut HinfDiagnostics, points: &mut Vec<Point>| {
            let (d, acc) = level(g, verify, cert * (1.0 + opts.norm_slack));
            // an unverified level counts as feasible when it meets the Riccati conditions
            let feasible = d.feasible() && (acc.is_some() || !verify);
            let certified = match &d.failure {
                None => Some(g),
                Some(LevelFailure::NormAboveGamma { achieved }) => {
                    Some(certified_level(*achieved, opts.norm_slack))
                }
                Some(_) => None,
            };
            let p = Point {
                t: g.ln(),
                margin: level_margin(&d),
                meets: meets_conditions(&d),
            };
            points.push(p);
            // the verification of a level already tried (its Riccati part reused) is not a new
            // level: its verdict replaces the earlier one
            match diag.history.iter_mut().rev().find(|h| h.0 == g) {
                Some(h) if verify => h.1 = feasible,
                _ => {
                    diag.iterations += 1;
                    diag.history.push((g, feasible));
                }
            }
            if feasible {
                diag.last_feasible = Some(d);
            } else {
                diag.last_infeasible = Some(d);
            }
            (p, certified.zip(acc))
        };
    let floor = bound * (1.0 + 1e-9);
    // a hint reaching below the lower bound knows less than the bound: start from the bound
    // (a hint from the bound itself, as the verified restart's, is kept)
    let hint = opts.bracket_hint.filter(|&(l, h)| h > floor && l >= bound);
    // a hint is near the optimum: widen from it by factors of 2, not 10; from a lower bound,
    // start just above it (below the optimum where the bound is tight: a lower end with a
    // margin for the secant; above it: a bracket of START_ABOVE_BOUND) and widen by growing
    // factors 1.5, 1.5^2, 1.5^4, then 10 (a loose bound costs a few levels, not dozens)
    let (start, mut factor, growing) = match (hint, opts.gamma_start) {
        (Some((_, h)), _) => (h, 2.0, false),
        (None, Some(g)) => (g.max(bound * 1.01), 10.0, false),
        (None, None) if bound > 0.0 => (bound * (1.0 + START_ABOVE_BOUND), 1.5, true),
        (None, None) => (1.0, 10.0, false),
    };
    let gamma_max = opts.gamma_max.unwrap_or(1e12 * start.max(1.0));
    // the lower bound is infeasible (the D11 bound by Thm 17.1 (i), the frequency bound by
    // Parrott's theorem): the lower end until a level is tested
    let mut lo = Point {
        t: if bound > 0.0 {
            bound.ln()
        } else {
            f64::NEG_INFINITY
        },
        margin: f64::NAN,
        meets: false,
    };
    let mut lo_tested = false;
    // upward search for a level meeting the conditions (hi)
    let mut g = start.min(gamma_max);
    let mut hi = loop {
        let (p, _) = test(g, false, f64::INFINITY, &mut diag, &mut points);
        if p.meets {
            break p;
        }
        lo = p;
        lo_tested = true;
        if g >= gamma_max || diag.iterations >= opts.max_iter {
            let last = diag.last_infeasible.clone().unwrap_or_default();
            return Err(SynthesisError::NoFeasibleLevel {
                gamma_max,
                diagnostics: Box::new(last),
            });
        }
        g = (g * factor).min(gamma_max);
        if growing {
            // never more than the factor of 10 of a start without a bound: a level far
            // above the optimum can fail numerically (R nearly singular at gamma^2 >> |D|^2)
            factor = (factor * factor).min(10.0);
        }
    };
    // downward search for a level failing the conditions when none has yet: the hint's
    // lower end first, then by factors; without a lower bound it ends 1e-12 below
    if !lo_tested {
        let stop = (hi.t.exp() * 1e-12).max(floor);
        let mut g = match hint {
            Some((l, _)) => l.min(hi.t.exp() * (1.0 - 4.0 * f64::EPSILON)),
            None => hi.t.exp() / factor,
        };
        while g.ln() > lo.t && diag.iterations < opts.max_iter {
            if g < stop {
                if !lo.t.is_finite() {
                    lo.t = g.ln();
                }
                break;
            }
            let (p, _) = test(g, false, f64::INFINITY, &mut diag, &mut points);
            if !p.meets {
                lo = p;
                break;
            }
            hi = p;
            g /= factor;
        }
        if !lo.t.is_finite() {
            lo.t = g.ln();
        }
    }
    // root search on the margin, bisection as the safeguard, until a certified level is
    // within the tolerance of lo
    let tol = (1.0 + opts.rel_tol).ln();
    let mut search = Search::new(opts.rel_tol, lo, hi, points);
    let (mut cert, mut best) = (f64::INFINITY, None);
    // the upper ends verified so far (in t)
    let mut verified: Vec<f64> = Vec::new();
    let keep = |c: f64, acc: T, cert: &mut f64, best: &mut Option<T>| {
        if c < *cert {
            *cert = c;
            *best = Some(acc);
        }
    };
    while cert.ln() - search.lo.t > tol && diag.iterations < opts.max_iter {
        let (t, verify) = if search.hi.t - search.lo.t > tol {
            (search.next(), false)
        } else if !verified.contains(&search.hi.t) {
            (search.hi.t, true)
        } else if search.certify_steps < MAX_CERTIFY_STEPS {
            (search.certify(cert.ln(), tol), true)
        } else {
            break;
        };
        let fresh = t > search.lo.t && t < cert.ln() && (verify || t != search.hi.t);
        if !fresh {
            break;
        }
        if verify {
            verified.push(t);
        }
        let (p, acc) = test(t.exp(), verify, cert, &mut diag, &mut Vec::new());
        search.record(p);
        if let Some((c, acc)) = acc {
            keep(c, acc, &mut cert, &mut best);
        }
    }
    // the levels tried above the bracket that met the conditions and were not verified,
    // lowest first
    let mut above: Vec<f64> = search
        .points
        .iter()
        .filter(|p| p.meets && p.t >= search.hi.t && !verified.contains(&p.t))
        .map(|p| p.t.exp())
        .collect();
    above.sort_by(f64::total_cmp);
    above.dedup();
    // the certification steps gave up with a certified level outside the tolerance: a
    // rel_tol below the verification's accuracy, where the controllers of the levels closest
    // to the optimum are too ill-conditioned to reach their own level (their attained norm is
    // above it: on hinf-sync at rel_tol 1e-8, 2.4e-6 above a level 4e-9 above the optimum) and
    // their crossings too flat to resolve the interval below 1e-2. Levels further up, whose
    // controllers are better conditioned, are tried at growing distances from the bracket's
    // upper end (tol, 4 tol, 16 tol, ...) until one certifies itself or the next would not
    // be below the best certified level (or, with none certified, up to MAX_WALK): gamma_opt
    // is then the lowest level certified on that grid, within a factor 4 of the distance at
    // which certification becomes possible
    if cert.ln() - search.lo.t > tol {
        let mut step = tol;
        while step <= MAX_WALK && diag.iterations < opts.max_iter.saturating_add(MAX_CERTIFY_STEPS)
        {
            let t = search.hi.t + step;
            if t >= cert.ln() {
                break;
            }
            let g = t.exp();
            let (_, acc) = test(g, true, cert, &mut diag, &mut Vec::new());
            if let Some((c, acc)) = acc {
                keep(c, acc, &mut cert, &mut best);
                if c <= g {
                    break;
                }
            }
            step *= 4.0;
        }
    }
    // no verified controller yet (the budget ran out, or every verified level failed): those
    // levels, then by growing factors above the highest
    let mut g = above.last().copied().unwrap_or(search.hi.t.exp());
    let mut factor = 1.0 + opts.rel_tol;
    let mut above = above.into_iter();
    while best.is_none() {
        let level = match above.next() {
            Some(l) => l,
            None => {
                g *= factor;
                factor *= 2.0;
                g
            }
        };
        if level > gamma_max || diag.iterations >= opts.max_iter.saturating_add(MAX_CERTIFY_STEPS) {
            let last = diag.last_infeasible.clone().unwrap_or_default();
            return Err(SynthesisError::NoFeasibleLevel {
                gamma_max,
                diagnostics: Box::new(last),
            });
        }
        let (_, acc) = test(level, true, cert, &mut diag, &mut Vec::new());
        if let Some((c, acc)) = acc {
            keep(c, acc, &mut cert, &mut best);
        }
    }
    let best = best.expect("a verified level");
    diag.bracket = (search.lo.t.exp(), cert);
    Ok(Iteration {
        gamma_opt: cert,
        best,
        diagnostics: diag,
    })
}

/// H-infinity synthesis of the central controller of a generalised plant, as MATLAB's and
/// python-control's `hinfsyn`: the last `nmeas` outputs of `p` are the measurements y, the last
/// `ncon` inputs the controls u; the controller is `u = K y` (positive feedback).
///
/// Checks the standard assumptions first (each failure is its own [`SynthesisError`]
/// variant), then iterates gamma (or tries the fixed `opts.gamma`). See the module docs for the
/// formulas, the acceptance test and the iteration.
///
/// A scalar plant with a closed-form optimum: `x' = x + w1 + u`, `z = [x; u]`, `y = x + w2`.
/// Its X and Y equations coincide, `2X - (1 - gamma^-2) X^2 + 1 = 0`, with the stabilising
/// root `X = (1 + sqrt(2 - gamma^-2)) / (1 - gamma^-2)` for gamma > 1, and the coupling
/// condition `rho(XY) = X^2 < gamma^2` first holds at `gamma_opt = 1 + sqrt 3`
/// (`(gamma^2 - 1)(gamma^2 - 2 gamma - 2) = 0`):
///
/// ```
/// use faer::{c64, mat};
/// use plumb_lti::StateSpace;
/// use plumb_synthesis::{hinfsyn, HinfOptions};
///
/// // x' = x + w1 + u, z = [x; u], y = x + w2: inputs [w1, w2, u], outputs [z1, z2, y]
/// let p = StateSpace::new(
///     mat![[1.0]],
///     mat![[1.0, 0.0, 1.0]],
///     mat![[1.0], [0.0], [1.0]],
///     mat![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
/// )?;
/// let opts = HinfOptions::default();
/// let sol = hinfsyn(&p, 1, 1, &opts)?;
/// let exact = 1.0 + 3f64.sqrt();
/// // gamma_opt is the feasible end of a bracket of relative width rel_tol (1e-4)
/// assert!(sol.gamma_opt >= exact * (1.0 - 1e-9));
/// assert!(sol.gamma_opt <= exact * (1.0 + 2.0 * opts.rel_tol));
/// assert!(sol.gamma >= sol.gamma_opt && sol.closed_loop_stable);
/// // its closed-loop norm is a certified interval below the level
/// assert!(sol.achieved_norm <= sol.achieved.upper_bound);
/// assert!(sol.achieved.upper_bound <= sol.gamma);
/// // achieved_norm is the closed loop's H-infinity norm, attained at peak_frequency. By hand
/// // there: with g = 1 / (s - 1) and q = K / (1 - g K), the loop w -> z is
/// // T = P11 + P12 q P21 = [[g + g q g, g q], [q g, q]]
/// let w = sol.peak_frequency;
/// let one = c64::new(1.0, 0.0);
/// let g = one / (c64::new(0.0, w) - one);
/// let k = sol.controller.freqresp(w)?[(0, 0)];
/// let q = k / (one - g * k);
/// let t = [g + g * q * g, g * q, q * g, q];
/// // sigma_max of the 2 x 2 matrix: the larger eigenvalue of T^H T
/// let a = t[0].norm_sqr() + t[2].norm_sqr();
/// let d = t[1].norm_sqr() + t[3].norm_sqr();
/// let b = (t[0].conj() * t[1] + t[2].conj() * t[3]).norm();
/// let sigma = (0.5 * (a + d) + (0.25 * (a - d).powi(2) + b * b).sqrt()).sqrt();
/// assert!((sigma / sol.achieved_norm - 1.0).abs() < 1e-9);
/// // and inside the certified interval, whose upper end is within the level
/// assert!(sigma <= sol.achieved.upper_bound * (1.0 + 1e-12));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn hinfsyn(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    opts: &HinfOptions,
) -> Result<HinfSolution, SynthesisError> {
    opts.validate()?;
    let part = p.partition(nmeas, ncon)?;
    let n = normalise(&part, opts.balance, opts.parallelism.par(2 * p.nstates()))?;
    check_all(&n)?;
    let bound = d11_bound(&n)?;
    let level = |g: f64, full: bool| try_level(p, nmeas, ncon, &n, g, bound, opts, full);
    // the plant's poles: where the iteration starts and the conditioning step's pole limit
    let poles = if opts.gamma.is_none() {
        p.poles()?
    } else {
        Vec::new()
    };
    let (gamma_opt, acc, mut diagnostics) = match opts.gamma {
        Some(g) => {
            let (d, acc) = level(g, true);
            match acc {
                Some(acc) if d.feasible() => {
                    let diagnostics = HinfDiagnostics {
                        iterations: 1,
                        d11_bound: bound,
                        bracket: (g, g),
                        history: vec![(g, true)],
                        last_feasible: Some(d),
                        ..Default::default()
                    };
                    (g, acc, diagnostics)
                }
                _ => {
                    return Err(SynthesisError::Infeasible {
                        gamma: g,
                        diagnostics: Box::new(d),
                    })
                }
            }
        }
        None => {
            let levels = Levels {
                p,
                nmeas,
                ncon,
                n: &n,
                bound,
                opts,
            };
            // a given start replaces the bound's use as the first level; a bracket hint
            // below the bound is dropped (a neighbour's optimum far from this one's)
            let frequency_bound = if opts.gamma_start.is_none() {
                frequency_bound(&n, &poles)?
            } else {
                0.0
            };
            let lower = bound.max(frequency_bound);
            let mut it = iterate_verified(lower, opts, opts.gamma_max, &levels)?;
            it.diagnostics.d11_bound = bound;
            it.diagnostics.frequency_bound = frequency_bound;
            (it.gamma_opt, it.best, it.diagnostics)
        }
    };
    let (gamma, acc, conditioning) = match &opts.conditioning {
        Conditioning::On(c) if opts.gamma.is_none() => Conditioner {
            plant: p,
            nmeas,
            ncon,
            p22: StateSpace::new(
                part.a.clone(),
                part.b2.clone(),
                part.c2.clone(),
                part.d22.clone(),
            )?,
            opts: c,
            backoff: opts.backoff,
            norm_slack: opts.norm_slack,
            limit: pole_limit(&poles, c.pole_factor, opts.max_controller_pole),
            par: n.par,
            level,
        }
        .run(gamma_opt, acc)?,
        _ => {
            let (gamma, acc) = backoff_level(
                p,
                nmeas,
                ncon,
                &n,
                bound,
                opts,
                gamma_opt,
                acc,
                &mut diagnostics,
            )?;
            (
                gamma,
                acc,
                ConditioningReport {
                    pole_limit: f64::INFINITY,
                    ..Default::default()
                },
            )
        }
    };
    // the returned controller's closed-loop interval (a level accepted on the level test alone,
    // as a fixed or backed-off level, has none yet)
    let mut acc = acc;
    attach_interval(&mut acc, gamma * (1.0 + opts.norm_slack)).map_err(|detail| {
        SynthesisError::Lti(plumb_lti::LtiError::Numerical {
            what: "closed-loop H-infinity norm of the returned controller",
            detail,
        })
    })?;
    let poles = controller_poles(&acc.controller)?;
    diagnostics.state_scaling = n.state_scale.clone();
    let controller = name_controller(acc.controller, p, nmeas, ncon);
    Ok(HinfSolution {
        gamma,
        gamma_opt,
        controller,
        fastest_pole: poles.fastest_pole,
        controller_stable: poles.stable,
        conditioning,
        achieved_norm: acc.achieved.norm,
        achieved: acc.achieved,
        peak_frequency: acc.achieved.peak_frequency,
        closed_loop_stable: true,
        closed_loop: acc.closed_loop,
        x: acc.x,
        y: acc.y,
        diagnostics,
    })
}

/// The central controller at `backoff * gamma_opt` (the iteration's controller when
/// `backoff = 1` or the level is fixed).
#[allow(clippy::too_many_arguments)]
fn backoff_level(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    n: &Normalised,
    bound: f64,
    opts: &HinfOptions,
    gamma_opt: f64,
    acc: Accepted,
    diagnostics: &mut HinfDiagnostics,
) -> Result<(f64, Accepted), SynthesisError> {
    if opts.gamma.is_some() || !(opts.backoff > 1.0) {
        return Ok((gamma_opt, acc));
    }
    let g = opts.backoff * gamma_opt;
    let (d, acc2) = try_level(p, nmeas, ncon, n, g, bound, opts, true);
    diagnostics.iterations += 1;
    diagnostics.history.push((g, d.feasible()));
    match acc2 {
        Some(a) if d.feasible() => {
            diagnostics.last_feasible = Some(d);
            Ok((g, a))
        }
        _ => Err(SynthesisError::Infeasible {
            gamma: g,
            diagnostics: Box::new(d),
        }),
    }
}

/// Names the controller's inputs after the plant's measurements and its outputs after the
/// plant's controls.
pub(crate) fn name_controller(
    k: StateSpace,
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> StateSpace {
    let ins: Vec<String> = p.output_names[p.noutputs() - nmeas..].to_vec();
    let outs: Vec<String> = p.input_names[p.ninputs() - ncon..].to_vec();
    let k2 = k.clone();
    k2.with_input_names(ins)
        .and_then(|k| k.with_output_names(outs))
        .unwrap_or(k)
}
