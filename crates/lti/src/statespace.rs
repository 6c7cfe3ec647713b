use faer::Mat;
use plumb_dense::{check_finite, check_shape};

use crate::LtiError;

/// A continuous-time linear time-invariant system
/// `x' = A x + B u`, `y = C x + D u`, with named inputs and outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    /// One name per input (column of B and D); defaults to `u1`, `u2`, ...
    pub input_names: Vec<String>,
    /// One name per output (row of C and D); defaults to `y1`, `y2`, ...
    pub output_names: Vec<String>,
}

fn default_names(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}{i}")).collect()
}

/// python-control's `ss(A, B, C, D)`: the same as [`StateSpace::new`].
pub fn ss(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<StateSpace, LtiError> {
    StateSpace::new(a, b, c, d)
}

impl StateSpace {
    /// Builds a system, checking that A is square, that B, C and D fit it, and that every entry
    /// is finite.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self, LtiError> {
        let n = a.nrows();
        check_shape(&a, "A", n, n)?;
        let m = b.ncols();
        check_shape(&b, "B", n, m)?;
        let p = c.nrows();
        check_shape(&c, "C", p, n)?;
        check_shape(&d, "D", p, m)?;
        for (mat, what) in [(&a, "A"), (&b, "B"), (&c, "C"), (&d, "D")] {
            check_finite(mat, what)?;
        }
        Ok(Self {
            a,
            b,
            c,
            d,
            input_names: default_names("u", m),
            output_names: default_names("y", p),
        })
    }

    /// A static gain `y = D u` (no states).
    pub fn gain(d: Mat<f64>) -> Result<Self, LtiError> {
        let (p, m) = (d.nrows(), d.ncols());
        Self::new(Mat::zeros(0, 0), Mat::zeros(0, m), Mat::zeros(p, 0), d)
    }

    /// Replaces the input names; errors when the count differs from the number of inputs.
    pub fn with_input_names<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<Self, LtiError> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.len() != self.ninputs() {
            return Err(LtiError::Names {
                what: "input names",
                expected: self.ninputs(),
                found: names.len(),
            });
        }
        self.input_names = names;
        Ok(self)
    }

    /// Replaces the output names; errors when the count differs from the number of outputs.
    pub fn with_output_names<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<Self, LtiError> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.len() != self.noutputs() {
            return Err(LtiError::Names {
                what: "output names",
                expected: self.noutputs(),
                found: names.len(),
            });
        }
        self.output_names = names;
        Ok(self)
    }

    /// Number of states.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs.
    pub fn noutputs(&self) -> usize {
        self.c.nrows()
    }
}
