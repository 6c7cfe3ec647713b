//! IDA, fragility, shards and their merge: a sharded run merges into the unsharded run's
//! outputs byte for byte; a merge with a unit missing, doubled or from another config fails
//! and writes nothing; the scaled IDA of a linear loop equals fresh simulations of the scaled
//! motions; a saturating device is simulated at each intensity; the Slurm scripts chain the
//! merge after the array.

mod common;
use common::{quiet, saturate, tmp_dir, workspace};

use std::path::{Path, PathBuf};

use plumb_excitation::spectrum::pseudo_spectral_acceleration;
use plumb_excitation::G;
use xtask::config::{self, Device, Quantity};
use xtask::excite::Signals;
use xtask::shard::{self, ShardSpec};
use xtask::units::{self, Outcome, Unit};

/// configs/fragility.toml cut down: 3 controllers, 6 motions of 6 s, 6 intensities, 3
/// perturbed buildings, 2 trade-off points; every kind of unit.
fn small_text() -> String {
    let text = std::fs::read_to_string(workspace().join("configs/fragility.toml")).unwrap();
    let start = text.find("[[controllers]]").unwrap();
    let head = &text[..start];
    format!(
        r#"{head}
[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "lqg"
kind = "lqg"

[[controllers]]
name = "hinf-sync"
kind = "hinf"
sync = true

[[excitations]]
name = "elcentro"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 4.0]

[monte_carlo]
samples = 3
seed = 5
stiffness = 0.2
mass = 0.1
excitation = "elcentro"

[tradeoff]
excitation = "elcentro"
controllers = ["hinf-sync"]
effort_weights = [0.5, 2.0]

[ida]
intensity_measure = "sa_t1"
intensities_g = [0.05, 0.1, 0.2, 0.4, 0.8, 1.6]

[ida.suite]
kind = "stochastic"
count = 6
model = "clough_penzien"
duration_s = 6.0
seed = 11

[fragility]

[[figures]]
file = "ida"
kind = "ida"
controllers = ["lqg"]

[[figures]]
file = "fragility"
kind = "fragility"
limit_drift_ratio = 0.005

[[figures]]
file = "drift5"
kind = "time_history"
quantity = "drift"
floor = 5
runs = [{{ controller = "uncontrolled", excitation = "elcentro" }}]
"#
    )
    .replace("[output]\ncsv = false\n", "")
    .replace("name = \"fragility\"", "name = \"small\"")
}

/// The small config written to a file (shards read their config from disk).
fn small_file(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("small.toml");
    std::fs::write(&p, small_text()).unwrap();
    p
}

/// Every file below `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    fn walk(d: &Path, base: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, base, out);
            } else {
                out.push(p.strip_prefix(base).unwrap().to_owned());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Runs `cfg` whole and in `n` shards, merges the shards, and asserts that every output
/// file (timings.json aside) is byte for byte the unsharded one; returns the merged folder.
fn merged_equals_whole(dir: &Path, cfg: &Path, n: usize) -> PathBuf {
    let (exp, _) = shard::load(cfg).unwrap();
    let all = units::all(&exp);
    let whole = dir.join("whole");
    xtask::run_experiment(&exp, &whole, &quiet(&whole)).unwrap();
    let shards = dir.join("shards");
    let mut counted = 0;
    for k in 1..=n {
        let r = shard::run_shard(cfg, ShardSpec { k, n }, &shards, &quiet(&shards)).unwrap();
        assert!(r.file.ends_with(format!("shard-{k}-of-{n}.json")));
        assert_eq!(r.failed, 0);
        counted += r.units;
    }
    assert_eq!(counted, all.len());
    let merged = dir.join("merged");
    shard::merge(&[shards], Some(&merged), &quiet(&merged)).unwrap();

    let a = std::fs::read(whole.join("summary.json")).unwrap();
    let b = std::fs::read(merged.join("summary.json")).unwrap();
    assert!(a == b, "merged summary.json differs from the unsharded one");
    let (fa, fb) = (files(&whole), files(&merged));
    assert_eq!(fa, fb);
    // timings.json holds wall-clock times: the one file two runs may not share
    for f in fa.iter().filter(|f| !f.ends_with("timings.json")) {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{} differs",
            f.display()
        );
    }
    merged
}

#[test]
fn three_shards_merge_into_the_unsharded_outputs_byte_for_byte() {
    let dir = tmp_dir("merge");
    let cfg = small_file(&dir);
    let (exp, _) = shard::load(&cfg).unwrap();
    let all = units::all(&exp);
    assert!(all.iter().any(|u| matches!(u, Unit::Run { .. })));
    assert!(all.iter().any(|u| matches!(u, Unit::Sample { .. })));
    assert!(all.iter().any(|u| matches!(u, Unit::Tradeoff { .. })));
    // nominal + 3 buildings, 6 motions each
    assert_eq!(all.iter().filter(|u| matches!(u, Unit::Ida(_))).count(), 24);

    let merged = merged_equals_whole(&dir, &cfg, 3);
    let a = std::fs::read(merged.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_slice(&a).unwrap();
    let ida = &s["ida"];
    assert_eq!(ida["intensity_measure"], "sa_t1");
    assert_eq!(ida["intensities"].as_array().unwrap().len(), 6);
    let curves = ida["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 3 * 6);
    for c in curves {
        assert_eq!(c["peak_drift_ratio"].as_array().unwrap().len(), 6);
    }
    let fr = s["fragility"].as_array().unwrap();
    assert_eq!(fr.len(), 3 * 4);
    for r in fr {
        assert!(r["controller"].is_string() && r["limit_drift_ratio"].is_number());
        assert!(r.get("median").is_some() && r.get("beta").is_some());
        assert_eq!(r["buildings"], "monte_carlo");
        // pooled: 3 buildings x 6 motions, stable ones
        assert!(r["analyses"][0].as_u64().unwrap() <= 18);
    }
    let report = std::fs::read_to_string(merged.join("report.md")).unwrap();
    assert!(report.contains("## Incremental dynamic analysis"));
    assert!(report.contains("## Fragility"));
    assert!(report.contains("![")); // the figures are embedded
}

/// Without CSV files a shard drops the samples of every run no figure draws (the shipped
/// configs/fragility.toml): those cleared histories still pass the merge's checks, and the
/// merged outputs are the unsharded ones (the Slurm round trip failed on exactly this).
#[test]
fn shards_without_csv_histories_merge_into_the_unsharded_outputs() {
    let dir = tmp_dir("merge-no-csv");
    std::fs::create_dir_all(&dir).unwrap();
    let text = format!("{}\n[output]\ncsv = false\n", small_text());
    let cfg = dir.join("small.toml");
    std::fs::write(&cfg, text).unwrap();
    let (exp, _) = shard::load(&cfg).unwrap();
    let runs = units::all(&exp)
        .into_iter()
        .filter_map(|u| match u {
            Unit::Run { index } => Some(index),
            _ => None,
        })
        .collect::<Vec<_>>();
    // the time-history figure keeps one run's samples, the others are cleared
    assert!(runs.iter().any(|&i| shard::history_needed(&exp, i)));
    assert!(runs.iter().any(|&i| !shard::history_needed(&exp, i)));
    merged_equals_whole(&dir, &cfg, 2);
}

#[test]
fn a_merge_with_units_missing_doubled_or_foreign_fails_and_writes_nothing() {
    let dir = tmp_dir("bad-merge");
    let cfg = small_file(&dir);
    let s = dir.join("s");
    for k in [1, 3] {
        shard::run_shard(&cfg, ShardSpec { k, n: 3 }, &s, &quiet(&s)).unwrap();
    }
    let out = dir.join("out");
    let e = shard::merge(std::slice::from_ref(&s), Some(&out), &quiet(&out))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("units missing") && e.contains("shard(s) 2/3"),
        "{e}"
    );
    assert!(!out.exists());

    // The same shard twice (a copy elsewhere).
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(s.join("shard-1-of-3.json"), copy.join("shard-1-of-3.json")).unwrap();
    shard::run_shard(&cfg, ShardSpec { k: 2, n: 3 }, &s, &quiet(&s)).unwrap();
    let e = shard::merge(&[s.clone(), copy], Some(&out), &quiet(&out))
        .unwrap_err()
        .to_string();
    assert!(e.contains("is doubled"), "{e}");
    assert!(!out.exists());

    // A shard of another config.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    let p = other.join("small.toml");
    std::fs::write(&p, small_text().replace("seed = 11", "seed = 12")).unwrap();
    let o = other.join("s");
    shard::run_shard(&p, ShardSpec { k: 2, n: 3 }, &o, &quiet(&o)).unwrap();
    let e = shard::merge(
        &[s.join("shard-1-of-3.json"), o.join("shard-2-of-3.json")],
        Some(&out),
        &quiet(&out),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("different configs"), "{e}");
    assert!(!out.exists());

    // Not a shard at all.
    let junk = dir.join("junk.json");
    std::fs::write(&junk, "{\"a\": 1}").unwrap();
    let e = shard::merge(&[junk], Some(&out), &quiet(&out))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a plumb shard file"), "{e}");
}

/// The peak drift ratio of a fresh simulation of `record` scaled by `s` through `lp`.
fn fresh_ratio(
    exp: &config::Experiment,
    lp: &xtask::closed_loop::RunLoop,
    record: &plumb_excitation::Record,
    s: f64,
) -> f64 {
    let sig = Signals {
        name: "x".into(),
        description: String::new(),
        dt: record.dt,
        ground: record.accel_mps2.iter().map(|a| a * s).collect(),
        f: None,
        noise: None,
    };
    let mut h = lp.simulate(&sig).unwrap();
    let d = xtask::run::take_quantity(exp, &mut h, Quantity::Drift, "x").unwrap();
    d.values
        .iter()
        .zip(&exp.structure.heights_m)
        .map(|(v, h)| v.iter().fold(0.0_f64, |m, x| m.max(x.abs())) / h)
        .fold(0.0, f64::max)
}

#[test]
fn scaled_ida_equals_simulations_of_the_scaled_motions() {
    let exp = config::parse(&workspace().join("configs/small.toml"), &small_text()).unwrap();
    let prep = units::prepare(&exp, false).unwrap();
    let ida = exp.ida.as_ref().unwrap();
    let xs = &ida.intensities_g;
    for m in [0, 4] {
        let rec = xtask::ida::motion(ida, m).unwrap();
        let im = xtask::ida::intensity_g(&ida.measure, &rec).unwrap();
        // The intensity is Sa(T1) of the unscaled motion: scaling by x / im gives Sa = x.
        let config::IntensityMeasure::Sa { period_s, .. } = ida.measure else {
            panic!()
        };
        let scaled = rec.scaled(xs[3] / im).unwrap();
        let sa = pseudo_spectral_acceleration(&scaled, period_s, 0.05).unwrap() / G;
        assert!((sa / xs[3] - 1.0).abs() < 1e-12, "Sa {sa} vs {}", xs[3]);
        let u = xtask::ida::IdaUnit {
            building: None,
            motion: m,
            intensity: None,
        };
        let Outcome::Ida(o) = prep.compute(&Unit::Ida(u)).unwrap() else {
            panic!()
        };
        for (c, v) in &o.drift_ratios {
            let v: Vec<f64> = v
                .as_ref()
                .unwrap()
                .iter()
                .map(|p| p.drift_ratio.unwrap())
                .collect();
            for j in [0, 5] {
                let want = fresh_ratio(&exp, &prep.loops[*c], &rec, xs[j] / im);
                assert!(
                    (v[j] - want).abs() <= 1e-9 * want,
                    "controller {c}, motion {m}, intensity {}: {} vs {want}",
                    xs[j],
                    v[j]
                );
            }
        }
    }
}

#[test]
fn a_saturating_device_is_simulated_at_each_intensity() {
    let mut exp = config::parse(&workspace().join("configs/small.toml"), &small_text()).unwrap();
    // 0.3 MN per story: inactive at the lowest intensities, binding at the top.
    let lqg = saturate(&mut exp, "lqg", vec![0.3; 5]);
    let all = units::all(&exp);
    let nonlinear: Vec<&Unit> = all
        .iter()
        .filter(|u| matches!(u, Unit::Ida(i) if i.intensity.is_some() && i.building.is_none()))
        .collect();
    assert_eq!(nonlinear.len(), 6 * 6);
    let prep = units::prepare(&exp, false).unwrap();
    let ida = exp.ida.as_ref().unwrap();
    let rec = xtask::ida::motion(ida, 1).unwrap();
    let im = xtask::ida::intensity_g(&ida.measure, &rec).unwrap();
    let linear_loop = prep.designs[lqg]
        .run_loop(&exp, &prep.model, &Device::Linear)
        .unwrap();
    let mut ratios = Vec::new();
    for j in 0..6 {
        let u = Unit::Ida(xtask::ida::IdaUnit {
            building: None,
            motion: 1,
            intensity: Some(j),
        });
        let Outcome::Ida(o) = prep.compute(&u).unwrap() else {
            panic!()
        };
        assert_eq!(o.drift_ratios.len(), 1);
        assert_eq!(o.drift_ratios[0].0, lqg);
        let sat = o.drift_ratios[0].1.as_ref().unwrap()[0]
            .drift_ratio
            .unwrap();
        let lin = fresh_ratio(&exp, &linear_loop, &rec, ida.intensities_g[j] / im);
        ratios.push((sat, lin));
    }
    // Below saturation the device is linear (to the integrator's tolerance); at the top the
    // clipped forces leave more drift than the linear controller.
    let (s0, l0) = ratios[0];
    assert!((s0 / l0 - 1.0).abs() < 1e-4, "{s0} vs {l0}");
    let (s5, l5) = ratios[5];
    assert!(s5 > 1.05 * l5, "saturated {s5} vs linear {l5}");
}

#[test]
fn ida_config_errors_are_located() {
    let path = workspace().join("configs/small.toml");
    let err = |text: String| config::parse(&path, &text).unwrap_err();
    let t = small_text();
    let e = err(t.replace(
        "intensities_g = [0.05, 0.1, 0.2, 0.4, 0.8, 1.6]",
        "intensities_g = [0.05, 0.2, 0.1]",
    ));
    assert_eq!(e.field, "ida.intensities_g");
    assert!(e.message.contains("increase"), "{e}");
    let e = err(t.replace("count = 6\n", "count = 6\nfiles = [\"a.AT2\"]\n"));
    assert_eq!(e.field, "ida.suite.files");
    let e = err(t.replace(
        "kind = \"stochastic\"\ncount = 6",
        "kind = \"records\"\ncount = 6",
    ));
    assert_eq!(e.field, "ida.suite.count");
    let start = t.find("[ida]").unwrap();
    let end = t.find("[fragility]").unwrap();
    let no_ida = format!("{}{}", &t[..start], &t[end..]).replace(
        "[[figures]]\nfile = \"ida\"\nkind = \"ida\"\ncontrollers = [\"lqg\"]\n",
        "",
    );
    let e = err(no_ida);
    assert_eq!(e.field, "fragility");
    assert!(e.message.contains("needs an [ida] section"), "{e}");
    let e = err(t.replace("limit_drift_ratio = 0.005", "limit_drift_ratio = 0.02"));
    assert_eq!(e.field, "figures[1].limit_drift_ratio");
    let e = err(t.replace("[fragility]\n", "[fragility]\nlimit_drift_ratios = [1.5]\n"));
    assert_eq!(e.field, "fragility.limit_drift_ratios");
    let e = err(t.replace("controllers = [\"lqg\"]", "controllers = [\"lqr\"]"));
    assert!(e.message.contains("no controller named `lqr`"), "{e}");
    // A records suite: two shipped records, and a folder suite of the shipped records.
    let rec = t.replace(
        "kind = \"stochastic\"\ncount = 6\nmodel = \"clough_penzien\"\nduration_s = 6.0\nseed = 11",
        "kind = \"records\"\nfiles = [\"records/RSN6_IMPVALL_ELC180.AT2\", \"records/RSN77_SFERN_PUL164.AT2\"]",
    );
    let exp = config::parse(&path, &rec).unwrap();
    assert_eq!(exp.ida.as_ref().unwrap().suite.len(), 2);
    assert!(exp
        .warnings
        .iter()
        .any(|w| w.message.contains("2 motion(s) is rough")));
    let folder = t.replace(
        "kind = \"stochastic\"\ncount = 6\nmodel = \"clough_penzien\"\nduration_s = 6.0\nseed = 11",
        "kind = \"folder\"\nfolder = \"records\"",
    );
    let exp = config::parse(&path, &folder).unwrap();
    assert_eq!(
        exp.ida.as_ref().unwrap().suite.len(),
        plumb_excitation::SHIPPED_RECORDS.len()
    );
}

#[test]
fn slurm_scripts_chain_the_merge_after_the_array() {
    let dir = tmp_dir("slurm");
    let cfg = small_file(&dir);
    let o = xtask::slurm::SlurmOptions {
        tasks: 4,
        partition: Some("debug".into()),
        time: Some("00:10:00".into()),
        cpus_per_task: Some(2),
        out: Some(dir.join("out")),
        ..Default::default()
    };
    let (s, units) = xtask::slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &o).unwrap();
    assert!(units > 20);
    let array = std::fs::read_to_string(&s.array).unwrap();
    for want in [
        "#SBATCH --array=1-4",
        "#SBATCH --partition=debug",
        "#SBATCH --time=00:10:00",
        "#SBATCH --cpus-per-task=2",
        "'/opt/plumb' experiment",
        "--shard \"${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}\"",
    ] {
        assert!(array.contains(want), "{want} not in\n{array}");
    }
    let merge = std::fs::read_to_string(&s.merge).unwrap();
    assert!(merge.contains("'/opt/plumb' merge"), "{merge}");
    let submit = std::fs::read_to_string(&s.submit).unwrap();
    assert!(
        submit.contains("--dependency=afterok:\"$array\""),
        "{submit}"
    );
    assert!(s.shards.is_dir() && s.out.ends_with("out"));
}

#[test]
fn shard_specs_from_arguments_and_slurm_variables() {
    assert_eq!(ShardSpec::parse("2/8").unwrap(), ShardSpec { k: 2, n: 8 });
    for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
        assert!(ShardSpec::parse(bad).is_err(), "{bad}");
    }
    let v =
        |id: &str, count: &str, min: Option<&str>| ShardSpec::from_vars(Some(id), Some(count), min);
    assert_eq!(
        v("1", "4", Some("1")).unwrap(),
        Some(ShardSpec { k: 1, n: 4 })
    );
    assert_eq!(
        v("0", "4", Some("0")).unwrap(),
        Some(ShardSpec { k: 1, n: 4 })
    );
    assert_eq!(v("3", "4", None).unwrap(), Some(ShardSpec { k: 3, n: 4 }));
    assert!(v("9", "4", Some("1")).is_err());
    assert_eq!(ShardSpec::from_vars(None, Some("4"), None).unwrap(), None);
}

#[test]
fn shard_numbers_come_back_bit_for_bit() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(3);
    let mut v: Vec<f64> = (0..20000)
        .map(|_| f64::from_bits(rng.random::<u64>()))
        .filter(|x| x.is_finite())
        .collect();
    v.extend([
        0.1 + 0.2,
        5e-324,
        -0.0,
        1.7976931348623157e308,
        2.2250738585072014e-308,
    ]);
    let text = serde_json::to_string(&v).unwrap();
    let back: Vec<f64> = serde_json::from_str(&text).unwrap();
    for (a, b) in v.iter().zip(&back) {
        assert_eq!(a.to_bits(), b.to_bits(), "{a:e}");
    }
}

/// The seed building with yielding stories (yield drift 1 cm, 10 % post-yield), two
/// controllers, 4 Clough-Penzien motions of 6 s at 5 PGAs, the IDA on the yielding building.
fn yielding_text() -> String {
    r#"name = "ida-yielding"
[structure]
masses_kg = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3]
stiffnesses_n_per_m = [147e6, 113e6, 99e6, 89e6, 84e6]
heights_m = [4.2, 3.6, 3.6, 3.6, 3.6]
[structure.damping]
kind = "rayleigh"
ratios = [0.05, 0.05]
modes = [1, 2]
[actuators]
stories = [1, 2, 3, 4, 5]
[sensors]
kind = "absolute_acceleration"
floors = [1, 3, 5]
[yielding]
yield_drift_m = 0.01
[controller_fragility]
buildings = 0
[[controllers]]
name = "uncontrolled"
kind = "none"
[[controllers]]
name = "lqg"
kind = "lqg"
[[excitations]]
name = "elcentro"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 2.0]
[ida]
intensity_measure = "pga"
intensities_g = [0.05, 0.2, 0.5, 1.0, 2.0]
building = "yielding"
[ida.suite]
kind = "stochastic"
count = 4
model = "clough_penzien"
duration_s = 6.0
seed = 3
[fragility]
limit_drift_ratios = [0.005, 0.01]
"#
    .to_owned()
}

fn ida_run(tag: &str, text: &str) -> serde_json::Value {
    let exp = config::parse(&workspace().join("configs/ida-yielding.toml"), text)
        .unwrap_or_else(|e| panic!("{e}"));
    let out = tmp_dir(tag);
    let done = xtask::run_experiment(&exp, &out, &quiet(&out)).unwrap();
    assert!(
        done.summary.failures.is_empty(),
        "{:?}",
        done.summary.failures
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    s
}

fn curve(s: &serde_json::Value, c: &str, m: &str) -> (Vec<Option<f64>>, Vec<bool>) {
    let k = s["ida"]["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["controller"] == c && k["motion"] == m)
        .unwrap();
    (
        k["peak_drift_ratio"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64())
            .collect(),
        k["collapse"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_bool().unwrap())
            .collect(),
    )
}

#[test]
fn a_yielding_ida_is_simulated_at_every_intensity_softens_and_counts_collapse() {
    let text = yielding_text();
    let exp = config::parse(&workspace().join("configs/ida-yielding.toml"), &text).unwrap();
    // every analysis at every intensity: 4 motions x 5 intensities, no scaled units
    let ida_units: Vec<Unit> = units::all(&exp)
        .into_iter()
        .filter(|u| matches!(u, Unit::Ida(_)))
        .collect();
    assert_eq!(ida_units.len(), 4 * 5);
    assert!(ida_units
        .iter()
        .all(|u| matches!(u, Unit::Ida(i) if i.intensity.is_some())));

    let yielding = ida_run("ida-y", &text);
    let linear = ida_run("ida-l", &text.replace("building = \"yielding\"\n", ""));
    assert_eq!(yielding["ida"]["building"], "yielding");
    assert_eq!(yielding["ida"]["collapse_drift_ratio"], 0.1);
    assert_eq!(linear["ida"]["building"], "linear");
    let xs = [0.05, 0.2, 0.5, 1.0, 2.0];
    let mut bent = 0.0_f64;
    for m in ["cp-001", "cp-002", "cp-003", "cp-004"] {
        let (lin, _) = curve(&linear, "uncontrolled", m);
        let (yld, _) = curve(&yielding, "uncontrolled", m);
        // the linear IDA is a straight line (exact scaling) ...
        let l0 = lin[0].unwrap() / xs[0];
        for j in 1..5 {
            assert!((lin[j].unwrap() / xs[j] / l0 - 1.0).abs() < 1e-12, "{m}");
        }
        // ... the yielding one starts on it (below the yield drift the stories are nearly
        // elastic; Bouc-Wen's z' = (1 - (beta sign(d' z) + gamma) |z|^2) d' / d_y already
        // bends them a little: 0.1-0.9 % measured at 0.05 g) and then leaves it
        let y0 = yld[0].unwrap() / xs[0];
        assert!((y0 / l0 - 1.0).abs() < 0.05, "{m}: {y0} vs {l0}");
        for j in 1..5 {
            if let Some(y) = yld[j] {
                bent = bent.max((y / xs[j] / y0 - 1.0).abs());
            }
        }
    }
    assert!(
        bent > 0.2,
        "the yielding IDA curves are straight lines: {bent}"
    );

    // Collapse at 0.4 % drift counts as exceedance of the 1 % limit state although the drift
    // itself stays below it.
    let low = ida_run(
        "ida-c",
        &text.replace(
            "building = \"yielding\"\n",
            "building = \"yielding\"\ncollapse_drift_ratio = 0.004\n",
        ),
    );
    let row = low["fragility"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["controller"] == "uncontrolled" && r["limit_drift_ratio"] == 0.01)
        .unwrap();
    let ms = ["cp-001", "cp-002", "cp-003", "cp-004"];
    let mut beyond_drift = false;
    for j in 0..5 {
        let cs: Vec<(Vec<Option<f64>>, Vec<bool>)> =
            ms.iter().map(|m| curve(&low, "uncontrolled", m)).collect();
        let collapsed = cs.iter().filter(|(_, c)| c[j]).count();
        let above = cs
            .iter()
            .filter(|(d, _)| d[j].is_some_and(|d| d > 0.01))
            .count();
        assert_eq!(
            row["exceedances"][j].as_u64().unwrap() as usize,
            collapsed,
            "{j}"
        );
        assert_eq!(
            row["collapses"][j].as_u64().unwrap() as usize,
            collapsed,
            "{j}"
        );
        beyond_drift |= collapsed > above;
        for (d, c) in &cs {
            assert_eq!(c[j], d[j].unwrap() > 0.004);
        }
    }
    assert!(beyond_drift, "no collapse below the limit's drift: {row}");

    // A run that does not converge is a collapse: an exceedance at every intensity.
    let stuck = ida_run("ida-n", &format!("{text}\n[evaluation]\nmax_steps = 30\n"));
    for row in stuck["fragility"].as_array().unwrap() {
        assert_eq!(row["exceedances"], row["analyses"], "{row}");
        assert_eq!(row["collapses"], row["analyses"], "{row}");
    }
    let (d, c) = curve(&stuck, "lqg", "cp-002");
    assert!(d.iter().all(Option::is_none) && c.iter().all(|x| *x));
    assert!(stuck["ida"]["fractiles"][0]["p50"][0].is_null());
    assert!(stuck["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w["message"].as_str().unwrap().contains("did not converge")));
}
