//! A lower bound on gamma_opt from the plant's frequency response (Parrott's theorem, point by
//! point), where the gamma iteration starts.
//!
//! Any controller makes the closed loop `Tzw = P11 + P12 Q P21` with `Q = K (I - P22 K)^-1`,
//! so at each frequency, whatever the complex matrix `Q(jw)`, `||Tzw(jw)|| >=
//! max(||(I - P12 P12^+) P11||, ||P11 (I - P21^+ P21)||)`: what of the disturbance reaches
//! the outputs in directions the controls cannot act on, or from directions the measurements
//! cannot see (S. Parrott, "On a quotient norm and the Sz.-Nagy-Foias lifting theorem", J.
//! Funct. Anal. 30, 1978; Zhou, Doyle and Glover, *Robust and Optimal Control*, 1996, Thm
//! 2.22 and sec. 17.1, whose D11 condition is this bound at w = infinity). Its largest value
//! over a few frequencies is a lower bound on gamma_opt, however far below it may be. The
//! projections are by Householder QR factorisations of P12 and P21' (their first columns
//! span at least the range even where they lose rank, so the bound stays one).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::{c64, Conj, Mat, MatRef, Par};
use plumb_dense::{sigma_max, Parallelism};
use plumb_lti::StateSpace;

use crate::normalise::Normalised;
use crate::SynthesisError;

/// The bound is discounted by this relative amount for the rounding of the frequency
/// responses and factorisations (it must stay below gamma_opt to serve as the lower end).
const ROUNDING_DISCOUNT: f64 = 1e-8;

/// Number of plant poles whose frequencies are tried, the most lightly damped first.
const POLE_FREQUENCIES: usize = 8;

/// `max_w` of the pointwise Parrott bound of the normalised plant over the frequencies of
/// its most lightly damped poles and 0 (`poles`: the plant's poles), discounted for rounding;
/// 0 when no frequency bounds anything.
pub(crate) fn frequency_bound(n: &Normalised, poles: &[c64]) -> Result<f64, SynthesisError> {
    let (nw, nu, nz, ny) = (n.nw(), n.nu(), n.nz(), n.ny());
    if nz == nu && nw == ny {
        return Ok(0.0);
    }
    let b = plumb_dense::hcat(&n.b1, &n.b2);
    let c = plumb_dense::vcat(&n.c1, &n.c2);
    let mut d = Mat::<f64>::zeros(nz + ny, nw + nu);
    d.as_mut().submatrix_mut(0, 0, nz, nw).copy_from(&n.d11);
    d.as_mut().submatrix_mut(0, nw, nz, nu).copy_from(n.d12());
    d.as_mut().submatrix_mut(nz, 0, ny, nw).copy_from(n.d21());
    let sys = StateSpace::new(n.a.clone(), b, c, d)?;
    let fr = sys.frequency_response()?;
    let mut best = 0.0f64;
    for w in frequencies(poles) {
        let Ok(g) = fr.at(w) else {
            continue; // a pole on the axis: no bound there
        };
        let p11 = g.as_ref().submatrix(0, 0, nz, nw);
        let p12 = g.as_ref().submatrix(0, nw, nz, nu);
        let p21 = g.as_ref().submatrix(nz, 0, ny, nw);
        let par = Parallelism::Auto.par(nz.max(nw));
        if nz > nu {
            let left = project_out(p12, p11, par);
            best = best.max(sigma_max(&left, par)?);
        }
        if nw > ny {
            let right = project_out(
                p21.adjoint().to_owned().as_ref(),
                p11.adjoint().to_owned().as_ref(),
                par,
            );
            best = best.max(sigma_max(&right, par)?);
        }
    }
    Ok(if best.is_finite() {
        best * (1.0 - ROUNDING_DISCOUNT)
    } else {
        0.0
    })
}

/// `(I - Q Q^H) x` with `Q` the thin QR factor of `a` (tall): `x` without its part in the
/// range of `a`, as `Q_full [0; I] Q_full^H x` by faer's Householder kernels with plumb's `par`.
fn project_out(a: MatRef<'_, c64>, x: MatRef<'_, c64>, par: Par) -> Mat<c64> {
    use faer::linalg::householder as hh;
    use faer::linalg::qr::no_pivoting::factor as qr;
    let (m, k) = a.shape();
    let bs = qr::recommended_block_size::<c64>(m, k);
    let mut factors = a.to_owned();
    let mut coeff = Mat::<c64>::zeros(bs, k);
    let mut y = x.to_owned();
    let req = qr::qr_in_place_scratch::<c64>(m, k, bs, par, Default::default())
        .or(
            hh::apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<c64>(
                m,
                bs,
                y.ncols(),
            ),
        )
        .or(
            hh::apply_block_householder_sequence_on_the_left_in_place_scratch::<c64>(
                m,
                bs,
                y.ncols(),
            ),
        );
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    qr::qr_in_place(
        factors.as_mut(),
        coeff.as_mut(),
        par,
        stack,
        Default::default(),
    );
    hh::apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
        factors.as_ref(),
        coeff.as_ref(),
        Conj::Yes,
        y.as_mut(),
        par,
        stack,
    );
    for j in 0..y.ncols() {
        for i in 0..k {
            y[(i, j)] = c64::new(0.0, 0.0);
        }
    }
    hh::apply_block_householder_sequence_on_the_left_in_place_with_conj(
        factors.as_ref(),
        coeff.as_ref(),
        Conj::No,
        y.as_mut(),
        par,
        stack,
    );
    y
}

/// 0 and the natural frequencies `|p|` of the plant's most lightly damped poles (largest
/// `|Im p| / |Re p|`), where a building's response to the ground peaks.
fn frequencies(poles: &[c64]) -> Vec<f64> {
    let mut complex: Vec<&c64> = poles.iter().filter(|p| p.im > 0.0).collect();
    complex.sort_by(|x, y| (y.im / y.re.abs()).total_cmp(&(x.im / x.re.abs())));
    let mut w = vec![0.0];
    w.extend(complex.iter().take(POLE_FREQUENCIES).map(|p| p.norm()));
    w
}
