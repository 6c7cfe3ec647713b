//! Shards of a general building's IDA (issue 28): a two-story portal frame given as frame data,
//! with plastic hinges (one unit per motion and intensity, each simulated) and without (one
//! unit per motion, scaled), under two short records of the benchmark's own CSV format
//! (`time_s,accel_m_s2`) at three PGAs, run whole and in 2 and 3 shards: the merged outputs
//! equal the unsharded ones byte for byte (timings.json aside); a missing shard is a typed
//! error naming its units; the Slurm scripts take the general experiment's units.

mod common;

use std::path::{Path, PathBuf};

use xtask::shard::{self, ShardSpec};

/// Two stories, one bay: columns 4 m, a 6 m beam at each floor, rigid floors, fixed bases.
const FRAME: &str = r#"{
  "title": "portal frame, two stories",
  "nodes": [
    {"id": 1, "x": 0.0, "y": 0.0}, {"id": 2, "x": 6.0, "y": 0.0},
    {"id": 3, "x": 0.0, "y": 4.0}, {"id": 4, "x": 6.0, "y": 4.0},
    {"id": 5, "x": 0.0, "y": 8.0}, {"id": 6, "x": 6.0, "y": 8.0}
  ],
  "sections": {"col": {"ea": 6.0e9, "ei": 6.0e7}, "beam": {"ea": 6.0e9, "ei": 9.0e7}},
  "elements": [
    {"id": 1, "kind": "beam_column", "nodes": [1, 3], "section": "col"},
    {"id": 2, "kind": "beam_column", "nodes": [2, 4], "section": "col"},
    {"id": 3, "kind": "beam_column", "nodes": [3, 5], "section": "col"},
    {"id": 4, "kind": "beam_column", "nodes": [4, 6], "section": "col"},
    {"id": 5, "kind": "beam_column", "nodes": [3, 4], "section": "beam"},
    {"id": 6, "kind": "beam_column", "nodes": [5, 6], "section": "beam"}
  ],
  "fixities": [
    {"node": 1, "ux": true, "uy": true, "rz": true},
    {"node": 2, "ux": true, "uy": true, "rz": true}
  ],
  "rigid_floors": [{"master": 3, "slaves": [4]}, {"master": 5, "slaves": [6]}],
  "nodal_masses": [
    {"node": 3, "ux": 4.0e4, "uy": 2.0e4, "rz": 100.0},
    {"node": 4, "uy": 2.0e4, "rz": 100.0},
    {"node": 5, "ux": 3.0e4, "uy": 1.5e4, "rz": 100.0},
    {"node": 6, "uy": 1.5e4, "rz": 100.0}
  ],
  "floors": [
    {"name": "floor 1", "node": 3, "height": 4.0, "base_shear_mass": 4.0e4},
    {"name": "floor 2", "node": 5, "height": 4.0, "base_shear_mass": 3.0e4}
  ],
  "damping": {"rayleigh": {"modes": [1, 2], "ratios": [0.02, 0.02]}}
}
"#;

/// Trilinear backbones (the benchmark's shape: EI2 0.905 EI1, EI3 0.03 EI1) with yield
/// curvatures low enough that the stronger motions yield the hinges.
const HINGES: &str = r#"{"sections": {
  "col": {"ei1": 6.0e7, "ei2": 5.43e7, "ei3": 1.8e6, "d1": 0.002, "d2": 0.0021},
  "beam": {"ei1": 9.0e7, "ei2": 8.145e7, "ei3": 2.7e6, "d1": 0.002, "d2": 0.0021}
}}
"#;

/// The first `seconds` of a benchmark record, in its own format.
fn short_record(dir: &Path, name: &str, seconds: f64) {
    let text = std::fs::read_to_string(
        common::workspace().join(format!("records/benchmark20/{name}.csv")),
    )
    .unwrap();
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for l in lines {
        let t: f64 = l.split(',').next().unwrap().parse().unwrap();
        if t <= seconds + 1e-9 {
            out.push_str(l);
            out.push('\n');
        }
    }
    std::fs::write(dir.join(format!("{name}.csv")), out).unwrap();
}

fn setup(dir: &Path, hinges: bool) -> PathBuf {
    std::fs::write(dir.join("portal.json"), FRAME).unwrap();
    std::fs::write(dir.join("portal_hinges.json"), HINGES).unwrap();
    for r in ["elcentro", "hachinohe"] {
        short_record(dir, r, 3.0);
    }
    let hinges = if hinges {
        "hinges = \"portal_hinges.json\"\n"
    } else {
        ""
    };
    let cfg = dir.join("portal_ida.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"name = "portal_ida"

[building]
frame = "portal.json"
{hinges}design_modes = 2

[actuators]
devices_per_story = [1, 1]
unit_n = 1e5
capacity_n = 1e5

[sensors]
floors = [1, 2]

[controller_fragility]
buildings = 0

[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "hinf"
kind = "hinf"
effort_weight = 1.0
noise_gain = 1.0

[[excitations]]
name = "elcentro"
file = "elcentro.csv"
scale = 1.0
duration_s = 3.0

[ida]
intensity_measure = "pga"
intensities_g = [0.1, 0.4, 0.8]

[ida.suite]
kind = "records"
files = ["elcentro.csv", "hachinohe.csv"]

[fragility]
limit_drift_ratios = [0.002, 0.005]
"#
        ),
    )
    .unwrap();
    cfg
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_owned());
            }
        }
    }
    out.sort();
    out
}

/// Shards 1..=n of `cfg` into `dir/shards-n`, merged into `dir/merged-n`.
fn sharded(dir: &Path, cfg: &Path, n: usize) -> PathBuf {
    let shards = dir.join(format!("shards-{n}"));
    let mut counted = 0;
    for k in 1..=n {
        let r = shard::run_shard(cfg, ShardSpec { k, n }, &shards, &common::quiet(&shards))
            .unwrap_or_else(|e| panic!("shard {k}/{n}: {e}"));
        assert!(r.file.ends_with(format!("shard-{k}-of-{n}.json")));
        counted += r.units;
    }
    let plan = shard::plan(cfg, &Default::default()).unwrap();
    assert_eq!(counted, plan.units);
    let merged = dir.join(format!("merged-{n}"));
    let done = shard::merge_any(&[shards], Some(&merged), &common::quiet(&merged))
        .unwrap_or_else(|e| panic!("merge of {n}: {e}"));
    assert!(matches!(done, shard::Merged::General(_)));
    merged
}

#[test]
fn a_frame_ida_in_shards_merges_into_the_unsharded_outputs_byte_for_byte() {
    for (hinges, units_per_motion) in [(true, 3), (false, 1)] {
        let dir = common::empty_dir(if hinges { "hinges" } else { "elastic" });
        let cfg = setup(&dir, hinges);
        let plan = shard::plan(&cfg, &Default::default()).unwrap();
        assert_eq!(plan.units, 2 * units_per_motion, "hinges {hinges}");
        let whole = dir.join("whole");
        let done = xtask::run_general(&cfg, &common::quiet(&whole)).unwrap();
        assert!(!done.failed, "{}", done.screen_summary);
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(whole.join("summary.json")).unwrap()).unwrap();
        // the study is not empty: both controllers' curves, and on the frame with hinges some
        // analysis past the elastic range (its drift ratio not proportional to the PGA)
        let curves = s["ida"]["curves"].as_array().unwrap();
        assert_eq!(curves.len(), 2 * 2, "{}", s["ida"]);
        if hinges {
            let bent = curves.iter().any(|c| {
                let d: Vec<f64> = c["peak_drift_ratio"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect();
                (d[2] / d[0] - 8.0).abs() > 1e-3 * 8.0
            });
            assert!(bent, "no analysis yielded: {}", s["ida"]["curves"]);
        }
        let shard_counts: &[usize] = if hinges { &[2, 3] } else { &[2] };
        for &n in shard_counts {
            let merged = sharded(&dir, &cfg, n);
            let (fa, fb) = (files(&whole), files(&merged));
            assert_eq!(fa, fb, "{n} shards");
            for f in fa.iter().filter(|f| !f.ends_with("timings.json")) {
                assert!(
                    std::fs::read(whole.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
                    "{n} shards, hinges {hinges}: {} differs",
                    f.display()
                );
            }
        }
        // a missing shard: nothing written, its units named
        if hinges {
            let only = dir.join("shards-3").join("shard-1-of-3.json");
            let out = dir.join("partial");
            let e = shard::merge_any(&[only], Some(&out), &common::quiet(&out)).unwrap_err();
            let msg = e.to_string();
            assert!(
                msg.contains("4 of 6 units missing") && msg.contains("2/3, 3/3"),
                "{msg}"
            );
            assert!(!out.exists());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn slurm_scripts_take_a_general_ida() {
    let dir = common::empty_dir("slurm");
    let cfg = setup(&dir, true);
    let o = xtask::slurm::SlurmOptions {
        tasks: 3,
        out: Some(dir.join("out")),
        ..Default::default()
    };
    let (s, units) = xtask::slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &o).unwrap();
    assert_eq!(units, 6);
    let array = std::fs::read_to_string(&s.array).unwrap();
    for want in [
        "#SBATCH --array=1-3",
        "#SBATCH --job-name=plumb-portal_ida",
        "'/opt/plumb' experiment",
        &format!("'{}'", cfg.display()),
    ] {
        assert!(array.contains(want), "{want} not in\n{array}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
