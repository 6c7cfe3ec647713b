use plumb_lti::StateSpace;

use crate::{Rhs, SampledInputs, SimError};

/// `x' = A x + B u(t)` with sampled inputs read linearly between samples: a [`Rhs`] for
/// checking the exact discretisations against [`crate::dopri45`] and [`crate::rk4`].
#[derive(Debug, Clone)]
pub struct LinearRhs {
    n: usize,
    /// A, column-major.
    a: Vec<f64>,
    /// B, column-major.
    b: Vec<f64>,
    inputs: SampledInputs,
    u: Vec<f64>,
}

impl LinearRhs {
    /// Errors when the input channel count differs from the system's inputs.
    pub fn new(sys: &StateSpace, inputs: SampledInputs) -> Result<Self, SimError> {
        let (n, m) = (sys.nstates(), sys.ninputs());
        if inputs.nchannels() != m {
            return Err(SimError::ChannelCount {
                what: "LinearRhs inputs",
                expected: m,
                found: inputs.nchannels(),
            });
        }
        let a = (0..n)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .map(|(i, j)| sys.a[(i, j)])
            .collect();
        let b = (0..m)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .map(|(i, j)| sys.b[(i, j)])
            .collect();
        Ok(Self {
            n,
            a,
            b,
            inputs,
            u: vec![0.0; m],
        })
    }

    /// The inputs.
    pub fn inputs(&self) -> &SampledInputs {
        &self.inputs
    }
}

impl Rhs for LinearRhs {
    fn dim(&self) -> usize {
        self.n
    }

    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.n;
        self.inputs.eval(t, &mut self.u);
        dx.fill(0.0);
        for (j, &xj) in x.iter().enumerate() {
            for (d, a) in dx.iter_mut().zip(&self.a[j * n..(j + 1) * n]) {
                *d += a * xj;
            }
        }
        for (j, &uj) in self.u.iter().enumerate() {
            for (d, b) in dx.iter_mut().zip(&self.b[j * n..(j + 1) * n]) {
                *d += b * uj;
            }
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.inputs.next_sample_after(t)
    }
}
