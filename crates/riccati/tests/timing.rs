//! Rough timings (ignored; run with --ignored --nocapture).
mod common;
use common::*;
use std::time::Instant;

#[test]
#[ignore]
fn timings() {
    let (a, g, q) = random_care(300, 200);
    let h = Mat::from_fn(400, 400, |i, j| match (i < 200, j < 200) {
        (true, true) => a[(i, j)],
        (true, false) => -g[(i, j - 200)],
        (false, true) => -q[(i - 200, j)],
        (false, false) => -a[(j - 200, i - 200)],
    });
    let t = Instant::now();
    let mut s = plumb_riccati::schur::real_schur(h.as_ref()).unwrap();
    println!("schur 400: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let k = plumb_riccati::schur::reorder_stable_first(&mut s);
    println!(
        "reorder 400: {:.1} ms ({k})",
        t.elapsed().as_secs_f64() * 1e3
    );
    let t = Instant::now();
    let _ = h.eigenvalues().unwrap();
    println!(
        "faer eigenvalues 400: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let t = Instant::now();
    let _ = plumb_riccati::lyap(
        (&a - Mat::<f64>::identity(200, 200) * faer::Scale(3.0)).as_ref(),
        q.as_ref(),
    )
    .unwrap();
    println!("lyap 200: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let mut opts = plumb_riccati::CareOptions::default();
    opts.refine_steps = 0;
    opts.residual_tol = 1.0;
    let _ = plumb_riccati::care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap();
    println!(
        "care sign 200 no refine: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
}
use faer::Mat;

#[test]
#[ignore]
fn refine_study() {
    let (a, g, q) = random_care(300, 200);
    for method in [
        plumb_riccati::CareMethod::Sign,
        plumb_riccati::CareMethod::Schur,
    ] {
        for balance in [true, false] {
            for steps in [0usize, 1, 2, 4] {
                let mut o = plumb_riccati::CareOptions::default();
                o.method = method;
                o.balance = balance;
                o.refine_steps = steps;
                o.residual_tol = 1.0;
                let s = plumb_riccati::care_with(a.as_ref(), g.as_ref(), q.as_ref(), &o).unwrap();
                println!("{method:?} balance={balance} steps<={steps}: taken {} residual {:.2e} ||X|| {:.2e}", s.refine_steps, s.residual, fro(&s.x));
            }
        }
    }
}
