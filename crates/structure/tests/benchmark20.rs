//! The ASCE 20-story benchmark frame (Ohtori, Christenson, Spencer & Dyke 2004) from
//! `configs/benchmark20/frame.json`: its size, frequencies and damping against the benchmark's
//! published values.

use plumb_structure::frame_data::FrameData;
use plumb_structure::presets::{benchmark20_building, benchmark20_frame};

#[test]
fn benchmark_frame_has_291_dofs_and_its_published_frequencies() {
    let data = benchmark20_frame();
    assert_eq!(data.nodes.len(), 138);
    assert_eq!(data.elements.len(), 242);
    let b = benchmark20_building().unwrap();
    // 414 DOFs - 18 fixed - 105 slaves (Ohtori et al. 2004; Bld_NLBM.m)
    assert_eq!(b.ndof(), 291);
    assert_eq!(b.nfloors(), 20);
    let modal = b.modal().unwrap();
    let f = modal.frequencies_hz();
    // the paper's first three natural frequencies, 0.261, 0.753 and 1.30 Hz, as the
    // benchmark's definition files print them (to 4 digits), checked to 1e-4 relative; the
    // model gives 0.2613039, 0.7526463, 1.2989878
    for (fi, target) in f.iter().zip([0.2613, 0.7527, 1.2990]) {
        assert!((fi - target).abs() <= 1e-4 * target, "{fi} vs {target}");
    }
    // Rayleigh 2 % in modes 1 and 5 (the benchmark's Damp_type 3, nCutOff 5)
    for mode in [0, 4] {
        assert!((modal.damping_ratios[mode] - 0.02).abs() < 1e-12);
    }
    // between them below 2 %, above them rising (zeta = a0 / 2w + a1 w / 2)
    assert!(modal.damping_ratios[1..4].iter().all(|&z| z < 0.02));
    assert!(modal.damping_ratios[5] > 0.02);
    // the masses: seismic mass r' M r is the one-frame total of levels B1 and 3..22 (the
    // ground level's ux is fixed), 5,549,970 kg; the effective masses sum to it
    let m_seismic = b.seismic_mass();
    let one_frame: f64 = [265610.0, 281660.0, 291880.0].iter().sum::<f64>() + 18.0 * 275820.0;
    assert!(
        (m_seismic - one_frame).abs() < 1e-9 * one_frame,
        "{m_seismic}"
    );
    let total: f64 = modal.effective_mass.iter().sum();
    // to the orthogonality of the modal basis across the split between its K-reduced low
    // modes and M-reduced high ones (observed 1.9e-8)
    assert!((total - m_seismic).abs() < 1e-7 * m_seismic);
    // the base shear uses the whole building's floor masses (EvalNLBM.m's mi, two frames)
    assert_eq!(b.base_shear_masses()[0], 563320.0);
    assert_eq!(b.base_shear_masses()[19], 583760.0);
}

#[test]
fn frame_data_errors_name_the_field() {
    let mut d = benchmark20_frame();
    d.elements[5].section = "99".into();
    let e = d.building().unwrap_err().to_string();
    assert!(
        e.contains("elements[5] (id 6).section") && e.contains("99"),
        "{e}"
    );
    let mut d = benchmark20_frame();
    d.rigid_floors[0].slaves.push(1000);
    let e = d.building().unwrap_err().to_string();
    assert!(
        e.contains("rigid_floors[0].slaves") && e.contains("1000"),
        "{e}"
    );
    let err = FrameData::from_json_str("{\"nodes\": [], \"sectionz\": {}}", "x.json").unwrap_err();
    let e = err.to_string();
    assert!(e.contains("x.json") && e.contains("sectionz"), "{e}");
}
