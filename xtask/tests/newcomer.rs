//! The paths a new user walks: suggestions for misspelt fields, keywords and names; lists of
//! the wrong length blamed on the right list; plausibility warnings; record paths; fields
//! that would be ignored; the coupling rule of plumb-sync; errors raised while running that
//! name the table and say what to try; the `plumb` command from another folder.

mod common;
use common::{empty_dir, paper_text, quiet, replace_once, workspace};

use xtask::config::{self, ConfigErrorKind as K};

/// Parses `text` as if it were `configs/<tag>.toml` of the repository.
fn parse(tag: &str, text: &str) -> Result<config::Experiment, config::ConfigError> {
    config::parse(&workspace().join(format!("configs/{tag}.toml")), text)
}

fn error(tag: &str, text: &str) -> config::ConfigError {
    match parse(tag, text) {
        Err(e) => e,
        Ok(_) => panic!("{tag}: expected an error, the file validated"),
    }
}

/// A small study: the seed building, uncontrolled and LQG, 2 s of El Centro.
fn small(record: &str) -> String {
    let text = std::fs::read_to_string(workspace().join("configs/paper.toml")).unwrap();
    let head = &text[..text.find("[[controllers]]").unwrap()];
    format!(
        "{head}[[controllers]]\nname = \"uncontrolled\"\nkind = \"none\"\n\n[[controllers]]\nname = \"lqg\"\nkind = \"lqg\"\n\n[[excitations]]\nname = \"elcentro\"\nkind = \"record\"\nfile = \"{record}\"\nwindow_s = [0.0, 2.0]\n"
    )
}

#[test]
fn misspelt_field_suggests_the_nearest() {
    let t = replace_once(
        &paper_text(5.0),
        "stiffnesses_n_per_m =",
        "stiffness_n_per_m =",
    );
    let e = error("misspelt", &t);
    assert_eq!(e.kind, K::UnknownField, "{e}");
    assert_eq!(e.field, "structure.stiffness_n_per_m", "{e}");
    assert!(
        e.to_string()
            .contains("did you mean `stiffnesses_n_per_m`?"),
        "{e}"
    );
}

#[test]
fn misspelt_keyword_suggests_the_nearest() {
    let t = replace_once(&paper_text(5.0), "kind = \"matrix\"", "kind = \"matrx\"");
    let e = error("keyword", &t);
    assert_eq!(e.kind, K::UnknownKeyword, "{e}");
    assert_eq!(e.field, "structure.damping.kind", "{e}");
    let msg = e.to_string();
    assert!(msg.contains("did you mean `matrix`?"), "{msg}");
    assert!(msg.contains("none, matrix, rayleigh, modal"), "{msg}");
}

#[test]
fn keyword_in_an_array_table_names_its_index() {
    let t = replace_once(&paper_text(5.0), "kind = \"lqg\"", "kind = \"lgq\"");
    let e = error("kwindex", &t);
    assert_eq!(e.kind, K::UnknownKeyword, "{e}");
    assert_eq!(e.field, "controllers[1].kind", "{e}");
    assert!(e.to_string().contains("did you mean `lqg`?"), "{e}");
}

#[test]
fn misspelt_name_suggests_the_nearest() {
    let t = replace_once(
        &paper_text(5.0),
        "controllers = [\"uncontrolled\", \"hinf\", \"hinf-sync\"",
        "controllers = [\"uncontrolled\", \"hinf\", \"hinf-snyc\"",
    );
    let e = error("name", &t);
    assert_eq!(e.kind, K::Reference, "{e}");
    assert!(e.to_string().contains("did you mean `hinf-sync`?"), "{e}");
}

#[test]
fn wrong_length_blames_the_list_that_disagrees_with_stories() {
    // `stories` given: the list that disagrees with it is blamed.
    let t = replace_once(
        &paper_text(5.0),
        "[structure]\nmasses_kg = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3]",
        "[structure]\nstories = 5\nmasses_kg = [215.2e3, 209.2e3, 207.0e3, 204.8e3]",
    );
    let e = error("blame1", &t);
    assert_eq!(
        (e.kind, e.field.as_str()),
        (K::Length, "structure.masses_kg"),
        "{e}"
    );
    assert!(e.message.contains("`structure.stories` = 5"), "{e}");
    // No `stories`: the first list sets the count, a later one that disagrees is blamed.
    let t = replace_once(
        &paper_text(5.0),
        "[147e6, 113e6, 99e6, 89e6, 84e6]",
        "[147e6, 113e6, 99e6, 89e6]",
    );
    let e = error("blame2", &t);
    assert_eq!(
        (e.kind, e.field.as_str()),
        (K::Length, "structure.stiffnesses_n_per_m"),
        "{e}"
    );
    assert!(e.message.contains("`structure.masses_kg` has 5"), "{e}");
    // Per-story lists elsewhere say what they disagree with, too.
    let t = replace_once(&paper_text(5.0), "alpha = 1.0", "alpha = [1.0, 1.0]");
    let e = error("blame3", &t);
    assert_eq!(
        (e.kind, e.field.as_str()),
        (K::Length, "regulated.alpha"),
        "{e}"
    );
    assert!(e.message.contains("`structure.masses_kg` has 5"), "{e}");
}

#[test]
fn implausible_values_warn_but_validate() {
    // Masses in tonnes: every floor below 1e3 kg, and the first period far too short.
    let t = replace_once(
        &paper_text(5.0),
        "masses_kg = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3]",
        "masses_kg = [215.2, 209.2, 207.0, 204.8, 266.1]",
    );
    let exp = parse("tonnes", &t).expect("implausible is not invalid");
    let masses: Vec<_> = exp
        .warnings
        .iter()
        .filter(|w| w.field.as_deref() == Some("structure.masses_kg"))
        .collect();
    assert_eq!(masses.len(), 1, "one warning per field: {:?}", exp.warnings);
    assert!(
        masses[0]
            .message
            .contains("every floor has a mass below 1e3 kg"),
        "{:?}",
        masses[0]
    );
    assert!(
        exp.warnings
            .iter()
            .any(|w| w.message.contains("first natural period")),
        "{:?}",
        exp.warnings
    );
    let line = t.lines().position(|l| l.starts_with("masses_kg")).unwrap() + 1;
    assert!(exp.warnings.iter().all(|w| w.line.is_some()));
    assert_eq!(exp.warnings[0].line, Some(line));
    // Stiffness in MN/m.
    let t = replace_once(
        &paper_text(5.0),
        "[147e6, 113e6, 99e6, 89e6, 84e6]",
        "[147, 113, 99, 89, 84]",
    );
    let exp = parse("soft", &t).unwrap();
    assert!(exp
        .warnings
        .iter()
        .any(|w| w.field.as_deref() == Some("structure.stiffnesses_n_per_m")));
    // A damping ratio given in percent.
    let text = std::fs::read_to_string(workspace().join("configs/tall.toml")).unwrap();
    let t = replace_once(&text, "ratios = [0.05, 0.05]", "ratios = [5.0, 5.0]");
    let exp = parse("percent", &t).unwrap();
    assert!(
        exp.warnings
            .iter()
            .any(|w| w.field.as_deref() == Some("structure.damping")
                && w.message.contains("damping ratio")),
        "{:?}",
        exp.warnings
    );
    // A section nothing uses.
    let exp = parse("unused", &small("records/RSN6_IMPVALL_ELC180.AT2")).unwrap();
    assert!(
        exp.warnings
            .iter()
            .any(|w| w.field.as_deref() == Some("unmodelled") && w.message.contains("no effect")),
        "{:?}",
        exp.warnings
    );
    // f(t) given but acting in no run.
    let t = replace_once(
        &paper_text(5.0),
        "unmodelled = true ",
        "unmodelled = false ",
    );
    let exp = parse("noft", &t).unwrap();
    let fields: Vec<_> = exp
        .warnings
        .iter()
        .filter_map(|w| w.field.clone())
        .collect();
    assert_eq!(
        fields,
        ["unmodelled.amplitude", "unmodelled.omega_rad_s"],
        "{:?}",
        exp.warnings
    );
    // The shipped configs are plausible.
    for f in ["paper", "records", "robustness", "tradeoff", "tall"] {
        let exp = config::load(&workspace().join(format!("configs/{f}.toml"))).unwrap();
        assert!(exp.warnings.is_empty(), "{f}: {:?}", exp.warnings);
    }
}

#[test]
fn warnings_reach_the_summary_and_the_report() {
    let t = replace_once(
        &small("records/RSN6_IMPVALL_ELC180.AT2"),
        "[147e6, 113e6, 99e6, 89e6, 84e6]",
        "[147e6, 113e6, 99e6, 89e6, 84e3]",
    );
    let exp = parse("warned", &t).unwrap();
    let out = empty_dir("warned");
    let opts = quiet(&out);
    xtask::run_experiment(&exp, &out, &opts).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let w = s["warnings"].as_array().unwrap();
    assert!(
        w.iter()
            .any(|w| w["field"] == "structure.stiffnesses_n_per_m"
                && w["message"]
                    .as_str()
                    .unwrap()
                    .contains("story 5 has a stiffness")),
        "{w:?}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Warnings"), "{report}");
    assert!(
        report.contains("`structure.stiffnesses_n_per_m`"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn record_paths_resolve_beside_the_config_and_name_every_path_tried() {
    let dir = empty_dir("records");
    std::fs::create_dir_all(dir.join("study/motions")).unwrap();
    std::fs::copy(
        workspace().join("records/RSN6_IMPVALL_ELC180.AT2"),
        dir.join("study/motions/elc.AT2"),
    )
    .unwrap();
    let cfg = dir.join("study/my.toml");
    let exp = config::parse(&cfg, &small("motions/elc.AT2")).expect("beside the config");
    assert_eq!(exp.excitations.len(), 1);
    // Not found: every place looked at is named.
    let e = config::parse(&cfg, &small("motions/nowhere.AT2")).unwrap_err();
    assert_eq!(e.kind, K::MissingRecord, "{e}");
    let tried = config::resolve_path(&cfg, "motions/nowhere.AT2").unwrap_err();
    assert!(tried.len() >= 3, "{tried:?}");
    for p in &tried {
        assert!(
            e.message.contains(&p.display().to_string()),
            "`{}` not named: {e}",
            p.display()
        );
    }
    // A copy of a shipped config finds the shipped records from any folder.
    let exp = config::parse(&cfg, &small("records/RSN6_IMPVALL_ELC180.AT2"))
        .expect("shipped record found");
    assert_eq!(exp.excitations[0].name, "elcentro");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_window_past_the_record_end_needs_pad() {
    let t = replace_once(
        &paper_text(5.0),
        "window_s = [0.0, 5]",
        "window_s = [50.0, 60.0]",
    );
    let e = error("pastend", &t);
    assert_eq!(
        (e.kind, e.field.as_str()),
        (K::Invalid, "excitations[0].window_s"),
        "{e}"
    );
    assert!(e.to_string().contains("pad = true"), "{e}");
    let t = replace_once(
        &paper_text(5.0),
        "window_s = [0.0, 5]",
        "window_s = [50.0, 60.0]\npad = true",
    );
    let exp = parse("padded", &t).expect("padding asked for");
    let config::Motion::Record {
        record,
        description,
    } = &exp.excitations[0].motion
    else {
        panic!("a record");
    };
    assert_eq!(record.len(), 1001, "{description}");
    assert!(record.accel_mps2[400..].iter().all(|a| *a == 0.0));
    assert!(description.contains("padded with zeros"), "{description}");
}

#[test]
fn fields_that_would_be_ignored_are_errors() {
    let base = paper_text(5.0);
    for (tag, from, to, field) in [
        (
            "model",
            "kind = \"record\"\nfile = \"records/RSN6_IMPVALL_ELC180.AT2\"",
            "kind = \"record\"\nmodel = \"kanai_tajimi\"\nfile = \"records/RSN6_IMPVALL_ELC180.AT2\"",
            "excitations[0].model",
        ),
        (
            "floor",
            "kind = \"story_peaks\"\nquantity = \"drift\"",
            "kind = \"story_peaks\"\nquantity = \"drift\"\nfloor = 2",
            "figures[5].floor",
        ),
        (
            "backoff",
            "name = \"hinf\"\nkind = \"hinf\"\n",
            "name = \"hinf\"\nkind = \"hinf\"\ngamma = 2.0\nbackoff = 1.1\n",
            "controllers[2].backoff",
        ),
        (
            "syncnone",
            "name = \"uncontrolled\"\nkind = \"none\"\n",
            "name = \"uncontrolled\"\nkind = \"none\"\nsync = true\n",
            "controllers[0].sync",
        ),
        (
            "ratios",
            "kind = \"matrix\"",
            "kind = \"matrix\"\nratios = [0.05, 0.05]",
            "structure.damping.ratios",
        ),
    ] {
        let e = error(tag, &replace_once(&base, from, to));
        assert_eq!((e.kind, e.field.as_str()), (K::Invalid, field), "{tag}: {e}");
    }
}

#[test]
fn coupling_is_judged_by_plumb_syncs_condition_number() {
    // I - 0.5 T on 40 stories: determinant 0.5^40 ~ 1e-12, but condition number about 3.
    let text = std::fs::read_to_string(workspace().join("configs/tall.toml")).unwrap();
    let stiff: Vec<String> = (0..40)
        .map(|i| format!("{:e}", 3e8 - 5e6 * i as f64))
        .collect();
    let t = text
        .replace("stories = 20", "stories = 40")
        .replace(
            &text[text.find("stiffnesses_n_per_m").unwrap()..text.find("\nheights_m").unwrap()],
            &format!("stiffnesses_n_per_m = [{}]", stiff.join(", ")),
        )
        .replace(
            &text[text.find("heights_m").unwrap()..text.find("\n\n[structure.damping]").unwrap()],
            "heights_m = 3.6",
        )
        .replace("alpha = 1.0", "alpha = -0.5");
    let exp = parse("tall40", &t).expect("alpha = -0.5 is well conditioned");
    assert_eq!(exp.structure.nfloors(), 40);
    // alpha = -0.999999 on the seed building: condition number ~1e30, rejected up front.
    let t = replace_once(&paper_text(5.0), "alpha = 1.0", "alpha = -0.999999");
    let e = error("nearsingular", &t);
    assert_eq!(
        (e.kind, e.field.as_str()),
        (K::RankDeficientWeights, "regulated.alpha"),
        "{e}"
    );
}

#[test]
fn an_infeasible_fixed_gamma_names_the_table_and_the_optimum() {
    let t = replace_once(
        &paper_text(2.0),
        "name = \"hinf\"\nkind = \"hinf\"\n",
        "name = \"hinf\"\nkind = \"hinf\"\ngamma = 1e-3\n",
    );
    let exp = parse("gammaopt", &t).unwrap();
    let out = empty_dir("gammaopt");
    let opts = quiet(&out.join("x"));
    // the design fails and is recorded; the study goes on without it
    let done = xtask::run_experiment(&exp, &out.join("x"), &opts).unwrap();
    let hinf = done
        .summary
        .controllers
        .iter()
        .find(|c| c.name == "hinf")
        .unwrap();
    let msg = hinf.message.clone().unwrap();
    let line = t.lines().position(|l| l == "name = \"hinf\"").unwrap() + 1;
    assert!(msg.contains(&format!("gammaopt.toml:{line}:")), "{msg}");
    assert!(msg.contains("[[controllers]] name = \"hinf\""), "{msg}");
    // The optimum of the paper's hinf design: the DGKF conditions' optimum 1.621944030 by
    // the synthesis tests' independent reference (crates/synthesis/tests/seed_preset.rs,
    // REFERENCE_OPTIMA; SLICOT's SB10AD at fixed levels agrees to 1e-9), which gamma_opt
    // lies above by at most its tolerance rel_tol = 1e-4 (and below by at most the
    // verification slack 1e-6).
    let at = msg.find("gamma_opt = ").expect("the iteration ran") + "gamma_opt = ".len();
    let g: f64 = msg[at..]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let opt = 1.621944030;
    assert!(
        g >= opt * (1.0 - 1e-6) && g <= opt * (1.0 + 1e-4),
        "gamma_opt = {g}, the optimum {opt}"
    );
    assert!(done.summary.failures.iter().any(|f| f.name == "hinf"));
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn actuator_capacity_is_reported_against() {
    let t = replace_once(
        &small("records/RSN6_IMPVALL_ELC180.AT2"),
        "unit_n = 1e6          # controls in MN",
        // linear actuators (`saturate = false`): the forces asked for, against the capacity
        "unit_n = 1e6\ncapacity_n = 1e3\nsaturate = false",
    );
    let exp = parse("capacity", &t).unwrap();
    let out = empty_dir("capacity");
    let opts = quiet(&out);
    let done = xtask::run_experiment(&exp, &out, &opts).unwrap();
    let lqg = done
        .summary
        .runs
        .iter()
        .find(|r| r.controller == "lqg")
        .unwrap();
    let ratios = lqg.peak_force_over_capacity.as_ref().expect("reported");
    for (r, f) in ratios.iter().zip(&lqg.peak_force_n) {
        let r = r.expect("an actuator in every story");
        assert!((r - f / 1e3).abs() <= 1e-12 * r, "{r} vs {f} / 1e3");
    }
    assert!(
        done.summary
            .warnings
            .iter()
            .any(|w| w.message.contains("times its capacity")),
        "{:?}",
        done.summary.warnings
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("Peak actuator force / capacity"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn the_plumb_command_runs_from_any_folder() {
    let dir = empty_dir("cli");
    std::fs::create_dir_all(dir.join("motions")).unwrap();
    std::fs::copy(
        workspace().join("records/RSN6_IMPVALL_ELC180.AT2"),
        dir.join("motions/elc.AT2"),
    )
    .unwrap();
    std::fs::write(dir.join("my.toml"), small("motions/elc.AT2")).unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_plumb"))
        .current_dir(&dir)
        .args(["experiment", "my.toml", "--out", "results", "--quiet"])
        .status()
        .unwrap();
    assert!(status.success());
    assert!(dir.join("results/summary.json").is_file());
    assert!(dir.join("results/histories/lqg__elcentro.csv").is_file());
    let _ = std::fs::remove_dir_all(dir);
}
