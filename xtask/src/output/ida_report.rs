//! The IDA and fragility sections of report.md and their lines of the terminal summary.

use std::fmt::Write;

use crate::config::{Device, Experiment, Ida};
use crate::ida::{fragility_of, FragilityRow, IdaSummary};

fn pct(x: f64) -> String {
    format!("{:.3}", 100.0 * x)
}

/// A fractile of the drift ratio in %, or `collapse` where collapsed motions reach it.
fn frac(x: Option<f64>) -> String {
    x.map_or("collapse".into(), pct)
}

/// An intensity: plain for moderate magnitudes, scientific for extrapolated extremes.
fn num(x: f64) -> String {
    if (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

/// What the IDA section says of an experiment of any schema: the controllers' names (indexed
/// as `ida.controllers`), how the analyses were made, and the buildings a pooled fragility
/// counts.
pub struct Context<'a> {
    pub ida: &'a Ida,
    pub names: Vec<&'a str>,
    /// How the analyses were made (scaled, simulated): one line each.
    pub method: Vec<String>,
    /// The `[monte_carlo]` buildings a pooled fragility counts.
    pub samples: usize,
}

/// `## Incremental dynamic analysis` and `## Fragility` of a shear-building experiment.
pub fn markdown(exp: &Experiment, s: &IdaSummary, fragility: Option<&[FragilityRow]>) -> String {
    let Some(ida) = &exp.ida else {
        return String::new();
    };
    let linear = !ida.yielding
        && ida
            .controllers
            .iter()
            .any(|&c| exp.controllers[c].device == Device::Linear);
    let nonlinear = ida.yielding
        || ida
            .controllers
            .iter()
            .any(|&c| exp.controllers[c].device != Device::Linear);
    let mut method = Vec::new();
    if linear {
        method.push("Linear closed loops are simulated once per motion and scaled: the response from rest to s a_g(t) is s times the response to a_g(t), so this is exact, not an approximation.".to_owned());
    }
    if nonlinear {
        method.push(format!(
            "{} simulated at every intensity.",
            if ida.yielding {
                "Every analysis is on the yielding building (`[yielding]`, Bouc-Wen stories), with the controllers' devices,"
            } else {
                "Loops through a nonlinear device are"
            }
        ));
    }
    let cx = Context {
        ida,
        names: exp.controllers.iter().map(|c| c.name.as_str()).collect(),
        method,
        samples: exp.monte_carlo.as_ref().map_or(0, |mc| mc.samples),
    };
    markdown_with(&cx, s, fragility)
}

/// `## Incremental dynamic analysis` and `## Fragility` of the experiment `cx` describes.
pub fn markdown_with(cx: &Context, s: &IdaSummary, fragility: Option<&[FragilityRow]>) -> String {
    let mut m = String::new();
    let ida = cx.ida;
    let im = match s.period_s {
        Some(t) => format!(
            "Sa(T1), the pseudo-spectral acceleration at the nominal building's first period T1 = {t:.4} s with {:.0} % damping",
            100.0 * s.damping_ratio.unwrap_or(0.05)
        ),
        None => "PGA".to_owned(),
    };
    let _ = writeln!(m, "## Incremental dynamic analysis\n");
    let _ = writeln!(
        m,
        "{} motions scaled to {} intensities of {im}, in {}. Peak drift ratio: the largest story drift over its story height, on the nominal building.",
        s.motions.len(),
        s.intensities.len(),
        s.intensity_unit
    );
    for line in &cx.method {
        let _ = writeln!(m, "{line}");
    }
    let collapses: usize = s
        .curves
        .iter()
        .map(|c| c.collapse.iter().filter(|x| **x).count())
        .sum();
    match s.collapse_drift_ratio {
        Some(l) => {
            let _ = writeln!(
                m,
                "Collapse: a peak drift ratio above {} %, or a run that does not converge; the curves flat-line at the last intensity before it, a fractile reached by collapsed motions reads `collapse`, and a collapse exceeds every limit state of the fragility. Collapsed analyses of the nominal building's curves: {collapses}.",
                pct(l)
            );
        }
        None if collapses > 0 => {
            let _ = writeln!(
                m,
                "Collapse: a run that does not converge ({collapses} of the nominal building's analyses); it exceeds every limit state of the fragility."
            );
        }
        None => {}
    }
    let _ = writeln!(
        m,
        "\n**Median (16 % - 84 %) peak drift ratio over the motions, %**\n"
    );
    let mut header = format!("| {} ({}) |", s.intensity_measure, s.intensity_unit);
    let mut sep = "|---|".to_owned();
    for f in &s.fractiles {
        header.push_str(&format!(" {} |", f.controller));
        sep.push_str("---|");
    }
    let _ = writeln!(m, "{header}\n{sep}");
    for (j, x) in s.intensities.iter().enumerate() {
        let mut row = format!("| {x} |");
        for f in &s.fractiles {
            row.push_str(&format!(
                " {} ({} - {}) |",
                frac(f.p50[j]),
                frac(f.p16[j]),
                frac(f.p84[j])
            ));
        }
        let _ = writeln!(m, "{row}");
    }
    let _ = writeln!(m);

    let Some(rows) = fragility else {
        return m;
    };
    let _ = writeln!(m, "## Fragility\n");
    let pooled = rows.first().map(|r| r.buildings.as_str()) == Some("monte_carlo");
    let _ = writeln!(
        m,
        "Lognormal fragility functions P(drift ratio > limit | IM = x) = Phi(ln(x / median) / beta), fitted by maximum likelihood to the exceedance counts at every intensity (Baker 2015; a collapse counts as an exceedance); {}. Median in {}. A closed loop that is unstable on a building exceeds every limit at every intensity: with u the unstable fraction, P(exceed | x) = u + (1 - u) Phi(ln(x / median) / beta), the fit made on the stable analyses. * marks a median above the largest intensity analysed (extrapolated).\n",
        if pooled {
            format!(
                "each count pools the motions on the {} `[monte_carlo]` buildings",
                cx.samples
            )
        } else {
            "each count is over the motions on the nominal building".to_owned()
        },
        s.intensity_unit
    );
    let limits: Vec<f64> = ida
        .fragility
        .as_ref()
        .map(|f| f.limit_drift_ratios.clone())
        .unwrap_or_default();
    let mut header = "| controller | unstable |".to_owned();
    let mut sep = "|---|---|".to_owned();
    for l in &limits {
        header.push_str(&format!(" {} % median | beta |", pct(*l)));
        sep.push_str("---|---|");
    }
    let _ = writeln!(m, "{header}\n{sep}");
    let mut notes = Vec::new();
    for &c in &ida.controllers {
        let name = cx.names[c];
        let unstable = rows
            .iter()
            .find(|r| r.controller == name)
            .map_or(0.0, |r| r.unstable_fraction);
        let mut row = format!("| {name} | {unstable:.3} |");
        for &l in &limits {
            let Some(f) = fragility_of(Some(rows), name, l) else {
                row.push_str(" - | - |");
                continue;
            };
            match (f.median, f.beta) {
                (Some(md), Some(b)) => {
                    let star = if f.note.is_some() { "*" } else { "" };
                    row.push_str(&format!(" {}{star} | {} |", num(md), num(b)));
                }
                _ => {
                    row.push_str(" - | - |");
                    if let Some(n) = &f.note {
                        notes.push(format!("`{name}` at {} %: {n}", pct(l)));
                    }
                }
            }
        }
        let _ = writeln!(m, "{row}");
    }
    let _ = writeln!(m);
    for n in notes {
        let _ = writeln!(m, "- {n}");
    }
    let _ = writeln!(m);
    m
}

/// Terminal lines: the median drift ratio at the top intensity and the fitted medians.
pub fn screen(s: &IdaSummary, fragility: Option<&[FragilityRow]>) -> String {
    let mut m = String::new();
    let top = s.intensities.len().saturating_sub(1);
    for f in &s.fractiles {
        let _ = write!(
            m,
            "  ida {:<20} median drift ratio {:>7} % at {} {}",
            f.controller,
            frac(f.p50[top]),
            s.intensities[top],
            s.intensity_unit
        );
        if let Some(rows) = fragility {
            let medians: Vec<String> = rows
                .iter()
                .filter(|row| row.controller == f.controller)
                .map(|row| {
                    format!(
                        "{}%: {}",
                        pct(row.limit_drift_ratio),
                        row.median.map_or("-".into(), num)
                    )
                })
                .collect();
            let _ = write!(m, "; fragility medians {}", medians.join(", "));
        }
        let _ = writeln!(m);
    }
    m
}
