use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{Divergence, Hold, Kernel, LsimMethod, LsimPlan, ModalOptions, Record};
use std::time::Instant;
fn best<F: FnMut()>(mut f: F) -> f64 {
    f();
    let mut b = f64::INFINITY;
    for _ in 0..7 {
        let s = Instant::now();
        f();
        b = b.min(s.elapsed().as_secs_f64());
    }
    b
}
fn building(n: usize) -> StateSpace {
    let (mass, k) = (2.2e5_f64, 1.06e8_f64);
    let omega = |j: usize| {
        let x = (2 * j - 1) as f64 * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64);
        2.0 * (k / mass).sqrt() * x.sin()
    };
    let (wi, wj) = (omega(1), omega(5.min(n)));
    let (a0, a1) = (2.0 * 0.05 * wi * wj / (wi + wj), 2.0 * 0.05 / (wi + wj));
    let km = Mat::from_fn(n, n, |i, j| {
        if i == j {
            if i + 1 < n {
                2.0 * k
            } else {
                k
            }
        } else if i.abs_diff(j) == 1 {
            -k
        } else {
            0.0
        }
    });
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            (j == n + i) as u8 as f64
        } else {
            let r = i - n;
            let c = j % n;
            let kk = km[(r, c)] / mass;
            if j < n {
                -kk
            } else {
                -(a1 * kk + if r == c { a0 } else { 0.0 })
            }
        }
    });
    let b = Mat::from_fn(2 * n, 1, |i, _| if i >= n { -1.0 } else { 0.0 });
    let c = Mat::from_fn(n, 2 * n, |i, j| {
        if j == i {
            1.0
        } else if i > 0 && j == i - 1 {
            -1.0
        } else {
            0.0
        }
    });
    StateSpace::new(a, b, c, Mat::zeros(n, 1)).unwrap()
}
fn main() {
    let steps = 5372;
    let dt = 0.01;
    let u: Vec<f64> = (0..steps)
        .map(|k| ((k as f64) * 0.037).sin() * (1.0 + (k as f64 * 0.001).cos()))
        .collect();
    for stories in [5usize, 25, 50, 100, 200] {
        let sys = building(stories);
        let mut line = format!(
            "stories {stories:3} (n={:3}, r={:3}):",
            2 * stories,
            stories
        );
        let mut hs = vec![];
        for method in [LsimMethod::Dense, LsimMethod::Modal] {
            let t0 = Instant::now();
            let plan = LsimPlan::with_method(
                &sys,
                dt,
                Hold::Foh,
                &Record::Outputs,
                method,
                &ModalOptions::default(),
            )
            .unwrap();
            let tp = t0.elapsed().as_secs_f64();
            let tr = best(|| {
                std::hint::black_box(
                    plan.run(&[&u[..]], None, Divergence::default(), Kernel::Loops)
                        .unwrap(),
                );
            });
            let h = plan
                .run(&[&u[..]], None, Divergence::default(), Kernel::Loops)
                .unwrap();
            let rep = h.report.clone().unwrap();
            hs.push(h);
            line += &format!(
                " {method:?}: plan {:.3} ms run {:.3} ms ({:?} bound {:?})",
                tp * 1e3,
                tr * 1e3,
                rep.path,
                rep.modal.and_then(|m| m.error_bound)
            );
        }
        let dev = hs[0]
            .signals
            .iter()
            .zip(&hs[1].signals)
            .map(|(a, b)| {
                let p = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                a.iter()
                    .zip(b)
                    .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
                    / p
            })
            .fold(0.0, f64::max);
        println!("{line} dev {dev:.2e}");
    }
}
