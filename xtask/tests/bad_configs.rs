//! Every kind of bad experiment file gives its own clear error, located in the file, and
//! writes nothing; a failed run keeps the last good results.

mod common;
use common::{paper_text, quiet, replace_once, without_mu, workspace};

use std::path::PathBuf;

use xtask::config::{self, ConfigErrorKind as K};

fn paper() -> String {
    without_mu(&paper_text(5.0))
}

/// Writes `text` to a temporary config file beside the real ones (so relative record paths
/// resolve the same way) and runs it with a fresh output folder.
fn run_text(
    tag: &str,
    text: &str,
) -> (
    Result<Vec<xtask::Completed>, xtask::Error>,
    PathBuf,
    PathBuf,
) {
    let dir = std::env::temp_dir().join(format!("plumb-bad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("configs")).unwrap();
    // records/ beside the config's parent, like the repository layout
    let cfg = dir.join("configs").join(format!("{tag}.toml"));
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("out");
    let opts = quiet(&out);
    let r = xtask::run_experiments(std::slice::from_ref(&cfg), &opts);
    (r, out, dir)
}

fn text_with_abs_records(text: &str) -> String {
    text.replace(
        "file = \"records/",
        &format!("file = \"{}/records/", workspace().display()),
    )
}

fn expect_config_error(tag: &str, text: &str, kind: K, field: &str, line_of: &str) -> String {
    let text = text_with_abs_records(text);
    let (r, out, dir) = run_text(tag, &text);
    let err = match r {
        Err(xtask::Error::Config(e)) => e,
        Err(other) => panic!("{tag}: expected a config error, got {other}"),
        Ok(_) => panic!("{tag}: expected an error, the run succeeded"),
    };
    assert_eq!(err.kind, kind, "{tag}: {err}");
    assert!(
        err.field.contains(field),
        "{tag}: field `{}` does not name `{field}`: {err}",
        err.field
    );
    let expected_line = text
        .lines()
        .position(|l| l.contains(line_of))
        .map(|i| i + 1)
        .unwrap();
    assert_eq!(err.line, expected_line, "{tag}: wrong line: {err}");
    assert!(err.column >= 1);
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("{tag}.toml:{}:", err.line)),
        "{tag}: message lacks file:line: {msg}"
    );
    assert!(!out.exists(), "{tag}: output written despite the error");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{tag}: stray files {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
    msg
}

#[test]
fn unknown_field() {
    let t = replace_once(&paper(), "[actuators]\n", "[actuators]\ncolour = \"red\"\n");
    let msg = expect_config_error("unknown", &t, K::UnknownField, "colour", "colour = ");
    assert!(
        msg.contains("stories"),
        "hint lists the allowed fields: {msg}"
    );
}

#[test]
fn wrong_type() {
    let t = replace_once(&paper(), "noise_gain = 0.01", "noise_gain = \"small\"");
    expect_config_error(
        "wrongtype",
        &t,
        K::WrongType,
        "sensors.noise_gain",
        "noise_gain = ",
    );
}

#[test]
fn missing_field() {
    let t = replace_once(&paper(), "kind = \"absolute_acceleration\"\n", "");
    let t2 = t.clone();
    let (r, _, dir) = run_text("missing", &text_with_abs_records(&t2));
    match r {
        Err(xtask::Error::Config(e)) => {
            assert_eq!(e.kind, K::MissingField, "{e}");
            assert!(e.field.contains("kind"), "{e}");
        }
        other => panic!("expected a missing-field error, got {:?}", other.err()),
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn missing_record() {
    let t = replace_once(&paper(), "RSN6_IMPVALL_ELC180.AT2", "RSN0_NOWHERE.AT2");
    let msg = expect_config_error(
        "norecord",
        &t,
        K::MissingRecord,
        "excitations[0].file",
        "RSN0_NOWHERE",
    );
    assert!(msg.contains("RSN0_NOWHERE.AT2"), "{msg}");
}

#[test]
fn negative_mass() {
    let t = replace_once(&paper(), "209.2e3", "-209.2e3");
    let msg = expect_config_error(
        "negmass",
        &t,
        K::NonPositive,
        "structure.masses_kg[1]",
        "masses_kg",
    );
    assert!(msg.contains("story 2"), "{msg}");
}

#[test]
fn floor_out_of_range() {
    let t = replace_once(&paper(), "floors = [1, 3, 5]", "floors = [1, 3, 7]");
    let msg = expect_config_error(
        "floor7",
        &t,
        K::FloorOutOfRange,
        "sensors.floors",
        "floors = [1, 3, 7]",
    );
    assert!(msg.contains("floor 7") && msg.contains("5 floors"), "{msg}");
}

#[test]
fn rank_deficient_weights() {
    let t = replace_once(&paper(), "effort_weight = 1.0", "effort_weight = 0.0");
    let msg = expect_config_error(
        "effort0",
        &t,
        K::RankDeficientWeights,
        "regulated.effort_weight",
        "effort_weight = 0.0",
    );
    assert!(msg.contains("D12"), "{msg}");
}

#[test]
fn singular_alpha() {
    let t = replace_once(&paper(), "alpha = 1.0", "alpha = -1.0");
    expect_config_error(
        "alpha",
        &t,
        K::RankDeficientWeights,
        "regulated.alpha",
        "alpha = -1.0",
    );
}

#[test]
fn unknown_controller_in_figure() {
    let t = replace_once(
        &paper(),
        "{ controller = \"hinf-sync\", excitation = \"elcentro\" }]\n\n[[figures]]\nfile = \"fig07",
        "{ controller = \"hinf-snyc\", excitation = \"elcentro\" }]\n\n[[figures]]\nfile = \"fig07",
    );
    expect_config_error(
        "figref",
        &t,
        K::Reference,
        "figures[0].runs[1].controller",
        "hinf-snyc",
    );
}

#[test]
fn syntax_error() {
    let t = replace_once(&paper(), "[sensors]", "[sensors");
    let (r, out, dir) = run_text("syntax", &text_with_abs_records(&t));
    match r {
        Err(xtask::Error::Config(e)) => assert_eq!(e.kind, K::Syntax, "{e}"),
        other => panic!("expected a syntax error, got {:?}", other.err()),
    }
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(dir);
}

/// A fixed gamma far below the optimum is detected by the synthesis: the design is recorded as
/// failed (naming the controller and the level), its runs not run, the rest of the study
/// written over the previous results in one step (no partial folder left).
#[test]
fn infeasible_fixed_gamma_is_a_failed_design_and_the_rest_is_written() {
    let good = text_with_abs_records(&paper());
    let (r, out, dir) = run_text("gamma", &good);
    r.expect("the unmodified preset runs");

    let bad = replace_once(
        &good,
        "name = \"hinf\"\nkind = \"hinf\"\n",
        "name = \"hinf\"\nkind = \"hinf\"\ngamma = 1e-3\n",
    );
    let cfg = dir.join("configs").join("gamma.toml");
    std::fs::write(&cfg, &bad).unwrap();
    let opts = quiet(&out);
    let done = xtask::run_experiments(std::slice::from_ref(&cfg), &opts).unwrap();
    let s = &done[0].summary;
    let hinf = s.controllers.iter().find(|c| c.name == "hinf").unwrap();
    assert_eq!(hinf.status, xtask::summary::RunStatus::Failed);
    assert!(
        hinf.message
            .as_deref()
            .unwrap()
            .contains("fixed gamma = 0.001 is infeasible"),
        "{:?}",
        hinf.message
    );
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(written["controllers"][2]["name"], "hinf");
    assert_eq!(written["controllers"][2]["status"], "failed");
    assert!(out.join("controllers/hinf-sync.json").is_file());
    assert!(!out.join("controllers/hinf.json").exists());
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.starts_with('.')),
        "partial folder left behind: {names:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn every_shipped_config_validates() {
    for f in ["paper", "records", "robustness", "tradeoff", "tall"] {
        let p = workspace().join("configs").join(format!("{f}.toml"));
        config::load(&p).unwrap_or_else(|e| panic!("{f}.toml: {e}"));
    }
}
