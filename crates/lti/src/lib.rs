//! plumb-lti: continuous-time state-space systems on faer.
//!
//! `StateSpace { a, b, c, d }` with named inputs and outputs, the partition of a generalised
//! plant (w, u -> z, y), interconnections (series, parallel, feedback, lower and upper LFT,
//! selection), poles, the matrix exponential ([`expm`], Al-Mohy & Higham 2009), zero- and
//! first-order-hold and Tustin discretisation (and the [`DigitalController`] built from
//! them, with its sampled closed loop judged in discrete time, [`SampledClosedLoop`]), the frequency response, the H2 and H-infinity norms (Bruinsma-Steinbuch 1990), the
//! additive split by poles (`stabsep`, `freqsep`, `residualise_fast`) and balanced reduction
//! (`hsvd`, `balred`: square-root truncation and singular-perturbation approximation, with
//! the error bound), and block diagonalisation by well-conditioned similarity
//! ([`bdschur`], Bavely-Stewart 1979).
//!
//! With the `nalgebra` feature, `nalgebra_interop` converts matrices both ways.
//!
//! ```
//! use faer::mat;
//! use plumb_lti::StateSpace;
//!
//! // a lightly damped mode wn^2 / (s^2 + 2 zeta wn s + wn^2), zeta = 0.01, wn = 2 rad/s
//! let (zeta, wn) = (0.01_f64, 2.0_f64);
//! let sys = StateSpace::new(
//!     mat![[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]],
//!     mat![[0.0], [wn * wn]],
//!     mat![[1.0, 0.0]],
//!     mat![[0.0]],
//! )?;
//! let h = sys.hinf_norm()?;
//! let exact = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
//! assert!((h.norm - exact).abs() < 1e-9 * exact);
//! let foh = sys.c2d_foh(0.01)?; // x[k+1] = phi x[k] + gamma0 u[k] + gamma1 u[k+1]
//! assert_eq!(foh.phi.nrows(), 2);
//! # Ok::<(), plumb_lti::LtiError>(())
//! ```

pub mod balance;
mod balred;
mod bdschur;
mod digital;
mod discretise;
mod error;
mod expm;
mod freq;
mod h2;
mod hinf;
mod interconnect;
#[cfg(feature = "nalgebra")]
pub mod nalgebra_interop;
mod plant;
mod poles;
mod sampled;
mod separate;
mod statespace;
mod wellposed;

pub use balred::{Balred, BalredMethod, Hsv, ReducedOrder};
pub use bdschur::{bdschur, bdschur_with, BdschurOptions, BlockDiagonal};
pub use digital::{DigitalController, Discretisation};
pub use discretise::{Discrete, Foh};
pub use error::LtiError;
pub use expm::expm;
pub use freq::FrequencyResponse;
pub use hinf::{GapLimit, HinfNorm, LevelHamiltonian, LevelTest, UpperBoundBasis, HINF_TARGET_GAP};
pub use plant::Partitioned;
pub use poles::{stable_abscissa, STABILITY_MARGIN};
pub use sampled::{check_record_duration, stable_radius, SampledClosedLoop};
pub use separate::{Residualised, Separation};
pub use statespace::{ss, StateSpace};
pub use wellposed::{loop_rcond, well_posed_loop, WELL_POSED_RCOND};
