//! Controllers that differ from an earlier one only in their device (configs/devices.toml's
//! `*-sat`, first-order and hydraulic variants) share its design: the same controller
//! matrices, designed once. The evidence that the design ran once is the failure of an
//! infeasible fixed level: the variant's error is the shared design's, not a design of its
//! own.

mod common;
use common::{replace_once, workspace};

use xtask::config::{self, Experiment};

/// configs/devices.toml with its records cut to `seconds`.
fn devices(seconds: f64) -> String {
    std::fs::read_to_string(workspace().join("configs/devices.toml"))
        .unwrap()
        .replace(
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"",
            &format!("file = \"records/RSN6_IMPVALL_ELC180.AT2\"\nwindow_s = [0.0, {seconds}]"),
        )
}

fn parse(text: &str) -> Experiment {
    config::parse(&workspace().join("configs/devices.toml"), text).unwrap_or_else(|e| panic!("{e}"))
}

fn index(exp: &Experiment, name: &str) -> usize {
    exp.controllers.iter().position(|c| c.name == name).unwrap()
}

fn designs(exp: &Experiment) -> Vec<Result<xtask::designed::Designed, xtask::Error>> {
    let model = xtask::model::nominal_model(exp).unwrap();
    let signals: Vec<_> = exp
        .excitations
        .iter()
        .map(|e| xtask::excite::signals(exp, e).unwrap())
        .collect();
    let buildings = xtask::perturbed::BoxBuildings::new(exp).unwrap();
    let pb = indicatif::ProgressBar::hidden();
    xtask::robustness::design_all(exp, &model, &signals, &buildings, &pb).unwrap()
}

#[test]
fn the_device_variants_share_their_primary_design() {
    let exp = parse(&devices(3.0));
    let shared: Vec<(String, Option<String>)> = (0..exp.controllers.len())
        .map(|i| {
            let p = xtask::robustness::shared_design(&exp, i);
            (
                exp.controllers[i].name.clone(),
                p.map(|p| exp.controllers[p].name.clone()),
            )
        })
        .collect();
    let want = |s: &str, p: Option<&str>| (s.to_owned(), p.map(str::to_owned));
    assert_eq!(
        shared,
        vec![
            want("uncontrolled", None),
            want("hinf", None),
            want("hinf-sync", None),
            want("hinf-sat", Some("hinf")),
            want("hinf-sync-sat", Some("hinf-sync")),
            want("hinf-sync-first-order", Some("hinf-sync")),
            want("hinf-sync-hydraulic", Some("hinf-sync")),
            // clipped_optimal takes its primary's design by its own rule
            want("mr-clipped", None),
        ]
    );
    let d = designs(&exp);
    let k = |name: &str| {
        let d = d[index(&exp, name)].as_ref().unwrap();
        assert_eq!(
            d.index,
            index(&exp, name),
            "{name}: the copy keeps its own index"
        );
        (d.controller.clone().unwrap(), d.gamma)
    };
    for (variant, primary) in [
        ("hinf-sat", "hinf"),
        ("hinf-sync-sat", "hinf-sync"),
        ("hinf-sync-hydraulic", "hinf-sync"),
    ] {
        let ((kv, gv), (kp, gp)) = (k(variant), k(primary));
        assert_eq!(gv, gp, "{variant}");
        for (a, b) in [
            (&kv.a, &kp.a),
            (&kv.b, &kp.b),
            (&kv.c, &kp.c),
            (&kv.d, &kp.d),
        ] {
            assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()), "{variant}");
            for i in 0..a.nrows() {
                for j in 0..a.ncols() {
                    assert_eq!(a[(i, j)].to_bits(), b[(i, j)].to_bits(), "{variant}");
                }
            }
        }
    }
    // A different design input is a design of its own: hinf-sat with another sync.
    let other = parse(&replace_once(
        &devices(3.0),
        "name = \"hinf-sat\"\nkind = \"hinf\"",
        "name = \"hinf-sat\"\nkind = \"hinf\"\ngamma_tol = 1e-3",
    ));
    assert_eq!(
        xtask::robustness::shared_design(&other, index(&other, "hinf-sat")),
        None
    );
}

#[test]
fn an_infeasible_shared_design_fails_once_for_both() {
    // gamma = 1.0 is below hinf's optimum (1.62): the design fails. hinf-sat's failure is
    // hinf's, reported as the design it shares, not a second synthesis of its own.
    let text = devices(2.0);
    let text = replace_once(
        &text,
        "name = \"hinf\"\nkind = \"hinf\"",
        "name = \"hinf\"\nkind = \"hinf\"\ngamma = 1.0",
    );
    let text = replace_once(
        &text,
        "name = \"hinf-sat\"\nkind = \"hinf\"",
        "name = \"hinf-sat\"\nkind = \"hinf\"\ngamma = 1.0",
    );
    let exp = parse(&text);
    let d = designs(&exp);
    let primary = d[index(&exp, "hinf")].as_ref().unwrap_err().to_string();
    let variant = d[index(&exp, "hinf-sat")].as_ref().unwrap_err().to_string();
    assert!(
        variant.contains("the design it shares with `hinf` failed") && variant.contains(&primary),
        "hinf-sat: {variant}\nhinf: {primary}"
    );
}
