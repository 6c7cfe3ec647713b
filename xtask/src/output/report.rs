//! report.md and the one-screen terminal summary.

use std::fmt::Write;
use std::path::Path;

use crate::config::Warning;
use crate::config::{Design, Experiment};
use crate::excite::Signals;
use crate::summary::{Reductions, RunSummary, Summary};

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.6}"))
}

/// A length given in m, in mm (the report's unit of displacements, drifts and strokes: in m
/// they need e-notation).
fn mm(x: f64) -> String {
    format!("{:.2}", 1e3 * x)
}

/// A force given in N, in kN (the report's unit of forces and base shears).
fn kn(x: f64) -> String {
    format!("{:.1}", 1e-3 * x)
}

/// A power given in W, in kW.
fn kw(x: f64) -> String {
    format!("{:.1}", 1e-3 * x)
}

/// An acceleration in m/s^2.
fn acc(x: f64) -> String {
    format!("{x:.3}")
}

/// How the report states reductions (summary.json `reduction_percent`).
pub const REDUCTION_CONVENTION: &str = "reduction = 100 (1 - x / x_uncontrolled) under the same excitation: positive is less than the uncontrolled building's, negative more";

/// The uncontrolled run (a controller of kind `none`) under the same excitation; `s.runs`
/// are the runs of `exp.runs`, in order.
fn baseline<'a>(exp: &Experiment, s: &'a Summary, excitation: usize) -> Option<&'a RunSummary> {
    s.runs.iter().zip(&exp.runs).find_map(|(r, k)| {
        (k.excitation == excitation
            && matches!(exp.controllers[k.controller].design, Design::None)
            && r.is_ok())
        .then_some(r)
    })
}

/// A reduction against the uncontrolled run (summary.json `reduction_percent`; positive:
/// less than uncontrolled, [`REDUCTION_CONVENTION`]).
fn reduction(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.1} %"))
}

/// A ratio to the uncontrolled building, or `-`.
fn times(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.3}"))
}

/// The evaluation criteria table (summary.json `criteria`).
fn criteria_section(m: &mut String, s: &Summary) {
    if s.criteria.is_empty() {
        return;
    }
    let _ = writeln!(m, "\n## Evaluation criteria\n");
    let _ = writeln!(
        m,
        "The criteria of the ASCE structural-control benchmarks (Spencer, Dyke & Deoskar 1998; Ohtori, Christenson, Spencer & Dyke 2004) for a linear shear building (`configs/README.md` gives the formulas). J1-J3, J7-J9: the controlled peak (J1-J3) or RMS (J7-J9) response over the uncontrolled building's under the same excitation, the largest over the excitations the controller runs under; below 1 is better. J11: largest actuator force / building weight ({} kN); J12: largest drift across an actuator; J13, J14: peak and RMS of the power sum_l |f_l v_l|; J15-J17: actuators, measurements, controller states.\n",
        kn(s.structure.weight_n)
    );
    let _ = writeln!(m, "| controller | J1 peak drift ratio | J2 peak acceleration | J3 peak base shear | J7 normed drift ratio | J8 normed acceleration | J9 normed base shear | J11 force / weight | J12 stroke (mm) | J13 peak power (kW) | J14 normed power (kW) | devices | sensors | order |");
    let _ = writeln!(
        m,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for c in &s.criteria {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {:.4} | {} | {} | {} | {} | {} | {} |",
            c.controller,
            times(c.ratios.peak_drift_ratio),
            times(c.ratios.peak_acceleration),
            times(c.ratios.peak_base_shear),
            times(c.ratios.normed_drift_ratio),
            times(c.ratios.normed_acceleration),
            times(c.ratios.normed_base_shear),
            c.peak_force_over_weight,
            mm(c.peak_stroke_m),
            kw(c.peak_power_w),
            kw(c.normed_power_w),
            c.devices,
            c.sensors,
            c.controller_order
        );
    }
}

/// The benchmark measures of the runs under one excitation (summary.json
/// `runs[].benchmark`), each normalised one with its ratio to the uncontrolled run.
fn benchmark_table(m: &mut String, runs: &[&RunSummary]) {
    let _ = writeln!(
        m,
        "**Benchmark measures** (in brackets: over the uncontrolled run; drift ratios in % of the story height, with the story; accelerations with the floor)\n"
    );
    let _ = writeln!(m, "| controller | peak drift ratio | peak acceleration (m/s^2) | peak base shear (kN) | RMS drift ratio | RMS acceleration (m/s^2) | RMS base shear (kN) | peak force / weight | peak stroke (mm) | peak power (kW) | RMS power (kW) |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let Some(b) = &r.benchmark else { continue };
        let q = b.vs_uncontrolled.as_ref();
        let with = |v: String, x: Option<Option<f64>>| match x.flatten() {
            Some(x) => format!("{v} ({x:.3})"),
            None => v,
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {:.4} | {} | {} | {} |",
            r.controller,
            with(
                format!(
                    "{:.3} % at story {}",
                    100.0 * b.peak_drift_ratio,
                    b.peak_drift_story
                ),
                q.map(|q| q.ratios.peak_drift_ratio)
            ),
            with(
                format!(
                    "{} at floor {}",
                    acc(b.peak_acceleration_mps2),
                    b.peak_acceleration_floor
                ),
                q.map(|q| q.ratios.peak_acceleration)
            ),
            with(kn(b.peak_base_shear_n), q.map(|q| q.ratios.peak_base_shear)),
            with(
                format!("{:.3} %", 100.0 * b.rms_drift_ratio),
                q.map(|q| q.ratios.normed_drift_ratio)
            ),
            with(
                acc(b.rms_acceleration_mps2),
                q.map(|q| q.ratios.normed_acceleration)
            ),
            with(
                kn(b.rms_base_shear_n),
                q.map(|q| q.ratios.normed_base_shear)
            ),
            b.peak_force_over_weight,
            mm(b.peak_stroke_m),
            kw(b.peak_power_w),
            kw(b.rms_power_w),
        );
    }
    let _ = writeln!(m);
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// A warning in one line: where, what, what to try.
pub(crate) fn warning_line(w: &Warning) -> String {
    let mut line = String::new();
    if let Some(f) = &w.field {
        line.push_str(&format!("`{f}`"));
        if let Some(l) = w.line {
            line.push_str(&format!(" (line {l})"));
        }
        line.push_str(": ");
    }
    line.push_str(&w.message);
    if let Some(h) = &w.hint {
        line.push_str(&format!(" ({h})"));
    }
    line
}

/// Where and why a failure stopped: ` at t = 2.3990 s, controller x16 = 4.29e8`.
fn stopped_at(time: Option<f64>, state: Option<&str>, value: Option<f64>) -> String {
    let mut out = String::new();
    if let Some(t) = time {
        out.push_str(&format!(" at t = {t:.4} s"));
    }
    match (state, value) {
        (Some(s), Some(v)) => out.push_str(&format!(", {s} = {v:.3e}")),
        (Some(s), None) => out.push_str(&format!(", {s}")),
        _ => {}
    }
    out
}

/// `## Failed runs and designs`, first in the report: what did not finish, where and why.
fn failures_section(m: &mut String, s: &Summary) {
    if s.failures.is_empty() {
        return;
    }
    let failed_runs = s.runs.iter().filter(|r| !r.is_ok()).count();
    let _ = writeln!(
        m,
        "## Failed runs and designs
"
    );
    let _ = writeln!(
        m,
        "**{} of {} runs did not finish**{}. They have `status` `diverged` or `failed` in summary.json (with `time`, `state` and `message`) and no results; every other result below is complete and does not depend on them.\n",
        failed_runs,
        s.runs.len(),
        match s.failures.iter().filter(|f| f.kind == "design").count() {
            0 => String::new(),
            n => format!(" ({n} design(s) failed: their runs were not run)"),
        }
    );
    let _ = writeln!(m, "| what | name | status | where | message |");
    let _ = writeln!(m, "|---|---|---|---|---|");
    for f in &s.failures {
        let at = stopped_at(f.time, f.state.as_deref(), f.state_value);
        let _ = writeln!(
            m,
            "| {} | `{}` | **{}** | {} | {} |",
            f.kind.replace('_', " "),
            f.name,
            f.status.keyword(),
            at.trim_start_matches(", ").trim(),
            f.message.replace('|', "\\|").replace('\n', " ")
        );
    }
    let _ = writeln!(m);
}

/// The Markdown report.
pub fn markdown(exp: &Experiment, s: &Summary, signals: &[Signals], figures: &[String]) -> String {
    let mut m = String::new();
    let n = exp.structure.nfloors();
    let _ = writeln!(m, "# Experiment `{}`\n", s.experiment);
    if !s.description.is_empty() {
        let _ = writeln!(m, "{}\n", s.description);
    }
    let _ = writeln!(m, "Configuration: `{}`.\n", s.config_file);
    failures_section(&mut m, s);
    m.push_str(&super::sections::verdicts(s));
    if !s.warnings.is_empty() {
        let _ = writeln!(m, "## Warnings\n");
        for w in &s.warnings {
            let _ = writeln!(m, "- {}", warning_line(w));
        }
        let _ = writeln!(m);
    }

    let _ = writeln!(m, "## Structure\n");
    let _ = writeln!(m, "| mode | natural frequency (rad/s) | damping ratio |");
    let _ = writeln!(m, "|---|---|---|");
    for (i, (w, z)) in s
        .structure
        .natural_frequencies_rad_s
        .iter()
        .zip(&s.structure.damping_ratios)
        .enumerate()
    {
        let _ = writeln!(m, "| {} | {w:.4} | {:.2} % |", i + 1, 100.0 * z);
    }

    let _ = writeln!(m, "\n## Excitations\n");
    for sig in signals {
        let _ = writeln!(m, "- `{}`: {}", sig.name, sig.description);
    }

    let _ = writeln!(m, "\n## Controllers\n");
    let _ = writeln!(
        m,
        "gamma: the level the controller was built for; gamma_opt: the optimal level found by the gamma iteration; achieved: the closed-loop H-infinity norm w -> z computed independently (Bruinsma-Steinbuch) on the design plant.\n"
    );
    let _ = writeln!(m, "| controller | kind | sync | robust | gamma | gamma_opt | achieved H-inf norm | closed loop stable | states |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|");
    for c in &s.controllers {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.name,
            c.kind,
            c.sync,
            c.robust,
            opt(c.gamma),
            opt(c.gamma_opt),
            opt(c.achieved_hinf_norm),
            c.closed_loop_stable.map_or("-".into(), |b| b.to_string()),
            c.controller_states.map_or("-".into(), |k| k.to_string()),
        );
    }

    m.push_str(&super::sections::buildable(s));
    m.push_str(&super::sections::robustness(s));
    criteria_section(&mut m, s);

    let _ = writeln!(m, "\n## Peak responses\n");
    for (e, sig) in signals.iter().enumerate() {
        let runs: Vec<&RunSummary> = s
            .runs
            .iter()
            .zip(&exp.runs)
            .filter_map(|(r, k)| (k.excitation == e && r.is_ok()).then_some(r))
            .collect();
        if runs.is_empty() {
            continue;
        }
        let base = baseline(exp, s, e);
        let _ = writeln!(m, "### Excitation `{}`\n", sig.name);
        if let Some(b) = base {
            let _ = writeln!(
                m,
                "Reductions are against `{}`: {REDUCTION_CONVENTION}.\n",
                b.controller
            );
        }
        benchmark_table(&mut m, &runs);
        // (title, unit, value in that unit, values, reductions)
        for (title, unit, show, get, red) in [
            (
                "Peak displacement (relative to the ground)",
                "mm",
                mm as fn(f64) -> String,
                (|r: &RunSummary| r.peak_displacement_m.clone()) as fn(&RunSummary) -> Vec<f64>,
                (|r: &Reductions| r.displacement.clone()) as fn(&Reductions) -> Vec<Option<f64>>,
            ),
            (
                "Peak story drift",
                "mm, and % of the story height",
                mm,
                |r: &RunSummary| r.peak_drift_m.clone(),
                |r: &Reductions| r.drift.clone(),
            ),
            (
                "Peak absolute acceleration",
                "m/s^2",
                acc,
                |r: &RunSummary| r.peak_abs_acceleration_mps2.clone(),
                |r: &Reductions| r.acceleration.clone(),
            ),
            (
                "Peak actuator force",
                "kN",
                kn,
                |r: &RunSummary| r.peak_force_n.clone(),
                |_: &Reductions| Vec::new(),
            ),
        ] {
            let place = if title.contains("drift") || title.contains("force") {
                "story"
            } else {
                "floor"
            };
            let _ = writeln!(m, "**{title} ({unit})**\n");
            let mut header = format!("| {place} |");
            let mut sep = "|---|".to_owned();
            for r in &runs {
                header.push_str(&format!(" {} |", r.controller));
                sep.push_str("---|");
                if base.is_some()
                    && !title.contains("force")
                    && base.map(|b| &b.controller) != Some(&r.controller)
                {
                    header.push_str(" reduction |");
                    sep.push_str("---|");
                }
            }
            let _ = writeln!(m, "{header}\n{sep}");
            let drift = title.contains("drift");
            for i in 0..n {
                let mut row = format!("| {} |", i + 1);
                for r in &runs {
                    let v = get(r)[i];
                    if drift {
                        row.push_str(&format!(
                            " {} ({:.3} %) |",
                            show(v),
                            r.peak_drift_percent[i]
                        ));
                    } else {
                        row.push_str(&format!(" {} |", show(v)));
                    }
                    if let Some(b) = base {
                        if !title.contains("force") && b.controller != r.controller {
                            let x = r.reduction_percent.as_ref().and_then(|x| red(x)[i]);
                            row.push_str(&format!(" {} |", reduction(x)));
                        }
                    }
                }
                let _ = writeln!(m, "{row}");
            }
            let _ = writeln!(m);
        }
        if runs.iter().any(|r| r.peak_force_over_capacity.is_some()) {
            let _ = writeln!(
                m,
                "**Peak actuator force / capacity** (`actuators.capacity_n`; in a linear run > 1 is a force the device could not deliver)\n"
            );
            let mut header = "| story |".to_owned();
            let mut sep = "|---|".to_owned();
            for r in &runs {
                header.push_str(&format!(" {} |", r.controller));
                sep.push_str("---|");
            }
            let _ = writeln!(m, "{header}\n{sep}");
            for i in 0..n {
                let mut row = format!("| {} |", i + 1);
                for r in &runs {
                    let cell = r
                        .peak_force_over_capacity
                        .as_ref()
                        .and_then(|v| v[i])
                        .map_or("-".to_owned(), |x| format!("{x:.3}"));
                    row.push_str(&format!(" {cell} |"));
                }
                let _ = writeln!(m, "{row}");
            }
            let _ = writeln!(m);
        }
        let dc = &exp.drift_check;
        let how = match runs[0].drift_check_procedure.as_deref() {
            Some("nonlinear_response_history") => "a nonlinear response history (ASCE 7-16 chapter 16): the drifts themselves, R and Cd not applied".to_owned(),
            _ => format!(
                "a linear response history (ASCE 7-16 §12.9.2, scaled as §12.9.1.2): forces and drifts x Ie / R, drifts then x Cd / Ie (§12.8.6), delta = (Cd / R) delta_e = {:.4} delta_e with Cd = {}, R = {}, Ie = {}",
                dc.amplification(),
                dc.cd,
                dc.r,
                dc.ie
            ),
        };
        let _ = writeln!(
            m,
            "**Drift check** of {how}; delta <= {} h (`[drift_check]`). Design drift / allowed drift per story; > 1 fails.\n",
            dc.limit_ratio
        );
        let mut header = "| story | height (m) | allowed (mm, % of the height) |".to_owned();
        let mut sep = "|---|---|---|".to_owned();
        for r in &runs {
            header.push_str(&format!(" {} |", r.controller));
            sep.push_str("---|");
        }
        let _ = writeln!(m, "{header}\n{sep}");
        for i in 0..n {
            let c0 = &runs[0].drift_check[i];
            let mut row = format!(
                "| {} | {:.2} | {} ({:.2} %) |",
                i + 1,
                c0.height_m,
                mm(c0.allowed_m),
                c0.allowed_percent
            );
            for r in &runs {
                let c = &r.drift_check[i];
                row.push_str(&format!(
                    " {:.3} {} |",
                    c.ratio,
                    if c.passes { "ok" } else { "**fails**" }
                ));
            }
            let _ = writeln!(m, "{row}");
        }
        let _ = writeln!(m);
    }

    m.push_str(&crate::output::device_report::section(exp, s));

    if let Some(mc) = &s.monte_carlo {
        let _ = writeln!(m, "## Robustness (Monte Carlo)\n");
        let _ = writeln!(
            m,
            "{} samples ({} distribution, {}), mass +-{:.0} %, stiffness +-{:.0} %, damping +-{:.0} %, under `{}`; controllers designed on the nominal model. Peak drift percentiles over the stable samples (largest story drift of each sample, mm; in brackets the largest drift ratio of each sample, % of the story height).\n",
            mc.samples,
            mc.distribution,
            if mc.per_story { "per story" } else { "one factor for all stories" },
            100.0 * mc.mass_spread,
            100.0 * mc.stiffness_spread,
            100.0 * mc.damping_spread,
            mc.excitation
        );
        let _ = writeln!(
            m,
            "| controller | stable | fraction stable | p5 | p50 | p95 | max |"
        );
        let _ = writeln!(m, "|---|---|---|---|---|---|---|");
        for c in &mc.controllers {
            let (p5, p50, p95, mx) = match (&c.max_peak_drift_m, &c.max_peak_drift_percent) {
                (Some(p), Some(q)) => {
                    let cell = |a: f64, b: f64| format!("{} ({b:.3} %)", mm(a));
                    (
                        cell(p.p5, q.p5),
                        cell(p.p50, q.p50),
                        cell(p.p95, q.p95),
                        cell(p.max, q.max),
                    )
                }
                _ => ("-".into(), "-".into(), "-".into(), "-".into()),
            };
            let _ = writeln!(
                m,
                "| {} | {}/{} | {:.3} | {p5} | {p50} | {p95} | {mx} |",
                c.controller, c.stable, c.samples, c.fraction_stable
            );
        }
        let _ = writeln!(m);
    }

    m.push_str(&super::sections::mu(exp, s));

    if let Some(t) = &s.tradeoff {
        let _ = writeln!(m, "## Trade-off sweep (excitation `{}`)\n", t.excitation);
        let _ = writeln!(m, "| controller | parameter | value | gamma | largest peak drift (mm) | largest peak drift ratio (% of the story height) | largest peak force (kN) | stable |");
        let _ = writeln!(m, "|---|---|---|---|---|---|---|---|");
        for p in &t.points {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {:.6} | {} | {:.3} % | {} | {} |",
                p.controller,
                p.parameter,
                p.value,
                p.gamma,
                mm(p.max_peak_drift_m),
                p.max_peak_drift_percent,
                kn(p.max_peak_force_n),
                p.closed_loop_stable
            );
        }
        let _ = writeln!(m);
    }

    if let Some(ida) = &s.ida {
        m.push_str(&crate::output::ida_report::markdown(
            exp,
            ida,
            s.fragility.as_deref(),
        ));
    }

    if !figures.is_empty() {
        let _ = writeln!(m, "## Figures\n");
        for (i, f) in figures.iter().enumerate() {
            let Some(spec) = exp.figures.iter().find(|x| format!("{}.svg", x.file) == *f) else {
                continue;
            };
            let title = if spec.title.is_empty() {
                spec.file.clone()
            } else {
                spec.title.clone()
            };
            let _ = writeln!(m, "### {title}\n\n![{title}]({f})\n");
            if let Some(c) = s.figure_captions.get(i).filter(|c| !c.is_empty()) {
                let _ = writeln!(m, "*{c}*\n");
            }
        }
    }
    m
}

/// The summary printed at the end of a run (fits one screen).
pub fn screen(exp: &Experiment, s: &Summary, out: &Path, seconds: f64) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "experiment `{}`: {:.2} s, results in {}",
        s.experiment,
        seconds,
        out.display()
    );
    if !s.failures.is_empty() {
        let failed_runs = s.runs.iter().filter(|r| !r.is_ok()).count();
        let _ = writeln!(
            m,
            "  COMPLETED WITH FAILURES: {failed_runs} of {} runs did not finish; every other result is written",
            s.runs.len()
        );
        for f in &s.failures {
            let _ = writeln!(
                m,
                "  {} {} `{}`{}: {}",
                f.status.keyword().to_uppercase(),
                f.kind.replace('_', " "),
                f.name,
                stopped_at(f.time, f.state.as_deref(), f.state_value),
                f.message.lines().next().unwrap_or("")
            );
        }
    }
    m.push_str(&super::sections::verdicts(s));
    // columns as wide as their longest entry, so that long names keep the table aligned
    let wn = s
        .controllers
        .iter()
        .map(|c| c.name.len())
        .fold(20, usize::max);
    let wk = s
        .controllers
        .iter()
        .map(|c| c.kind.len())
        .fold(6, usize::max);
    let we = s
        .runs
        .iter()
        .map(|r| r.excitation.len())
        .fold(22, usize::max);
    let _ = writeln!(
        m,
        "  {:<wn$} {:>wk$} {:>12} {:>12} {:>12} {:>7} {:<20}",
        "controller", "kind", "gamma", "gamma_opt", "achieved", "stable", "robust (lever)"
    );
    for c in &s.controllers {
        let _ = writeln!(
            m,
            "  {:<wn$} {:>wk$} {:>12} {:>12} {:>12} {:>7} {:<20}",
            c.name,
            c.kind,
            c.gamma.map_or("-".into(), |x| format!("{x:.5}")),
            c.gamma_opt.map_or("-".into(), |x| format!("{x:.5}")),
            c.achieved_hinf_norm
                .map_or("-".into(), |x| format!("{x:.5}")),
            if c.status.is_ok() {
                c.closed_loop_stable.map_or("-".into(), |b| b.to_string())
            } else {
                "FAILED".into()
            },
            super::sections::column(c)
        );
    }
    let _ = writeln!(
        m,
        "  {:<wn$} {:<we$} {:>11} {:>8} {:>9} {:>11} {:>11} {:>6}",
        "run",
        "excitation",
        "drift (mm)",
        "% of h",
        "reduction",
        "acc (m/s2)",
        "force (kN)",
        "code"
    );
    for (r, k) in s.runs.iter().zip(&exp.runs).take(40) {
        if !r.is_ok() {
            let _ = writeln!(
                m,
                "  {:<wn$} {:<we$} {:>11} {}",
                r.controller,
                r.excitation,
                r.status.keyword().to_uppercase(),
                stopped_at(r.time, None, None).trim()
            );
            continue;
        }
        let d = max(&r.peak_drift_m);
        let base = baseline(exp, s, k.excitation).map(|b| max(&b.peak_drift_m));
        let _ = writeln!(
            m,
            "  {:<wn$} {:<we$} {:>11} {:>8.3} {:>9} {:>11} {:>11} {:>6}",
            r.controller,
            r.excitation,
            mm(d),
            max(&r.peak_drift_percent),
            reduction(base.filter(|b| *b > 0.0).map(|b| 100.0 * (1.0 - d / b))),
            acc(max(&r.peak_abs_acceleration_mps2)),
            kn(max(&r.peak_force_n)),
            if r.drift_check.iter().all(|c| c.passes) {
                "ok"
            } else {
                "FAILS"
            }
        );
    }
    if s.runs.len() > 40 {
        let _ = writeln!(m, "  ... {} more runs in summary.json", s.runs.len() - 40);
    }
    let _ = writeln!(
        m,
        "  drift: the largest peak story drift; reduction of it: {REDUCTION_CONVENTION}; code: the drift check ({})",
        match exp.drift_procedure {
            Some(p) => p.keyword().replace('_', " "),
            None => format!(
                "Cd / R = {:.4} on the linear building, none on the yielding one",
                exp.drift_check.amplification()
            ),
        }
    );
    if let Some(mc) = &s.monte_carlo {
        for c in &mc.controllers {
            let _ = writeln!(
                m,
                "  monte carlo {:<20} stable {:>4}/{:<4} p95 max drift {}",
                c.controller,
                c.stable,
                c.samples,
                c.max_peak_drift_m
                    .as_ref()
                    .map_or("-".into(), |p| format!("{} mm", mm(p.p95)))
            );
        }
    }
    if let Some(ida) = &s.ida {
        m.push_str(&crate::output::ida_report::screen(
            ida,
            s.fragility.as_deref(),
        ));
    }
    if let Some(t) = &s.tradeoff {
        let _ = writeln!(
            m,
            "  trade-off: {} designs under `{}`",
            t.points.len(),
            t.excitation
        );
    }
    m
}
