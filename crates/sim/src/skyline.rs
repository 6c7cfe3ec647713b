//! A symmetric matrix in skyline (profile) storage with its LDL' factorisation (K. J. Bathe,
//! *Finite Element Procedures*, 1996, section 8.2.3, the active-column solver): a frame's
//! stiffness has a narrow profile when its nodes are numbered level by level, so a factorisation
//! costs `sum_j height_j^2` instead of `n^3 / 3`.

/// Upper triangle by columns: column j holds rows `first[j]..=j`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Skyline {
    first: Vec<usize>,
    ptr: Vec<usize>,
    pub(crate) val: Vec<f64>,
}

impl Skyline {
    /// A zero matrix with the profile `first` (`first[j] <= j`).
    pub(crate) fn new(first: Vec<usize>) -> Self {
        let mut ptr = Vec::with_capacity(first.len() + 1);
        let mut at = 0;
        for (j, &f) in first.iter().enumerate() {
            ptr.push(at);
            at += j + 1 - f;
        }
        ptr.push(at);
        Self {
            first,
            ptr,
            val: vec![0.0; at],
        }
    }

    pub(crate) fn n(&self) -> usize {
        self.first.len()
    }

    /// Index of (i, j) for `first[j] <= i <= j`, None outside the profile.
    #[inline]
    pub(crate) fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        (i >= self.first[j]).then(|| self.ptr[j] + i - self.first[j])
    }

    /// `y = A x` (A symmetric).
    pub(crate) fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for j in 0..self.n() {
            let f = self.first[j];
            let col = &self.val[self.ptr[j]..self.ptr[j + 1]];
            let xj = x[j];
            let mut acc = 0.0;
            for (k, &a) in col[..col.len() - 1].iter().enumerate() {
                let i = f + k;
                y[i] += a * xj;
                acc += a * x[i];
            }
            y[j] += acc + col[col.len() - 1] * xj;
        }
    }

    /// Factorises in place into `L D L'` (unit L stored above the diagonal as `L'`, D on the
    /// diagonal). Errors with the column of the first non-positive pivot.
    pub(crate) fn factor(&mut self) -> Result<(), usize> {
        let n = self.n();
        for j in 0..n {
            let fj = self.first[j];
            let pj = self.ptr[j];
            // g_ij = a_ij - sum_{r = max(f_i, f_j)}^{i-1} l_ri g_rj
            for i in fj..j {
                let fi = self.first[i];
                let pi = self.ptr[i];
                let lo = fi.max(fj);
                let mut s = 0.0;
                for r in lo..i {
                    s += self.val[pi + r - fi] * self.val[pj + r - fj];
                }
                self.val[pj + i - fj] -= s;
            }
            // l_rj = g_rj / d_rr; d_jj = a_jj - sum g_rj l_rj
            let mut d = self.val[pj + j - fj];
            for r in fj..j {
                let g = self.val[pj + r - fj];
                let drr = self.val[self.ptr[r] + r - self.first[r]];
                let l = g / drr;
                d -= g * l;
                self.val[pj + r - fj] = l;
            }
            if !(d > 0.0) {
                return Err(j);
            }
            self.val[pj + j - fj] = d;
        }
        Ok(())
    }

    /// Solves `A x = b` in place with the factors of [`Skyline::factor`].
    pub(crate) fn solve(&self, x: &mut [f64]) {
        let n = self.n();
        for j in 0..n {
            let fj = self.first[j];
            let pj = self.ptr[j];
            let mut s = 0.0;
            for r in fj..j {
                s += self.val[pj + r - fj] * x[r];
            }
            x[j] -= s;
        }
        for j in 0..n {
            x[j] /= self.val[self.ptr[j] + j - self.first[j]];
        }
        for j in (0..n).rev() {
            let fj = self.first[j];
            let pj = self.ptr[j];
            let xj = x[j];
            for r in fj..j {
                x[r] -= self.val[pj + r - fj] * xj;
            }
        }
    }
}
