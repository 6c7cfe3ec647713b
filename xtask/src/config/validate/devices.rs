//! Real devices and yielding stories: each controller's devices (`[actuators]` and its own
//! `actuators = {...}`: capacity and saturation, first-order or hydraulic dynamics; the MR
//! dampers of a `clipped_optimal` controller and its primary), `[yielding]` with each
//! excitation's `building`, and `[evaluation]`.

use plumb_sim::{ActuatorModel, BoucWenShape, BoucWenStory, Device as SimDevice};
use plumb_sim::{HydraulicActuator, MrDamper};
use toml::Spanned;

use super::{span, Count, Ctx, R};
use crate::config::devices::{
    ActuatorKeyword, BuildingKeyword, Devices, EvaluationSettings, MrSizing, RawActuatorModel,
    RawEvaluation, RawHydraulic, RawMrDamper, RawYielding, Yielding, MR_FRACTION_OF_CAPACITY,
    MR_FRACTION_OF_STORY_SHEAR, MR_REFERENCE_DRIFT_RATIO, MR_TEST_AMPLITUDE_M, MR_TEST_CYCLES,
    MR_TEST_HZ, MR_TEST_SAMPLES,
};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{Controller, Design, Device, Structure};
use crate::config::raw::{
    ControllerKeyword, NumOrList, RawActuators, RawController, RawExcitation,
};

/// A yield drift above this fraction of the story height is a warning (cm given for m).
const MAX_YIELD_DRIFT_RATIO: f64 = 0.05;

/// The index of a `clipped_optimal` controller's `primary` (controller `i` of `raw`): a
/// designed controller (not `none`, not another `clipped_optimal`).
pub(super) fn primary(cx: &Ctx, raw: &[RawController], i: usize) -> R<usize> {
    let c = &raw[i];
    let field = format!("controllers[{i}].primary");
    let Some(p) = &c.primary else {
        return Err(cx.err(
            span(&c.kind),
            field,
            K::MissingField,
            "a `clipped_optimal` controller needs `primary`: the controller whose desired force the MR dampers follow",
            Some("e.g. primary = \"hinf-sync\""),
        ));
    };
    let names: Vec<&str> = raw.iter().map(|r| r.name.get_ref().as_str()).collect();
    let names = super::Names {
        what: "controller",
        names,
    };
    let j = names.index(cx, p, &field)?;
    let kind = *raw[j].kind.get_ref();
    if matches!(
        kind,
        ControllerKeyword::None | ControllerKeyword::ClippedOptimal
    ) {
        return Err(cx.err(
            span(p),
            field,
            K::Reference,
            format!(
                "controller `{}` is of kind `{}`: it gives no desired force",
                p.get_ref(),
                if kind == ControllerKeyword::None {
                    "none"
                } else {
                    "clipped_optimal"
                }
            ),
            Some("name an `lqr`, `lqg` or `hinf` controller"),
        ));
    }
    Ok(j)
}

/// Fields that apply to one controller kind only: `primary` and `mr_damper` to
/// `clipped_optimal`; `actuators`, `sync` and `robust` not to it (its actuators are the MR
/// dampers, its design is its primary's).
pub(super) fn kind_fields(cx: &Ctx, c: &RawController, f: &dyn Fn(&str) -> String) -> R<()> {
    if *c.kind.get_ref() == ControllerKeyword::ClippedOptimal {
        let why = "does not apply to a `clipped_optimal` controller: it runs MR dampers";
        cx.not_here(&c.actuators, &f("actuators"), why)?;
        let why = "comes from the primary controller of a `clipped_optimal` controller";
        cx.not_here(&c.sync, &f("sync"), why)?;
        cx.not_here(&c.robust, &f("robust"), why)?;
        let why_digital = "does not apply to a `clipped_optimal` controller: its MR loop runs the primary's continuous controller";
        cx.not_here(&c.sample_time_s, &f("sample_time_s"), why_digital)?;
        cx.not_here(&c.order, &f("order"), why)?;
        for (v, k) in [
            (&c.gamma, "gamma"),
            (&c.gamma_tol, "gamma_tol"),
            (&c.gamma_max, "gamma_max"),
            (&c.backoff, "backoff"),
        ] {
            cx.not_here(v, &f(k), why)?;
        }
    } else {
        let why = "applies to kind `clipped_optimal` only";
        cx.not_here(&c.primary, &f("primary"), why)?;
        cx.not_here(&c.mr_damper, &f("mr_damper"), why)?;
    }
    Ok(())
}

/// The actuators' settings of one controller: `[actuators]` with its overrides.
struct Settings<'a> {
    capacity_n: Option<Vec<f64>>,
    capacity_at: Option<(std::ops::Range<usize>, String)>,
    saturate: Option<(&'a Spanned<bool>, String)>,
    model: ActuatorKeyword,
    model_at: Option<(std::ops::Range<usize>, String)>,
    bandwidth_hz: Option<(&'a Spanned<f64>, String)>,
    hydraulic: Option<(&'a Spanned<RawHydraulic>, String)>,
}

/// A per-actuator capacity list (N) of `field`, one value for all or one per actuator.
fn capacities(cx: &Ctx, v: &Spanned<NumOrList>, nact: usize, field: &str) -> R<Vec<f64>> {
    let cap = v.get_ref().expand(nact);
    if cap.len() != nact {
        return Err(cx.err(
            span(v),
            field,
            K::Length,
            format!("{} capacities for {nact} actuators", cap.len()),
            Some("give one capacity (N) for all, or one per actuator"),
        ));
    }
    if let Some(i) = cap.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(cx.err(
            span(v),
            format!("{field}[{i}]"),
            K::NonPositive,
            format!("capacity {} N must be positive and finite", cap[i]),
            None,
        ));
    }
    Ok(cap)
}

/// Sets every controller's device from `[actuators]` (`base`, its capacities already
/// validated into `base_capacity_n`) and the controllers' own tables.
#[allow(clippy::too_many_arguments)]
pub(super) fn devices(
    cx: &Ctx,
    base: &RawActuators,
    base_capacity_n: Option<&[f64]>,
    raw: &[RawController],
    controllers: &mut [Controller],
    stories: &[usize],
    unit_newtons: f64,
    structure: &Structure,
) -> R<()> {
    let nact = stories.len();
    for (i, (c, ctl)) in raw.iter().zip(controllers.iter_mut()).enumerate() {
        let f = |k: &str| format!("controllers[{i}].{k}");
        if let Design::ClippedOptimal { .. } = ctl.design {
            let reference = mr_reference(base_capacity_n, structure, stories);
            let (d, sizing) = mr_damper(
                cx,
                c.mr_damper.as_ref(),
                &f("mr_damper"),
                reference,
                span(&c.kind),
            )?;
            ctl.device = Device::Evaluation(Devices {
                devices: vec![SimDevice::MrDamper(d); nact],
                stories: stories.to_vec(),
                unit_newtons,
                mr_sizing: Some(sizing),
            });
            continue;
        }
        let own = c.actuators.as_ref().map(|a| a.get_ref());
        let mut s = Settings {
            capacity_n: base_capacity_n.map(<[f64]>::to_vec),
            capacity_at: base
                .capacity_n
                .as_ref()
                .map(|v| (span(v), "actuators.capacity_n".to_owned())),
            saturate: base
                .saturate
                .as_ref()
                .map(|v| (v, "actuators.saturate".to_owned())),
            model: base
                .model
                .as_ref()
                .map_or(ActuatorKeyword::Ideal, |m| *m.get_ref()),
            model_at: base
                .model
                .as_ref()
                .map(|v| (span(v), "actuators.model".to_owned())),
            bandwidth_hz: base
                .bandwidth_hz
                .as_ref()
                .map(|v| (v, "actuators.bandwidth_hz".to_owned())),
            hydraulic: base
                .hydraulic
                .as_ref()
                .map(|v| (v, "actuators.hydraulic".to_owned())),
        };
        if let Some(o) = own {
            override_with(cx, &mut s, o, nact, &f("actuators"))?;
        }
        ctl.device = device(cx, &s, stories, unit_newtons)?;
    }
    Ok(())
}

fn override_with<'a>(
    cx: &Ctx,
    s: &mut Settings<'a>,
    o: &'a RawActuatorModel,
    nact: usize,
    table: &str,
) -> R<()> {
    let g = |k: &str| format!("{table}.{k}");
    if let Some(v) = &o.capacity_n {
        s.capacity_n = Some(capacities(cx, v, nact, &g("capacity_n"))?);
        s.capacity_at = Some((span(v), g("capacity_n")));
    }
    if let Some(v) = &o.saturate {
        s.saturate = Some((v, g("saturate")));
    }
    if let Some(v) = &o.model {
        s.model = *v.get_ref();
        s.model_at = Some((span(v), g("model")));
        // A model chosen here does not inherit the other model's parameters.
        s.bandwidth_hz = None;
        s.hydraulic = None;
    }
    if let Some(v) = &o.bandwidth_hz {
        s.bandwidth_hz = Some((v, g("bandwidth_hz")));
    }
    if let Some(v) = &o.hydraulic {
        s.hydraulic = Some((v, g("hydraulic")));
    }
    Ok(())
}

fn device(cx: &Ctx, s: &Settings, stories: &[usize], unit_newtons: f64) -> R<Device> {
    // A capacity clips the commands unless `saturate = false` says otherwise.
    let saturate = match &s.saturate {
        Some((v, _)) => *v.get_ref(),
        None => s.capacity_n.is_some(),
    };
    if saturate && s.capacity_n.is_none() {
        let (v, field) = s.saturate.as_ref().expect("saturate is set");
        return Err(cx.err(
            span(*v),
            field.clone(),
            K::MissingField,
            "saturation needs a capacity: no `capacity_n` is given",
            Some("set `capacity_n` (N, one for all or one per actuator)"),
        ));
    }
    let model_field = s
        .model_at
        .as_ref()
        .map_or("actuators.model".to_owned(), |(_, f)| f.clone());
    let model_span = s.model_at.as_ref().map_or(0..0, |(r, _)| r.clone());
    if s.model != ActuatorKeyword::FirstOrder {
        if let Some((v, field)) = &s.bandwidth_hz {
            return Err(cx.err(
                span(*v),
                field.clone(),
                K::Invalid,
                "`bandwidth_hz` applies to `model = \"first_order\"` only",
                Some("remove it, or set the model to first_order"),
            ));
        }
    }
    if !s.model.is_hydraulic() {
        if let Some((v, field)) = &s.hydraulic {
            return Err(cx.err(
                span(*v),
                field.clone(),
                K::Invalid,
                "`hydraulic` applies to `model = \"hydraulic\"` or `\"hydraulic_linear\"` only",
                Some("remove it, or set the model to hydraulic"),
            ));
        }
    }
    let models: Vec<ActuatorModel> = match s.model {
        ActuatorKeyword::Ideal => vec![ActuatorModel::Ideal; stories.len()],
        ActuatorKeyword::FirstOrder => {
            let Some((v, field)) = &s.bandwidth_hz else {
                return Err(cx.err(
                    model_span,
                    model_field.replace("model", "bandwidth_hz"),
                    K::MissingField,
                    "a first-order actuator needs `bandwidth_hz`",
                    Some("e.g. bandwidth_hz = 20.0 (tau = 1 / (2 pi 20) s)"),
                ));
            };
            let hz = cx.positive(v, field)?;
            let time_constant = 1.0 / (2.0 * std::f64::consts::PI * hz);
            vec![ActuatorModel::FirstOrder { time_constant }; stories.len()]
        }
        ActuatorKeyword::Hydraulic | ActuatorKeyword::HydraulicLinear => {
            let Some(cap) = &s.capacity_n else {
                return Err(cx.err(
                    model_span,
                    model_field.replace("model", "capacity_n"),
                    K::MissingField,
                    "a hydraulic actuator is sized from its capacity: no `capacity_n` is given",
                    Some("set `capacity_n` (N); `saturate = true` also limits the command to it"),
                ));
            };
            let empty = RawHydraulic::default();
            let (h, table) = s
                .hydraulic
                .as_ref()
                .map_or((&empty, "actuators.hydraulic".to_owned()), |(v, f)| {
                    (v.get_ref(), f.clone())
                });
            cap.iter()
                .map(|&c| {
                    let a = hydraulic(cx, h, c, &table, model_span.clone())?;
                    Ok(if s.model == ActuatorKeyword::Hydraulic {
                        ActuatorModel::Hydraulic(a)
                    } else {
                        ActuatorModel::HydraulicLinear(a)
                    })
                })
                .collect::<R<_>>()?
        }
    };
    if s.model == ActuatorKeyword::Ideal && !saturate {
        return Ok(Device::Linear);
    }
    let devices = models
        .into_iter()
        .enumerate()
        .map(|(j, model)| SimDevice::Actuator {
            model,
            capacity: if saturate {
                s.capacity_n.as_ref().map(|c| c[j] / unit_newtons)
            } else {
                None
            },
        })
        .collect();
    Ok(Device::Evaluation(Devices {
        devices,
        stories: stories.to_vec(),
        unit_newtons,
        mr_sizing: None,
    }))
}

/// One hydraulic actuator of capacity `capacity_n`: plumb-sim's sizing rule
/// (`HydraulicActuator::sized`, stroke 0.5 m by default) with the given parameters in place
/// of the sized ones.
fn hydraulic(
    cx: &Ctx,
    h: &RawHydraulic,
    capacity_n: f64,
    table: &str,
    at: std::ops::Range<usize>,
) -> R<HydraulicActuator> {
    let g = |k: &str| format!("{table}.{k}");
    let stroke = cx.opt_pos(&h.stroke_m, &g("stroke_m"), 0.5)?;
    let mut a = HydraulicActuator::sized(capacity_n, stroke)
        .map_err(|e| cx.err(at.clone(), table, K::Invalid, e.to_string(), None))?;
    a.oil_stiffness = cx.opt_pos(
        &h.oil_stiffness_n_per_m,
        &g("oil_stiffness_n_per_m"),
        a.oil_stiffness,
    )?;
    a.valve_time_constant = cx.opt_pos(
        &h.valve_time_constant_s,
        &g("valve_time_constant_s"),
        a.valve_time_constant,
    )?;
    a.force_gain = cx.opt_pos(
        &h.force_gain_m_per_s_n,
        &g("force_gain_m_per_s_n"),
        a.force_gain,
    )?;
    a.leakage_rate = cx.opt_nonneg(
        &h.leakage_rate_per_s,
        &g("leakage_rate_per_s"),
        a.leakage_rate,
    )?;
    Ok(a)
}

/// The reference force of the default MR damper (N) and its rule: [`MR_FRACTION_OF_CAPACITY`]
/// of the smallest actuator capacity, else [`MR_FRACTION_OF_STORY_SHEAR`] of the smallest
/// elastic story shear at [`MR_REFERENCE_DRIFT_RATIO`] over the damper stories.
fn mr_reference(
    capacity: Option<&[f64]>,
    st: &Structure,
    stories: &[usize],
) -> (f64, &'static str) {
    match capacity {
        Some(c) => (
            MR_FRACTION_OF_CAPACITY * c.iter().copied().fold(f64::INFINITY, f64::min),
            "capacity",
        ),
        None => (
            MR_FRACTION_OF_STORY_SHEAR
                * stories
                    .iter()
                    .map(|&j| {
                        st.stiffnesses_n_per_m[j - 1]
                            * MR_REFERENCE_DRIFT_RATIO
                            * st.heights_m[j - 1]
                    })
                    .fold(f64::INFINITY, f64::min),
            "story_shear",
        ),
    }
}

/// The peak force (N) of damper `d` at `v_max` in the sizing test of Spencer et al. (1997)
/// ([`MR_TEST_HZ`], [`MR_TEST_AMPLITUDE_M`]), over the last cycle.
pub fn mr_test_peak_force(d: &MrDamper) -> Result<f64, plumb_sim::SimError> {
    let h = d.sinusoid_response(
        MR_TEST_HZ,
        MR_TEST_AMPLITUDE_M,
        d.v_max,
        MR_TEST_CYCLES,
        MR_TEST_SAMPLES,
    )?;
    let f = h.get("force").unwrap_or(&[]);
    let last = ((MR_TEST_CYCLES - 1) * MR_TEST_SAMPLES).min(f.len());
    Ok(f[last..].iter().fold(0.0_f64, |m, x| m.max(x.abs())))
}

/// The MR damper of `mr_damper = {...}`: Spencer et al. (1997) with the given parameters in
/// its place, every force coefficient then multiplied by `scale`. Without `scale` and without
/// a force coefficient given, the damper is sized to the building: `scale` makes its peak
/// force at `v_max` in the sizing test equal to `reference` (see [`mr_reference`]); with a
/// force coefficient given, 1.
fn mr_damper(
    cx: &Ctx,
    raw: Option<&Spanned<RawMrDamper>>,
    table: &str,
    reference: (f64, &'static str),
    at: std::ops::Range<usize>,
) -> R<(MrDamper, MrSizing)> {
    let mut d = MrDamper::spencer_1997();
    let empty = RawMrDamper::default();
    let r = raw.map_or(&empty, |rs| rs.get_ref());
    let at = raw.map_or(at, span);
    let g = |k: &str| format!("{table}.{k}");
    for (v, k, p) in [
        (&r.c0a, "c0a", &mut d.c0a),
        (&r.c0b, "c0b", &mut d.c0b),
        (&r.k0, "k0", &mut d.k0),
        (&r.c1a, "c1a", &mut d.c1a),
        (&r.c1b, "c1b", &mut d.c1b),
        (&r.k1, "k1", &mut d.k1),
        (&r.alpha_a, "alpha_a", &mut d.alpha_a),
        (&r.alpha_b, "alpha_b", &mut d.alpha_b),
        (&r.gamma, "gamma", &mut d.gamma),
        (&r.beta, "beta", &mut d.beta),
    ] {
        *p = cx.opt_nonneg(v, &g(k), *p)?;
    }
    d.a = cx.opt_pos(&r.a, &g("a"), d.a)?;
    d.n = cx.opt_pos(&r.n, &g("n"), d.n)?;
    d.eta = cx.opt_pos(&r.eta, &g("eta"), d.eta)?;
    d.v_max = cx.opt_pos(&r.v_max, &g("v_max"), d.v_max)?;
    d.validate()
        .map_err(|e| cx.err(at.clone(), table, K::Invalid, e.to_string(), None))?;
    let forces_given = [
        &r.c0a, &r.c0b, &r.k0, &r.c1a, &r.c1b, &r.k1, &r.alpha_a, &r.alpha_b,
    ]
    .iter()
    .any(|v| v.is_some());
    let test = |d: &MrDamper| {
        mr_test_peak_force(d).map_err(|e| {
            cx.err(
                at.clone(),
                table,
                K::Invalid,
                format!(
                    "the damper's sizing test ({MR_TEST_HZ} Hz, {} cm at v_max) failed: {e}",
                    100.0 * MR_TEST_AMPLITUDE_M
                ),
                None,
            )
        })
    };
    let (scale, rule, reference_force) = match (&r.scale, forces_given) {
        (Some(v), _) => (cx.positive(v, &g("scale"))?, "given", None),
        (None, true) => (1.0, "parameters", None),
        (None, false) => {
            let unit = test(&d)?;
            if !(unit.is_finite() && unit > 0.0) {
                return Err(cx.err(
                    at,
                    table,
                    K::Invalid,
                    format!("the damper's peak force in its sizing test is {unit} N: it cannot be sized"),
                    Some("give `scale`"),
                ));
            }
            (reference.0 / unit, reference.1, Some(reference.0))
        }
    };
    let d = d.scaled(scale);
    d.validate()
        .map_err(|e| cx.err(at.clone(), table, K::Invalid, e.to_string(), None))?;
    // the force is linear in the scale (every force coefficient scales, the kinematics not)
    let peak = test(&d)?;
    Ok((
        d,
        MrSizing {
            scale,
            rule: rule.into(),
            peak_force_at_v_max_n: peak,
            reference_force_n: reference_force,
        },
    ))
}

/// A per-story list of numbers in `[lo, hi]` (one value for all, or one per story).
fn per_story_in(
    cx: &Ctx,
    v: &Spanned<NumOrList>,
    count: &Count,
    field: &str,
    (lo, hi): (f64, f64),
) -> R<Vec<f64>> {
    let vals = v.get_ref().expand(count.n);
    if vals.len() != count.n {
        return Err(cx.err(
            span(v),
            field,
            K::Length,
            format!("{} values, but {}", vals.len(), count.from),
            Some("give one value for all stories, or one per story (story 1 first)"),
        ));
    }
    if let Some(i) = vals
        .iter()
        .position(|x| !(x.is_finite() && *x >= lo && *x <= hi))
    {
        return Err(cx.err(
            span(v),
            format!("{field}[{i}]"),
            K::Invalid,
            format!("story {}: {} is outside [{lo}, {hi}]", i + 1, vals[i]),
            None,
        ));
    }
    Ok(vals)
}

/// `[yielding]` and the excitations' `building`.
pub(super) fn yielding(
    cx: &mut Ctx,
    raw: Option<&RawYielding>,
    excitations: &[RawExcitation],
    structure: &Structure,
    count: &Count,
) -> R<Option<Yielding>> {
    let wants = |e: &RawExcitation| {
        e.building
            .as_ref()
            .is_some_and(|b| *b.get_ref() == BuildingKeyword::Yielding)
    };
    let Some(y) = raw else {
        if let Some((i, e)) = excitations.iter().enumerate().find(|(_, e)| wants(e)) {
            let b = e.building.as_ref().expect("building is set");
            return Err(cx.err(
                span(b),
                format!("excitations[{i}].building"),
                K::Reference,
                "`building = \"yielding\"` needs a [yielding] section",
                Some("add [yielding] with `yield_drift_m` or `yield_strength_n`"),
            ));
        }
        return Ok(None);
    };
    let at = cx.loc.header_line("yielding");
    let header = cx
        .loc
        .text
        .find("[yielding]")
        .map_or(0..0, |s| s..s + "[yielding]".len());
    let ks = &structure.stiffnesses_n_per_m;
    let yield_drift = match (&y.yield_drift_m, &y.yield_strength_n) {
        (Some(d), None) => per_story_in(cx, d, count, "yielding.yield_drift_m", (0.0, f64::MAX))?,
        (None, Some(s)) => {
            let s = per_story_in(cx, s, count, "yielding.yield_strength_n", (0.0, f64::MAX))?;
            s.iter().zip(ks).map(|(s, k)| s / k).collect()
        }
        (Some(_), Some(s)) => {
            return Err(cx.err(
                span(s),
                "yielding.yield_strength_n",
                K::Invalid,
                "give `yield_drift_m` or `yield_strength_n`, not both",
                None,
            ))
        }
        (None, None) => {
            return Err(cx.err(
                header,
                "yielding.yield_drift_m",
                K::MissingField,
                "[yielding] needs `yield_drift_m` or `yield_strength_n` (one value for all stories or one per story)",
                None,
            ))
        }
    };
    let field = if y.yield_drift_m.is_some() {
        "yielding.yield_drift_m"
    } else {
        "yielding.yield_strength_n"
    };
    if let Some(j) = yield_drift.iter().position(|d| *d <= 0.0) {
        let v = y.yield_drift_m.as_ref().or(y.yield_strength_n.as_ref());
        return Err(cx.err(
            v.map_or(0..0, span),
            format!("{field}[{j}]"),
            K::NonPositive,
            format!("story {}: the yield point must be positive", j + 1),
            None,
        ));
    }
    if let Some(d) = &y.yield_drift_m {
        let heights = &structure.heights_m;
        if let Some(j) = (0..count.n).find(|&j| yield_drift[j] > MAX_YIELD_DRIFT_RATIO * heights[j])
        {
            cx.warn(
                span(d),
                "yielding.yield_drift_m",
                format!(
                    "story {}: the yield drift {} m is above {} % of its height ({} m)",
                    j + 1,
                    super::num(yield_drift[j]),
                    100.0 * MAX_YIELD_DRIFT_RATIO,
                    heights[j]
                ),
                "yield_drift_m is in m (a story yields near 0.5-1 % of its height): was cm given?",
            );
        }
    }
    let alpha = match &y.post_yield_ratio {
        Some(v) => per_story_in(cx, v, count, "yielding.post_yield_ratio", (0.0, 1.0))?,
        None => vec![0.1; count.n],
    };
    let d = BoucWenShape::default();
    let shape = BoucWenShape {
        a: cx.opt_pos(&y.a, "yielding.a", d.a)?,
        beta: y
            .beta
            .as_ref()
            .map_or(Ok(d.beta), |v| finite(cx, v, "yielding.beta"))?,
        gamma: y
            .gamma
            .as_ref()
            .map_or(Ok(d.gamma), |v| finite(cx, v, "yielding.gamma"))?,
        n: cx.opt_pos(&y.n, "yielding.n", d.n)?,
    };
    if shape.beta + shape.gamma <= 0.0 {
        let v = y.beta.as_ref().or(y.gamma.as_ref());
        return Err(cx.err(
            v.map_or(header.clone(), span),
            "yielding.beta",
            K::Invalid,
            format!(
                "beta + gamma = {} must be positive (else z is unbounded)",
                shape.beta + shape.gamma
            ),
            None,
        ));
    }
    if shape.n < 1.0 {
        let v = y.n.as_ref().expect("n < 1 was given");
        return Err(cx.err(
            span(v),
            "yielding.n",
            K::Invalid,
            format!("n = {} must be at least 1", shape.n),
            Some("1 yields smoothly, 20 nearly bilinearly"),
        ));
    }
    if shape.beta < shape.gamma.abs() {
        let v = y.beta.as_ref().or(y.gamma.as_ref());
        cx.warn(
            v.map_or(header.clone(), span),
            "yielding.beta",
            format!(
                "beta = {} < |gamma| = {}: the hysteretic energy can decrease (the shape is not thermodynamically admissible)",
                shape.beta,
                shape.gamma.abs()
            ),
            "beta >= |gamma| keeps the dissipation non-negative",
        );
    }
    let free_vibration_s = cx.opt_nonneg(&y.free_vibration_s, "yielding.free_vibration_s", 10.0)?;
    // the free vibration is integrated and kept at the records' steps (>= 1e-4 s with a warning)
    if let Some(v) = &y.free_vibration_s {
        cx.steps_at_most(span(v), "yielding.free_vibration_s", free_vibration_s, 1e-3)?;
    }
    let residual_window_s = cx.opt_pos(&y.residual_window_s, "yielding.residual_window_s", 2.0)?;
    if residual_window_s > free_vibration_s {
        let v = y.residual_window_s.as_ref().or(y.free_vibration_s.as_ref());
        cx.warn(
            v.map_or(header.clone(), span),
            "yielding.residual_window_s",
            format!(
                "the residual-drift window ({residual_window_s} s) is longer than the free vibration after the record ({free_vibration_s} s): the residual drift then averages part of the shaking"
            ),
            "raise `free_vibration_s` or shorten `residual_window_s`",
        );
    }
    let every = y.every_run.as_ref().is_some_and(|b| *b.get_ref());
    let flags: Vec<bool> = excitations.iter().map(|e| every || wants(e)).collect();
    if !flags.iter().any(|&b| b) {
        cx.warnings.push(crate::config::Warning {
            field: Some("yielding".into()),
            line: Some(at).filter(|l| *l > 0),
            message: "[yielding] has no effect: no excitation has `building = \"yielding\"` and `every_run` is not set".into(),
            hint: Some("set `building = \"yielding\"` on the excitations to run on it".into()),
        });
    }
    Ok(Some(Yielding {
        stories: (0..count.n)
            .map(|j| BoucWenStory::new(ks[j], yield_drift[j], alpha[j]).with_shape(shape))
            .collect(),
        free_vibration_s,
        residual_window_s,
        excitations: flags,
    }))
}

fn finite(cx: &Ctx, v: &Spanned<f64>, field: &str) -> R<f64> {
    let x = *v.get_ref();
    if x.is_finite() {
        Ok(x)
    } else {
        Err(cx.err(span(v), field, K::Invalid, "must be finite", None))
    }
}

/// `[evaluation]`.
pub(super) fn evaluation(cx: &Ctx, e: &RawEvaluation) -> R<EvaluationSettings> {
    let d = EvaluationSettings::default();
    let max_steps = match &e.max_steps {
        Some(v) if *v.get_ref() == 0 => {
            return Err(cx.err(
                span(v),
                "evaluation.max_steps",
                K::NonPositive,
                "the step budget must be positive",
                None,
            ))
        }
        Some(v) => *v.get_ref(),
        None => d.max_steps,
    };
    Ok(EvaluationSettings {
        integrator: e
            .integrator
            .as_ref()
            .map_or(d.integrator, |i| i.get_ref().integrator()),
        rtol: cx.opt_pos(&e.rtol, "evaluation.rtol", d.rtol)?,
        atol: cx.opt_pos(&e.atol, "evaluation.atol", d.atol)?,
        max_steps,
    })
}
