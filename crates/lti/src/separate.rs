//! Additive decomposition of a system by its poles, `G = G1 + G2`, and the residualisation of
//! fast modes.
//!
//! The state matrix (after the diagonal state balancing of [`crate::balance::balance_system`])
//! is brought to real Schur form `A = Z T Z'` with the selected eigenvalues first (plumb-riccati's
//! ordered Schur form), `T = [T11 T12; 0 T22]`, and block-diagonalised by the solution X of the
//! Sylvester equation `T11 X - X T22 + T12 = 0` (unique because the two blocks share no
//! eigenvalue): with `W = [I X; 0 I]`, `W^-1 T W = diag(T11, T22)` (Golub and Van Loan,
//! *Matrix Computations*, 4th ed., sec. 7.6.3, "block diagonalization"). In the coordinates
//! `x = Z W xi`, with `Z'B = [B1; B2]` and `C Z = [C1 C2]`,
//!
//! ```text
//!   G1 = (T11, B1 - X B2, C1, D),    G2 = (T22, B2, C1 X + C2, 0).
//! ```
//!
//! This is MATLAB's `stabsep` / `freqsep`. `||X||` measures how close the two groups of
//! modes are to being coupled (the condition of the split); it is returned.
//!
//! Residualising the fast part `G2` (all its poles of modulus above a cut-off) replaces it by
//! its DC gain `-C2~ T22^-1 B2`: the singular-perturbation approximation of the fast modes
//! (Kokotovic, Khalil and O'Reilly, *Singular Perturbation Methods in Control*, 1986, ch. 2;
//! MATLAB `modred(..., 'MatchDC')` on the modal coordinates), which keeps the DC gain exactly
//! and changes the response below the cut-off by terms of order `|s| / |lambda_fast|`.

use faer::Mat;
use plumb_dense::{fro, inverse_checked, max_abs, mul, Parallelism};

use crate::balance::balance_system;
use crate::poles::STABILITY_MARGIN;
use crate::{LtiError, StateSpace};

/// `G = selected + rest`, from [`StateSpace::stabsep`] or [`StateSpace::freqsep`].
#[derive(Debug, Clone, PartialEq)]
pub struct Separation {
    /// The part with the selected poles; it carries the feedthrough D.
    pub selected: StateSpace,
    /// The part with the other poles; zero feedthrough.
    pub rest: StateSpace,
    /// Frobenius norm of the Sylvester solution X that decouples the two parts (in the
    /// balanced Schur coordinates): large when the two groups of modes are nearly coupled.
    pub coupling: f64,
}

/// The fast modes of a system residualised by [`StateSpace::residualise_fast`].
#[derive(Debug, Clone, PartialEq)]
pub struct Residualised {
    /// The slow part with the fast part's DC gain added to its feedthrough.
    pub system: StateSpace,
    /// Number of states removed.
    pub removed: usize,
    /// The poles removed.
    pub removed_poles: Vec<faer::c64>,
    /// As [`Separation::coupling`].
    pub coupling: f64,
}

fn numerical(what: &'static str) -> impl Fn(plumb_riccati::RiccatiError) -> LtiError {
    move |e| LtiError::Numerical {
        what,
        detail: e.to_string(),
    }
}

impl StateSpace {
    /// Splits the system as `G = G1 + G2`, `G1` holding the poles for which `select(re, im)`
    /// holds (and the feedthrough), `G2` the others; see the module documentation. Input
    /// and output names are kept on both parts.
    pub fn separate(&self, select: impl Fn(f64, f64) -> bool) -> Result<Separation, LtiError> {
        let n = self.nstates();
        let (m, p) = (self.ninputs(), self.noutputs());
        let par = Parallelism::Auto.par(n);
        let (bal, _) = balance_system(self);
        let mut schur = plumb_riccati::schur::real_schur(bal.a.as_ref())
            .map_err(numerical("real Schur form"))?;
        let k = plumb_riccati::schur::reorder(&mut schur, &select)
            .map_err(numerical("ordering of the Schur form"))?;
        let z = &schur.z;
        let t = &schur.t;
        let zb = mul(z.transpose(), &bal.b, par);
        let cz = mul(&bal.c, z, par);
        let t11 = t.as_ref().submatrix(0, 0, k, k).to_owned();
        let t22 = t.as_ref().submatrix(k, k, n - k, n - k).to_owned();
        let t12 = t.as_ref().submatrix(0, k, k, n - k).to_owned();
        let neg_t22 = Mat::from_fn(n - k, n - k, |i, j| -t22[(i, j)]);
        let x = if k == 0 || k == n {
            Mat::zeros(k, n - k)
        } else {
            plumb_riccati::sylvester(t11.as_ref(), neg_t22.as_ref(), t12.as_ref())
                .map_err(numerical("Sylvester equation decoupling the two parts"))?
        };
        let b1 = zb.as_ref().subrows(0, k).to_owned();
        let b2 = zb.as_ref().subrows(k, n - k).to_owned();
        let c1 = cz.as_ref().subcols(0, k).to_owned();
        let c2 = cz.as_ref().subcols(k, n - k).to_owned();
        let b1x = &b1 - &mul(&x, &b2, par);
        let c2x = &mul(&c1, &x, par) + &c2;
        let name = |s: StateSpace| {
            s.with_input_names(self.input_names.clone())
                .and_then(|s| s.with_output_names(self.output_names.clone()))
        };
        let selected = name(StateSpace::new(t11, b1x, c1, self.d.clone())?)?;
        let rest = name(StateSpace::new(t22, b2, c2x, Mat::zeros(p, m))?)?;
        Ok(Separation {
            selected,
            rest,
            coupling: fro(&x),
        })
    }

    /// MATLAB's `stabsep`: `G = stable + antistable`, the first part with the poles that
    /// plumb's stability rule ([`crate::stable_abscissa`]) calls stable (and D), the second
    /// with the others (imaginary-axis poles included).
    pub fn stabsep(&self) -> Result<Separation, LtiError> {
        let threshold = -STABILITY_MARGIN * max_abs(&self.a);
        self.separate(|re, _| re < threshold)
    }

    /// MATLAB's `freqsep`: `G = slow + fast`, the slow part with the poles of modulus at most
    /// `cutoff` rad/s (and D), the fast part with the others.
    pub fn freqsep(&self, cutoff: f64) -> Result<Separation, LtiError> {
        check_cutoff(cutoff)?;
        self.separate(|re, im| re.hypot(im) <= cutoff)
    }

    /// Residualises the modes of modulus above `cutoff` rad/s: the slow part of
    /// [`StateSpace::freqsep`] with the fast part's DC gain added to D (see the module
    /// documentation). The DC gain is kept exactly; a system without fast modes comes back
    /// unchanged (`removed = 0`).
    pub fn residualise_fast(&self, cutoff: f64) -> Result<Residualised, LtiError> {
        check_cutoff(cutoff)?;
        let fast_poles: Vec<faer::c64> = self
            .poles()?
            .into_iter()
            .filter(|z| z.norm() > cutoff)
            .collect();
        if fast_poles.is_empty() {
            return Ok(Residualised {
                system: self.clone(),
                removed: 0,
                removed_poles: Vec::new(),
                coupling: 0.0,
            });
        }
        let sep = self.freqsep(cutoff)?;
        let fast = &sep.rest;
        let nf = fast.nstates();
        let par = Parallelism::Auto.par(nf);
        // DC gain of the fast part: -C2 T22^-1 B2 (T22 has no eigenvalue near zero).
        let t22_inv = inverse_checked(&fast.a, "fast block of the state matrix", par)?;
        let mut slow = sep.selected;
        slow.d = &slow.d - &mul(&fast.c, mul(&t22_inv, &fast.b, par), par);
        Ok(Residualised {
            system: slow,
            removed: nf,
            removed_poles: fast_poles,
            coupling: sep.coupling,
        })
    }
}

fn check_cutoff(cutoff: f64) -> Result<(), LtiError> {
    if !(cutoff.is_finite() && cutoff > 0.0) {
        return Err(LtiError::InvalidArgument {
            what: "cutoff",
            value: cutoff,
            expected: "a finite frequency > 0 (rad/s)",
        });
    }
    Ok(())
}
