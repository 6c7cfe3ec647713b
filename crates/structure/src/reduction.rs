//! Model reduction for design: modal truncation of a [`Building`] with an a-priori bound on the
//! error (plumb-lti's `StateSpace::balred` reduces any [`crate::StructuralModel`]'s systems
//! further, with its own bound).

use faer::Mat;

use plumb_dense::{mul, Llt, Parallelism};

use crate::{Building, Floor, StructureError};

/// A modal truncation of a [`Building`]: the first `modes` modes as a building of its own
/// (modal coordinates: M = I, K = diag(w^2), C = Phi_r' C Phi_r, r = Phi_r' M r, the floors
/// `W Phi_r`), and bounds on the H-infinity norm of the error.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalTruncation {
    /// The reduced building (its degrees of freedom `mode1`, `mode2`, ...).
    pub building: Building,
    /// Modes kept.
    pub modes: usize,
    /// Sum of the kept effective masses over `r' M r`.
    pub mass_ratio: f64,
    /// `||G - G_r||_inf` bound for ground acceleration (m/s^2) to floor displacements (m).
    pub bound_ground_to_displacement: f64,
    /// The same bound for floor forces (N, one per floor) to floor displacements (m).
    pub bound_force_to_displacement: f64,
}

/// `max_w 1 / |w_n^2 - w^2 + 2 j zeta w_n w|`: `1 / (2 zeta w_n^2 sqrt(1 - zeta^2))` for
/// `zeta < 1/sqrt(2)`, else `1 / w_n^2` (the static value; Chopra, eq. 3.2.15).
fn peak_gain(w: f64, zeta: f64) -> f64 {
    if zeta < std::f64::consts::FRAC_1_SQRT_2 {
        1.0 / (2.0 * zeta.max(0.0) * w * w * (1.0 - zeta * zeta).sqrt())
    } else {
        1.0 / (w * w)
    }
}

impl Building {
    /// Keeps the first `modes` modes (1 <= modes <= n). The damping must be classical
    /// (`C M^-1 K` symmetric to 1e-9, Caughey & O'Kelly 1965), so that the discarded modes are
    /// decoupled from the kept ones and the error is their sum; each discarded mode n adds at
    /// most `||W phi_n|| |b_n| peak_gain(w_n, zeta_n)` to it (the triangle inequality; `b_n` the
    /// mode's input: `Gamma_n` for the ground, `||W phi_n||` for unit floor forces), which the
    /// bounds sum. The reduced building's floors do not satisfy `W r = 1` exactly (the missing
    /// mass of the discarded modes); its model takes them as they are.
    ///
    /// ```
    /// let b = plumb_structure::presets::benchmark20_building()?;
    /// let t = b.modal_truncation(20)?;
    /// assert_eq!(t.building.ndof(), 20);
    /// // the first 20 modes carry most of the seismic mass
    /// assert!(t.mass_ratio > 0.9);
    /// // the kept modes' frequencies are the full model's (to rounding: two eigensolves)
    /// let (w, w_full) = (t.building.natural_frequencies()?[0], b.natural_frequencies()?[0]);
    /// assert!((w - w_full).abs() <= 1e-12 * w_full);
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    #[allow(clippy::needless_range_loop)]
    pub fn modal_truncation(&self, modes: usize) -> Result<ModalTruncation, StructureError> {
        let n = self.ndof();
        if modes == 0 || modes > n {
            return Err(StructureError::Mode {
                what: "modal truncation",
                mode: modes,
                nmodes: n,
            });
        }
        let par = Parallelism::Auto.par(n);
        // Caughey's condition on C M^-1 K
        let llt = Llt::new(self.m.as_ref(), "M", par)?;
        let y = mul(&self.c, llt.solve(&self.k), par);
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for j in 0..n {
            for i in 0..n {
                num += (y[(i, j)] - y[(j, i)]).powi(2);
                den += y[(i, j)].powi(2);
            }
        }
        let asym = if den > 0.0 {
            (num / (2.0 * den)).sqrt()
        } else {
            0.0
        };
        if asym > 1e-9 {
            return Err(StructureError::NonClassicalDamping {
                what: "modal truncation",
                coupling: asym,
            });
        }
        let modal = self.modal()?;
        let phi = &modal.shapes;
        let w = &modal.frequencies_rad_s;
        let wmap = mul(self.floor_map(), phi, par); // floors x modes
        let col_norm = |c: usize| {
            (0..self.nfloors())
                .map(|i| wmap[(i, c)].powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (mut bg, mut bf) = (0.0, 0.0);
        for c in modes..n {
            let g = peak_gain(w[c], modal.damping_ratios[c]);
            let wn = col_norm(c);
            bg += wn * modal.participation[c].abs() * g;
            bf += wn * wn * g;
        }
        let phir = Mat::from_fn(n, modes, |i, j| phi[(i, j)]);
        let cphi = mul(&self.c, &phir, par);
        let cr = mul(phir.transpose(), &cphi, par);
        let mr = Mat::from_fn(modes, modes, |i, j| if i == j { 1.0 } else { 0.0 });
        let kr = Mat::from_fn(modes, modes, |i, j| if i == j { w[i] * w[i] } else { 0.0 });
        let rr: Vec<f64> = modal.participation[..modes].to_vec();
        let floors: Vec<Floor> = self
            .floors
            .iter()
            .enumerate()
            .map(|(i, f)| {
                Floor::weighted(
                    f.name.clone(),
                    (0..modes).map(|c| (c, wmap[(i, c)])).collect(),
                )
            })
            .collect();
        let mut b = Building::new(mr, kr, rr, floors, &self.heights)?
            .with_base_shear_masses(&self.base_shear_masses)?
            .with_dof_names((1..=modes).map(|i| format!("mode{i}")))?;
        b.c = plumb_dense::symmetrise(cr.as_ref());
        b.modal_basis = true;
        let total: f64 = modal.effective_mass.iter().sum();
        let kept: f64 = modal.effective_mass[..modes].iter().sum();
        Ok(ModalTruncation {
            building: b,
            modes,
            mass_ratio: kept / total,
            bound_ground_to_displacement: bg,
            bound_force_to_displacement: bf,
        })
    }
}
