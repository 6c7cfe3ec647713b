//! report.md and the one-screen terminal summary.

use std::fmt::Write;
use std::path::Path;

use crate::config::Warning;
use crate::config::{Design, Experiment};
use crate::excite::Signals;
use crate::summary::{RunSummary, Summary};

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.6}"))
}

fn e3(x: f64) -> String {
    format!("{x:.4e}")
}

/// The uncontrolled run (a controller of kind `none`) under the same excitation; `s.runs`
/// are the runs of `exp.runs`, in order.
fn baseline<'a>(exp: &Experiment, s: &'a Summary, excitation: usize) -> Option<&'a RunSummary> {
    s.runs.iter().zip(&exp.runs).find_map(|(r, k)| {
        (k.excitation == excitation && matches!(exp.controllers[k.controller].design, Design::None))
            .then_some(r)
    })
}

fn reduction(x: f64, base: f64) -> String {
    if base > 0.0 {
        format!("{:+.1} %", 100.0 * (1.0 - x / base))
    } else {
        "-".into()
    }
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// A warning in one line: where, what, what to try.
fn warning_line(w: &Warning) -> String {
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

/// The Markdown report.
pub fn markdown(exp: &Experiment, s: &Summary, signals: &[Signals], figures: &[String]) -> String {
    let mut m = String::new();
    let n = exp.structure.nfloors();
    let _ = writeln!(m, "# Experiment `{}`\n", s.experiment);
    if !s.description.is_empty() {
        let _ = writeln!(m, "{}\n", s.description);
    }
    let _ = writeln!(m, "Configuration: `{}`.\n", s.config_file);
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

    m.push_str(&crate::buildable::report_section(s));

    let _ = writeln!(m, "\n## Peak responses\n");
    for (e, sig) in signals.iter().enumerate() {
        let runs: Vec<&RunSummary> = s
            .runs
            .iter()
            .zip(&exp.runs)
            .filter_map(|(r, k)| (k.excitation == e).then_some(r))
            .collect();
        if runs.is_empty() {
            continue;
        }
        let base = baseline(exp, s, e);
        let _ = writeln!(m, "### Excitation `{}`\n", sig.name);
        if let Some(b) = base {
            let _ = writeln!(
                m,
                "Reductions are against `{}` under the same excitation.\n",
                b.controller
            );
        }
        for (title, unit, get) in [
            (
                "Peak displacement (relative to the ground)",
                "m",
                (|r: &RunSummary| r.peak_displacement_m.clone()) as fn(&RunSummary) -> Vec<f64>,
            ),
            ("Peak story drift", "m", |r: &RunSummary| {
                r.peak_drift_m.clone()
            }),
            ("Peak absolute acceleration", "m/s^2", |r: &RunSummary| {
                r.peak_abs_acceleration_mps2.clone()
            }),
            ("Peak actuator force", "N", |r: &RunSummary| {
                r.peak_force_n.clone()
            }),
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
            for i in 0..n {
                let mut row = format!("| {} |", i + 1);
                for r in &runs {
                    let v = get(r)[i];
                    row.push_str(&format!(" {} |", e3(v)));
                    if let Some(b) = base {
                        if !title.contains("force") && b.controller != r.controller {
                            row.push_str(&format!(" {} |", reduction(v, get(b)[i])));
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
        let _ = writeln!(
            m,
            "**Drift check** (delta_p = Cd delta_e <= {} h, Cd = {}): inelastic drift / allowed drift per story; > 1 fails.\n",
            exp.drift_check.limit_ratio, exp.drift_check.cd
        );
        let mut header = "| story | height (m) | allowed (m) |".to_owned();
        let mut sep = "|---|---|---|".to_owned();
        for r in &runs {
            header.push_str(&format!(" {} |", r.controller));
            sep.push_str("---|");
        }
        let _ = writeln!(m, "{header}\n{sep}");
        for i in 0..n {
            let c0 = &runs[0].drift_check[i];
            let mut row = format!("| {} | {:.2} | {:.4} |", i + 1, c0.height_m, c0.allowed_m);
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

    m.push_str(&crate::device_report::section(exp, s));

    if let Some(mc) = &s.monte_carlo {
        let _ = writeln!(m, "## Robustness (Monte Carlo)\n");
        let _ = writeln!(
            m,
            "{} samples ({} distribution, {}), mass +-{:.0} %, stiffness +-{:.0} %, damping +-{:.0} %, under `{}`; controllers designed on the nominal model. Peak drift percentiles over the stable samples (largest story drift of each sample, m).\n",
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
            let (p5, p50, p95, mx) = c
                .max_peak_drift_m
                .as_ref()
                .map_or(("-".into(), "-".into(), "-".into(), "-".into()), |p| {
                    (e3(p.p5), e3(p.p50), e3(p.p95), e3(p.max))
                });
            let _ = writeln!(
                m,
                "| {} | {}/{} | {:.3} | {p5} | {p50} | {p95} | {mx} |",
                c.controller, c.stable, c.samples, c.fraction_stable
            );
        }
        let _ = writeln!(m);
    }

    m.push_str(&crate::mu::report_section(exp, s));

    if let Some(t) = &s.tradeoff {
        let _ = writeln!(m, "## Trade-off sweep (excitation `{}`)\n", t.excitation);
        let _ = writeln!(m, "| controller | parameter | value | gamma | largest peak drift (m) | largest peak force (N) | stable |");
        let _ = writeln!(m, "|---|---|---|---|---|---|---|");
        for p in &t.points {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {:.6} | {} | {} | {} |",
                p.controller,
                p.parameter,
                p.value,
                p.gamma,
                e3(p.max_peak_drift_m),
                e3(p.max_peak_force_n),
                p.closed_loop_stable
            );
        }
        let _ = writeln!(m);
    }

    if let Some(ida) = &s.ida {
        m.push_str(&crate::ida::report::markdown(
            exp,
            ida,
            s.fragility.as_deref(),
        ));
    }

    if !figures.is_empty() {
        let _ = writeln!(m, "## Figures\n");
        for (f, spec) in figures.iter().zip(&exp.figures) {
            let title = if spec.title.is_empty() {
                spec.file.clone()
            } else {
                spec.title.clone()
            };
            let _ = writeln!(m, "### {title}\n\n![{title}]({f})\n");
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
    let _ = writeln!(
        m,
        "  {:<20} {:>6} {:>12} {:>12} {:>12} {:>7}",
        "controller", "kind", "gamma", "gamma_opt", "achieved", "stable"
    );
    for c in &s.controllers {
        let _ = writeln!(
            m,
            "  {:<20} {:>6} {:>12} {:>12} {:>12} {:>7}",
            c.name,
            c.kind,
            c.gamma.map_or("-".into(), |x| format!("{x:.5}")),
            c.gamma_opt.map_or("-".into(), |x| format!("{x:.5}")),
            c.achieved_hinf_norm
                .map_or("-".into(), |x| format!("{x:.5}")),
            c.closed_loop_stable.map_or("-".into(), |b| b.to_string())
        );
    }
    let _ = writeln!(
        m,
        "  {:<20} {:<22} {:>11} {:>9} {:>11} {:>11} {:>6}",
        "run", "excitation", "max drift", "vs none", "max acc", "max force", "code"
    );
    for (r, k) in s.runs.iter().zip(&exp.runs).take(40) {
        let d = max(&r.peak_drift_m);
        let base = baseline(exp, s, k.excitation).map(|b| max(&b.peak_drift_m));
        let _ = writeln!(
            m,
            "  {:<20} {:<22} {:>11.4e} {:>9} {:>11.4e} {:>11.4e} {:>6}",
            r.controller,
            r.excitation,
            d,
            base.map_or("-".into(), |b| reduction(d, b)),
            max(&r.peak_abs_acceleration_mps2),
            max(&r.peak_force_n),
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
                    .map_or("-".into(), |p| format!("{:.4e} m", p.p95))
            );
        }
    }
    if let Some(ida) = &s.ida {
        m.push_str(&crate::ida::report::screen(ida, s.fragility.as_deref()));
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
