//! Shared set-up of the xtask tests: the workspace, scratch folders, the paper preset's text.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The workspace root (configs/, records/).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_owned()
}

/// A scratch path for `tag`, one per test file, tag and process; absent (an earlier one is
/// removed).
pub fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "plumb-{}-{tag}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// [`tmp_dir`], created empty.
pub fn empty_dir(tag: &str) -> PathBuf {
    let d = tmp_dir(tag);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Quiet runs (no progress bars, no warnings on the terminal) into `out`.
pub fn quiet(out: &Path) -> xtask::RunOptions {
    xtask::RunOptions {
        out: Some(out.to_owned()),
        quiet: true,
        progress: false,
        force: false,
        allow_large: false,
    }
}

/// configs/paper.toml with its record cut to the first `seconds` seconds.
pub fn paper_text(seconds: f64) -> String {
    std::fs::read_to_string(workspace().join("configs/paper.toml"))
        .unwrap()
        .replace(
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"",
            &format!("file = \"records/RSN6_IMPVALL_ELC180.AT2\"\nwindow_s = [0.0, {seconds}]"),
        )
}

/// `text` with the first `from` replaced by `to`; `from` must be there.
pub fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "test setup: `{from}` not in the text");
    text.replacen(from, to, 1)
}

/// Puts the controller named `name` behind saturating actuators of `capacity` (control units,
/// one per actuator); returns its index.
pub fn saturate(exp: &mut xtask::config::Experiment, name: &str, capacity: Vec<f64>) -> usize {
    let i = exp
        .controllers
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("test setup: no controller `{name}`"));
    exp.controllers[i].device =
        xtask::config::Device::Law(plumb_sim::ForceLaw::Saturated { capacity });
    i
}

/// paper.toml's text without its mu design, for the tests that are not about it: its D-K
/// iteration is most of the preset's run time.
pub fn without_mu(text: &str) -> String {
    let start = text
        .find("[[controllers]]   # robust to the building itself")
        .expect("paper.toml has its mu design");
    let end = start + text[start..].find("\n\n").unwrap() + 2;
    let t = format!("{}{}", &text[..start], &text[end..]);
    t.replace(", \"mu-sync\"]", "]")
}

/// A history file (CSV with a header row) as columns by name.
pub fn read_csv(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let mut cols = vec![Vec::new(); header.len()];
    for l in lines {
        for (c, v) in l.split(',').enumerate() {
            cols[c].push(v.parse::<f64>().unwrap());
        }
    }
    header.into_iter().zip(cols).collect()
}

/// The run of controller `c` under excitation `e` in a summary.json.
pub fn run_of<'a>(s: &'a serde_json::Value, c: &str, e: &str) -> &'a serde_json::Value {
    s["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["controller"] == c && r["excitation"] == e)
        .unwrap_or_else(|| panic!("no run {c}@{e}"))
}
