//! Modal analysis of (K, M) and the modal damping ratios of C.

use faer::Mat;
use plumb_dense::{mul, Parallelism};

use crate::StructureError;

/// Modal data of a building, modes in ascending frequency (mode 1 first).
///
/// References: Chopra, *Dynamics of Structures*, 4th ed., sections 10.2-10.6 (modes, mass
/// normalisation), 13.2 (participation factor Gamma_n = phi_n' M 1 / phi_n' M phi_n, effective
/// modal mass M_n* = Gamma_n^2 phi_n' M phi_n; with mass-normalised phi both simplify to the
/// forms below and sum_n M_n* = 1' M 1, eq. 13.2.15).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalData {
    /// Natural frequencies w_n (rad/s), ascending.
    pub frequencies_rad_s: Vec<f64>,
    /// Mode shapes as columns (n x n), mass-normalised (Phi' M Phi = I), each with its roof
    /// (last floor) component positive.
    pub shapes: Mat<f64>,
    /// Participation factors Gamma_n = phi_n' M 1 (kg^1/2 with mass-normalised shapes).
    pub participation: Vec<f64>,
    /// Effective modal masses Gamma_n^2 (kg); they sum to the total mass.
    pub effective_mass: Vec<f64>,
    /// Modal damping ratios of the current C: phi_n' C phi_n / (2 w_n). For non-classical C
    /// these are the diagonal of the modal damping matrix (off-diagonal coupling ignored).
    pub damping_ratios: Vec<f64>,
}

impl ModalData {
    /// Number of modes.
    pub fn nmodes(&self) -> usize {
        self.frequencies_rad_s.len()
    }
    /// Natural frequencies in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.frequencies_rad_s
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }
    /// Natural periods (s).
    pub fn periods_s(&self) -> Vec<f64> {
        self.frequencies_rad_s
            .iter()
            .map(|w| 2.0 * std::f64::consts::PI / w)
            .collect()
    }
    /// Damped frequencies w_n sqrt(1 - zeta_n^2) (rad/s) of the modal ratios (0 where
    /// zeta_n >= 1).
    pub fn damped_frequencies_rad_s(&self) -> Vec<f64> {
        self.frequencies_rad_s
            .iter()
            .zip(&self.damping_ratios)
            .map(|(w, z)| w * (1.0 - z * z).max(0.0).sqrt())
            .collect()
    }
}

impl crate::Building {
    /// Modal analysis of (K, M) (Cholesky reduction to a standard symmetric eigenproblem), the
    /// participation factors `Gamma_n = phi_n' M r` of the ground influence vector r (their
    /// squares, the effective masses, sum to `r' M r`: Chopra eq. 13.2.15) and the modal damping
    /// ratios of the current C. Shapes have their top floor's displacement positive.
    pub fn modal(&self) -> Result<ModalData, StructureError> {
        let n = self.ndof();
        let (w, phi) = self.eigen()?;
        let par = Parallelism::Auto.par(n);
        let mphi = mul(&self.m, &phi, par);
        let cphi = mul(&self.c, &phi, par);
        let participation: Vec<f64> = (0..n)
            .map(|p| (0..n).map(|r| mphi[(r, p)] * self.r[r]).sum())
            .collect();
        let effective_mass = participation.iter().map(|g| g * g).collect();
        let damping_ratios = (0..n)
            .map(|p| {
                let c: f64 = (0..n).map(|r| phi[(r, p)] * cphi[(r, p)]).sum();
                c / (2.0 * w[p])
            })
            .collect();
        Ok(ModalData {
            frequencies_rad_s: w,
            shapes: phi,
            participation,
            effective_mass,
            damping_ratios,
        })
    }
}
