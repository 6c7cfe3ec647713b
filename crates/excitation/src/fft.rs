//! A small complex FFT: iterative radix-2 (Cooley-Tukey) for powers of two, Bluestein's chirp-z
//! algorithm (Bluestein 1970; Oppenheim & Schafer, *Discrete-Time Signal Processing*, 3rd ed.,
//! sec. 9.6.2) for other lengths. Forward transform X_k = sum_n x_n exp(-2 pi i k n / N).

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct C {
    pub re: f64,
    pub im: f64,
}

impl C {
    pub fn new(re: f64, im: f64) -> C {
        C { re, im }
    }
    fn mul(self, o: C) -> C {
        C::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn conj(self) -> C {
        C::new(self.re, -self.im)
    }
    pub fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
}

fn radix2(x: &mut [C], inverse: bool) {
    let n = x.len();
    debug_assert!(n.is_power_of_two());
    let mut j = 0usize;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            x.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    let mut len = 2;
    while len <= n {
        let ang = sign * std::f64::consts::TAU / len as f64;
        let half = len / 2;
        // twiddles computed directly (not by recurrence) for accuracy
        let tw: Vec<C> = (0..half)
            .map(|k| {
                let a = ang * k as f64;
                C::new(a.cos(), a.sin())
            })
            .collect();
        for start in (0..n).step_by(len) {
            for k in 0..half {
                let u = x[start + k];
                let v = x[start + k + half].mul(tw[k]);
                x[start + k] = C::new(u.re + v.re, u.im + v.im);
                x[start + k + half] = C::new(u.re - v.re, u.im - v.im);
            }
        }
        len <<= 1;
    }
}

/// In-place forward DFT (unnormalised) of any length.
pub(crate) fn fft(x: &mut [C]) {
    let n = x.len();
    if n <= 1 {
        return;
    }
    if n.is_power_of_two() {
        radix2(x, false);
        return;
    }
    // Bluestein: X_k = conj(w_k) sum_n (x_n conj(w_n)) w_{k-n}, w_m = exp(i pi m^2 / N)
    let m = (2 * n - 1).next_power_of_two();
    let w: Vec<C> = (0..n)
        .map(|k| {
            // k^2 mod 2N keeps the angle small and exact
            let k2 = ((k as u128 * k as u128) % (2 * n as u128)) as f64;
            let a = std::f64::consts::PI * k2 / n as f64;
            C::new(a.cos(), a.sin())
        })
        .collect();
    let mut a = vec![C::default(); m];
    for k in 0..n {
        a[k] = x[k].mul(w[k].conj());
    }
    let mut b = vec![C::default(); m];
    b[0] = w[0];
    for k in 1..n {
        b[k] = w[k];
        b[m - k] = w[k];
    }
    radix2(&mut a, false);
    radix2(&mut b, false);
    for k in 0..m {
        a[k] = a[k].mul(b[k]);
    }
    radix2(&mut a, true);
    let scale = 1.0 / m as f64;
    for k in 0..n {
        let v = a[k].mul(w[k].conj());
        x[k] = C::new(v.re * scale, v.im * scale);
    }
}

/// In-place inverse DFT with the 1/N factor.
pub(crate) fn ifft(x: &mut [C]) {
    let n = x.len();
    for v in x.iter_mut() {
        *v = v.conj();
    }
    fft(x);
    let s = 1.0 / n as f64;
    for v in x.iter_mut() {
        *v = C::new(v.re * s, -v.im * s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(x: &[C]) -> Vec<C> {
        let n = x.len();
        (0..n)
            .map(|k| {
                let mut s = C::default();
                for (j, v) in x.iter().enumerate() {
                    let a = -std::f64::consts::TAU * ((k * j) % n) as f64 / n as f64;
                    let p = v.mul(C::new(a.cos(), a.sin()));
                    s = C::new(s.re + p.re, s.im + p.im);
                }
                s
            })
            .collect()
    }

    #[test]
    fn matches_naive_dft_for_powers_of_two_and_other_lengths() {
        for n in [1usize, 2, 3, 5, 8, 12, 64, 100, 127, 256] {
            let x: Vec<C> = (0..n)
                .map(|k| {
                    C::new(
                        (k as f64 * 0.7).sin() + 0.1 * k as f64,
                        (k as f64 * 1.3).cos(),
                    )
                })
                .collect();
            let want = naive(&x);
            let mut got = x.clone();
            fft(&mut got);
            let scale = want.iter().map(|v| v.norm_sqr().sqrt()).fold(1.0, f64::max);
            for (g, w) in got.iter().zip(&want) {
                let e = ((g.re - w.re).powi(2) + (g.im - w.im).powi(2)).sqrt();
                assert!(e <= 1e-12 * scale * n as f64, "n = {n}: error {e}");
            }
            ifft(&mut got);
            for (g, v) in got.iter().zip(&x) {
                assert!((g.re - v.re).abs() < 1e-12 * scale && (g.im - v.im).abs() < 1e-12 * scale);
            }
        }
    }
}
