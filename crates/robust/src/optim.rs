//! BFGS with a weak Wolfe line search (Nocedal & Wright, *Numerical Optimization*, 2nd ed.,
//! alg. 6.1 with the bracketing search of Lewis & Overton, "Nonsmooth optimization via
//! quasi-Newton methods", Math. Programming 141, 2013), for the small scaling
//! problems of the mu upper bound. Any point it returns is a valid scaling, so stopping early
//! only costs tightness.

/// Stopping rules of [`minimise`].
#[derive(Clone, Copy)]
pub(crate) struct Stop {
    /// Iteration limit.
    pub max_iter: usize,
    /// Stop when the last [`WINDOW`] iterations together lowered f by less than
    /// `rel_tol * |f|` (one slow iteration on a kink does not stop the search).
    pub rel_tol: f64,
    /// Stop as soon as f is at or below this value.
    pub below: f64,
}

/// Iterations over which the progress of [`Stop::rel_tol`] is measured.
pub(crate) const WINDOW: usize = 5;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimises `f` from `x0`, returning the point and f there; `eval(x)` returns
/// `(f(x), gradient)` or None where f is not defined (treated as +infinity by the line
/// search).
pub(crate) fn minimise<F>(x0: Vec<f64>, stop: &Stop, mut eval: F) -> Option<(Vec<f64>, f64)>
where
    F: FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
{
    let n = x0.len();
    let (mut f, mut g) = eval(&x0)?;
    let mut x = x0;
    if n == 0 || f <= stop.below {
        return Some((x, f));
    }
    // Inverse Hessian approximation, row-major n x n.
    let mut h = vec![0.0; n * n];
    let reset = |h: &mut Vec<f64>, scale: f64| {
        h.iter_mut().for_each(|v| *v = 0.0);
        (0..n).for_each(|i| h[i * n + i] = scale);
    };
    reset(&mut h, 1.0);
    let mut first = true;
    let mut iterations = 0;
    let mut history = vec![f];
    while iterations < stop.max_iter {
        iterations += 1;
        let mut d: Vec<f64> = (0..n).map(|i| -dot(&h[i * n..(i + 1) * n], &g)).collect();
        let mut slope = dot(&g, &d);
        if !(slope < 0.0) {
            reset(&mut h, 1.0);
            d = g.iter().map(|v| -v).collect();
            slope = -dot(&g, &g);
            if !(slope < 0.0) {
                break;
            }
        }
        // Weak Wolfe bracketing search (c1 = 1e-4, c2 = 0.9).
        let (c1, c2) = (1e-4, 0.9);
        let (mut lo, mut hi, mut t) = (0.0f64, f64::INFINITY, 1.0f64);
        let mut accepted: Option<(Vec<f64>, f64, Vec<f64>)> = None;
        let mut best: Option<(Vec<f64>, f64, Vec<f64>)> = None;
        for _ in 0..40 {
            let xt: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + t * b).collect();
            match eval(&xt) {
                Some((ft, gt)) if ft.is_finite() => {
                    if best.as_ref().is_none_or(|b| ft < b.1) {
                        best = Some((xt.clone(), ft, gt.clone()));
                    }
                    if ft > f + c1 * t * slope {
                        hi = t;
                    } else if dot(&gt, &d) < c2 * slope {
                        lo = t;
                    } else {
                        accepted = Some((xt, ft, gt));
                        break;
                    }
                }
                _ => hi = t,
            }
            t = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * lo.max(t)
            };
            if hi.is_finite() && hi - lo < 1e-14 * (1.0 + lo) {
                break;
            }
        }
        let (xn, fnew, gn) = match accepted.or(best) {
            Some(p) if p.1 < f => p,
            _ => break,
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-300 {
            if first {
                reset(&mut h, sy / dot(&y, &y));
                first = false;
            }
            // H <- (I - rho s y') H (I - rho y s') + rho s s'
            let rho = 1.0 / sy;
            let hy: Vec<f64> = (0..n).map(|i| dot(&h[i * n..(i + 1) * n], &y)).collect();
            let yhy = dot(&y, &hy);
            for i in 0..n {
                for j in 0..n {
                    h[i * n + j] += -rho * (s[i] * hy[j] + hy[i] * s[j])
                        + (rho * rho * yhy + rho) * s[i] * s[j];
                }
            }
        }
        history.push(fnew);
        x = xn;
        f = fnew;
        g = gn;
        let window_start = history[history.len().saturating_sub(WINDOW + 1)];
        let stalled = history.len() > WINDOW && window_start - f <= stop.rel_tol * f.abs();
        if f <= stop.below || stalled {
            break;
        }
    }
    Some((x, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock() {
        let stop = Stop {
            max_iter: 500,
            rel_tol: 0.0,
            below: f64::NEG_INFINITY,
        };
        let (x, f) = minimise(vec![-1.2, 1.0], &stop, |x| {
            let (a, b) = (x[0], x[1]);
            let f = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            let g = vec![
                -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                200.0 * (b - a * a),
            ];
            Some((f, g))
        })
        .unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-5 && (x[1] - 1.0).abs() < 1e-5,
            "{x:?}"
        );
        assert!(f < 1e-10, "f = {f}");
    }
}
