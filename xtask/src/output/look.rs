//! How the figures of an experiment look, so that they read at a glance: one colour and line
//! style per controller in every figure, and forces in kN or MN.

use plotters::style::RGBColor;

use crate::config::{Design, Experiment};
use crate::output::plot::{Style, PALETTE};

/// The uncontrolled building: dark grey, solid, in every figure.
const UNCONTROLLED: RGBColor = RGBColor(90, 90, 90);

/// The style of controller `c`: dark grey for the uncontrolled building; the others take the
/// palette's colours in the order they are defined, every second one dashed.
pub fn style(exp: &Experiment, c: usize) -> Style {
    let uncontrolled: Vec<bool> = exp
        .controllers
        .iter()
        .map(|x| matches!(x.design, Design::None))
        .collect();
    style_of(&uncontrolled, c)
}

/// [`style`] for an experiment of any schema: `uncontrolled[i]` whether controller i is the
/// uncontrolled building.
pub fn style_of(uncontrolled: &[bool], c: usize) -> Style {
    if uncontrolled[c] {
        return Style {
            color: UNCONTROLLED,
            dashed: false,
        };
    }
    let k = uncontrolled[..c].iter().filter(|u| !**u).count();
    Style {
        color: PALETTE[k % PALETTE.len()],
        dashed: k % 2 == 1,
    }
}

/// The styles of a figure's series of controllers `cs`: each its controller's, and a
/// controller drawn again (under another excitation) with the other line style.
pub fn styles(exp: &Experiment, cs: &[usize]) -> Vec<Style> {
    cs.iter()
        .enumerate()
        .map(|(i, &c)| {
            let mut s = style(exp, c);
            if cs[..i].contains(&c) {
                s.dashed = !s.dashed;
            }
            s
        })
        .collect()
}

/// The force unit for values up to `max_n` newtons: (newtons per unit, name), kN from 1 kN,
/// MN from 1 MN.
pub fn force_unit(max_n: f64) -> (f64, &'static str) {
    if max_n >= 1e6 {
        (1e6, "MN")
    } else if max_n >= 1e3 {
        (1e3, "kN")
    } else {
        (1.0, "N")
    }
}

#[cfg(test)]
mod tests {
    use super::force_unit;

    #[test]
    fn forces_read_in_kn_or_mn() {
        assert_eq!(force_unit(3.1e7), (1e6, "MN"));
        assert_eq!(force_unit(2.5e5), (1e3, "kN"));
        assert_eq!(force_unit(12.0), (1.0, "N"));
    }
}
