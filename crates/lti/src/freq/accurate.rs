//! `G(s)` to working precision of the stored system: iterative refinement with residuals in
//! twice the working precision (mixed-precision refinement, Higham, *Accuracy and Stability
//! of Numerical Algorithms*, 2nd ed., sec. 12.1: the forward error falls to the order of eps
//! once `cond(s I - A) eps < 1`), the solution kept as an unevaluated double-double sum and the
//! residual and `C X + D` accumulated by the Ogita-Rump-Oishi `Dot2` (T. Ogita, S. M. Rump and
//! S. Oishi, "Accurate sum and dot product", SIAM J. Sci. Comput. 26(6), 2005, algorithm 5.3).
//! A backward-stable evaluation is off by `cond eps`: on a 12-state loop with poles over five
//! decades one ulp of A's entries moves `sigma_max` by 6e-7, and so does the refined double one.

use faer::{c64, Mat};

use super::{FrequencyResponse, LtiError};

/// Sum `s + c` compensated: `s` the running floating sum, `c` the rounding errors (Dot2).
#[derive(Clone, Copy, Default)]
struct Dot2 {
    s: f64,
    c: f64,
}

impl Dot2 {
    fn add(&mut self, a: f64) {
        let s = self.s + a;
        let z = s - self.s;
        self.c += (self.s - (s - z)) + (a - z);
        self.s = s;
    }

    /// `+= a b`, the product's rounding error by a fused multiply-add.
    fn add_product(&mut self, a: f64, b: f64) {
        let p = a * b;
        self.c += a.mul_add(b, -p);
        self.add(p);
    }

    fn value(self) -> f64 {
        self.s + self.c
    }
}

/// A complex n x m matrix as `hi + lo`, the solution of the refinement.
struct DoubleDouble {
    hi: Mat<c64>,
    lo: Mat<c64>,
}

impl DoubleDouble {
    /// `+= d`, renormalised so that `hi` is the rounded sum.
    fn add(&mut self, d: &Mat<c64>) {
        let two = |h: &mut f64, l: &mut f64, a: f64| {
            let mut acc = Dot2 { s: *h, c: *l };
            acc.add(a);
            *h = acc.s + acc.c;
            *l = acc.c - (*h - acc.s);
        };
        for j in 0..d.ncols() {
            for i in 0..d.nrows() {
                let (h, l) = (&mut self.hi[(i, j)], &mut self.lo[(i, j)]);
                two(&mut h.re, &mut l.re, d[(i, j)].re);
                two(&mut h.im, &mut l.im, d[(i, j)].im);
            }
        }
    }
}

/// Refinement steps at most; each gains `-log10(cond eps)` digits.
const MAX_STEPS: usize = 4;

impl FrequencyResponse {
    /// `G(s) = C (s I - A)^-1 B + D` of the stored (balanced) system accurate to working
    /// precision where `cond(s I - A) eps < 1` (module docs of `freq::accurate`), at some
    /// times the cost of [`FrequencyResponse::eval_s`]: for a value that must be attained,
    /// as the lower end of an H-infinity norm.
    pub fn eval_s_accurate(&self, s: c64) -> Result<Mat<c64>, LtiError> {
        let Some(r) = &self.refine else {
            return self.eval_s(s);
        };
        let (n, m, p) = (self.h.nrows(), self.b.ncols(), self.c.nrows());
        let (lu, xh) = self.solve(s)?;
        let mut x = DoubleDouble {
            hi: &r.z * &xh,
            lo: Mat::zeros(n, m),
        };
        for _ in 0..MAX_STEPS {
            // res = B + A x - s x, x = hi + lo, to twice the working precision
            let res = Mat::from_fn(n, m, |i, j| {
                let (mut re, mut im) = (Dot2::default(), Dot2::default());
                re.add(r.b[(i, j)].re);
                for k in 0..n {
                    let a = r.a[(i, k)].re;
                    re.add_product(a, x.hi[(k, j)].re);
                    im.add_product(a, x.hi[(k, j)].im);
                    re.add(a * x.lo[(k, j)].re);
                    im.add(a * x.lo[(k, j)].im);
                }
                let (h, l) = (x.hi[(i, j)], x.lo[(i, j)]);
                re.add_product(-s.re, h.re);
                re.add_product(s.im, h.im);
                im.add_product(-s.re, h.im);
                im.add_product(-s.im, h.re);
                re.add(-(s.re * l.re - s.im * l.im));
                im.add(-(s.re * l.im + s.im * l.re));
                c64::new(re.value(), im.value())
            });
            let mut d = r.z.transpose() * &res;
            lu.solve_in_place(d.as_mut(), self.par);
            let d = &r.z * &d;
            x.add(&d);
            let size = |m: &Mat<c64>| {
                (0..m.ncols())
                    .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
                    .fold(0.0f64, |a, (i, j)| a.max(m[(i, j)].norm()))
            };
            if size(&d) <= f64::EPSILON * f64::EPSILON * size(&x.hi) {
                break;
            }
        }
        let g = Mat::from_fn(p, m, |i, j| {
            let (mut re, mut im) = (Dot2::default(), Dot2::default());
            re.add(self.d[(i, j)]);
            for k in 0..n {
                let c = r.c[(i, k)].re;
                re.add_product(c, x.hi[(k, j)].re);
                im.add_product(c, x.hi[(k, j)].im);
                re.add(c * x.lo[(k, j)].re);
                im.add(c * x.lo[(k, j)].im);
            }
            c64::new(re.value(), im.value())
        });
        if g.col_iter()
            .flat_map(|c| c.iter())
            .any(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(super::pole_error());
        }
        Ok(g)
    }

    /// The largest singular value of [`FrequencyResponse::eval_s_accurate`] at `jw`.
    pub fn sigma_max_at_accurate(&self, w: f64) -> Result<f64, LtiError> {
        super::check_frequency(w)?;
        let g = self.eval_s_accurate(c64::new(0.0, w))?;
        let par = plumb_dense::Parallelism::Auto.par(g.nrows().max(g.ncols()));
        Ok(plumb_dense::singular_values(g.as_ref(), par)
            .map_err(|e| LtiError::Numerical {
                what: "singular values of the frequency response",
                detail: e.to_string(),
            })?
            .first()
            .copied()
            .unwrap_or(0.0))
    }
}
