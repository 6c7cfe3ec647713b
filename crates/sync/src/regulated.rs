//! The regulated outputs z = C1 x + D12 u of a generalised plant, for a building state
//! x = [q; q'] (q the n floor displacements relative to the ground, q' their velocities).

use faer::Mat;
use plumb_dense::{check_shape, singular_values, Parallelism};

use crate::{coupling_matrix, drift_operator, Alpha, SyncError};

#[derive(Debug, Clone)]
struct Block {
    names: Vec<String>,
    c: Mat<f64>,
    d: Mat<f64>,
    dg: Mat<f64>,
}

/// Builder of regulated outputs. Rows are appended in call order. Errors (bad weight, alpha or
/// shape) are kept and reported by [`RegulatedOutputs::build`].
///
/// The seed preset (docs/SEED.md): `RegulatedOutputs::new(5, 5).coupled_error(Alpha::Scalar(1.0),
/// 100.0).effort(1.0)` gives z = [100 (I + T) q; 1.0 u]. On two floors:
///
/// ```
/// use plumb_sync::{Alpha, RegulatedOutputs};
///
/// let reg = RegulatedOutputs::new(2, 2)
///     .coupled_error(Alpha::Scalar(1.0), 100.0)
///     .effort(1.0)
///     .build()?;
/// // x = [q1, q2, q1', q2'], u = [u1, u2]
/// let (x, u) = ([0.01, 0.03, 0.5, -0.5], [2.0, -1.0]);
/// let z: Vec<f64> = (0..reg.nz())
///     .map(|i| {
///         (0..4).map(|j| reg.c1[(i, j)] * x[j]).sum::<f64>()
///             + (0..2).map(|j| reg.d12[(i, j)] * u[j]).sum::<f64>()
///     })
///     .collect();
/// // 100 (q + T q) = 100 [2 q1, 2 q2 - q1], then the efforts
/// let exact = [2.0, 100.0 * (2.0 * 0.03 - 0.01), 2.0, -1.0];
/// assert!(z.iter().zip(exact).all(|(a, b)| (a - b).abs() < 1e-12));
/// assert!(reg.d12_full_column_rank());
/// # Ok::<(), plumb_sync::SyncError>(())
/// ```
#[derive(Debug, Clone)]
pub struct RegulatedOutputs {
    nfloors: usize,
    ncontrols: usize,
    blocks: Vec<Block>,
    error: Option<SyncError>,
}

/// Regulated outputs: z = C1 x + D11g a_g + D12 u, with row names.
#[derive(Debug, Clone, PartialEq)]
pub struct Regulated {
    /// nz x 2n.
    pub c1: Mat<f64>,
    /// nz x nu.
    pub d12: Mat<f64>,
    /// nz x 1: direct feed of the ground acceleration (zero unless
    /// [`RegulatedOutputs::acceleration_with_ground`] gave one).
    pub d11_ground: Mat<f64>,
    /// One name per row.
    pub names: Vec<String>,
}

impl RegulatedOutputs {
    /// A builder for a building of `nfloors` floors (state 2 nfloors) with `ncontrols` controls.
    pub fn new(nfloors: usize, ncontrols: usize) -> Self {
        Self {
            nfloors,
            ncontrols,
            blocks: Vec::new(),
            error: if nfloors == 0 {
                Some(SyncError::Empty {
                    what: "number of floors",
                })
            } else {
                None
            },
        }
    }

    fn fail(mut self, e: SyncError) -> Self {
        if self.error.is_none() {
            self.error = Some(e);
        }
        self
    }

    fn check_weight(weight: f64, what: &'static str) -> Result<(), SyncError> {
        if !weight.is_finite() {
            return Err(SyncError::NonFinite { what });
        }
        if weight < 0.0 {
            return Err(SyncError::NegativeWeight {
                what,
                value: weight,
            });
        }
        Ok(())
    }

    /// Appends rows `weight * [p 0] x` for an n x n matrix p on the displacements.
    fn on_displacement(self, what: &'static str, weight: f64, p: Mat<f64>, prefix: &str) -> Self {
        if let Err(e) = Self::check_weight(weight, what) {
            return self.fail(e);
        }
        let n = self.nfloors;
        let c = Mat::from_fn(
            n,
            2 * n,
            |i, j| if j < n { weight * p[(i, j)] } else { 0.0 },
        );
        let names = (1..=n).map(|i| format!("{prefix}{i}")).collect();
        let nu = self.ncontrols;
        self.push(names, c, Mat::zeros(n, nu), Mat::zeros(n, 1))
    }

    fn push(mut self, names: Vec<String>, c: Mat<f64>, d: Mat<f64>, dg: Mat<f64>) -> Self {
        if self.error.is_none() {
            self.blocks.push(Block { names, c, d, dg });
        }
        self
    }

    /// weight * q (rows `z_disp_floor<i>`, 1/m times weight units).
    pub fn displacement(self, weight: f64) -> Self {
        let n = self.nfloors;
        let p = Mat::identity(n, n);
        self.on_displacement("displacement", weight, p, "z_disp_floor")
    }

    /// weight * T q, the story drifts (rows `z_drift_story<j>`).
    pub fn drift(self, weight: f64) -> Self {
        let p = drift_operator(self.nfloors);
        self.on_displacement("drift", weight, p, "z_drift_story")
    }

    /// weight * (I + alpha T) q, the coupled synchronisation error of the seed's eq. 4 with
    /// e = q (rows `z_sync_floor<i>`). alpha = 0 gives weight * q.
    pub fn coupled_error(self, alpha: Alpha, weight: f64) -> Self {
        match coupling_matrix(self.nfloors, &alpha) {
            Ok(p) => self.on_displacement("coupled error", weight, p, "z_sync_floor"),
            Err(e) => self.fail(e),
        }
    }

    /// weight * (c_acc x + d_acc_u u): acceleration rows (e.g. a building model's absolute
    /// accelerations, which have no ground feedthrough), rows `z_acc<k>`.
    pub fn acceleration(self, weight: f64, c_acc: &Mat<f64>, d_acc_u: &Mat<f64>) -> Self {
        let g = Mat::zeros(c_acc.nrows(), 1);
        self.acceleration_with_ground(weight, c_acc, d_acc_u, &g)
    }

    /// As [`RegulatedOutputs::acceleration`] with a direct feed `d_acc_ground` (rows x 1) of
    /// the ground acceleration, e.g. for relative accelerations; it goes to
    /// [`Regulated::d11_ground`].
    pub fn acceleration_with_ground(
        self,
        weight: f64,
        c_acc: &Mat<f64>,
        d_acc_u: &Mat<f64>,
        d_acc_ground: &Mat<f64>,
    ) -> Self {
        let r = c_acc.nrows();
        let names = (1..=r).map(|k| format!("z_acc{k}")).collect();
        self.rows("acceleration", weight, names, c_acc, d_acc_u, d_acc_ground)
    }

    /// weight * u (rows `z_u<j>`): the control effort.
    pub fn effort(self, weight: f64) -> Self {
        let nu = self.ncontrols;
        let n = self.nfloors;
        let names = (1..=nu).map(|j| format!("z_u{j}")).collect();
        let c = Mat::zeros(nu, 2 * n);
        let d = Mat::identity(nu, nu);
        let g = Mat::zeros(nu, 1);
        self.rows("effort", weight, names, &c, &d, &g)
    }

    /// Any rows weight * (c x + d u + dg a_g) with the given names (c: r x 2n, d: r x nu,
    /// dg: r x 1).
    pub fn rows(
        self,
        what: &'static str,
        weight: f64,
        names: Vec<String>,
        c: &Mat<f64>,
        d: &Mat<f64>,
        dg: &Mat<f64>,
    ) -> Self {
        if let Err(e) = Self::check_weight(weight, what) {
            return self.fail(e);
        }
        let r = c.nrows();
        let (nx, nu) = (2 * self.nfloors, self.ncontrols);
        for (m, rows, cols, w) in [
            (c, r, nx, "C rows"),
            (d, r, nu, "D rows"),
            (dg, r, 1, "ground rows"),
        ] {
            if let Err(e) = check_shape(m, w, rows, cols) {
                return self.fail(e.into());
            }
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    if !m[(i, j)].is_finite() {
                        return self.fail(SyncError::NonFinite { what });
                    }
                }
            }
        }
        if names.len() != r {
            return self.fail(SyncError::Length {
                what: "row names",
                expected: r,
                found: names.len(),
            });
        }
        let sc = |m: &Mat<f64>| Mat::from_fn(m.nrows(), m.ncols(), |i, j| weight * m[(i, j)]);
        let (c, d, dg) = (sc(c), sc(d), sc(dg));
        self.push(names, c, d, dg)
    }

    /// Assembles the rows; errors with the first problem met, or [`SyncError::NoRows`].
    /// A D12 without full column rank (e.g. no effort row) is allowed: see
    /// [`Regulated::d12_full_column_rank`].
    pub fn build(self) -> Result<Regulated, SyncError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if self.blocks.is_empty() {
            return Err(SyncError::NoRows);
        }
        let nz: usize = self.blocks.iter().map(|b| b.c.nrows()).sum();
        let (nx, nu) = (2 * self.nfloors, self.ncontrols);
        let mut c1 = Mat::zeros(nz, nx);
        let mut d12 = Mat::zeros(nz, nu);
        let mut d11_ground = Mat::zeros(nz, 1);
        let mut names = Vec::with_capacity(nz);
        let mut r0 = 0;
        for b in &self.blocks {
            for i in 0..b.c.nrows() {
                for j in 0..nx {
                    c1[(r0 + i, j)] = b.c[(i, j)];
                }
                for j in 0..nu {
                    d12[(r0 + i, j)] = b.d[(i, j)];
                }
                d11_ground[(r0 + i, 0)] = b.dg[(i, 0)];
            }
            r0 += b.c.nrows();
            names.extend(b.names.iter().cloned());
        }
        Ok(Regulated {
            c1,
            d12,
            d11_ground,
            names,
        })
    }
}

impl Regulated {
    /// Number of regulated outputs.
    pub fn nz(&self) -> usize {
        self.c1.nrows()
    }

    /// Numerical rank of D12: singular values above max(nz, nu) eps sigma_max.
    pub fn d12_rank(&self) -> usize {
        let (nz, nu) = (self.d12.nrows(), self.d12.ncols());
        if nz == 0 || nu == 0 {
            return 0;
        }
        let s = match singular_values(&self.d12, Parallelism::Auto.par(nz.max(nu))) {
            Ok(s) => s,
            Err(_) => return 0,
        };
        let smax = s.first().copied().unwrap_or(0.0);
        let tol = (nz.max(nu) as f64) * f64::EPSILON * smax;
        s.iter().filter(|&&v| v > tol && v > 0.0).count()
    }

    /// Whether D12 has full column rank (needed by H-infinity and H2 synthesis: every control
    /// must be penalised in z).
    pub fn d12_full_column_rank(&self) -> bool {
        self.d12_rank() == self.d12.ncols()
    }

    /// Whether the ground acceleration feeds z directly (D11 != 0).
    pub fn has_ground_feedthrough(&self) -> bool {
        (0..self.d11_ground.nrows()).any(|i| self.d11_ground[(i, 0)] != 0.0)
    }
}
