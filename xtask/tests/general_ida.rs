//! IDA and fragility on a general building (`[ida]` beside `[building]`, issue 28): a 3-story
//! shear building given as a user's M and K files, uncontrolled and with an H-infinity design,
//! under two records at four intensities. The IDA scales one run per motion on this elastic
//! building; every scaled value is checked against a fresh run of the general path at that
//! intensity (an `[[excitations]]` case of the record scaled to it), with the device capacity
//! high (no clipping: the scaling is exact) and low (the clipped runs are nonlinear: the IDA
//! simulates them). The fragility counts are recounted from the curves, and bad `[ida]` input
//! is a typed error naming the file and the field.

mod common;

use std::path::{Path, PathBuf};

use serde_json::Value;
use xtask::config::ConfigErrorKind as K;

const MASSES: [f64; 3] = [2.0e5, 2.0e5, 1.5e5];
const STIFFNESSES: [f64; 3] = [1.2e8, 1.0e8, 0.8e8];
const INTENSITIES: [f64; 4] = [0.1, 0.2, 0.4, 0.8];
const RECORDS: [&str; 2] = ["RSN6_IMPVALL_ELC180", "RSN77_SFERN_PUL164"];

/// M as Matrix Market, K (assembled by hand from the stories) as CSV.
fn write_matrices(dir: &Path) {
    let mut mtx = "%%MatrixMarket matrix coordinate real general\n3 3 3\n".to_string();
    for (i, m) in MASSES.iter().enumerate() {
        mtx.push_str(&format!("{} {} {m:e}\n", i + 1, i + 1));
    }
    std::fs::write(dir.join("m.mtx"), mtx).unwrap();
    let mut k = [[0.0; 3]; 3];
    for (j, kj) in STIFFNESSES.iter().enumerate() {
        k[j][j] += kj;
        if j > 0 {
            k[j - 1][j - 1] += kj;
            k[j - 1][j] -= kj;
            k[j][j - 1] -= kj;
        }
    }
    let csv: String = k
        .iter()
        .map(|r| r.map(|v| format!("{v:e}")).join(",") + "\n")
        .collect();
    std::fs::write(dir.join("k.csv"), csv).unwrap();
}

fn record_path(name: &str) -> PathBuf {
    common::workspace().join(format!("records/{name}.AT2"))
}

/// A record at 0.01 s (m/s^2) and its PGA in g.
fn read_record(name: &str) -> (Vec<f64>, f64) {
    let r = plumb_excitation::Record::read(record_path(name)).unwrap();
    assert!((r.dt - 0.01).abs() < 1e-12, "{name}: dt {}", r.dt);
    let peak = r.accel_mps2.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    (r.accel_mps2, peak / plumb_excitation::G)
}

/// The record as a general case's CSV (`time_s,accel_m_s2`) in `dir`.
fn write_case_record(dir: &Path, name: &str) {
    let (a, _) = read_record(name);
    let mut csv = "time_s,accel_m_s2\n".to_string();
    for (k, v) in a.iter().enumerate() {
        csv.push_str(&format!("{},{v:e}\n", k as f64 * 0.01));
    }
    std::fs::write(dir.join(format!("{name}.csv")), csv).unwrap();
}

/// The config: the IDA of both controllers under both records, and a case of each record
/// scaled to each intensity (the fresh runs the IDA is checked against).
fn config_text(capacity_n: f64, ida_extra: &str) -> String {
    let mut cases = String::new();
    for r in RECORDS {
        let (a, pga) = read_record(r);
        let duration = 0.01 * (a.len() - 1) as f64;
        for x in INTENSITIES {
            cases.push_str(&format!(
                "[[excitations]]\nname = \"{r}-{x}\"\nfile = \"{r}.csv\"\nscale = {}\nduration_s = {duration}\n\n",
                x / pga
            ));
        }
    }
    let files: Vec<String> = RECORDS
        .iter()
        .map(|r| format!("\"{}\"", record_path(r).display()))
        .collect();
    format!(
        r#"name = "ida3"

[building]
mass = "m.mtx"
stiffness = "k.csv"
floor_dofs = [0, 1, 2]
heights_m = [4.0, 3.5, 3.5]
rayleigh_modes = [1, 3]
rayleigh_ratios = [0.02, 0.02]
design_modes = 3

[actuators]
devices_per_story = [1, 1, 1]
unit_n = 1e6
capacity_n = {capacity_n:e}

[sensors]
floors = [1, 2, 3]

[controller_fragility]
buildings = 0

[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "hinf-sync"
kind = "hinf"
sync = true
effort_weight = 1.0
noise_gain = 1.0

{cases}
[ida]
intensity_measure = "pga"
intensities_g = {INTENSITIES:?}
{ida_extra}

[ida.suite]
kind = "records"
files = [{}]

[fragility]
limit_drift_ratios = [0.001, 0.002, 0.004]
"#,
        files.join(", ")
    )
}

fn setup(tag: &str, text: &str) -> PathBuf {
    let dir = common::empty_dir(tag);
    write_matrices(&dir);
    for r in RECORDS {
        write_case_record(&dir, r);
    }
    let cfg = dir.join("ida3.toml");
    std::fs::write(&cfg, text).unwrap();
    cfg
}

fn run(tag: &str, capacity_n: f64) -> Value {
    let cfg = setup(tag, &config_text(capacity_n, ""));
    let out = common::tmp_dir(&format!("{tag}-out"));
    let done = xtask::run_general(&cfg, &common::quiet(&out)).unwrap_or_else(|e| panic!("{e}"));
    assert!(!done.failed, "{}", done.screen_summary);
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Incremental dynamic analysis"),
        "{report}"
    );
    assert!(report.contains("## Fragility"), "{report}");
    for f in s["figures"].as_array().unwrap() {
        let svg = std::fs::read_to_string(out.join(f.as_str().unwrap())).unwrap();
        assert!(svg.starts_with("<svg"), "{f}");
        assert!(report.contains(f.as_str().unwrap()), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
    s
}

/// The largest story of the fresh run of `c` under `case` (its `peak_drift_ratio`), and
/// whether its commands were clipped.
fn fresh(s: &Value, c: &str, case: &str) -> (f64, bool) {
    let r = common::run_of(s, c, case);
    assert_eq!(r["status"], "ok", "{c}@{case}");
    let peak = r["peak_drift_ratio"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(0.0, f64::max);
    (peak, r["devices"]["clipped_samples"].as_u64().unwrap() > 0)
}

fn curve(s: &Value, c: &str, m: &str) -> Vec<f64> {
    s["ida"]["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["controller"] == c && k["motion"] == m)
        .unwrap_or_else(|| panic!("no curve {c} {m}"))["peak_drift_ratio"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// Every IDA point against the fresh run at its intensity; the number of clipped fresh runs.
fn check_against_fresh_runs(s: &Value) -> usize {
    let mut clipped = 0;
    for c in ["uncontrolled", "hinf-sync"] {
        for m in RECORDS {
            let ida = curve(s, c, m);
            for (j, x) in INTENSITIES.iter().enumerate() {
                let (want, clip) = fresh(s, c, &format!("{m}-{x}"));
                clipped += usize::from(clip);
                // the case's record is interpolated at 0.01 s by the case reader and the IDA's
                // by plumb-excitation's resampling, and the scaled runs differ by rounding
                // (seen 3e-15), 1e-12
                assert!(
                    (ida[j] - want).abs() <= 1e-12 * want,
                    "{c} {m} at {x} g: IDA {} against a fresh run {want}",
                    ida[j]
                );
            }
        }
    }
    clipped
}

#[test]
fn the_ida_of_an_elastic_building_is_its_runs_at_each_intensity() {
    let s = run("elastic", 1e8);
    assert_eq!(s["ida"]["building"], "linear");
    assert_eq!(s["ida"]["intensity_measure"], "pga");
    // nothing clips: every intensity but the first is the first's run scaled
    assert_eq!(check_against_fresh_runs(&s), 0);
    // the linear scaling, seen in the curves: r(x) / x the same at every intensity
    for c in ["uncontrolled", "hinf-sync"] {
        for m in RECORDS {
            let v = curve(&s, c, m);
            for j in 1..v.len() {
                let (a, b) = (v[j] / INTENSITIES[j], v[0] / INTENSITIES[0]);
                assert!((a / b - 1.0).abs() < 1e-14, "{c} {m}: {a} against {b}");
            }
        }
    }
    // the fragility's counts are the curves' exceedances, over the two motions
    for row in s["fragility"].as_array().unwrap() {
        let c = row["controller"].as_str().unwrap();
        let limit = row["limit_drift_ratio"].as_f64().unwrap();
        for j in 0..INTENSITIES.len() {
            let n = RECORDS
                .iter()
                .filter(|m| curve(&s, c, m)[j] > limit)
                .count();
            assert_eq!(row["exceedances"][j], n, "{c} at {limit}, intensity {j}");
            assert_eq!(row["analyses"][j], RECORDS.len());
        }
        assert_eq!(row["unstable_fraction"], 0.0);
    }
}

#[test]
fn clipped_intensities_are_simulated() {
    // a capacity the design's commands pass at the higher intensities only
    let s = run("clipped", CLIP_CAPACITY_N);
    let clipped = check_against_fresh_runs(&s);
    assert!(
        clipped > 0 && clipped < 2 * INTENSITIES.len(),
        "{clipped} clipped runs"
    );
    // the clipped runs are not the linear scaling of the first intensity's (which the fresh
    // runs would have refused)
    for m in RECORDS {
        let v = curve(&s, "hinf-sync", m);
        let top = INTENSITIES.len() - 1;
        let scaled = v[0] * INTENSITIES[top] / INTENSITIES[0];
        eprintln!("{m}: clipped {} against scaled {scaled}", v[top]);
        assert!(
            (v[top] / scaled - 1.0).abs() > 1e-3,
            "{m}: {} {scaled}",
            v[top]
        );
    }
}

/// A capacity at which hinf-sync clips at the higher intensities: its peak device force is
/// 0.55 and 0.38 MN at 0.1 g under the two records (4.4 and 3.1 MN at 0.8 g), so 3 of its 8
/// runs clip.
const CLIP_CAPACITY_N: f64 = 2e6;

fn load_err(tag: &str, text: &str) -> xtask::config::ConfigError {
    let cfg = setup(tag, text);
    let e = match xtask::general::config::load(&cfg) {
        Ok(_) => panic!("{tag}: accepted"),
        Err(e) => e,
    };
    assert_eq!(e.file, cfg, "{e}");
    assert!(e.to_string().contains("ida3.toml"), "{e}");
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
    e
}

#[test]
fn bad_ida_input_names_the_field() {
    let base = config_text(1e8, "");
    let cases: Vec<(&str, String, &str, K)> = vec![
        (
            "yielding",
            config_text(1e8, "building = \"yielding\""),
            "ida.building",
            K::Reference,
        ),
        (
            "pooled",
            common::replace_once(
                &base,
                "[fragility]\n",
                "[fragility]\nbuildings = \"monte_carlo\"\n",
            ),
            "fragility.buildings",
            K::Invalid,
        ),
        (
            "step",
            common::replace_once(
                &base,
                "kind = \"records\"\n",
                "kind = \"records\"\ndt_s = 0.005\n",
            ),
            "ida.suite.dt_s",
            K::Invalid,
        ),
        (
            "name",
            config_text(1e8, "controllers = [\"hinf\"]"),
            "ida.controllers",
            K::Reference,
        ),
        (
            "levels",
            common::replace_once(
                &base,
                &format!("intensities_g = {INTENSITIES:?}"),
                "intensities_g = [0.2, 0.1]",
            ),
            "ida.intensities_g",
            K::Invalid,
        ),
        (
            "alone",
            base[..base.find("[ida]").unwrap()].to_owned() + "[fragility]\n",
            "fragility",
            K::MissingField,
        ),
        (
            "unknown",
            config_text(1e8, "collapse_drift = 0.1"),
            "ida.collapse_drift",
            K::UnknownField,
        ),
    ];
    for (tag, text, field, kind) in cases {
        let e = load_err(tag, &text);
        assert_eq!(e.field, field, "{tag}: {e}");
        assert_eq!(e.kind, kind, "{tag}: {e}");
    }
}

#[test]
fn the_ida_is_bounded_before_it_starts() {
    // 1000 intensities x 10000 motions of an hour: beyond the 48 single-core hours
    let levels: Vec<String> = (1..=1000).map(|k| format!("{}", 0.01 * k as f64)).collect();
    let text = common::replace_once(
        &config_text(1e8, ""),
        &format!("intensities_g = {INTENSITIES:?}"),
        &format!("intensities_g = [{}]", levels.join(", ")),
    );
    let start = text.find("[ida.suite]").unwrap();
    let end = text.find("[fragility]").unwrap();
    let text = format!(
        "{}[ida.suite]\nkind = \"stochastic\"\ncount = 10000\nmodel = \"kanai_tajimi\"\nduration_s = 3600.0\n\n{}",
        &text[..start],
        &text[end..]
    );
    let e = load_err("bound", &text);
    assert_eq!(e.field, "ida.intensities_g", "{e}");
    assert!(e.to_string().contains("the IDA"), "{e}");
}
