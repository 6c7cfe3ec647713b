//! The 2-D frame builder against closed forms: a cantilever's tip stiffness and frequencies, a
//! portal frame's lateral stiffness, and shear buildings recovered from rigid beams.
#![allow(clippy::needless_range_loop)]

use plumb_structure::frame::{Dof, DofState, Fixity, Frame, Section};
use plumb_structure::{ShearBuilding, StructureError};

/// A vertical cantilever of `n` equal elements, fixed at the base.
fn cantilever(n: usize, l: f64, ei: f64, ea: f64) -> (Frame, Vec<usize>) {
    let mut f = Frame::new();
    let nodes: Vec<usize> = (0..=n)
        .map(|i| f.add_node(0.0, l * i as f64 / n as f64).unwrap())
        .collect();
    for i in 0..n {
        f.add_beam_column(nodes[i], nodes[i + 1], Section { ea, ei })
            .unwrap();
    }
    f.fix(nodes[0], Fixity::FIXED).unwrap();
    (f, nodes)
}

#[test]
fn cantilever_tip_stiffness_is_3ei_over_l3() {
    let (l, ei, ea) = (6.0, 3.0e8, 1.0e10);
    for n in [1, 4, 13] {
        let (mut f, nodes) = cantilever(n, l, ei, ea);
        for &node in &nodes[1..] {
            f.add_mass(node, [1.0, 1.0, 1.0]).unwrap();
        }
        let a = f.assemble().unwrap();
        assert_eq!(a.ndof(), 3 * n);
        let k = a.lateral_stiffness(*nodes.last().unwrap()).unwrap();
        let exact = 3.0 * ei / l.powi(3);
        // Euler-Bernoulli elements are exact for end loads: rounding of a Cholesky solve
        assert!((k - exact).abs() < 1e-10 * exact, "n = {n}: {k} vs {exact}");
    }
    // an inclined cantilever: the tip's stiffness along the member is EA/L, across it 3EI/L^3,
    // so the horizontal stiffness of a member at angle t from the horizontal is
    // 1 / (cos^2 t L / EA + sin^2 t L^3 / (3 EI))
    let t: f64 = 0.6;
    let mut f = Frame::new();
    let a0 = f.add_node(0.0, 0.0).unwrap();
    let a1 = f.add_node(l * t.cos(), l * t.sin()).unwrap();
    f.add_beam_column(a0, a1, Section { ea, ei }).unwrap();
    f.fix(a0, Fixity::FIXED).unwrap();
    let k = f.assemble().unwrap().lateral_stiffness(a1).unwrap();
    let exact = 1.0 / (t.cos().powi(2) * l / ea + t.sin().powi(2) * l.powi(3) / (3.0 * ei));
    assert!((k - exact).abs() < 1e-10 * exact);
}

#[test]
fn cantilever_frequencies() {
    let (l, ei, ea) = (6.0, 3.0e8, 1.0e10);
    // a tip mass on a massless column: w^2 = 3 EI / (m L^3); the tip's rotational and vertical
    // inertia (1e-9 of m L^2 and the same m) move it by about 1e-9 relative
    let m = 2.0e4;
    let (mut f, nodes) = cantilever(3, l, ei, ea);
    for &node in &nodes[1..3] {
        f.add_mass(node, [1e-9 * m, 1e-9 * m, 1e-9 * m * l * l])
            .unwrap();
    }
    f.add_mass(nodes[3], [m, m, 1e-9 * m * l * l]).unwrap();
    let a = f.assemble().unwrap();
    let b = a.building(&[("tip".to_string(), nodes[3])], &[l]).unwrap();
    let w = b.natural_frequencies().unwrap();
    let exact = (3.0 * ei / (m * l.powi(3))).sqrt();
    assert!((w[0] - exact).abs() < 1e-7 * exact, "{} vs {exact}", w[0]);
    // a uniform cantilever (mass per length mb) with masses lumped at 100 nodes: the first two
    // frequencies converge to (beta L)^2 sqrt(EI / (mb L^4)), beta L = 1.8751, 4.6941
    // (Chopra, Dynamics of Structures, table 16.3.1), as 1/n^2 (observed 4.6e-5 and 1.6e-4)
    let n = 100;
    let mb = 500.0;
    let (mut f, nodes) = cantilever(n, l, ei, ea);
    let h = l / n as f64;
    for (i, &node) in nodes.iter().enumerate().skip(1) {
        let mi = if i == n { mb * h / 2.0 } else { mb * h };
        f.add_mass(node, [mi, mi, mi * h * h * 1e-6]).unwrap();
    }
    let a = f.assemble().unwrap();
    let b = a.building(&[("tip".to_string(), nodes[n])], &[l]).unwrap();
    let w = b.natural_frequencies().unwrap();
    for (wi, bl) in w.iter().zip([1.875104068711961f64, 4.694091132974175]) {
        let exact = bl * bl * (ei / (mb * l.powi(4))).sqrt();
        assert!((wi - exact).abs() < 1e-3 * exact, "{wi} vs {exact}");
    }
}

#[test]
fn portal_frame_lateral_stiffness() {
    // Chopra, Dynamics of Structures, eq. 1.3.5 (slope-deflection, inextensible members):
    // k = 24 EIc / h^3 (12 rho + 1) / (12 rho + 4), rho = (EIb / L) / (2 EIc / h)
    let (h, span, eic) = (3.6, 7.2, 1.5e8);
    for eib in [0.3e8, 1.5e8, 9.0e8] {
        let mut f = Frame::grid(&[h], &[span]).unwrap();
        let (b0, b1) = (f.node_at(0, 0).unwrap(), f.node_at(0, 1).unwrap());
        let (t0, t1) = (f.node_at(1, 0).unwrap(), f.node_at(1, 1).unwrap());
        // axially rigid members by constraint-free means: EA 1e6 times the bending terms
        let ea = 1e6 * 12.0 * eic / (h * h);
        f.add_beam_column(b0, t0, Section { ea, ei: eic }).unwrap();
        f.add_beam_column(b1, t1, Section { ea, ei: eic }).unwrap();
        f.add_beam_column(t0, t1, Section { ea, ei: eib }).unwrap();
        f.fix(b0, Fixity::FIXED).unwrap();
        f.fix(b1, Fixity::FIXED).unwrap();
        f.rigid_floor(t0, &[t1]).unwrap();
        let a = f.assemble().unwrap();
        // 2 nodes x 3 - 1 slave
        assert_eq!(a.ndof(), 5);
        assert_eq!(a.state(t1, Dof::Ux).unwrap(), DofState::Slave { master: 0 });
        let k = a.lateral_stiffness(t0).unwrap();
        let rho = (eib / span) / (2.0 * eic / h);
        let exact = 24.0 * eic / h.powi(3) * (12.0 * rho + 1.0) / (12.0 * rho + 4.0);
        // column shortening (EA 1e6 x the bending stiffness) changes k by about 1e-6
        assert!(
            (k - exact).abs() < 1e-5 * exact,
            "rho = {rho}: {k} vs {exact}"
        );
    }
}

/// A grid frame of `stories` x `bays` with fixed bases, rigid floors on line 0's node.
fn grid_frame(heights: &[f64], bays: &[f64], eic: &[f64], eib: f64, ea: f64) -> Frame {
    let mut f = Frame::grid(heights, bays).unwrap();
    let lines = bays.len() + 1;
    for level in 0..heights.len() {
        for line in 0..lines {
            let (a, b) = (
                f.node_at(level, line).unwrap(),
                f.node_at(level + 1, line).unwrap(),
            );
            f.add_beam_column(a, b, Section { ea, ei: eic[level] })
                .unwrap();
        }
    }
    for level in 1..=heights.len() {
        for bay in 0..bays.len() {
            let (a, b) = (
                f.node_at(level, bay).unwrap(),
                f.node_at(level, bay + 1).unwrap(),
            );
            f.add_beam_column(a, b, Section { ea, ei: eib }).unwrap();
        }
        let master = f.node_at(level, 0).unwrap();
        let slaves: Vec<usize> = (1..lines).map(|l| f.node_at(level, l).unwrap()).collect();
        f.rigid_floor(master, &slaves).unwrap();
    }
    for line in 0..lines {
        f.fix(f.node_at(0, line).unwrap(), Fixity::FIXED).unwrap();
    }
    f
}

#[test]
fn shear_building_recovered_from_rigid_beams() {
    let heights: [f64; 3] = [4.2, 3.6, 3.6];
    let bays = [6.0, 6.0];
    let eic = [3.0e8, 2.5e8, 2.0e8];
    let masses = [2.0e5, 1.9e5, 1.6e5];
    let lines = bays.len() + 1;
    let story_k: Vec<f64> = (0..3)
        .map(|s| lines as f64 * 12.0 * eic[s] / heights[s].powi(3))
        .collect();
    let sb = ShearBuilding::from_stories(&masses, &story_k, &heights).unwrap();
    let w_sb = sb.natural_frequencies().unwrap();

    // (a) rigid beams and inextensible columns by constraint: rotations and vertical
    // displacements of the floor nodes fixed; what is left is the shear building exactly
    let mut f = grid_frame(&heights, &bays, &eic, 1.0e8, 1.0e10);
    for level in 1..=3 {
        for line in 0..lines {
            let node = f.node_at(level, line).unwrap();
            f.fix(
                node,
                Fixity {
                    ux: false,
                    uy: true,
                    rz: true,
                },
            )
            .unwrap();
        }
        f.add_mass(f.node_at(level, 0).unwrap(), [masses[level - 1], 0.0, 0.0])
            .unwrap();
    }
    let a = f.assemble().unwrap();
    assert_eq!(a.ndof(), 3);
    for i in 0..3 {
        for j in 0..3 {
            let (kf, ks) = (a.k[(i, j)], sb.stiffness()[(i, j)]);
            assert!(
                (kf - ks).abs() <= 1e-14 * story_k[0],
                "K[{i}][{j}] {kf} vs {ks}"
            );
            assert_eq!(a.m[(i, j)], sb.mass()[(i, j)]);
        }
    }
    let floors: Vec<(String, usize)> = (1..=3)
        .map(|l| (format!("floor{l}"), f.node_at(l, 0).unwrap()))
        .collect();
    let b = a.building(&floors, &heights).unwrap();
    let w = b.natural_frequencies().unwrap();
    for i in 0..3 {
        assert!((w[i] - w_sb[i]).abs() < 1e-13 * w_sb[i]);
    }

    // (b) beams 1e4 times stiffer than the columns, the floor nodes free to rotate and move
    // vertically with small masses: the three lateral modes approach the shear building's as
    // the beam-to-column stiffness ratio grows (one story: 3 / (12 rho + 4) relative, rho ~ 1e4,
    // so 2.5e-5 in k and about 1e-5 in w)
    let ea = 1e6 * 12.0 * eic[0] / (heights[0] * heights[0]);
    let mut f = grid_frame(&heights, &bays, &eic, 1.0e4 * eic[0], ea);
    for level in 1..=3 {
        for line in 0..lines {
            let node = f.node_at(level, line).unwrap();
            let ux = if line == 0 { masses[level - 1] } else { 0.0 };
            f.add_mass(node, [ux, 1.0, 1e-3]).unwrap();
        }
    }
    let a = f.assemble().unwrap();
    assert_eq!(a.ndof(), 3 + 3 * 3 * 2);
    let b = a.building(&floors, &heights).unwrap();
    let w = b.natural_frequencies().unwrap();
    for i in 0..3 {
        assert!(
            (w[i] - w_sb[i]).abs() < 1e-4 * w_sb[i],
            "mode {}: {} vs {}",
            i + 1,
            w[i],
            w_sb[i]
        );
    }
}

#[test]
fn frame_input_errors() {
    let mut f = Frame::new();
    let a = f.add_node(0.0, 0.0).unwrap();
    let b = f.add_node(0.0, 3.0).unwrap();
    assert!(matches!(
        f.add_beam_column(a, 7, Section { ea: 1.0, ei: 1.0 }),
        Err(StructureError::Node {
            node: 7,
            nnodes: 2,
            ..
        })
    ));
    assert!(f
        .add_beam_column(a, a, Section { ea: 1.0, ei: 1.0 })
        .is_err());
    assert!(matches!(
        f.add_beam_column(a, b, Section { ea: -1.0, ei: 1.0 }),
        Err(StructureError::NonPositive { .. })
    ));
    f.add_beam_column(a, b, Section { ea: 1e9, ei: 1e8 })
        .unwrap();
    f.fix(a, Fixity::FIXED).unwrap();
    f.rigid_floor(b, &[a]).unwrap();
    assert!(matches!(
        f.assemble(),
        Err(StructureError::Constraint { .. })
    ));
    assert!(f.add_mass(b, [1.0, f64::NAN, 0.0]).is_err());
    // a massless rotation: M is not positive definite
    let mut g = Frame::new();
    let a = g.add_node(0.0, 0.0).unwrap();
    let b = g.add_node(0.0, 3.0).unwrap();
    g.add_beam_column(a, b, Section { ea: 1e9, ei: 1e8 })
        .unwrap();
    g.fix(a, Fixity::FIXED).unwrap();
    g.add_mass(b, [1.0, 1.0, 0.0]).unwrap();
    let asm = g.assemble().unwrap();
    assert!(matches!(
        asm.building(&[("top".into(), b)], &[3.0]),
        Err(StructureError::Dense(
            plumb_dense::DenseError::NotPositiveDefinite { what: "M" }
        ))
    ));
}
