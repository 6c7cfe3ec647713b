//! Plastic hinges (`plumb_structure::plastic`): the trilinear backbone from rest, Masing's
//! unloading branches, the element's end moments in antisymmetric bending against the backbone
//! in closed form, the elastic tangent against the assembled K, and the yielding tangent against
//! finite differences of the restoring forces.

use plumb_structure::frame::{Fixity, Frame, Section};
use plumb_structure::plastic::{Backbone, HingeState, PlasticFrame};
use plumb_structure::presets::benchmark20_plastic_frame;

/// Section 1 of the ASCE benchmark (struct20.m's mat_tbl).
fn section1() -> Backbone {
    Backbone::new("s1", 2.4959e8, 2.2584e8, 7.4866e6, 0.012659, 0.013325).unwrap()
}

/// The backbone's curvature at moment m (its inverse, in closed form).
fn curvature(bb: &Backbone, m: f64) -> f64 {
    let a = m.abs();
    let phi = if a <= bb.m1() {
        a / bb.ei1
    } else if a <= bb.m2() {
        bb.d1 + (a - bb.m1()) / bb.ei2
    } else {
        bb.d2 + (a - bb.m2()) / bb.ei3
    };
    phi.copysign(m)
}

#[test]
fn hinge_follows_the_backbone_from_rest() {
    let bb = section1();
    let mut st = HingeState::default();
    // monotonic loading in small steps, and one jump from rest: the same state (stress driven)
    for k in 1..=200 {
        let m = 1.3 * bb.m2() * k as f64 / 200.0;
        let (next, phi_p, _, _) = st.update(&bb, m);
        st = next;
        let phi = m / bb.ei1 + phi_p;
        let exact = curvature(&bb, m);
        // the units' sums against the piecewise closed form: rounding
        assert!(
            (phi - exact).abs() <= 1e-12 * exact.abs(),
            "{m}: {phi} {exact}"
        );
        assert!((bb.moment(phi) - m).abs() <= 1e-9 * m);
    }
    let (jump, _, _, _) = HingeState::default().update(&bb, 1.3 * bb.m2());
    assert_eq!(jump, st);
}

#[test]
fn unloading_follows_masing() {
    let bb = section1();
    let ma = 1.4 * bb.m2();
    let (st, pa, _, _) = HingeState::default().update(&bb, ma);
    let phia = ma / bb.ei1 + pa;
    // Masing: phi(M) = phi_a - 2 phi_backbone((M_a - M) / 2) on the way down
    let mut s = st;
    for k in 1..=100 {
        let m = ma - 2.6 * ma * k as f64 / 100.0;
        let (next, pp, _, _) = s.update(&bb, m);
        s = next;
        let phi = m / bb.ei1 + pp;
        let masing = phia - 2.0 * curvature(&bb, (ma - m) / 2.0);
        assert!(
            (phi - masing).abs() <= 1e-12 * phia,
            "{m}: {phi} vs {masing}"
        );
    }
}

#[test]
fn backbone_errors_name_the_field() {
    let e = Backbone::new("sections.7", 1.0, 2.0, 0.5, 0.1, 0.2).unwrap_err();
    assert!(e.to_string().contains("sections.7") && e.to_string().contains("decrease"));
    let e = Backbone::new("s", 3.0, 2.0, 1.0, 0.2, 0.1).unwrap_err();
    assert!(e.to_string().contains("d2"));
    assert!(Backbone::new("s", f64::NAN, 2.0, 1.0, 0.1, 0.2).is_err());
}

/// One horizontal beam-column of length l, both ends free to rotate only.
fn one_beam(l: f64, bb: Backbone) -> PlasticFrame {
    let mut f = Frame::new();
    let a = f.add_node(0.0, 0.0).unwrap();
    let b = f.add_node(l, 0.0).unwrap();
    f.add_beam_column(
        a,
        b,
        Section {
            ea: 1e10,
            ei: bb.ei1,
        },
    )
    .unwrap();
    for n in [a, b] {
        f.fix(
            n,
            Fixity {
                ux: true,
                uy: true,
                rz: false,
            },
        )
        .unwrap();
    }
    let asm = f.assemble().unwrap();
    PlasticFrame::new(&f, &asm, &[Some(bb)]).unwrap()
}

#[test]
fn antisymmetric_bending_gives_the_backbone_moment() {
    // equal end rotations theta: M_i = M_j = M with end curvature 6 theta / L (inflection at
    // mid-span), so M = backbone(6 theta / L) in closed form
    let (bb, l) = (section1(), 6.096);
    let mut pf = one_beam(l, bb);
    let mut f = [0.0; 2];
    for k in 1..=60 {
        let phi = 3.0 * bb.d1 * k as f64 / 60.0;
        let th = phi * l / 6.0;
        pf.trial(&[th, th], &mut f).unwrap();
        pf.commit(true);
        let m = bb.moment(phi);
        assert!(
            (f[0] - m).abs() <= 1e-9 * m && (f[1] - m).abs() <= 1e-9 * m,
            "{f:?} {m}"
        );
        let c = pf.end_curvatures(0);
        assert!((c[0] - phi).abs() <= 1e-9 * phi);
    }
    let r = pf.records()[0];
    assert!((r.max_ductility - 3.0).abs() < 1e-9);
    assert_eq!(pf.plastic_connections(), 2);
}

#[test]
fn elastic_tangent_is_the_assembled_stiffness() {
    let data = plumb_structure::presets::benchmark20_frame();
    let (frame, _) = data.frame().unwrap();
    let asm = frame.assemble().unwrap();
    let (mut pf, _) = benchmark20_plastic_frame().unwrap();
    let n = pf.ndof();
    let mut f = vec![0.0; n];
    pf.trial(&vec![0.0; n], &mut f).unwrap();
    let mut k = faer::Mat::<f64>::zeros(n, n);
    pf.add_tangent(|i, j, v| k[(i, j)] += v);
    let scale = (0..n).map(|i| asm.k[(i, i)].abs()).fold(0.0, f64::max);
    let diff = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| (k[(i, j)] - asm.k[(i, j)]).abs())
        .fold(0.0, f64::max);
    // the same element matrices summed in the same order: rounding of the largest entry
    assert!(diff <= 1e-13 * scale, "{diff:e} of {scale:e}");
    // and the restoring force of a displacement is K u
    let u: Vec<f64> = (0..n).map(|i| 1e-4 * ((i * 7 % 13) as f64 - 6.0)).collect();
    pf.trial(&u, &mut f).unwrap();
    for (i, fi) in f.iter().enumerate() {
        let ku: f64 = (0..n).map(|j| asm.k[(i, j)] * u[j]).sum();
        // |u| <= 6e-4: the force's rounding against the largest stiffness
        assert!((fi - ku).abs() <= 1e-10 * scale * 1e-4, "{i}: {fi} {ku}");
    }
}

#[test]
fn yielding_tangent_matches_finite_differences() {
    // a beam loaded past d2 at one end and within d1 at the other: the tangent of the trial
    // state against central differences of the restoring force (one yielding pattern on both
    // sides of the point)
    let (bb, l) = (section1(), 6.096);
    let mut pf = one_beam(l, bb);
    let mut f = [0.0; 2];
    let th = [2.5 * bb.d1 * l / 6.0, -0.2 * bb.d1 * l / 6.0];
    pf.trial(&th, &mut f).unwrap();
    let mut k = [[0.0; 2]; 2];
    pf.add_tangent(|i, j, v| k[i][j] += v);
    let eps = 1e-9;
    for j in 0..2 {
        let (mut up, mut dn) = (th, th);
        up[j] += eps;
        dn[j] -= eps;
        let (mut fu, mut fd) = ([0.0; 2], [0.0; 2]);
        pf.trial(&up, &mut fu).unwrap();
        pf.trial(&dn, &mut fd).unwrap();
        for i in 0..2 {
            let fdv = (fu[i] - fd[i]) / (2.0 * eps);
            // piecewise linear: the difference quotient is exact up to the rounding of f / eps
            assert!(
                (fdv - k[i][j]).abs() <= 1e-5 * k[0][0],
                "{i}{j}: {fdv} {}",
                k[i][j]
            );
        }
    }
    // the yielding end is softer than the elastic 4 EI / L
    assert!(k[0][0] < 0.5 * 4.0 * bb.ei1 / l);
}

/// The hinge map of one beam bent past yield: one member, both connections plastic at the
/// closed-form ductility, each mark 12 % of the member in from its own end.
#[test]
fn hinge_map_marks_the_yielded_ends() {
    use plumb_structure::hinge_map::{HingeMap, MARK_INSET};
    let (bb, l) = (section1(), 6.096);
    let mut pf = one_beam(l, bb);
    let map = HingeMap::of(&pf);
    assert_eq!(map.members, vec![[(0.0, 0.0), (l, 0.0)]]);
    assert_eq!((map.marks.len(), map.plastic_connections()), (2, 0));
    let mut f = [0.0; 2];
    // antisymmetric bending to end curvature 2 d1: ductility 2 at both ends
    let th = 2.0 * bb.d1 * l / 6.0;
    for k in 1..=40 {
        let s = th * k as f64 / 40.0;
        pf.trial(&[s, s], &mut f).unwrap();
        pf.commit(true);
    }
    let map = HingeMap::of(&pf);
    assert_eq!(map.plastic_connections(), 2);
    // rounding of the element Newton (seen 0), the backbone's 1e-9 above
    assert!((map.peak_ductility() - 2.0).abs() < 1e-9);
    for m in &map.marks {
        let x = if m.connection.end == 0 {
            MARK_INSET * l
        } else {
            (1.0 - MARK_INSET) * l
        };
        assert!((m.at.0 - x).abs() < 1e-12 * l && m.at.1 == 0.0, "{m:?}");
    }
    assert_eq!(map.extent(), Some(((0.0, l), (0.0, 0.0))));
}
