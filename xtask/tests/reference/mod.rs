//! An independent check of an experiment's controlled runs and designs, from its output
//! files alone (nalgebra; no plumb code but the JSON parser's and plumb-lti's `StateSpace`
//! as a container): every exported controller (`controllers/<name>.json`) is closed around
//! its exported plant (`plants/<name>.json`) by the loop equations, driven by the record and
//! f(t) as the test reads them, and integrated exactly for inputs linear between samples
//! (first-order hold from nalgebra's matrix exponential of the block matrix
//! `[[A dt, B dt, 0], [0, 0, I], [0, 0, 0]]`); the peaks of that simulation are compared with
//! summary.json's. The w -> z loop of each design is swept by the synthesis tests' reference
//! (crates/synthesis/tests/common/oracle.rs) against `achieved_hinf_norm`.
#![allow(dead_code)]

#[path = "../../../crates/synthesis/tests/common/oracle.rs"]
pub mod oracle;

use std::path::Path;

use nalgebra::DMatrix;

type M = DMatrix<f64>;

/// A system file of the outputs: its matrices, input names and partition.
pub struct SystemFile {
    pub a: M,
    pub b: M,
    pub c: M,
    pub d: M,
    pub input_names: Vec<String>,
    pub nmeas: usize,
    pub ncon: usize,
}

fn matrix(v: &serde_json::Value, rows: usize, cols: usize) -> M {
    let r = v.as_array().expect("a matrix is an array of rows");
    assert_eq!(r.len(), rows, "matrix rows");
    M::from_fn(rows, cols, |i, j| {
        r[i].as_array().expect("a row is an array")[j]
            .as_f64()
            .expect("a number")
    })
}

fn count(v: &serde_json::Value) -> usize {
    v.as_array().map_or(0, |r| r.len())
}

/// Reads `plants/<name>.json` or `controllers/<name>.json` (row-major nested arrays; an
/// empty `a` for a static controller).
pub fn read_system(path: &Path) -> SystemFile {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let n = count(&v["a"]);
    let (p, m) = (count(&v["c"]).max(count(&v["d"])), count(&v["input_names"]));
    let input_names: Vec<String> = v["input_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect();
    SystemFile {
        a: matrix(&v["a"], n, n),
        b: if n == 0 {
            M::zeros(0, m)
        } else {
            matrix(&v["b"], n, m)
        },
        c: if n == 0 {
            M::zeros(p, 0)
        } else {
            matrix(&v["c"], p, n)
        },
        d: matrix(&v["d"], p, m),
        input_names,
        nmeas: v["nmeas"].as_u64().unwrap() as usize,
        ncon: v["ncon"].as_u64().unwrap() as usize,
    }
}

impl SystemFile {
    pub fn state_space(&self) -> plumb_lti::StateSpace {
        let f = |m: &M| faer::Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
        plumb_lti::StateSpace::new(f(&self.a), f(&self.b), f(&self.c), f(&self.d)).unwrap()
    }
}

/// The run loop: plant `p` (states `x = [q; q']` of `nfloors` floors), controller `k`
/// (`u = K y`), driven by the plant's inputs w and, when the plant has no input f, by f
/// entering the state derivative through `bf`; states `[x; xk]`, inputs `[w; f]`, outputs
/// `[q; u; q'']`, q'' the floors' accelerations relative to the ground. With
/// `E = (I - Dk D22)^-1`: `u = E (Dk C2 x + Ck xk + Dk D21 w)`, `y = C2 x + D21 w + D22 u`.
pub fn run_loop(p: &SystemFile, k: &SystemFile, bf: &[f64], nfloors: usize) -> (M, M, M, M) {
    let (nmeas, ncon) = (p.nmeas, p.ncon);
    let (n, nk) = (p.a.nrows(), k.a.nrows());
    let nw = p.b.ncols() - ncon;
    let nz = p.c.nrows() - nmeas;
    let has_f = p.input_names.iter().any(|s| s == "f_unmodelled");
    let nin = nw + usize::from(!has_f);
    let mut b1 = M::zeros(n, nin);
    b1.view_mut((0, 0), (n, nw))
        .copy_from(&p.b.view((0, 0), (n, nw)));
    if !has_f {
        for i in 0..n {
            b1[(i, nw)] = bf[i];
        }
    }
    let b2 = p.b.view((0, nw), (n, ncon)).into_owned();
    let c2 = p.c.view((nz, 0), (nmeas, n)).into_owned();
    let mut d21 = M::zeros(nmeas, nin);
    d21.view_mut((0, 0), (nmeas, nw))
        .copy_from(&p.d.view((nz, 0), (nmeas, nw)));
    let d22 = p.d.view((nz, nw), (nmeas, ncon)).into_owned();
    let e = (M::identity(ncon, ncon) - &k.d * &d22)
        .try_inverse()
        .expect("I - Dk D22 invertible");
    let ux = &e * &k.d * &c2;
    let uk = &e * &k.c;
    let uw = &e * &k.d * &d21;
    let yx = &c2 + &d22 * &ux;
    let yk = &d22 * &uk;
    let yw = &d21 + &d22 * &uw;
    let ns = n + nk;
    let mut a = M::zeros(ns, ns);
    a.view_mut((0, 0), (n, n)).copy_from(&(&p.a + &b2 * &ux));
    a.view_mut((0, n), (n, nk)).copy_from(&(&b2 * &uk));
    a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * &yx));
    a.view_mut((n, n), (nk, nk)).copy_from(&(&k.a + &k.b * &yk));
    let mut b = M::zeros(ns, nin);
    b.view_mut((0, 0), (n, nin)).copy_from(&(&b1 + &b2 * &uw));
    b.view_mut((n, 0), (nk, nin)).copy_from(&(&k.b * &yw));
    // outputs: q, u, then q'' = the velocity rows of the state derivative
    let no = nfloors + ncon + nfloors;
    let mut c = M::zeros(no, ns);
    let mut d = M::zeros(no, nin);
    for i in 0..nfloors {
        c[(i, i)] = 1.0;
    }
    c.view_mut((nfloors, 0), (ncon, n)).copy_from(&ux);
    c.view_mut((nfloors, n), (ncon, nk)).copy_from(&uk);
    d.view_mut((nfloors, 0), (ncon, nin)).copy_from(&uw);
    let r = nfloors + ncon;
    c.view_mut((r, 0), (nfloors, ns))
        .copy_from(&a.view((nfloors, 0), (nfloors, ns)));
    d.view_mut((r, 0), (nfloors, nin))
        .copy_from(&b.view((nfloors, 0), (nfloors, nin)));
    (a, b, c, d)
}

/// First-order-hold discretisation: `(Phi, G1 - G2, G2)` with
/// `x[k+1] = Phi x[k] + (G1 - G2) u[k] + G2 u[k+1]` from nalgebra's matrix exponential.
pub fn foh(a: &M, b: &M, dt: f64) -> (M, M, M) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = M::zeros(n + 2 * m, n + 2 * m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    big.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    for i in 0..m {
        big[(n + i, n + m + i)] = 1.0;
    }
    let e = big.exp();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let g1 = e.view((0, n), (n, m)).into_owned();
    let g2 = e.view((0, n + m), (n, m)).into_owned();
    (phi, &g1 - &g2, g2)
}

/// Peaks of one run: per floor or story, floor 1 first.
#[derive(Debug, Clone)]
pub struct Peaks {
    pub displacement: Vec<f64>,
    pub drift: Vec<f64>,
    pub abs_acceleration: Vec<f64>,
    pub force: Vec<f64>,
}

/// Simulates the loop of [`run_loop`] under `inputs` (one row per loop input, a column per
/// sample of step `dt`, from rest) and returns its peaks; forces are `u * unit_n` (one
/// actuator per story), absolute accelerations `q'' + a_g` with `a_g` the loop's input 0.
pub fn simulate(sys: &(M, M, M, M), inputs: &M, dt: f64, nfloors: usize, unit_n: f64) -> Peaks {
    let (a, b, c, d) = sys;
    let (phi, g0, g1) = foh(a, b, dt);
    let mut x = nalgebra::DVector::<f64>::zeros(a.nrows());
    let mut p = Peaks {
        displacement: vec![0.0; nfloors],
        drift: vec![0.0; nfloors],
        abs_acceleration: vec![0.0; nfloors],
        force: vec![0.0; nfloors],
    };
    let steps = inputs.ncols();
    for k in 0..steps {
        let w = inputs.column(k).into_owned();
        let y = c * &x + d * &w;
        for i in 0..nfloors {
            let q = y[i];
            let below = if i == 0 { 0.0 } else { y[i - 1] };
            p.displacement[i] = p.displacement[i].max(q.abs());
            p.drift[i] = p.drift[i].max((q - below).abs());
            p.force[i] = p.force[i].max((y[nfloors + i] * unit_n).abs());
            let acc = y[2 * nfloors + i] + w[0];
            p.abs_acceleration[i] = p.abs_acceleration[i].max(acc.abs());
        }
        if k + 1 < steps {
            let w1 = inputs.column(k + 1).into_owned();
            x = &phi * &x + &g0 * &w + &g1 * &w1;
        }
    }
    p
}
