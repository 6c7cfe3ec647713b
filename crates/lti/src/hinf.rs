//! The H-infinity norm as a certified interval: a lower bound attained at a frequency and an
//! upper bound certified by a structure-preserving level test.
//!
//! For `gamma > sigma_max(D)` and `R = gamma^2 I - D'D`, `gamma` is a singular value of `G(jw)`
//! exactly when `jw` is an eigenvalue of the Hamiltonian
//!
//! ```text
//! H(gamma) = [  A + B R^-1 D' C          B R^-1 B'              ]
//!            [ -C' (I + D R^-1 D') C    -(A + B R^-1 D' C)'      ]
//! ```
//!
//! (Boyd, Balakrishnan and Kabamba 1989; Bruinsma and Steinbuch 1990, eq. 5 up to the
//! similarity diag(I, gamma I)), so a stable G has `||G||_inf < gamma` iff `sigma_max(D) <
//! gamma` and H(gamma) has no imaginary eigenvalue. The eigenvalues of H(gamma) are computed
//! by plumb-riccati's structure-preserving solver ([`plumb_riccati::hamiltonian`]: symplectic
//! URV and periodic Schur form, Benner, Mehrmann and Xu 1998), which returns an imaginary pair
//! with real part exactly zero and keeps it there under rounding; no axis tolerance is used.
//!
//! The iteration (Benner and Mitchell, "Faster and more accurate computation of the H-infinity
//! norm via optimization", SIAM J. Sci. Comput. 40(5):A3609-A3635, 2018):
//! 1. the lower bound `l` starts at `max(sigma_max(D), sigma_max(G(0)), sigma_max(G(j w_p)))` over
//!    pole-based test frequencies `w_p` (Bruinsma-Steinbuch sec. 3, extended to the most lightly
//!    damped poles);
//! 2. the level `gamma = l (1 + gap)` is tested, `gap` the target relative gap (1e-10 by
//!    default); with no imaginary eigenvalue, `gamma` is the certified upper bound and the
//!    interval `[l, gamma]` is returned;
//! 3. otherwise the imaginary eigenvalues `j w_1 < ... < j w_k` split the frequency axis into
//!    intervals on which `sigma_max(G(jw)) - gamma` has one sign (each `w_i` is where some
//!    singular value equals gamma); on every interval whose midpoint lies above gamma,
//!    `sigma_max` is maximised locally (Brent's parabolic interpolation with golden-section
//!    steps, Brent 1973 ch. 5, to a relative frequency tolerance of 1e-10: `sigma_max` is flat
//!    to second order at a smooth peak, so the maximum is found to rounding), and the largest
//!    local maximum becomes `l`; back to 2. Each lower bound is a directly evaluated
//!    `sigma_max(G(jw))`, never inferred from eigenvalues;
//! 4. if imaginary eigenvalues appear but no evaluation reaches the level (the crossings of a
//!    nearly flat or nearly tangent peak are not resolved at this gap: the computed Hamiltonian
//!    is that of a system within rounding whose norm reaches the level), the gap is widened
//!    tenfold and the reason kept ([`GapLimit::UnresolvedCrossings`]).
//!
//! Near-axis eigenvalues (`|Re l| <= 1e-3 |l|`, a complex quadruple from two crossings merged
//! by rounding) are never taken as crossings, but `sigma_max` is evaluated at their
//! frequencies: a value at or above the level is a witness like any other.
//!
//! Where `R` is ill-conditioned (rcond below 1e-6: the level near `sigma_max(D)`, a peak at or
//! near `w = infinity`), the level test uses the Hamiltonian of the frequency-inverted system
//! `G(alpha / s)` (realisation `alpha A^-1, A^-1 B, -alpha C A^-1, D - C A^-1 B`), which has the
//! same singular values at `w = alpha / nu` and inverts `gamma^2 I - G(0)'G(0)` instead; this
//! is the fallback used in place of the even (skew-Hamiltonian/Hamiltonian) pencil of Benner,
//! Sima and Voigt (2012, SLICOT AB13HD), whose structured QZ plumb does not have. Where both
//! shifts are ill-conditioned, the level is raised until one is not and the reason kept
//! ([`GapLimit::IllConditionedShift`]).
//!
//! The system is balanced by a diagonal state scaling (SLICOT TB01ID) first; the Hamiltonian
//! solver balances H by a symplectic diagonal similarity of its own.
//!
//! What the certificate does not cover: the eigenvalues are those of a Hamiltonian within the
//! solver's backward error `O(eps ||H||)`, and on a nearly all-pass system (`sigma_max` flat
//! to 1e-7 over a band, as hinfsyn's optimal closed loops are) that error moves the band's
//! eigenvalues far off the axis, so a rise of the band above the lower bound smaller than the
//! eigenproblem's value resolution shows no crossing at all (sync100's closed loop: a rise of
//! 7.4e-8 at 0.26 rad/s, the level Hamiltonian's nearest eigenvalues at `|Re l| / |l|` 0.13).
//! Where `sigma_max` stays within 1e-4 of the lower bound beside the peak, a level within 1e-4
//! of it is returned as certified only after a flat-peak guard has sampled the band and
//! maximised locally from the best sample without reaching the level (`Prepared::flat_guard`):
//! there the upper bound rests on that sampling, not on a proof, and the result says so
//! ([`HinfNorm::upper_bound_basis`], `LevelTest::Below`'s `basis`: [`UpperBoundBasis`]).

use faer::{c64, Mat};
use plumb_dense::{all_finite, blocks, eye, mul, mul3, singular_values, Lu, Parallelism};
use plumb_riccati::hamiltonian::{self, HamiltonianEigenvalues};
use std::cmp::Ordering;

use crate::balance::balance_system;
use crate::{FrequencyResponse, LtiError, StateSpace};

/// Default target of the relative gap between the certified upper bound and the attained lower
/// bound.
pub const HINF_TARGET_GAP: f64 = 1e-10;
/// Iteration budget: Hamiltonian eigenvalue problems per norm (typically 1 to 4).
const MAX_ITER: usize = 60;
/// Number of lightly damped poles whose frequencies seed the lower bound.
const POLE_SEEDS: usize = 12;
/// The gap is widened by this factor when crossings are not resolved (tenfold: each step is an
/// eigenvalue problem, but a hundredfold step returned intervals up to 100x wider than the
/// first resolving gap, and hinfsyn certifies a level with the interval's upper end: a random
/// plant's gamma_opt ended 1.29e-4 above the optimum at rel_tol 1e-4, now within it).
const GAP_GROWTH: f64 = 10.0;
/// The widest gap tried before the norm is returned uncertified.
const MAX_GAP: f64 = 1e-2;
/// Reciprocal condition of `gamma^2 I - D'D` below which the shift counts as ill-conditioned
/// (AB13HD switches to its pencil at 100 sqrt(eps), 1.5e-6).
const SHIFT_RCOND_MIN: f64 = 1e-6;
/// The relative resolution `eps ||H||_1 / w_slow` of G's level eigenvalue problem at its slowest
/// frequency of interest (the smallest pole modulus) above which the level test also runs on
/// the frequency-inverted system: G's crossings there are then computed only to about that
/// fraction of their frequency.
const RESOLUTION_SPLIT: f64 = 1e-10;
/// At most this many runs of the flat-peak guard per norm.
const MAX_GUARDS: usize = 2;
/// An eigenvalue with `|Re l| <= NEAR_AXIS |l|` is a near-axis candidate (evaluated, never a
/// crossing).
const NEAR_AXIS: f64 = 1e-3;
/// The flat-peak guard: `sigma_max` within this relative distance of the lower bound counts as
/// flat; at most this many steps of 2 find the flat band's edges; this many intervals of
/// uniform samples over it, and at most this many of the level's eigenvalues in it.
const FLAT_REL: f64 = 1e-4;
const FLAT_STEPS: usize = 16;
const FLAT_SAMPLES: usize = 8;
/// A band from w = 0 is sampled at this many points an octave, from this many octaves below its
/// first probe (half the smallest pole modulus) to its upper edge, at most `FLAT_STEPS + 1`
/// octaves above the probe: at most 88 evaluations, each O(n^2) on the Hessenberg form, against
/// the level test's O(n^3).
const FLAT_PER_OCTAVE: usize = 4;
const FLAT_OCTAVES_BELOW: i32 = 4;
/// The value accuracy the guard's local maximisation aims at (relative).
const GUARD_GAP: f64 = 1e-10;
/// Relative frequency tolerance and budget of the local maximisation.
const LOCAL_REL_TOL: f64 = 1e-10;
const LOCAL_MAX_EVALS: usize = 80;

/// Why an H-infinity norm's gap exceeds its target.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum GapLimit {
    /// A level test found imaginary eigenvalues at a level no evaluation of `sigma_max`
    /// reached: the crossings are not resolved there (a nearly flat or nearly tangent peak, or
    /// a badly conditioned realisation; the computed Hamiltonian is that of a nearby system
    /// whose norm reaches the level). `rel_level` is the highest such level, relative to the
    /// lower bound (`level / lower - 1`).
    UnresolvedCrossings { rel_level: f64 },
    /// `gamma^2 I - D'D` (and that of the frequency-inverted system) was ill-conditioned at the
    /// levels within the target (reciprocal condition `rcond`, below 1e-6): the level was
    /// raised until the shift was well conditioned.
    IllConditionedShift { rcond: f64 },
    /// The iteration budget ran out; the upper bound is the last certified level, if any.
    IterationBudget,
    /// The next level to test was at or above the caller's cap
    /// ([`StateSpace::hinf_norm_below`]): no upper bound certified below it.
    AtCap { cap: f64 },
}

impl std::fmt::Display for GapLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UnresolvedCrossings { rel_level } => write!(
                f,
                "imaginary eigenvalues without a crossing at {rel_level:.1e} above the lower bound (crossings not resolved: a nearly flat or tangent peak)"
            ),
            Self::IllConditionedShift { rcond } => write!(
                f,
                "gamma^2 I - D'D ill-conditioned near the lower bound (rcond {rcond:.1e}; peak at or near infinite frequency)"
            ),
            Self::IterationBudget => write!(f, "iteration budget exhausted"),
            Self::AtCap { cap } => {
                write!(f, "no upper bound certified below the cap {cap:.12e}")
            }
        }
    }
}

/// What a certified upper bound of an H-infinity norm, or a level test's `Below`, rests on.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum UpperBoundBasis {
    /// No upper bound was certified (`upper_bound` infinite or not computed).
    None,
    /// The value is exact: a system without states, inputs or outputs (its norm is
    /// `sigma_max(D)`), or the zero system.
    Exact,
    /// The level test: H(upper bound) has no imaginary eigenvalue, and `sigma_max` is not flat
    /// beside the peak (a proof for the system within the eigensolver's backward error).
    LevelTest,
    /// `sigma_max` stays within 1e-4 of the lower bound over the band `[low, high]` (rad/s)
    /// beside the peak, where the level test's eigenvalues are not reliable (module docs): the
    /// bound rests there on the flat-peak guard's sampling and local maximisation finding no
    /// point at the level, not on a proof.
    FlatBandSampling { low: f64, high: f64 },
}

impl UpperBoundBasis {
    /// Whether the bound is a proof (exact, or the level test outside a flat band).
    pub fn is_proof(&self) -> bool {
        matches!(self, Self::Exact | Self::LevelTest)
    }

    /// The basis of a level test's `Below` verdict: the flat band its guard sampled, if any.
    fn of_level(band: Option<(f64, f64)>) -> Self {
        band.map_or(Self::LevelTest, |(low, high)| Self::FlatBandSampling {
            low,
            high,
        })
    }
}

impl std::fmt::Display for UpperBoundBasis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::None => write!(f, "no certified upper bound"),
            Self::Exact => write!(f, "exact"),
            Self::LevelTest => write!(f, "the structure-preserving level test"),
            Self::FlatBandSampling { low, high } => write!(
                f,
                "sampling of the flat band {low:.3e}-{high:.3e} rad/s (not a proof there)"
            ),
        }
    }
}

/// The H-infinity norm `sup_w sigma_max(G(jw))` as an interval `[lower_bound, upper_bound]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// The norm as plumb reports it: the lower bound, `sigma_max(G(j peak_frequency))`, a value
    /// the transfer matrix attains (equal to [`lower_bound`](Self::lower_bound)).
    pub norm: f64,
    /// The frequency (rad/s) of the peak; `f64::INFINITY` when the supremum is approached only
    /// as `w -> inf` (the peak is `sigma_max(D)`).
    pub peak_frequency: f64,
    /// The certified upper bound: a level at which the structure-preserving level test found
    /// no imaginary eigenvalue (so `lower_bound <= ||G||_inf < upper_bound`, exactly for the
    /// system within rounding that the eigenvalue computation is backward stable for).
    /// `f64::INFINITY` when no level was certified ([`gap_limit`](Self::gap_limit) says why).
    pub upper_bound: f64,
    /// Number of Hamiltonian eigenvalue problems solved.
    pub iterations: usize,
    /// The attained lower bound (the same as [`norm`](Self::norm)).
    pub lower_bound: f64,
    /// `(upper_bound - lower_bound) / lower_bound` (0 for the zero system).
    pub rel_gap: f64,
    /// The relative gap asked for (1e-10 for [`StateSpace::hinf_norm`]).
    pub target_gap: f64,
    /// Why `rel_gap` exceeds `target_gap` (`None`: it does not).
    pub gap_limit: Option<GapLimit>,
    /// What `upper_bound` rests on: a proof, or the flat-peak guard's sampling of a flat band.
    pub upper_bound_basis: UpperBoundBasis,
}

impl HinfNorm {
    fn exact(value: f64, peak_frequency: f64, target_gap: f64) -> Self {
        Self {
            norm: value,
            peak_frequency,
            upper_bound: value,
            iterations: 0,
            lower_bound: value,
            rel_gap: 0.0,
            target_gap,
            gap_limit: None,
            upper_bound_basis: UpperBoundBasis::Exact,
        }
    }
}

/// The level-gamma Hamiltonian `H(gamma) = [A_h G; Q -A_h']` of the module docs, as its three
/// blocks (G and Q symmetric), for plumb-riccati's structure-preserving eigenvalue solver.
#[derive(Debug, Clone)]
pub struct LevelHamiltonian {
    /// `A + B R^-1 D' C`.
    pub a: Mat<f64>,
    /// `B R^-1 B'`.
    pub g: Mat<f64>,
    /// `-C' (I + D R^-1 D') C`.
    pub q: Mat<f64>,
}

impl LevelHamiltonian {
    /// Builds H(gamma) of `sys` (`gamma > sigma_max(D)`; the caller balances the system).
    pub fn new(sys: &StateSpace, gamma: f64) -> Result<Self, LtiError> {
        let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
        let (a, b, c, d) = (&sys.a, &sys.b, &sys.c, &sys.d);
        let par = Parallelism::Auto.par(2 * n);
        // R = gamma^2 I - D'D (positive definite because gamma > sigma_max(D)).
        let dtd = mul(d.transpose(), d, par);
        let r = Mat::from_fn(m, m, |i, j| {
            (if i == j { gamma * gamma } else { 0.0 }) - dtd[(i, j)]
        });
        let lu = Lu::new(&r, par);
        // R^-1 [D'C, B']
        let rhs = blocks(
            &[m],
            &[n, n],
            &[&[
                Some(mul(d.transpose(), c, par).as_ref()),
                Some(b.transpose()),
            ]],
        );
        let sol = lu.solve(&rhs);
        let rdc = sol.as_ref().submatrix(0, 0, m, n).to_owned();
        let rbt = sol.as_ref().submatrix(0, n, m, n).to_owned();
        let ah = a + &mul(b, &rdc, par);
        let g = mul(b, &rbt, par);
        // I + D R^-1 D'
        let rdt = lu.solve(d.transpose());
        let inner = &eye(p) + &mul(d, &rdt, par);
        let q = mul3(c.transpose(), &inner, c, par);
        let sym =
            |m: &Mat<f64>, s: f64| Mat::from_fn(n, n, |i, j| 0.5 * s * (m[(i, j)] + m[(j, i)]));
        let out = Self {
            a: ah,
            g: sym(&g, 1.0),
            q: sym(&q, -1.0),
        };
        if !(all_finite(&out.a) && all_finite(&out.g) && all_finite(&out.q)) {
            return Err(LtiError::Numerical {
                what: "H-infinity norm",
                detail: format!("Hamiltonian at gamma = {gamma:e} is not finite"),
            });
        }
        Ok(out)
    }

    /// The full matrix `[A_h G; Q -A_h']` (for the QR path and tests).
    pub fn matrix(&self) -> Mat<f64> {
        let n = self.a.nrows();
        Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
            (true, true) => self.a[(i, j)],
            (true, false) => self.g[(i, j - n)],
            (false, true) => self.q[(i - n, j)],
            (false, false) => -self.a[(j - n, i - n)],
        })
    }

    /// Its eigenvalues by the structure-preserving solver.
    pub fn eigenvalues(&self) -> Result<HamiltonianEigenvalues, LtiError> {
        hamiltonian::eigvals(self.a.as_ref(), self.g.as_ref(), self.q.as_ref()).map_err(|e| {
            LtiError::Numerical {
                what: "H-infinity level test (Hamiltonian eigenvalues)",
                detail: e.to_string(),
            }
        })
    }
}

/// The verdict of a structure-preserving level test `||G||_inf < gamma?` on a stable system
/// ([`StateSpace::hinf_level_test`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LevelTest {
    /// Certified: `sigma_max(D) < gamma` and H(gamma) has no imaginary eigenvalue; `basis`
    /// says whether a flat band's sampling carries the verdict ([`UpperBoundBasis`]).
    Below { basis: UpperBoundBasis },
    /// A witness: `sigma_max(G(j frequency)) = sigma >= gamma` (`frequency` infinite for
    /// `sigma_max(D) >= gamma`).
    Above { sigma: f64, frequency: f64 },
    /// H(gamma) has imaginary eigenvalues but no evaluation of `sigma_max` (midpoints and local
    /// maxima of the intervals between them) reaches gamma: the norm is within the level test's
    /// resolution of gamma, neither certified below nor shown above.
    Unresolved { best_sigma: f64 },
}

/// A balanced stable system prepared for level tests: its frequency response, the singular
/// values of D, and (made when first needed) the frequency-inverted system.
struct Prepared {
    sys: StateSpace,
    /// The slowest frequency of interest: the smallest pole modulus (or, where the poles are
    /// not known, the inverse of `||A^-1||_1`, estimated when first needed).
    slow: f64,
    fr: FrequencyResponse,
    sv_d: Vec<f64>,
    inverted: Option<Option<Inverted>>,
}

/// `G(alpha / s)`: the realisation `alpha A^-1, A^-1 B, -alpha C A^-1, D - C A^-1 B`
/// (balanced), whose singular values at `j nu` are those of G at `w = alpha / nu`.
struct Inverted {
    sys: StateSpace,
    alpha: f64,
    sv_d: Vec<f64>,
}

/// The level's crossings: exact imaginary eigenvalues' frequencies (sorted, in G's frequency
/// variable) and the near-axis candidates' frequencies.
struct Scan {
    crossings: Vec<f64>,
    near: Vec<f64>,
    /// `|Im l|` of every eigenvalue.
    all: Vec<f64>,
    /// The eigenvalues (one of each pair, in G's frequency variable: for the inverted system,
    /// mapped by `nu -> alpha / nu` on the imaginary part, the real part kept relative) for the
    /// flat-peak guard.
    eig: Vec<c64>,
}

/// Reciprocal condition of `gamma^2 I - D'D` from the singular values of D (`m` inputs, `p`
/// outputs): `(gamma^2 - s_1^2) / (gamma^2 - s_min^2)`, `s_min = 0` when `m != p`.
fn shift_rcond(gamma: f64, sv: &[f64], m: usize, p: usize) -> f64 {
    let s1 = sv.first().copied().unwrap_or(0.0);
    let smin = if m == p {
        sv.last().copied().unwrap_or(0.0)
    } else {
        0.0
    };
    let g2 = gamma * gamma;
    if g2.partial_cmp(&(s1 * s1)) != Some(Ordering::Greater) {
        return 0.0;
    }
    (g2 - s1 * s1) / (g2 - smin * smin)
}

fn numerical(what: &'static str) -> impl Fn(plumb_dense::DenseError) -> LtiError {
    move |e| LtiError::Numerical {
        what,
        detail: e.to_string(),
    }
}

impl Prepared {
    /// `poles`: all the system's poles (they set the slowest frequency of interest).
    fn new(sys: &StateSpace, poles: &[c64]) -> Result<Self, LtiError> {
        let slow = poles
            .iter()
            .map(|p| p.norm())
            .filter(|&w| w > 0.0)
            .fold(f64::INFINITY, f64::min);
        let (sys, _) = balance_system(sys);
        let fr = FrequencyResponse::new(&sys)?;
        let par = Parallelism::Auto.par(sys.noutputs().max(sys.ninputs()));
        let sv_d =
            singular_values(sys.d.as_ref(), par).map_err(numerical("singular values of D"))?;
        Ok(Self {
            sys,
            slow: if slow.is_finite() { slow } else { 1.0 },
            fr,
            sv_d,
            inverted: None,
        })
    }

    fn sigma(&self, w: f64) -> Result<f64, LtiError> {
        if w.is_infinite() {
            return Ok(self.sv_d.first().copied().unwrap_or(0.0));
        }
        self.fr.sigma_max_at(w)
    }

    fn inverted(&mut self) -> Option<&Inverted> {
        if self.inverted.is_none() {
            self.inverted = Some(invert(&self.sys));
        }
        self.inverted.as_ref().and_then(|i| i.as_ref())
    }

    /// The structured level test's eigenvalues at `gamma`. On G, and also on the inverted
    /// system where the time scales are far apart (`||A||_1 ||A^-1||_1 > SPREAD_SPLIT`: the
    /// eigenvalue problem's backward error is `eps ||H||`, set by the fastest poles, which the
    /// slow band's crossings cannot afford, while the inverted system's is set by the slowest);
    /// the crossings of both are taken together (each realisation resolves its own band, and a
    /// spurious crossing costs only an evaluation), and a level is clear only when both show
    /// none. On the inverted system alone where G's shift is ill-conditioned and its is not.
    fn scan(&mut self, gamma: f64) -> Result<Scan, LtiError> {
        let (m, p) = (self.sys.ninputs(), self.sys.noutputs());
        let direct = shift_rcond(gamma, &self.sv_d, m, p);
        // G's eigenvalue problem first, where its shift is well conditioned
        let mut direct_scan = None;
        let mut resolution = f64::INFINITY;
        if direct >= SHIFT_RCOND_MIN {
            let e = LevelHamiltonian::new(&self.sys, gamma)?.eigenvalues()?;
            // its backward error eps ||H|| against the slowest frequency of interest
            resolution = f64::EPSILON * e.norm / self.slow;
            direct_scan = Some(classify(&e));
            if resolution.partial_cmp(&RESOLUTION_SPLIT) != Some(Ordering::Greater) {
                return Ok(direct_scan.expect("just made"));
            }
        }
        // the inverted system where G's shift is ill-conditioned or its slow band unresolved
        let inverted = match self.inverted() {
            Some(inv) => {
                let r = shift_rcond(gamma, &inv.sv_d, m, p);
                let wanted = (direct < SHIFT_RCOND_MIN && r > direct)
                    || (resolution > RESOLUTION_SPLIT && r >= SHIFT_RCOND_MIN);
                if wanted {
                    let alpha = inv.alpha;
                    let e = LevelHamiltonian::new(&inv.sys, gamma)?.eigenvalues()?;
                    let mut scan = classify(&e);
                    // nu -> w = alpha / nu; nu = 0 is w = infinity, where sigma = sigma_max(D)
                    // is below the level
                    let map = |v: &mut Vec<f64>| {
                        *v = v.iter().filter(|&&x| x > 0.0).map(|&x| alpha / x).collect();
                        v.sort_by(f64::total_cmp);
                    };
                    map(&mut scan.crossings);
                    map(&mut scan.near);
                    map(&mut scan.all);
                    scan.eig = scan
                        .eig
                        .iter()
                        .filter(|l| l.norm() > 0.0)
                        .map(|l| {
                            // w = alpha / nu, the ratio |Re| / |l| kept
                            let r = l.re.abs() / l.norm();
                            let w = alpha / l.im.abs().max(f64::MIN_POSITIVE);
                            c64::new(r * w, w)
                        })
                        .collect();
                    Some((scan, alpha))
                } else {
                    None
                }
            }
            None => None,
        };
        if direct_scan.is_none() && inverted.is_none() {
            // neither shift well conditioned: G's, the caller having raised the level
            let e = LevelHamiltonian::new(&self.sys, gamma)?.eigenvalues()?;
            direct_scan = Some(classify(&e));
        }
        Ok(match (direct_scan, inverted) {
            (Some(a), Some((b, split))) => a.merge(b, split),
            (Some(a), None) => a,
            (None, Some((b, _))) => b,
            (None, None) => unreachable!("one realisation is always scanned"),
        })
    }

    /// The largest singular value at or above the level: the midpoints of the intervals
    /// between consecutive crossings, then a local maximisation on each interval whose
    /// midpoint is above `gamma`, and the near-axis candidates. Returns the best `(sigma, w)`
    /// found (`sigma` may be below `gamma` when no interval is above it).
    fn best_above(&self, gamma: f64, scan: &Scan, gap: f64) -> Result<(f64, f64), LtiError> {
        let mut best = (f64::NEG_INFINITY, 0.0);
        for pair in scan.crossings.windows(2) {
            let (lo, hi) = (pair[0], pair[1]);
            if hi.partial_cmp(&lo) != Some(Ordering::Greater) {
                continue;
            }
            let mid = 0.5 * (lo + hi);
            let s = self.sigma(mid)?;
            let cand = if s > gamma {
                local_max(&self.fr, lo, hi, mid, s, gap)?
            } else {
                (s, mid)
            };
            if cand.0 > best.0 {
                best = cand;
            }
        }
        for &w in &scan.near {
            let s = self.sigma(w)?;
            if s > best.0 {
                best = (s, w);
            }
        }
        Ok(best)
    }
}

/// What the flat-peak guard found: the flat band it sampled (`None`: `sigma_max` is not flat
/// beside the peak, the guard did not run) and the best point above the lower bound in it.
#[derive(Debug, Clone, Copy)]
struct FlatGuard {
    band: Option<(f64, f64)>,
    witness: Option<(f64, f64)>,
}

impl FlatGuard {
    const NOT_FLAT: Self = Self {
        band: None,
        witness: None,
    };
}

impl Prepared {
    /// The flat-peak guard as the standalone level test runs it at a level whose scan shows
    /// no crossing (`best` the best evaluation of the scan's candidates, with its frequency): anchored at that
    /// candidate or at w = 0, whichever is higher, with the smallest pole modulus as the probe
    /// scale of a peak at w = 0. Returns the guard's band and a witness `sigma >= gamma` if one
    /// is found.
    fn level_guard(
        &self,
        gamma: f64,
        scan: &Scan,
        best: (f64, f64),
    ) -> Result<FlatGuard, LtiError> {
        let s0 = self.sigma(0.0)?;
        if s0 >= gamma {
            return Ok(FlatGuard {
                band: None,
                witness: Some((s0, 0.0)),
            });
        }
        self.level_guard_from(gamma, scan, best, s0)
    }

    /// [`Prepared::level_guard`] with `sigma_max(G(0)) = s0` already evaluated.
    fn level_guard_from(
        &self,
        gamma: f64,
        scan: &Scan,
        best: (f64, f64),
        s0: f64,
    ) -> Result<FlatGuard, LtiError> {
        let (lb, peak) = if best.0 > s0 { best } else { (s0, 0.0) };
        let g = self.flat_guard(gamma, lb, peak, scan, self.slow)?;
        Ok(FlatGuard {
            band: g.band,
            witness: g.witness.filter(|&(s, _)| s >= gamma),
        })
    }

    /// The flat-peak guard of a certification (module docs): where `sigma_max` stays within
    /// `FLAT_REL` of the lower bound `lb` at both probes beside the peak (0.7 and 1.4 times its
    /// frequency, or half and all of the smallest pole modulus for a peak at w = 0), the level
    /// test's eigenvalues in that flat band are not reliable (a nearly all-pass loop: the band's
    /// eigenvalues of H move far under rounding, and both the structured solver and the QR
    /// algorithm can miss a crossing there). The band's edges are found by steps of 2 from
    /// the peak while `sigma_max` stays within `FLAT_REL`; `sigma_max` is evaluated at
    /// `FLAT_SAMPLES` points spread over it (a band from w = 0: on a log grid of
    /// `FLAT_PER_OCTAVE` points an octave, with w = 0 and the probes) and at the frequencies of
    /// the level's eigenvalues inside it, and maximised locally from the best. Returns the band
    /// it sampled (none where `sigma_max` is not flat) and a point above `lb` if one is found.
    fn flat_guard(
        &self,
        gamma: f64,
        lb: f64,
        peak: f64,
        scan: &Scan,
        min_pole: f64,
    ) -> Result<FlatGuard, LtiError> {
        // a level well above the lower bound is not threatened by a hidden bump of a flat band
        if gamma > lb * (1.0 + FLAT_REL)
            || !peak.is_finite()
            || !(min_pole > 0.0 && min_pole.is_finite())
        {
            return Ok(FlatGuard::NOT_FLAT);
        }
        let floor = lb * (1.0 - FLAT_REL);
        let (p1, p2) = if peak > 0.0 {
            (0.7 * peak, 1.4 * peak)
        } else {
            (0.5 * min_pole, min_pole)
        };
        if self.sigma(p1)? < floor || self.sigma(p2)? < floor {
            return Ok(FlatGuard::NOT_FLAT);
        }
        // the band where sigma stays within FLAT_REL of lb, by steps of 2
        let mut lo = if peak > 0.0 { peak } else { 0.0 };
        if peak > 0.0 {
            for _ in 0..FLAT_STEPS {
                let w = lo / 2.0;
                if self.sigma(w)? < floor {
                    break;
                }
                lo = w;
            }
        }
        let mut hi = p2;
        for _ in 0..FLAT_STEPS {
            let w = hi * 2.0;
            if self.sigma(w)? < floor {
                break;
            }
            hi = w;
        }
        // uniform samples (in log scale over a band of more than a decade); a band from w = 0
        // on a log grid of FLAT_PER_OCTAVE points an octave from FLAT_OCTAVES_BELOW octaves
        // under the first probe, with w = 0 and both probes: a uniform grid from 0 spaces its
        // points by an eighth of the band, and a rise of the band below the slowest pole (the
        // sync100 closed loop's, 7.4e-8 above sigma_max(G(0)) at 0.26 rad/s, half its
        // smallest pole modulus) falls between them
        let mut points: Vec<f64> = if lo > 0.0 {
            let log = hi > 10.0 * lo;
            (0..=FLAT_SAMPLES)
                .map(|k| {
                    let t = k as f64 / FLAT_SAMPLES as f64;
                    if log {
                        lo * (hi / lo).powf(t)
                    } else {
                        lo + (hi - lo) * t
                    }
                })
                .collect()
        } else {
            let from = p1 / 2f64.powi(FLAT_OCTAVES_BELOW);
            let count = ((hi / from).log2() * FLAT_PER_OCTAVE as f64).ceil() as usize;
            let mut v: Vec<f64> = (0..=count.max(FLAT_SAMPLES))
                .map(|k| from * (hi / from).powf(k as f64 / count.max(FLAT_SAMPLES) as f64))
                .collect();
            v.extend([0.0, p1, p2]);
            v
        };
        // and the level's eigenvalues inside the band nearest the axis
        let mut inside: Vec<(f64, f64)> = scan
            .eig
            .iter()
            .filter(|l| l.im.abs() >= lo && l.im.abs() <= hi)
            .map(|l| (l.re.abs() / l.norm(), l.im.abs()))
            .collect();
        inside.sort_by(|a, b| a.0.total_cmp(&b.0));
        points.extend(inside.iter().take(FLAT_SAMPLES).map(|p| p.1));
        points.sort_by(f64::total_cmp);
        points.dedup();
        let values: Vec<f64> = points
            .iter()
            .map(|&w| self.sigma(w))
            .collect::<Result<_, _>>()?;
        let k = (0..points.len())
            .max_by(|&a, &b| values[a].total_cmp(&values[b]))
            .expect("the band has points");
        let band = Some((lo, hi));
        if values[k].partial_cmp(&lb) != Some(Ordering::Greater) {
            return Ok(FlatGuard {
                band,
                witness: None,
            });
        }
        let a = if k > 0 { points[k - 1] } else { points[k] };
        let b = if k + 1 < points.len() {
            points[k + 1]
        } else {
            points[k]
        };
        let best = if b > a {
            local_max(&self.fr, a, b, points[k], values[k], GUARD_GAP)?
        } else {
            (values[k], points[k])
        };
        Ok(FlatGuard {
            band,
            witness: Some(best),
        })
    }
}

impl Scan {
    /// G's scan (`self`) and the inverted system's (`other`) taken together, each trusted in
    /// its own band: G's crossings above `split` (the frequency scale between the fastest and
    /// the slowest poles), the inverted system's below it, where each eigenvalue problem's
    /// backward error is small against the frequencies. A crossing outside its realisation's
    /// band becomes a near-axis candidate (evaluated, never blocking a certificate).
    fn merge(mut self, other: Scan, split: f64) -> Scan {
        let (keep, moved): (Vec<f64>, Vec<f64>) = self.crossings.iter().partition(|&&w| w >= split);
        let (keep2, moved2): (Vec<f64>, Vec<f64>) =
            other.crossings.iter().partition(|&&w| w < split);
        self.crossings = keep;
        self.crossings.extend(keep2);
        self.crossings.sort_by(f64::total_cmp);
        self.near.extend(other.near);
        self.near.extend(moved);
        self.near.extend(moved2);
        self.near.sort_by(f64::total_cmp);
        self.all.extend(other.all);
        self.eig.extend(other.eig);
        self
    }
}

/// Splits a Hamiltonian spectrum into exact crossings and near-axis candidates.
fn classify(e: &HamiltonianEigenvalues) -> Scan {
    let crossings = e.imaginary();
    let mut near: Vec<f64> = e
        .half
        .iter()
        .filter(|l| l.re != 0.0 && l.re.abs() <= NEAR_AXIS * l.norm() && l.im >= 0.0)
        .map(|l| l.im)
        .collect();
    near.sort_by(f64::total_cmp);
    let all = e.half.iter().map(|l| l.im.abs()).collect();
    Scan {
        crossings,
        near,
        all,
        eig: e.half.clone(),
    }
}

/// The frequency-inverted system, or `None` when A is too close to singular to invert.
fn invert(sys: &StateSpace) -> Option<Inverted> {
    let n = sys.nstates();
    if n == 0 {
        return None;
    }
    let par = Parallelism::Auto.par(n);
    let ai = Lu::new(&sys.a, par).inverse();
    // refused where the inverse is not one to a few digits (A nearly singular)
    let mut res = mul(&sys.a, &ai, par);
    for i in 0..n {
        res[(i, i)] -= 1.0;
    }
    if !(all_finite(&ai) && norm1(&res) <= 1e-6) {
        return None;
    }
    // alpha: a frequency scale between the largest and the smallest (the 1-norms of A and of
    // its inverse); the spread ||A||_1 ||A^-1||_1 says how far apart they are
    let (na, nai) = (norm1(&sys.a), norm1(&ai));
    let alpha = (na / nai).sqrt();
    if !(alpha > 0.0 && alpha.is_finite()) {
        return None;
    }
    let aib = mul(&ai, &sys.b, par);
    let cai = mul(&sys.c, &ai, par);
    let a = Mat::from_fn(n, n, |i, j| alpha * ai[(i, j)]);
    let c = Mat::from_fn(cai.nrows(), n, |i, j| -alpha * cai[(i, j)]);
    let d = &sys.d - mul(&sys.c, &aib, par);
    let inv = StateSpace::new(a, aib, c, d).ok()?;
    let (inv, _) = balance_system(&inv);
    let sv_d = singular_values(inv.d.as_ref(), Parallelism::Auto.par(inv.ninputs())).ok()?;
    Some(Inverted {
        sys: inv,
        alpha,
        sv_d,
    })
}

/// The 1-norm of a matrix.
fn norm1(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| m.col_as_slice(j).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Brent's maximisation of `sigma_max(G(jw))` on `[lo, hi]` (parabolic interpolation through
/// the three best points, golden-section steps where the parabola is not trusted; Brent 1973,
/// *Algorithms for Minimization without Derivatives*, ch. 5), started at `(x0, f0)`. It stops
/// when the frequency is known to `LOCAL_REL_TOL |w|`, or earlier, once the parabola's
/// curvature `c` (`sigma ~ sigma* - c (w - w*)^2`) says that the frequency is known well enough
/// for the value to be within `gap / 100` relative of the maximum (`c dw^2`). Returns the best
/// point seen.
fn local_max(
    fr: &FrequencyResponse,
    lo: f64,
    hi: f64,
    x0: f64,
    f0: f64,
    gap: f64,
) -> Result<(f64, f64), LtiError> {
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let f = |w: f64| fr.sigma_max_at(w).map(|s| -s);
    let (mut a, mut b) = (lo, hi);
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let (mut fx, mut fw, mut fv) = (-f0, -f0, -f0);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..LOCAL_MAX_EVALS {
        let xm = 0.5 * (a + b);
        let mut tol1 = LOCAL_REL_TOL * x.abs() + 1e-300;
        // the curvature of the parabola through x, w, v (second divided difference of -sigma)
        if x != w && x != v && w != v {
            let c = ((fv - fx) / (v - x) - (fw - fx) / (w - x)) / (v - w);
            if c > 0.0 && c.is_finite() {
                let dw = (0.01 * gap * fx.abs() / c).sqrt();
                tol1 = tol1.max(0.5 * dw);
            }
        }
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // parabola through x, w, v
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if !(p.abs() >= (0.5 * q * etemp).abs() || p <= q * (a - x) || p >= q * (b - x)) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u)?;
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    Ok((-fx, x))
}

/// Lower-bound seeds: `w = 0`, and for the poles with the largest `|Im p| / |Re p|` (and the
/// Bruinsma-Steinbuch choice, the pole maximising `|Im p / (Re p |p|)|`, or the smallest
/// `|p|` if all are real) the frequencies `|Im p|` and `|p|`.
fn seed_frequencies(poles: &[c64]) -> Vec<f64> {
    let mut seeds = vec![0.0];
    let complex: Vec<&c64> = poles.iter().filter(|p| p.im > 0.0).collect();
    if complex.is_empty() {
        if let Some(p) = poles.iter().min_by(|x, y| x.norm().total_cmp(&y.norm())) {
            seeds.push(p.norm());
        }
    } else {
        let bs = complex.iter().max_by(|x, y| {
            let kx = (x.im / (x.re * x.norm())).abs();
            let ky = (y.im / (y.re * y.norm())).abs();
            kx.total_cmp(&ky)
        });
        if let Some(p) = bs {
            seeds.push(p.norm());
        }
        let mut ranked = complex.clone();
        ranked.sort_by(|x, y| (y.im / y.re.abs()).total_cmp(&(x.im / x.re.abs())));
        for p in ranked.iter().take(POLE_SEEDS) {
            seeds.push(p.im);
            seeds.push(p.norm());
        }
    }
    seeds
}

fn check_gap(rel_tol: f64) -> Result<(), LtiError> {
    if !(1e-14..=0.1).contains(&rel_tol) {
        return Err(LtiError::InvalidArgument {
            what: "rel_tol",
            value: rel_tol,
            expected: "a relative gap in [1e-14, 0.1]",
        });
    }
    Ok(())
}

impl StateSpace {
    /// The H-infinity norm as a certified interval with target relative gap 1e-10
    /// ([`HINF_TARGET_GAP`]; see [`StateSpace::hinf_norm_tol`]).
    pub fn hinf_norm(&self) -> Result<HinfNorm, LtiError> {
        self.hinf_norm_tol(HINF_TARGET_GAP)
    }

    /// The H-infinity norm of a stable system as an interval (module docs): `norm`, the
    /// attained lower bound, with its peak frequency, and `upper_bound`, certified by a
    /// structure-preserving level test, their relative gap at most `rel_tol` (in `[1e-14,
    /// 0.1]`) where the problem's conditioning allows it and the reason where not. Errors with
    /// [`LtiError::Unstable`] when a pole has `Re >= 0`.
    pub fn hinf_norm_tol(&self, rel_tol: f64) -> Result<HinfNorm, LtiError> {
        if self.nstates() == 0 || self.ninputs() == 0 || self.noutputs() == 0 {
            return self.hinf_norm_with_poles(&[], rel_tol);
        }
        let poles = self.poles()?;
        self.hinf_norm_with_poles(&poles, rel_tol)
    }

    /// [`StateSpace::hinf_norm_tol`] of a system whose poles the caller has already computed
    /// (by [`StateSpace::poles`]; `poles` must be all of them, as they decide stability and
    /// seed the lower bound): saves the eigenvalue problem of A where the caller checked
    /// stability itself, as hinfsyn's closed-loop verification does.
    pub fn hinf_norm_with_poles(&self, poles: &[c64], rel_tol: f64) -> Result<HinfNorm, LtiError> {
        self.hinf_norm_warm(poles, rel_tol, None)
    }

    /// [`StateSpace::hinf_norm_with_poles`] warm-started from an interval computed before on
    /// the same system (typically a coarser one, as hinfsyn's search computes): the earlier
    /// peak frequency seeds the lower bound (its `sigma_max` is re-evaluated here, so the lower
    /// bound stays attained), and the earlier certified upper bound is kept as an upper bound
    /// (a level at or above it is not tested again: it was certified on this system). Where the
    /// earlier interval's gap was within the flat-peak guard's reach (target gap at most 1e-4)
    /// and its attained value is the warm lower bound, the guard is not run again at that
    /// lower bound (it ran there, or the earlier call spent its guard budget; the standalone
    /// level test's guard still runs at the level returned as certified). The result is
    /// the same kind of certified interval: `lower_bound` attained, `upper_bound` certified.
    ///
    /// ```
    /// use faer::mat;
    /// use plumb_lti::StateSpace;
    ///
    /// // 1 / (s^2 + 0.2 s + 1): peak 1 / (2 zeta sqrt(1 - zeta^2)) at sqrt(1 - 2 zeta^2)
    /// let g = StateSpace::new(
    ///     mat![[0.0, 1.0], [-1.0, -0.2]],
    ///     mat![[0.0], [1.0]],
    ///     mat![[1.0, 0.0]],
    ///     mat![[0.0]],
    /// )?;
    /// let poles = g.poles()?;
    /// let coarse = g.hinf_norm_with_poles(&poles, 1e-4)?;
    /// let fine = g.hinf_norm_warm(&poles, 1e-10, Some(&coarse))?;
    /// let exact = 1.0 / (2.0 * 0.1 * (1.0f64 - 0.01).sqrt());
    /// assert!(fine.lower_bound <= exact * (1.0 + 1e-14) && exact <= fine.upper_bound);
    /// assert!(fine.rel_gap <= 1e-10 * (1.0 + 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn hinf_norm_warm(
        &self,
        poles: &[c64],
        rel_tol: f64,
        warm: Option<&HinfNorm>,
    ) -> Result<HinfNorm, LtiError> {
        self.norm_interval(poles, rel_tol, warm, f64::INFINITY)
    }

    /// [`StateSpace::hinf_norm_with_poles`] for a caller that needs a certified upper bound
    /// below `cap` only (hinfsyn's search, which keeps the lowest certified level): the
    /// iteration stops, with no certified upper bound (`upper_bound` infinite,
    /// [`GapLimit::AtCap`]), as soon as its next level would be at or above `cap`; below it the
    /// result is that of [`StateSpace::hinf_norm_with_poles`]. Each level above the lower
    /// bound is an eigenvalue problem of order `2 n`, so a nearly all-pass loop whose crossings
    /// stay unresolved over several tenfold widenings is given up at the cap.
    pub fn hinf_norm_below(
        &self,
        poles: &[c64],
        rel_tol: f64,
        cap: f64,
    ) -> Result<HinfNorm, LtiError> {
        self.norm_interval(poles, rel_tol, None, cap)
    }

    /// The interval of [`StateSpace::hinf_norm_warm`], stopped below `cap`
    /// ([`StateSpace::hinf_norm_below`]).
    fn norm_interval(
        &self,
        poles: &[c64],
        rel_tol: f64,
        warm: Option<&HinfNorm>,
        cap: f64,
    ) -> Result<HinfNorm, LtiError> {
        check_gap(rel_tol)?;
        if self.nstates() == 0 || self.ninputs() == 0 || self.noutputs() == 0 {
            let par = Parallelism::Auto.par(self.noutputs().max(self.ninputs()));
            let sv =
                singular_values(self.d.as_ref(), par).map_err(numerical("singular values of D"))?;
            return Ok(HinfNorm::exact(
                sv.first().copied().unwrap_or(0.0),
                0.0,
                rel_tol,
            ));
        }
        self.check_poles(poles, "H-infinity norm")?;
        let min_pole = poles.iter().map(|p| p.norm()).fold(f64::INFINITY, f64::min);
        let mut prep = Prepared::new(self, poles)?;
        // the initial lower bound
        let mut lb = prep.sv_d.first().copied().unwrap_or(0.0);
        let mut peak = f64::INFINITY;
        for w in seed_frequencies(poles) {
            let s = prep.sigma(w)?;
            if s > lb {
                lb = s;
                peak = w;
            }
        }
        // the earlier interval's peak (re-evaluated: the lower bound stays attained) and its
        // certified upper bound
        let mut known_upper = f64::INFINITY;
        let mut known_basis = UpperBoundBasis::None;
        let mut guarded = f64::NAN;
        if let Some(h) = warm {
            if h.peak_frequency.is_finite() && h.peak_frequency >= 0.0 {
                let s = prep.sigma(h.peak_frequency)?;
                if s > lb {
                    lb = s;
                    peak = h.peak_frequency;
                }
                // the lower bound the flat-peak guard last ran at, in the earlier call
                if s == h.norm && s == lb && h.target_gap <= FLAT_REL && h.upper_bound.is_finite() {
                    guarded = lb;
                }
            }
            if h.upper_bound.is_finite() && h.upper_bound >= lb {
                known_upper = h.upper_bound;
                known_basis = h.upper_bound_basis;
            }
        }
        if lb == 0.0 {
            return Ok(HinfNorm::exact(0.0, 0.0, rel_tol));
        }
        let mut gap = rel_tol;
        let mut limit: Option<GapLimit> = None;
        // the earlier certified upper bound, once the level to test reaches it
        let known = |lb: f64, peak: f64, iter: usize, limit: Option<GapLimit>| HinfNorm {
            norm: lb,
            peak_frequency: peak,
            upper_bound: known_upper,
            iterations: iter,
            lower_bound: lb,
            rel_gap: known_upper / lb - 1.0,
            target_gap: rel_tol,
            gap_limit: if known_upper > lb * (1.0 + rel_tol) {
                limit
            } else {
                None
            },
            upper_bound_basis: known_basis,
        };
        // no certified upper bound: the attained lower bound and why
        let uncertified = |lb: f64, peak: f64, iter: usize, gap_limit: Option<GapLimit>| HinfNorm {
            norm: lb,
            peak_frequency: peak,
            upper_bound: f64::INFINITY,
            iterations: iter,
            lower_bound: lb,
            rel_gap: f64::INFINITY,
            target_gap: rel_tol,
            gap_limit,
            upper_bound_basis: UpperBoundBasis::None,
        };
        // the level to test reached the caller's cap: no certified bound below it
        let at_cap = |lb: f64, peak: f64, iter: usize| {
            uncertified(lb, peak, iter, Some(GapLimit::AtCap { cap }))
        };
        // (the lower bound the flat-peak guard last ran at: once per lower bound)
        let mut guards = 0usize;
        let (m, p) = (self.ninputs(), self.noutputs());
        for iter in 1..=MAX_ITER {
            let mut gamma = lb * (1.0 + gap);
            // a shift too ill-conditioned on both realisations: the lowest level whose direct
            // shift is well conditioned (the inverted one is tried first at every level)
            let direct = shift_rcond(gamma, &prep.sv_d, m, p);
            let inverted = if direct < SHIFT_RCOND_MIN {
                prep.inverted()
                    .map_or(0.0, |inv| shift_rcond(gamma, &inv.sv_d, m, p))
            } else {
                0.0
            };
            if direct.max(inverted) < SHIFT_RCOND_MIN {
                let s1 = prep.sv_d[0];
                let smin = if m == p {
                    *prep.sv_d.last().unwrap()
                } else {
                    0.0
                };
                let r = SHIFT_RCOND_MIN * 1.01;
                let g = ((s1 * s1 - r * smin * smin) / (1.0 - r)).sqrt();
                limit = Some(GapLimit::IllConditionedShift {
                    rcond: direct.max(inverted),
                });
                gamma = gamma.max(g);
                gap = gap.max(gamma / lb - 1.0);
            }
            if gamma >= cap {
                return Ok(at_cap(lb, peak, iter - 1));
            }
            // (a lower bound above the earlier upper bound, by rounding: that bound is dropped)
            if gamma >= known_upper && lb <= known_upper {
                return Ok(known(lb, peak, iter - 1, limit));
            }
            let scan = prep.scan(gamma)?;
            let (best, w) = prep.best_above(gamma, &scan, gap)?;
            if best > lb {
                // a witness at or above gamma raises the lower bound; one below it (a local
                // maximum of an interval whose midpoint was above) still counts
                lb = best;
                peak = w;
            }
            if best >= gamma {
                continue;
            }
            if scan.crossings.is_empty() {
                let guard = if lb != guarded && guards < MAX_GUARDS {
                    guarded = lb;
                    guards += 1;
                    prep.flat_guard(gamma, lb, peak, &scan, min_pole)?
                } else {
                    FlatGuard::NOT_FLAT
                };
                if let Some((s, w)) = guard.witness {
                    // the flat band hides a higher point: no certificate at this level
                    lb = s;
                    peak = w;
                    continue;
                }
                // the certificate is the standalone level test's verdict at this very level
                // (its guard anchored at w = 0 as well, whatever the budget above): a witness
                // at or above gamma there means the eigenvalues missed a crossing
                let level = prep.level_guard(gamma, &scan, (best, w))?;
                if let Some((s, w)) = level.witness {
                    lb = s;
                    peak = w;
                    continue;
                }
                let rel_gap = gamma / lb - 1.0;
                return Ok(HinfNorm {
                    norm: lb,
                    peak_frequency: peak,
                    upper_bound: gamma,
                    iterations: iter,
                    lower_bound: lb,
                    rel_gap,
                    target_gap: rel_tol,
                    // the gap aimed at, not rel_gap (which rounds to a few ulps above it)
                    gap_limit: if gap > rel_tol { limit } else { None },
                    upper_bound_basis: UpperBoundBasis::of_level(level.band.or(guard.band)),
                });
            }
            // crossings, but no evaluation reaches the level: not resolved at this gap
            limit = Some(GapLimit::UnresolvedCrossings {
                rel_level: gamma / lb - 1.0,
            });
            gap *= GAP_GROWTH;
            if lb * (1.0 + gap) >= known_upper && lb <= known_upper {
                return Ok(known(lb, peak, iter, limit));
            }
            if gap > MAX_GAP {
                return Ok(uncertified(lb, peak, iter, limit));
            }
        }
        Ok(HinfNorm {
            norm: lb,
            peak_frequency: peak,
            upper_bound: f64::INFINITY,
            iterations: MAX_ITER,
            lower_bound: lb,
            rel_gap: f64::INFINITY,
            target_gap: rel_tol,
            gap_limit: Some(GapLimit::IterationBudget),
            upper_bound_basis: UpperBoundBasis::None,
        })
    }

    /// The structure-preserving level test `||G||_inf < gamma?` of a system known to be
    /// stable (the caller checks; poles are not computed here): `Below` is certified by H(gamma)
    /// having no imaginary eigenvalue (module docs, with the same fallback for an
    /// ill-conditioned shift), `Above` carries a witness `sigma_max(G(jw)) >= gamma`, and
    /// `Unresolved` says the level is within the test's resolution of the norm.
    pub fn hinf_level_test(&self, gamma: f64) -> Result<LevelTest, LtiError> {
        let poles = if self.nstates() > 0 {
            self.poles()?
        } else {
            Vec::new()
        };
        self.hinf_level_test_with_poles(gamma, &poles)
    }

    /// [`StateSpace::hinf_level_test`] of a system whose poles the caller has computed (all of
    /// them; stability is the caller's to check).
    pub fn hinf_level_test_with_poles(
        &self,
        gamma: f64,
        poles: &[c64],
    ) -> Result<LevelTest, LtiError> {
        if !(gamma.is_finite() && gamma > 0.0) {
            return Err(LtiError::InvalidArgument {
                what: "gamma",
                value: gamma,
                expected: "a positive finite level",
            });
        }
        if self.nstates() == 0 || self.ninputs() == 0 || self.noutputs() == 0 {
            let par = Parallelism::Auto.par(self.noutputs().max(self.ninputs()));
            let sv =
                singular_values(self.d.as_ref(), par).map_err(numerical("singular values of D"))?;
            let s = sv.first().copied().unwrap_or(0.0);
            return Ok(if s < gamma {
                LevelTest::Below {
                    basis: UpperBoundBasis::Exact,
                }
            } else {
                LevelTest::Above {
                    sigma: s,
                    frequency: f64::INFINITY,
                }
            });
        }
        if poles.len() != self.nstates() {
            return Err(LtiError::InvalidArgument {
                what: "poles",
                value: poles.len() as f64,
                expected: "all the poles of the system (one per state)",
            });
        }
        let mut prep = Prepared::new(self, poles)?;
        let s_d = prep.sv_d.first().copied().unwrap_or(0.0);
        if s_d.partial_cmp(&gamma) != Some(Ordering::Less) {
            return Ok(LevelTest::Above {
                sigma: s_d,
                frequency: f64::INFINITY,
            });
        }
        let s0 = prep.sigma(0.0)?;
        if s0.partial_cmp(&gamma) != Some(Ordering::Less) {
            return Ok(LevelTest::Above {
                sigma: s0,
                frequency: 0.0,
            });
        }
        let scan = prep.scan(gamma)?;
        let (best, w) = prep.best_above(gamma, &scan, GUARD_GAP)?;
        if best >= gamma {
            return Ok(LevelTest::Above {
                sigma: best,
                frequency: w,
            });
        }
        if !scan.crossings.is_empty() {
            let lb = if best > s0 { best } else { s0 };
            return Ok(LevelTest::Unresolved { best_sigma: lb });
        }
        let guard = prep.level_guard_from(gamma, &scan, (best, w), s0)?;
        match guard.witness {
            Some((s, w)) => Ok(LevelTest::Above {
                sigma: s,
                frequency: w,
            }),
            None => Ok(LevelTest::Below {
                basis: UpperBoundBasis::of_level(guard.band),
            }),
        }
    }

    /// Checks that `poles` are all the poles and in the open left half-plane.
    fn check_poles(&self, poles: &[c64], what: &'static str) -> Result<(), LtiError> {
        if poles.len() != self.nstates() {
            return Err(LtiError::InvalidArgument {
                what: "poles",
                value: poles.len() as f64,
                expected: "all the poles of the system (one per state)",
            });
        }
        let abscissa = poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
        if !crate::stable_abscissa(abscissa, self.a.as_ref()) {
            return Err(LtiError::Unstable {
                what,
                max_real_part: abscissa,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    /// The flat-peak guard at a level whose eigenvalues showed no crossing (an empty scan: what
    /// the structured eigenproblem of the sync100 closed loop gave at its returned upper bound,
    /// 7.4e-8 below a 30-digit sigma_max at 0.26 rad/s): the band `d + eps h(s)` in series
    /// with an all-pass of real poles from 0.1 to 1e6 rad/s, flat to 1e-7 over eight decades,
    /// its peak at w = 0 among the seeds but the gain `|d + eps h(jw)|` (closed form, swept
    /// densely) rising 1.9e-8 above it at 0.63 rad/s, under four octaves above the first probe
    /// (0.05 rad/s). A uniform grid from 0 over the band (to 6.6e3 rad/s) skipped the
    /// rise; the guard must return a witness at or above the level.
    #[test]
    fn flat_guard_finds_a_rise_that_a_uniform_grid_from_zero_skips() {
        let (d, eps, zeta) = (1.0, 1e-7, 0.3);
        let mut sys = StateSpace::new(
            mat![[0.0, 1.0], [-1.0, -2.0 * zeta]],
            mat![[0.0], [1.0]],
            mat![[eps, 0.0]],
            mat![[d]],
        )
        .unwrap();
        for i in 0..8 {
            let p = 0.1 * 1e7_f64.powf(i as f64 / 7.0);
            let ap = StateSpace::new(mat![[-p]], mat![[1.0]], mat![[-2.0 * p]], mat![[1.0]]);
            sys = sys.series(&ap.unwrap()).unwrap();
        }
        let gain = |w: f64| {
            let s = c64::new(0.0, w);
            (c64::new(d, 0.0) + c64::new(eps, 0.0) / (s * s + s * (2.0 * zeta) + 1.0)).norm()
        };
        let (peak, at) = (0..=20000)
            .map(|j| 2.0 * j as f64 / 20000.0)
            .map(|w| (gain(w), w))
            .fold((0.0, 0.0), |b, x| if x.0 > b.0 { x } else { b });
        let poles = sys.poles().unwrap();
        let prep = Prepared::new(&sys, &poles).unwrap();
        let s0 = prep.sigma(0.0).unwrap();
        assert!((s0 - gain(0.0)).abs() <= 1e-14, "{s0} vs {}", gain(0.0));
        let level = s0 * (1.0 + 1e-10);
        assert!(peak > level * (1.0 + 1e-8), "{peak} at {at}");
        let empty = Scan {
            crossings: Vec::new(),
            near: Vec::new(),
            all: Vec::new(),
            eig: Vec::new(),
        };
        let guard = prep.level_guard(level, &empty, (s0, 0.0)).unwrap();
        assert!(guard.band.is_some(), "the band is flat");
        let (s, w) = guard
            .witness
            .expect("the guard finds the rise above the level");
        assert!(
            s >= level && s <= peak * (1.0 + 1e-13),
            "{s} at {w}; sweep {peak} at {at}"
        );
        assert!(peak - s <= 1e-12 * peak, "{s} at {w}; sweep {peak} at {at}");
    }

    /// Two lightly damped modes in series with a feedthrough: the norm with the poles given
    /// is the norm computed from scratch, and against the closed form of the dominant peak
    /// and a dense sweep; the interval is certified to its 1e-10 target; an incomplete pole
    /// list is a typed error.
    #[test]
    fn norm_with_given_poles_matches_and_checks_the_count() {
        let (z1, w1) = (0.002_f64, 3.0_f64);
        let sys = StateSpace::new(
            mat![
                [0.0, 1.0, 0.0, 0.0],
                [-w1 * w1, -2.0 * z1 * w1, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, -400.0, -4.0]
            ],
            mat![[0.0], [w1 * w1], [0.0], [1.0]],
            mat![[1.0, 0.0, 1.0, 0.0]],
            mat![[0.0]],
        )
        .unwrap();
        let poles = sys.poles().unwrap();
        let a = sys.hinf_norm().unwrap();
        let b = sys.hinf_norm_with_poles(&poles, 1e-10).unwrap();
        assert_eq!(a, b);
        assert!(
            a.gap_limit.is_none() && a.rel_gap <= 1e-10 * (1.0 + 1e-6),
            "{a:?}"
        );
        assert_eq!(a.lower_bound, a.norm);
        // a resonant peak, not a flat band: the bound is the level test's proof
        assert_eq!(a.upper_bound_basis, UpperBoundBasis::LevelTest);
        // the second mode adds at most |1 / (400 - w^2 + 4 j w)| ~ 1 / 391 at w ~ 3
        let single = 1.0 / (2.0 * z1 * (1.0 - z1 * z1).sqrt());
        assert!(
            (a.norm - single).abs() <= 2e-3 * single,
            "{} vs {single}",
            a.norm
        );
        let sweep = (0..20001)
            .map(|k| w1 * (0.99 + 0.02 * k as f64 / 20000.0))
            .map(|w| sys.sigma_max_at(w).unwrap())
            .fold(0.0, f64::max);
        assert!(a.norm >= sweep * (1.0 - 1e-12) && a.upper_bound >= sweep);
        assert!(matches!(
            sys.hinf_norm_with_poles(&poles[..3], 1e-9),
            Err(LtiError::InvalidArgument { what: "poles", .. })
        ));
    }

    /// A flat band with no hidden rise: `1 + eps / (s + 1)` (peak `1 + eps` at w = 0, falling
    /// monotonically) in series with an all-pass of real poles from 0.1 to 1e6 rad/s, flat to
    /// 1e-7 over eight decades. The interval holds the closed-form norm `1 + eps`, and its upper
    /// bound says it rests on the flat band's sampling, not on a proof; `1 + 1 / (s + 1)` (norm
    /// 2 at w = 0, not flat) is certified by the level test alone.
    #[test]
    fn a_flat_band_bound_says_it_rests_on_sampling() {
        let eps = 1e-7;
        let mut sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[eps]], mat![[1.0]]).unwrap();
        for i in 0..8 {
            let p = 0.1 * 1e7_f64.powf(i as f64 / 7.0);
            let ap = StateSpace::new(mat![[-p]], mat![[1.0]], mat![[-2.0 * p]], mat![[1.0]]);
            sys = sys.series(&ap.unwrap()).unwrap();
        }
        let exact = 1.0 + eps;
        let a = sys.hinf_norm().unwrap();
        assert!(
            a.norm <= exact * (1.0 + 1e-15) && a.norm >= exact * (1.0 - 1e-14),
            "{a:?}"
        );
        assert!(a.upper_bound >= exact, "{a:?}");
        assert!(
            matches!(a.upper_bound_basis, UpperBoundBasis::FlatBandSampling { low, high }
                if low == 0.0 && high > 1e3),
            "{:?}",
            a.upper_bound_basis
        );
        assert!(!a.upper_bound_basis.is_proof());
        // the standalone level test at the certified level says the same
        assert!(matches!(
            sys.hinf_level_test(a.upper_bound).unwrap(),
            LevelTest::Below {
                basis: UpperBoundBasis::FlatBandSampling { .. }
            }
        ));
        let steep = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
        let b = steep.hinf_norm().unwrap();
        assert!((b.norm - 2.0).abs() <= 1e-15, "{b:?}");
        assert_eq!(b.upper_bound_basis, UpperBoundBasis::LevelTest);
        let gain = StateSpace::new(
            Mat::zeros(0, 0),
            Mat::zeros(0, 1),
            Mat::zeros(1, 0),
            mat![[2.0]],
        )
        .unwrap();
        let g = gain.hinf_norm().unwrap();
        assert_eq!((g.norm, g.upper_bound_basis), (2.0, UpperBoundBasis::Exact));
    }
}
