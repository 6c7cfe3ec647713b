//! The frequency-response lower bound where hinfsyn's gamma iteration starts
//! (`diagnostics.frequency_bound`): its closed form on scalar plants, the same bound computed
//! independently on the seed plant (nalgebra: the original plant, dense LU, projectors by
//! the normal equations instead of the normalised plant, Hessenberg form and QR), and that
//! it stays below gamma_opt.

mod common;

use common::scalar_output_plant;
use common::seed::seed_plant;
use faer::Mat;
use nalgebra::{Complex, DMatrix};
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions};

type CMat = DMatrix<Complex<f64>>;

const NMEAS: usize = 3;
const NCON: usize = 5;

/// The bound's discount for rounding (relative).
const DISCOUNT: f64 = 1e-8;

#[test]
fn scalar_plants_have_the_closed_form_bound() {
    // P12 = [g; 1], P11 = [g 0; 0 0], g = 1 / (s - a): the part of P11 outside P12's range
    // has norm |g| / sqrt(1 + |g|^2), at w = 0 (the only frequency of a real pole)
    // 1 / sqrt(1 + a^2); with the pole at the origin no frequency is tried: 0
    for a in [-1.0, 1.0, 3.0] {
        let sol = hinfsyn(&scalar_output_plant(a), 1, 1, &HinfOptions::default()).unwrap();
        let exact = 1.0 / (1.0 + a * a).sqrt() * (1.0 - DISCOUNT);
        let fb = sol.diagnostics.frequency_bound;
        assert!((fb - exact).abs() < 1e-14, "a {a}: {fb} vs {exact}");
        assert!(fb < sol.gamma_opt);
    }
    let sol = hinfsyn(&scalar_output_plant(0.0), 1, 1, &HinfOptions::default()).unwrap();
    assert_eq!(sol.diagnostics.frequency_bound, 0.0);
}

/// `P(jw)` of the plant by nalgebra's dense LU.
fn response(p: &plumb_lti::StateSpace, w: f64) -> CMat {
    let c = |x: &Mat<f64>| CMat::from_fn(x.nrows(), x.ncols(), |i, j| Complex::new(x[(i, j)], 0.0));
    let n = p.nstates();
    let jwa = CMat::identity(n, n) * Complex::new(0.0, w) - c(&p.a);
    c(&p.c) * jwa.lu().solve(&c(&p.b)).unwrap() + c(&p.d)
}

/// `(I - A (A^H A)^-1 A^H) X`: X without its part in the range of the tall, full-rank A.
fn outside_range(a: &CMat, x: &CMat) -> CMat {
    let gram = a.adjoint() * a;
    x - a * gram.lu().solve(&(a.adjoint() * x)).unwrap()
}

fn sigma_max(x: &CMat) -> f64 {
    x.singular_values().max()
}

#[test]
fn the_seed_bound_matches_an_independent_computation_and_is_tight() {
    for (alpha, robust) in [(0.0, false), (1.0, false), (1.0, true)] {
        let p = seed_plant(alpha, robust);
        let off = HinfOptions::default().with_conditioning(Conditioning::Off);
        let sol = hinfsyn(&p, NMEAS, NCON, &off).unwrap();
        let (nw, nz) = (p.ninputs() - NCON, p.noutputs() - NMEAS);
        // the frequencies: 0 and |p| of the 8 poles with the largest |Im p| / |Re p|
        let mut poles: Vec<_> = p
            .poles()
            .unwrap()
            .into_iter()
            .filter(|z| z.im > 0.0)
            .collect();
        poles.sort_by(|x, y| (y.im / y.re.abs()).total_cmp(&(x.im / x.re.abs())));
        let freqs = std::iter::once(0.0).chain(poles.iter().take(8).map(|z| z.norm()));
        let mut bound: f64 = 0.0;
        for w in freqs {
            let g = response(&p, w);
            let p11 = g.view((0, 0), (nz, nw)).into_owned();
            let p12 = g.view((0, nw), (nz, NCON)).into_owned();
            let p21 = g.view((nz, 0), (NMEAS, nw)).into_owned();
            let left = outside_range(&p12, &p11);
            let right = outside_range(&p21.adjoint(), &p11.adjoint());
            bound = bound.max(sigma_max(&left)).max(sigma_max(&right));
        }
        let fb = sol.diagnostics.frequency_bound;
        let rel = (fb / (1.0 - DISCOUNT) - bound).abs() / bound;
        assert!(
            rel < 1e-9,
            "alpha {alpha}, robust {robust}: {fb} vs {bound} ({rel:e})"
        );
        assert!(fb < sol.gamma_opt);
        // measured: the plain designs' bound is within 0.3 % of gamma_opt, the robust
        // design's 25 % below it (its unmodelled input reaches z through the plant's dynamics)
        let ratio = fb / sol.gamma_opt;
        let expected = if robust { 0.70..0.80 } else { 0.99..1.0 };
        assert!(
            expected.contains(&ratio),
            "alpha {alpha}, robust {robust}: {ratio}"
        );
    }
}

#[test]
fn the_dual_plant_has_the_same_bound() {
    // transposing the plant swaps the two sides of the bound (what the controls cannot act
    // on becomes what the measurements cannot see) and keeps gamma_opt
    let p = seed_plant(1.0, false);
    let t = |x: &Mat<f64>| x.transpose().to_owned();
    let dual = plumb_lti::StateSpace::new(t(&p.a), t(&p.c), t(&p.b), t(&p.d)).unwrap();
    let off = HinfOptions::default().with_conditioning(Conditioning::Off);
    let primal = hinfsyn(&p, NMEAS, NCON, &off).unwrap();
    let dual = hinfsyn(&dual, NCON, NMEAS, &off).unwrap();
    let (a, b) = (
        primal.diagnostics.frequency_bound,
        dual.diagnostics.frequency_bound,
    );
    assert!((a - b).abs() < 1e-9 * a, "{a} vs {b}");
    assert!((primal.gamma_opt - dual.gamma_opt).abs() < 2e-4 * primal.gamma_opt);
}
