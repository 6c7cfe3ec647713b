//! report.md's sections of the design steps: the buildable controllers (conditioning,
//! reduction, digital controller, fragility), the robustness step and its verdicts, and the
//! mu analyses. Each reads summary.json's numbers only.

use crate::config::Experiment;
use crate::summary::{ControllerSummary, MuSummary, Summary};

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn factors(v: &[f64]) -> String {
    let f: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", f.join(", "))
}

/// report.md's section on buildable controllers: the level used, the controller's poles, the
/// reduction, the digital controller, the fragility; a sentence for every fragile design.
pub fn buildable(s: &Summary) -> String {
    use std::fmt::Write;
    let mut m = String::new();
    let cs: Vec<_> = s
        .controllers
        .iter()
        .filter(|c| c.controller_states.is_some())
        .collect();
    if cs.is_empty() {
        return m;
    }
    let _ = writeln!(m, "\n## Buildable controllers\n");
    let _ = writeln!(
        m,
        "level: gamma / gamma_opt of the controller built (gamma_opt stays the verified optimum); fastest pole: max |pole| of the controller (rad/s); stability rate: closed loop stable on the perturbed buildings of `[controller_fragility]`; smallest destabilising perturbation: the largest relative change of a story stiffness or floor mass factor in the smallest destabilising perturbation found (box vertices, random points, bisection on the box size); peak drift: the largest story drift over the stable buildings, 5th to 95th percentile.\n"
    );
    let _ = writeln!(m, "| controller | level | fastest pole (rad/s) | controller stable | states | digital | stability rate | smallest destabilising perturbation | peak drift p5-p95 (m) |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|");
    for c in &cs {
        let level = c
            .conditioning
            .as_ref()
            .map_or("-".into(), |r| format!("{:.4}", r.level_over_gamma_opt));
        let digital = c.digital.as_ref().map_or("continuous".into(), |d| {
            format!(
                "{} s, {}, delay {}",
                d.sample_time_s, d.method, d.delay_samples
            )
        });
        let (rate, dp, drift) = match &c.fragility {
            None => ("-".into(), "-".into(), "-".into()),
            Some(f) => (
                format!("{} of {}", pct(f.stability_rate), f.buildings),
                f.destabilising_perturbation
                    .as_ref()
                    .map_or("none found".into(), |d| pct(d.max_relative_change)),
                f.max_peak_drift_m
                    .as_ref()
                    .map_or("-".into(), |p| format!("{:.4e} - {:.4e}", p.p5, p.p95)),
            ),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.name,
            level,
            c.fastest_pole_rad_s
                .map_or("-".into(), |p| format!("{p:.4e}")),
            c.controller_stable.map_or("-".into(), |b| b.to_string()),
            c.controller_states.map_or("-".into(), |k| k.to_string()),
            digital,
            rate,
            dp,
            drift
        );
    }
    let _ = writeln!(m);
    for c in &cs {
        if let Some(r) = &c.conditioning {
            if !r.enabled {
                let _ = writeln!(
                    m,
                    "- `{}`: conditioning off; the central controller at the level asked for.",
                    c.name
                );
            } else if let Some(why) = &r.reason {
                let _ = writeln!(
                    m,
                    "- `{}`: no level up to the cap meets every criterion: {why}",
                    c.name
                );
            } else if r.removed_modes > 0 {
                let _ = writeln!(
                    m,
                    "- `{}`: {} controller mode(s) faster than {} rad/s residualised, the closed loop verified.",
                    c.name,
                    r.removed_modes,
                    r.pole_limit_rad_s.map_or("the limit".into(), |p| format!("{p:.4e}"))
                );
            }
        }
        if let Some(r) = &c.reduction {
            let _ = writeln!(
                m,
                "- `{}`: reduced from {} to {} states ({}); error bound ||K - Kr||_inf <= {:.4e}; achieved closed-loop norm {:.6} (full controller {}).",
                c.name,
                r.full_order,
                r.order,
                r.method,
                r.error_bound,
                r.achieved_hinf_norm,
                r.full_achieved_hinf_norm.map_or("-".into(), |x| format!("{x:.6}"))
            );
        }
        let Some(f) = &c.fragility else { continue };
        if f.stability_rate < 0.99 || f.destabilising_perturbation.is_some() {
            let mut line = format!(
                "- `{}` {}: its closed loop is stable on {} of {} buildings with story stiffness +-{:.0} % and floor mass +-{:.0} %",
                c.name,
                if f.stability_rate < 0.99 {
                    "is fragile"
                } else {
                    "is fragile at the edge of the box"
                },
                pct(f.stability_rate),
                f.buildings,
                100.0 * f.stiffness_spread,
                100.0 * f.mass_spread
            );
            if let Some(d) = &f.destabilising_perturbation {
                let _ = write!(
                    line,
                    "; changes of {} ({:.3} of that box) destabilise it: stiffness factors {}, mass factors {}",
                    pct(d.max_relative_change),
                    d.box_scale,
                    factors(&d.stiffness_factors),
                    factors(&d.mass_factors)
                );
            }
            let _ = writeln!(m, "{line}.");
        }
        if f.sampled_diverged > 0 {
            let _ = writeln!(
                m,
                "- `{}`: the sampled-data loop diverged on {} building(s) whose continuous loop is stable (counted as unstable).",
                c.name, f.sampled_diverged
            );
        }
    }
    m
}

/// The terminal's robustness column: `yes`, `yes (level)`, `NO`, ... (`-` where it does not
/// apply).
pub fn column(c: &ControllerSummary) -> String {
    match &c.robustness {
        None => "-".into(),
        Some(r) if r.robustly_stable => match r.lever.as_str() {
            "none" | "off" => "yes".into(),
            l => format!("yes ({})", l.replace('_', " ")),
        },
        Some(_) => "NO".into(),
    }
}

/// report.md's section: the box, each design's verdict and lever, the effort weights.
pub fn robustness(s: &Summary) -> String {
    use std::fmt::Write;
    let cs: Vec<_> = s
        .controllers
        .iter()
        .filter(|c| c.robustness.is_some() || c.effort.is_some())
        .collect();
    let mut m = String::new();
    if cs.is_empty() {
        return m;
    }
    let _ = writeln!(m, "\n## Robust stability and effort weights\n");
    if let Some(r) = cs.iter().find_map(|c| c.robustness.as_ref()) {
        let _ = writeln!(
            m,
            "Every design must hold story stiffness +-{:.0} % and floor mass +-{:.0} % (the box of `[controller_fragility]`): plumb-robust's test on the uncertain building (mu below 1 at every frequency: guaranteed, damping matrix nominal), then the sampled buildings (built directly). Lever: what made a design robust (`level`: the H-infinity level raised; `bandwidth`: designed for more sensor noise than the sensors' `noise_gain`, a lower controller bandwidth; `effort_weight`: the effort weight raised; `mu_box`: the mu design's box widened). Effort weight: `config` as given, `capacity` chosen so that the design's peak force under the design excitation is within the actuators' capacity, `default` 1.\n",
            100.0 * r.stiffness,
            100.0 * r.mass
        );
    }
    let _ = writeln!(m, "| controller | robustly stable | verdict | sampled stable | lever | design sensor noise (x) | effort weight | weight from | design peak force / capacity (excitation) |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|");
    for c in &cs {
        let (rs, verdict, sampled, lever, noise) = match &c.robustness {
            None => ("-".into(), "-".into(), "-".into(), "-".into(), "-".into()),
            Some(r) => (
                if r.robustly_stable {
                    "yes".to_owned()
                } else {
                    "**NO**".to_owned()
                },
                r.verdict.replace('_', " "),
                format!("{}/{}", r.sampled_stable, r.sampled_buildings),
                r.lever.replace('_', " "),
                format!("{:.3}", r.noise_scale),
            ),
        };
        let (w, from, force) = match &c.effort {
            None => ("-".into(), "-".into(), "-".into()),
            Some(e) => (
                format!("{:.4}", e.effort_weight),
                match e.raised_from {
                    Some(w0) => format!("{} ({w0:.4}), raised", e.source),
                    None => e.source.clone(),
                },
                match (e.design_peak_force_over_capacity, &e.design_excitation) {
                    (Some(x), Some(x_e)) => format!("{x:.3} (`{x_e}`)"),
                    _ => "-".into(),
                },
            ),
        };
        let _ = writeln!(
            m,
            "| {} | {rs} | {verdict} | {sampled} | {lever} | {noise} | {w} | {from} | {force} |",
            c.name
        );
    }
    let _ = writeln!(m);
    for c in &cs {
        if let Some(r) = &c.robustness {
            let _ = writeln!(m, "- `{}`: {}.", c.name, r.note);
        }
    }
    m
}

/// The verdicts of [`crate::robustness::verdicts`] as lines for the top of report.md and of
/// the terminal summary (empty when there are none).
pub fn verdicts(s: &Summary) -> String {
    use crate::robustness::Verdict;
    let mut m = String::new();
    for v in crate::robustness::verdicts(&s.controllers) {
        m.push_str(&match v {
            Verdict::NotRobust {
                controller,
                facts,
                setting,
                ..
            } => format!(
                "**VERDICT: `{controller}` is NOT robustly stable** on {facts}; it is shipped because `robustness = \"{setting}\"`.\n\n"
            ),
            Verdict::OverCapacity {
                controller,
                times,
                facts,
                ..
            } => format!(
                "**VERDICT: `{controller}` asks for {times:.3} times the actuators' capacity** {facts}.\n\n"
            ),
        });
    }
    m
}

fn pct_range(r: &[f64]) -> String {
    let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = r.iter().copied().fold(0.0, f64::max);
    if lo == hi {
        format!("+-{:.0} %", 100.0 * hi)
    } else {
        format!("+-{:.0} to {:.0} %", 100.0 * lo, 100.0 * hi)
    }
}

/// The report section: every analysed controller's guaranteed margin, box stability and
/// nominal peak drift, the comparison of each `mu` design with the robust designs, and the
/// D-K histories. Empty when no controller was analysed.
pub fn mu(exp: &Experiment, s: &Summary) -> String {
    use std::fmt::Write;
    let analysed: Vec<(usize, &MuSummary)> = s
        .controllers
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.mu.as_ref().map(|m| (i, m)))
        .collect();
    if analysed.is_empty() {
        return String::new();
    }
    // The largest peak drift of controller i in its first run without f(t) acting.
    let drift = |i: usize| -> Option<(String, f64)> {
        s.runs.iter().zip(&exp.runs).find_map(|(r, k)| {
            (k.controller == i && !exp.excitations[k.excitation].unmodelled && r.is_ok()).then(
                || {
                    (
                        r.excitation.clone(),
                        r.peak_drift_m.iter().copied().fold(0.0, f64::max),
                    )
                },
            )
        })
    };
    let mut m = String::new();
    let _ = writeln!(m, "## Robustness to stiffness and mass (mu)\n");
    let _ = writeln!(
        m,
        "mu: peak over frequency of the upper bound on the structured singular value of the loop the stiffness and mass errors see (real parameters, D-G scalings); the loop is guaranteed stable for every building in the box scaled by the stability radius 1 / mu, so mu < 1 guarantees the box. Box check: buildings sampled uniformly in the box (seed {}), built directly, closed-loop poles. Peak drift: the nominal building's largest story drift.\n",
        crate::mu::BOX_SEED
    );
    let _ = writeln!(
        m,
        "| controller | box (stiffness, mass) | mu peak | at (rad/s) | guaranteed stability radius | destabilising radius found | stable in the box | nominal peak drift (m) | analysis frequencies |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|");
    for &(i, a) in &analysed {
        let c = &s.controllers[i];
        let d = drift(i).map_or("-".into(), |(e, x)| format!("{x:.4e} (`{e}`)"));
        let _ = writeln!(
            m,
            "| {} | {}, {} of `{}` | {:.4} | {:.2} | {:.4} | {:.4} | {}/{} | {d} | {} |",
            c.name,
            pct_range(&a.stiffness_radius),
            pct_range(&a.mass_radius),
            a.box_of,
            a.mu_peak,
            a.critical_frequency_rad_s,
            a.stability_radius,
            a.stability_radius_upper,
            a.box_stable,
            a.box_samples,
            a.frequencies,
        );
    }
    let _ = writeln!(m);
    for &(i, a) in &analysed {
        let Some(dk) = &a.dk else { continue };
        let c = &s.controllers[i];
        let verdict = if a.mu_peak < 1.0 {
            "robustly stable over its whole box (guaranteed)"
        } else {
            "**not** guaranteed stable over its whole box"
        };
        let _ = writeln!(
            m,
            "`{}` is {verdict}: mu = {:.4}, {}/{} sampled buildings stable.\n",
            c.name, a.mu_peak, a.box_stable, a.box_samples
        );
        for &(j, b) in &analysed {
            if j == i || b.dk.is_some() || b.box_of != c.name {
                continue;
            }
            let o = &s.controllers[j];
            let _ = write!(
                m,
                "- against `{}` (mu {:.4}, radius {:.4}, {}/{} stable)",
                o.name, b.mu_peak, b.stability_radius, b.box_stable, b.box_samples
            );
            match (drift(i), drift(j)) {
                (Some((e, x)), Some((_, y))) if y > 0.0 => {
                    let _ = write!(
                        m,
                        ": nominal peak drift under `{e}` {x:.4e} m against {y:.4e} m ({:+.1} %).",
                        100.0 * (x / y - 1.0)
                    );
                }
                _ => m.push('.'),
            }
            m.push('\n');
        }
        let _ = writeln!(
            m,
            "\nD-K iteration of `{}`: {} K-steps (wall-clock times in timings.json), stopped: {}; iteration {} returned ({} frequencies). Robust performance at level {:.4} (1.25 times its nominal w -> z norm {:.4}: every building of the box with ||T_zw||_inf below it): mu {:.4} ({}; < 1 holds). The iteration's own mu, at level 1 (the unweighted w -> z), {:.4} ({}).\n",
            c.name,
            dk.iterations.len(),
            dk.stop.replace('_', " "),
            dk.best,
            dk.frequencies,
            dk.performance_level,
            dk.nominal_norm,
            dk.performance_mu,
            if dk.robust_performance {
                "**holds**"
            } else {
                "**does not hold**"
            },
            dk.performance_mu_peak,
            if dk.performance_mu_peak < 1.0 {
                "level 1 holds"
            } else {
                "level 1 does not hold"
            }
        );
        let _ = writeln!(
            m,
            "| iteration | gamma | gamma_opt | mu (robust performance, level 1) | complex bound | states |"
        );
        let _ = writeln!(m, "|---|---|---|---|---|---|");
        for (n, it) in dk.iterations.iter().enumerate() {
            let _ = writeln!(
                m,
                "| {n} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                it.gamma, it.gamma_opt, it.mu_peak, it.complex_mu_peak, it.controller_states,
            );
        }
        let _ = writeln!(m);
    }
    m
}
