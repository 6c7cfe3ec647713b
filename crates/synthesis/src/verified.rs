//! What a verified H-infinity level is: a level's diagnostics and failure, an accepted level
//! (controller, closed loop, certified norm interval), and the closed-loop norm rules
//! (`full_norm`, `certify_at`) that hinfsyn's gamma iteration and its conditioning step both
//! apply. Below both, so that they import it and not each other.

use faer::{c64, Mat};
use plumb_lti::{HinfNorm, LevelTest, StateSpace, UpperBoundBasis, HINF_TARGET_GAP};
use plumb_riccati::RiccatiError;

/// Why a level was rejected.
#[derive(Debug, Clone, PartialEq)]
pub enum LevelFailure {
    /// gamma <= max(sigma_max[D1111 D1112], sigma_max[D1111' D1121']).
    D11Bound { bound: f64 },
    /// The X equation has no stabilising solution (solver's error).
    RiccatiX(RiccatiError),
    /// The Y equation has no stabilising solution (solver's error).
    RiccatiY(RiccatiError),
    /// X is not positive semidefinite.
    XNotPsd { min_eig: f64, max_eig: f64 },
    /// Y is not positive semidefinite.
    YNotPsd { min_eig: f64, max_eig: f64 },
    /// rho(XY) >= gamma^2.
    SpectralRadius { rho_over_gamma2: f64 },
    /// The controller could not be formed (I - gamma^-2 YX or I + Dk D22 singular, ...).
    Controller(String),
    /// The verified closed loop is unstable.
    ClosedLoopUnstable { max_real_pole: f64 },
    /// The closed loop's certified norm bound (the interval's upper end, where a level test at
    /// the level itself did not certify it) exceeds gamma (1 + norm_slack).
    NormAboveGamma { achieved: f64 },
    /// The closed-loop verification itself failed (interconnection or norm computation).
    Verification(String),
}

impl std::fmt::Display for LevelFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::D11Bound { bound } => write!(f, "gamma is not above the D11 bound {bound:.6e}"),
            Self::RiccatiX(e) => write!(f, "X Riccati equation: {e}"),
            Self::RiccatiY(e) => write!(f, "Y Riccati equation: {e}"),
            Self::XNotPsd { min_eig, max_eig } => {
                write!(f, "X is not positive semidefinite (eigenvalues in [{min_eig:.3e}, {max_eig:.3e}])")
            }
            Self::YNotPsd { min_eig, max_eig } => {
                write!(f, "Y is not positive semidefinite (eigenvalues in [{min_eig:.3e}, {max_eig:.3e}])")
            }
            Self::SpectralRadius { rho_over_gamma2 } => {
                write!(f, "rho(XY)/gamma^2 = {rho_over_gamma2:.6} >= 1")
            }
            Self::Controller(s) => write!(f, "controller construction: {s}"),
            Self::ClosedLoopUnstable { max_real_pole } => {
                write!(f, "closed loop unstable (max Re pole {max_real_pole:.3e})")
            }
            Self::NormAboveGamma { achieved } => {
                write!(
                    f,
                    "certified closed-loop norm bound {achieved:.12e} exceeds gamma"
                )
            }
            Self::Verification(s) => write!(f, "closed-loop verification failed: {s}"),
        }
    }
}

/// Diagnostics of one level.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LevelDiagnostics {
    pub gamma: f64,
    /// None when the level was accepted.
    pub failure: Option<LevelFailure>,
    /// Scale-free residuals of the X and Y equations (as reported by plumb-riccati).
    pub x_residual: Option<f64>,
    pub y_residual: Option<f64>,
    /// Extreme eigenvalues of X and Y (balanced, normalised coordinates).
    pub min_eig_x: Option<f64>,
    pub max_eig_x: Option<f64>,
    pub min_eig_y: Option<f64>,
    pub max_eig_y: Option<f64>,
    /// rho(XY) / gamma^2.
    pub rho_xy_over_gamma2: Option<f64>,
    /// Largest real part of the verified closed-loop poles.
    pub closed_loop_max_real_pole: Option<f64>,
    /// Verified closed-loop H-infinity norm: the attained lower bound of its interval.
    pub achieved_norm: Option<f64>,
    /// The certified upper bound of the closed-loop norm (the interval's, or the level itself
    /// where a level test certified it; infinite when neither certified).
    pub achieved_upper_bound: Option<f64>,
}

impl LevelDiagnostics {
    /// True when the level was accepted.
    pub fn feasible(&self) -> bool {
        self.failure.is_none()
    }
    /// The failure as text ("feasible" if none).
    pub fn failure_text(&self) -> String {
        match &self.failure {
            None => "feasible".into(),
            Some(f) => f.to_string(),
        }
    }
}

/// One accepted level.
#[derive(Debug, Clone)]
pub(crate) struct Accepted {
    pub controller: StateSpace,
    pub closed_loop: StateSpace,
    /// The closed-loop norm's interval; `norm` NaN until computed.
    pub achieved: HinfNorm,
    /// A level the structured level test certified the closed-loop norm below, when one did,
    /// with what the verdict rests on.
    pub certified_below: Option<(f64, UpperBoundBasis)>,
    /// The closed loop's poles as `StateSpace::poles` computed them for its stability check:
    /// the norm's interval and level tests of the same closed loop reuse them (the same
    /// numbers they would compute, one eigenvalue problem of A fewer each).
    pub poles: Vec<c64>,
    pub x: Mat<f64>,
    pub y: Mat<f64>,
}

/// Target relative gap of the full closed-loop norm's interval (plumb-lti's default).
pub(crate) const FULL_NORM_TOL: f64 = HINF_TARGET_GAP;

/// An interval not computed yet (`norm` NaN).
pub(crate) fn no_norm() -> HinfNorm {
    HinfNorm {
        norm: f64::NAN,
        peak_frequency: f64::NAN,
        upper_bound: f64::NAN,
        iterations: 0,
        lower_bound: f64::NAN,
        rel_gap: f64::NAN,
        target_gap: FULL_NORM_TOL,
        gap_limit: None,
        upper_bound_basis: UpperBoundBasis::None,
    }
}

/// The full closed-loop H-infinity norm (plumb-lti `hinf_norm`: a certified interval) of a
/// closed loop already known to be stable, whose poles (all of them, by `StateSpace::poles`)
/// its stability check computed.
pub(crate) fn full_norm(cl: &StateSpace, poles: &[c64]) -> Result<HinfNorm, String> {
    cl.hinf_norm_with_poles(poles, FULL_NORM_TOL)
        .map_err(|e| e.to_string())
}

/// [`full_norm`] warm-started from an interval of the same closed loop computed before
/// (plumb-lti `hinf_norm_warm`).
pub(crate) fn full_norm_warm(
    cl: &StateSpace,
    poles: &[c64],
    earlier: &HinfNorm,
) -> Result<HinfNorm, String> {
    cl.hinf_norm_warm(poles, FULL_NORM_TOL, Some(earlier))
        .map_err(|e| e.to_string())
}

/// [`full_norm`] of a closed loop whose poles the caller has computed (its stability check).
/// With a finite `cap` (the search's best certified level), the interval stops where it could
/// only certify a level at or above it (plumb-lti `hinf_norm_below`: upper bound infinite).
pub(crate) fn full_norm_with_poles(
    cl: &StateSpace,
    poles: &[c64],
    gap: f64,
    cap: f64,
) -> Result<HinfNorm, String> {
    cl.hinf_norm_below(poles, gap, cap)
        .map_err(|e| e.to_string())
}

/// The closed loop's certified bound against a level: where the interval's upper end is above
/// `level` but its attained lower bound is not, a structure-preserving level test at `level`
/// itself decides (a closed loop nearly all-pass at its level, as the central controller's near
/// the optimum, has a norm closer to the level than the interval's gap); returns the interval
/// with the tighter certified upper bound when the test certifies it.
pub(crate) fn certify_at(cl: &StateSpace, poles: &[c64], mut hn: HinfNorm, level: f64) -> HinfNorm {
    if hn.upper_bound <= level || !(hn.norm <= level) {
        return hn;
    }
    if let Ok(LevelTest::Below { basis }) = cl.hinf_level_test_with_poles(level, poles) {
        hn.upper_bound = level;
        hn.upper_bound_basis = basis;
        hn.rel_gap = level / hn.norm - 1.0;
        hn.iterations += 1;
    }
    hn
}
