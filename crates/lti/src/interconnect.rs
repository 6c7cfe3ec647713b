//! Interconnections: series, parallel, feedback, the lower and upper linear fractional
//! transformations and input/output selection (the formulas of K. Zhou, J. C. Doyle, K. Glover,
//! *Robust and Optimal Control*, 1996, sec. 3.6 and 10.1, written out for direct feedthrough
//! terms).
//!
//! Algebraic loops are closed through `(I - D22 Dk)^-1` after the well-posedness test of
//! [`crate::well_posed_loop`].

use faer::{Mat, MatRef, Par};
use plumb_dense::{all_finite, blocks, eye, mul, DenseError, Lu, Parallelism};

use crate::{well_posed_loop, LtiError, StateSpace, WELL_POSED_RCOND};

/// `L^-1 rhs` for a loop matrix already found well posed (a non-finite result is reported as
/// singular).
fn loop_solve(
    l: &Mat<f64>,
    rhs: &Mat<f64>,
    what: &'static str,
    par: Par,
) -> Result<Mat<f64>, LtiError> {
    let y = Lu::new(l, par).solve(rhs);
    if !all_finite(&y) {
        return Err(LtiError::Singular {
            what,
            rcond: 0.0,
            threshold: WELL_POSED_RCOND,
        });
    }
    Ok(y)
}

fn with_names(mut sys: StateSpace, inputs: Vec<String>, outputs: Vec<String>) -> StateSpace {
    debug_assert_eq!(inputs.len(), sys.ninputs());
    debug_assert_eq!(outputs.len(), sys.noutputs());
    sys.input_names = inputs;
    sys.output_names = outputs;
    sys
}

fn dim_err(what: &'static str, er: usize, ec: usize, r: usize, c: usize) -> LtiError {
    DenseError::Dimension {
        what,
        expected_rows: er,
        expected_cols: ec,
        rows: r,
        cols: c,
    }
    .into()
}

impl StateSpace {
    /// Series connection `next ∘ self`: the outputs of `self` drive the inputs of `next`
    /// (transfer matrix `G_next(s) G_self(s)`). The state is `[x_self; x_next]`; input names
    /// are those of `self`, output names those of `next`.
    pub fn series(&self, next: &StateSpace) -> Result<StateSpace, LtiError> {
        if next.ninputs() != self.noutputs() {
            return Err(dim_err(
                "series: inputs of `next` vs outputs of `self`",
                self.noutputs(),
                1,
                next.ninputs(),
                1,
            ));
        }
        let (n1, n2) = (self.nstates(), next.nstates());
        let (m, p) = (self.ninputs(), next.noutputs());
        let par = Parallelism::Auto.par(n1 + n2);
        let b2c1 = mul(&next.b, &self.c, par);
        let b2d1 = mul(&next.b, &self.d, par);
        let d2c1 = mul(&next.d, &self.c, par);
        let a = blocks(
            &[n1, n2],
            &[n1, n2],
            &[
                &[Some(self.a.as_ref()), None],
                &[Some(b2c1.as_ref()), Some(next.a.as_ref())],
            ],
        );
        let b = blocks(
            &[n1, n2],
            &[m],
            &[&[Some(self.b.as_ref())], &[Some(b2d1.as_ref())]],
        );
        let c = blocks(
            &[p],
            &[n1, n2],
            &[&[Some(d2c1.as_ref()), Some(next.c.as_ref())]],
        );
        let d = mul(&next.d, &self.d, par);
        let sys = StateSpace::new(a, b, c, d)?;
        Ok(with_names(
            sys,
            self.input_names.clone(),
            next.output_names.clone(),
        ))
    }

    /// Parallel connection `G_self + G_other` (same inputs, outputs summed). State
    /// `[x_self; x_other]`; names are those of `self`.
    pub fn parallel(&self, other: &StateSpace) -> Result<StateSpace, LtiError> {
        if other.ninputs() != self.ninputs() || other.noutputs() != self.noutputs() {
            return Err(dim_err(
                "parallel: `other` (outputs x inputs)",
                self.noutputs(),
                self.ninputs(),
                other.noutputs(),
                other.ninputs(),
            ));
        }
        let (n1, n2) = (self.nstates(), other.nstates());
        let (m, p) = (self.ninputs(), self.noutputs());
        let a = blocks(
            &[n1, n2],
            &[n1, n2],
            &[
                &[Some(self.a.as_ref()), None],
                &[None, Some(other.a.as_ref())],
            ],
        );
        let b = blocks(
            &[n1, n2],
            &[m],
            &[&[Some(self.b.as_ref())], &[Some(other.b.as_ref())]],
        );
        let c = blocks(
            &[p],
            &[n1, n2],
            &[&[Some(self.c.as_ref()), Some(other.c.as_ref())]],
        );
        let d = &self.d + &other.d;
        let sys = StateSpace::new(a, b, c, d)?;
        Ok(with_names(
            sys,
            self.input_names.clone(),
            self.output_names.clone(),
        ))
    }

    /// Feedback around `self` through `k`: `u = r + sign * K y` (python-control's
    /// `feedback(sys, k, sign)`, whose default is `sign = -1`). The closed loop maps `r` to
    /// the outputs `y` of `self`; its state is `[x_self; x_k]`; names are those of `self`.
    /// Errors when the algebraic loop `I - sign D_k D` is singular or ill-conditioned.
    pub fn feedback(&self, k: &StateSpace, sign: f64) -> Result<StateSpace, LtiError> {
        if !sign.is_finite() {
            return Err(LtiError::InvalidArgument {
                what: "feedback sign",
                value: sign,
                expected: "a finite number (usually -1 or +1)",
            });
        }
        if k.ninputs() != self.noutputs() || k.noutputs() != self.ninputs() {
            return Err(dim_err(
                "feedback: `k` (outputs x inputs)",
                self.ninputs(),
                self.noutputs(),
                k.noutputs(),
                k.ninputs(),
            ));
        }
        // Feedback is the lower LFT of P = [[G, G], [G, G]]-like plant: write it directly.
        // u = r + s (Ck xk + Dk y), y = C x + D u  =>  (I - s D Dk) y = C x + D r + s D Ck xk.
        let (n, nk) = (self.nstates(), k.nstates());
        let (m, p) = (self.ninputs(), self.noutputs());
        let sdk = Mat::from_fn(k.noutputs(), k.ninputs(), |i, j| sign * k.d[(i, j)]);
        let sck = Mat::from_fn(k.noutputs(), nk, |i, j| sign * k.c[(i, j)]);
        let what = "feedback loop I - sign D Dk";
        let loop_mat = well_posed_loop(self.d.as_ref(), sdk.as_ref(), what)?;
        let par = Parallelism::Auto.par(n + nk);
        // y = Y (C x + D sCk xk + D r)
        let rhs = blocks(
            &[p],
            &[n, nk, m],
            &[&[
                Some(self.c.as_ref()),
                Some(mul(&self.d, &sck, par).as_ref()),
                Some(self.d.as_ref()),
            ]],
        );
        let y = loop_solve(&loop_mat, &rhs, what, par)?;
        let (yx, yk, yr) = split3(y.as_ref(), n, nk, m);
        // u = r + sCk xk + sDk y
        let ux = mul(&sdk, &yx, par);
        let uk = &sck + &mul(&sdk, &yk, par);
        let ur = &eye(m) + &mul(&sdk, &yr, par);
        let a = blocks(
            &[n, nk],
            &[n, nk],
            &[
                &[
                    Some((&self.a + &mul(&self.b, &ux, par)).as_ref()),
                    Some(mul(&self.b, &uk, par).as_ref()),
                ],
                &[
                    Some(mul(&k.b, &yx, par).as_ref()),
                    Some((&k.a + &mul(&k.b, &yk, par)).as_ref()),
                ],
            ],
        );
        let b = blocks(
            &[n, nk],
            &[m],
            &[
                &[Some(mul(&self.b, &ur, par).as_ref())],
                &[Some(mul(&k.b, &yr, par).as_ref())],
            ],
        );
        let c = blocks(&[p], &[n, nk], &[&[Some(yx.as_ref()), Some(yk.as_ref())]]);
        let sys = StateSpace::new(a, b, c, yr)?;
        Ok(with_names(
            sys,
            self.input_names.clone(),
            self.output_names.clone(),
        ))
    }

    /// Lower linear fractional transformation `F_l(P, K)` of the generalised plant `self`
    /// (inputs `[w; u]`, outputs `[z; y]`, the last `nmeas` outputs measured and the last `ncon`
    /// inputs controlled) with the controller `K: y -> u`, closed as `u = K y` (positive
    /// feedback, the `hinfsyn` convention). D22 is handled: the loop is closed through
    /// `(I - D22 Dk)^-1`, and an ill-posed loop (reciprocal condition below
    /// [`WELL_POSED_RCOND`]) is an error. The state is `[x_plant; x_controller]`; the names
    /// are the plant's w inputs and z outputs.
    pub fn lft_lower(
        &self,
        k: &StateSpace,
        nmeas: usize,
        ncon: usize,
    ) -> Result<StateSpace, LtiError> {
        let pp = self.partition(nmeas, ncon)?;
        if k.ninputs() != nmeas || k.noutputs() != ncon {
            return Err(dim_err(
                "lft_lower: controller (outputs = ncon x inputs = nmeas)",
                ncon,
                nmeas,
                k.noutputs(),
                k.ninputs(),
            ));
        }
        let (n, nk) = (self.nstates(), k.nstates());
        let (nw, nz) = (pp.nw(), pp.nz());
        // y = Y (C2 x + D22 Ck xk + D21 w), Y = (I - D22 Dk)^-1
        let what = "lft_lower loop I - D22 Dk";
        let loop_mat = well_posed_loop(pp.d22.as_ref(), k.d.as_ref(), what)?;
        let par = Parallelism::Auto.par(n + nk);
        let d22ck = mul(&pp.d22, &k.c, par);
        let rhs = blocks(
            &[nmeas],
            &[n, nk, nw],
            &[&[
                Some(pp.c2.as_ref()),
                Some(d22ck.as_ref()),
                Some(pp.d21.as_ref()),
            ]],
        );
        let y = loop_solve(&loop_mat, &rhs, what, par)?;
        let (yx, yk, yw) = split3(y.as_ref(), n, nk, nw);
        // u = Ck xk + Dk y
        let ux = mul(&k.d, &yx, par);
        let uk = &k.c + &mul(&k.d, &yk, par);
        let uw = mul(&k.d, &yw, par);
        let a = blocks(
            &[n, nk],
            &[n, nk],
            &[
                &[
                    Some((&pp.a + &mul(&pp.b2, &ux, par)).as_ref()),
                    Some(mul(&pp.b2, &uk, par).as_ref()),
                ],
                &[
                    Some(mul(&k.b, &yx, par).as_ref()),
                    Some((&k.a + &mul(&k.b, &yk, par)).as_ref()),
                ],
            ],
        );
        let b = blocks(
            &[n, nk],
            &[nw],
            &[
                &[Some((&pp.b1 + &mul(&pp.b2, &uw, par)).as_ref())],
                &[Some(mul(&k.b, &yw, par).as_ref())],
            ],
        );
        let c = blocks(
            &[nz],
            &[n, nk],
            &[&[
                Some((&pp.c1 + &mul(&pp.d12, &ux, par)).as_ref()),
                Some(mul(&pp.d12, &uk, par).as_ref()),
            ]],
        );
        let d = &pp.d11 + &mul(&pp.d12, &uw, par);
        let sys = StateSpace::new(a, b, c, d)?;
        Ok(with_names(
            sys,
            self.input_names[..nw].to_vec(),
            self.output_names[..nz].to_vec(),
        ))
    }

    /// Upper linear fractional transformation `F_u(P, Delta)` of `self` (inputs
    /// `[w_delta; w]`, outputs `[z_delta; z]`, the first `nz_delta` outputs and the first
    /// `nw_delta` inputs the uncertainty channel) with `delta: z_delta -> w_delta`, closed as
    /// `w_delta = Delta z_delta`: `P22 + P21 Delta (I - P11 Delta)^-1 P12` (ZDG sec. 10.1). It is
    /// [`StateSpace::lft_lower`] of the plant with the channel moved last, so well-posedness
    /// is decided by the same test. The state is `[x_plant; x_delta]`; the names are the
    /// plant's w inputs and z outputs.
    pub fn lft_upper(
        &self,
        delta: &StateSpace,
        nz_delta: usize,
        nw_delta: usize,
    ) -> Result<StateSpace, LtiError> {
        let (m, p) = (self.ninputs(), self.noutputs());
        if nz_delta > p || nw_delta > m {
            return Err(dim_err(
                "lft_upper: uncertainty channel (outputs x inputs) larger than the plant",
                nz_delta,
                nw_delta,
                p,
                m,
            ));
        }
        let cols: Vec<usize> = (nw_delta..m).chain(0..nw_delta).collect();
        let rows: Vec<usize> = (nz_delta..p).chain(0..nz_delta).collect();
        self.select_inputs(&cols)?
            .select_outputs(&rows)?
            .lft_lower(delta, nz_delta, nw_delta)
    }

    /// Block-diagonal union (python-control's `append`): inputs `[u_self; u_other]`, outputs
    /// `[y_self; y_other]`, state `[x_self; x_other]`, names concatenated.
    pub fn append(&self, other: &StateSpace) -> Result<StateSpace, LtiError> {
        let (n1, n2) = (self.nstates(), other.nstates());
        let (m1, m2) = (self.ninputs(), other.ninputs());
        let (p1, p2) = (self.noutputs(), other.noutputs());
        let diag = |x: &Mat<f64>, y: &Mat<f64>, r: [usize; 2], c: [usize; 2]| {
            blocks(
                &r,
                &c,
                &[&[Some(x.as_ref()), None], &[None, Some(y.as_ref())]],
            )
        };
        let sys = StateSpace::new(
            diag(&self.a, &other.a, [n1, n2], [n1, n2]),
            diag(&self.b, &other.b, [n1, n2], [m1, m2]),
            diag(&self.c, &other.c, [p1, p2], [n1, n2]),
            diag(&self.d, &other.d, [p1, p2], [m1, m2]),
        )?;
        let inputs = self
            .input_names
            .iter()
            .chain(&other.input_names)
            .cloned()
            .collect();
        let outputs = self
            .output_names
            .iter()
            .chain(&other.output_names)
            .cloned()
            .collect();
        Ok(with_names(sys, inputs, outputs))
    }

    /// The outputs `first .. first + w.ninputs()` filtered by `w` (a square weight: the
    /// block's outputs `W(s) G_block(s)`), the other outputs unchanged: `self` in series with
    /// the block-diagonal `diag(I, W, I)`, as a frequency-weighted regulated output of a
    /// generalised plant is built (the effort weight of mixed-sensitivity design). The state
    /// is `[x_self; x_w]`; names are kept.
    pub fn weight_outputs(&self, first: usize, w: &StateSpace) -> Result<StateSpace, LtiError> {
        let (p, k) = (self.noutputs(), w.ninputs());
        if w.noutputs() != k || first + k > p {
            return Err(dim_err(
                "weight_outputs: a square weight on outputs first .. first + k",
                k,
                k,
                w.noutputs(),
                w.ninputs(),
            ));
        }
        let weight = pass_through(first)?
            .append(w)?
            .append(&pass_through(p - first - k)?)?;
        let sys = self.series(&weight)?;
        Ok(with_names(
            sys,
            self.input_names.clone(),
            self.output_names.clone(),
        ))
    }

    /// The inputs `first .. first + w.noutputs()` shaped by `w` (a square weight: the block's
    /// columns `G_block(s) W(s)`), the other inputs unchanged: the block-diagonal
    /// `diag(I, W, I)` in series with `self`, as a disturbance of a generalised plant is given
    /// its spectrum (a Kanai-Tajimi ground filter on the ground acceleration). The state is
    /// `[x_w; x_self]`; names are kept.
    pub fn weight_inputs(&self, first: usize, w: &StateSpace) -> Result<StateSpace, LtiError> {
        let (m, k) = (self.ninputs(), w.noutputs());
        if w.ninputs() != k || first + k > m {
            return Err(dim_err(
                "weight_inputs: a square weight on inputs first .. first + k",
                k,
                k,
                w.noutputs(),
                w.ninputs(),
            ));
        }
        let weight = pass_through(first)?
            .append(w)?
            .append(&pass_through(m - first - k)?)?;
        let sys = weight.series(self)?;
        Ok(with_names(
            sys,
            self.input_names.clone(),
            self.output_names.clone(),
        ))
    }

    /// The subsystem with the outputs `rows` (in that order; repeats allowed), keeping
    /// their names.
    pub fn select_outputs(&self, rows: &[usize]) -> Result<StateSpace, LtiError> {
        let p = self.noutputs();
        if let Some(&bad) = rows.iter().find(|&&r| r >= p) {
            return Err(LtiError::Index {
                what: "select_outputs",
                index: bad,
                len: p,
            });
        }
        let c = Mat::from_fn(rows.len(), self.nstates(), |i, j| self.c[(rows[i], j)]);
        let d = Mat::from_fn(rows.len(), self.ninputs(), |i, j| self.d[(rows[i], j)]);
        let sys = StateSpace::new(self.a.clone(), self.b.clone(), c, d)?;
        let names = rows.iter().map(|&r| self.output_names[r].clone()).collect();
        Ok(with_names(sys, self.input_names.clone(), names))
    }

    /// The subsystem with the inputs `cols` (in that order; repeats allowed), keeping their
    /// names.
    pub fn select_inputs(&self, cols: &[usize]) -> Result<StateSpace, LtiError> {
        let m = self.ninputs();
        if let Some(&bad) = cols.iter().find(|&&c| c >= m) {
            return Err(LtiError::Index {
                what: "select_inputs",
                index: bad,
                len: m,
            });
        }
        let b = Mat::from_fn(self.nstates(), cols.len(), |i, j| self.b[(i, cols[j])]);
        let d = Mat::from_fn(self.noutputs(), cols.len(), |i, j| self.d[(i, cols[j])]);
        let sys = StateSpace::new(self.a.clone(), b, self.c.clone(), d)?;
        let names = cols.iter().map(|&c| self.input_names[c].clone()).collect();
        Ok(with_names(sys, names, self.output_names.clone()))
    }
}

/// The static identity on `n` channels (no states), a weight's pass-through block.
fn pass_through(n: usize) -> Result<StateSpace, LtiError> {
    StateSpace::new(
        Mat::zeros(0, 0),
        Mat::zeros(0, n),
        Mat::zeros(n, 0),
        Mat::identity(n, n),
    )
}

/// Splits the columns of `m` into three consecutive blocks of widths `w1`, `w2`, `w3`.
fn split3(m: MatRef<'_, f64>, w1: usize, w2: usize, w3: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let r = m.nrows();
    (
        m.submatrix(0, 0, r, w1).to_owned(),
        m.submatrix(0, w1, r, w2).to_owned(),
        m.submatrix(0, w1 + w2, r, w3).to_owned(),
    )
}
