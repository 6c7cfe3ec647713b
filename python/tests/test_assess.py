"""plumb-assess from Python: the benchmark criteria against numpy's own evaluation of the
formulas, percentiles against numpy.percentile, the fragility fits against closed forms,
the intensity measures against an independent oscillator, and the controller fragility
check of an experiment file against its summary.json."""

import json
import math
import pathlib
import statistics

import numpy as np
import pytest

import plumb
from conftest import needs_scipy

REPO = pathlib.Path(__file__).resolve().parents[2]
G = 9.80665


def _run(rng, n, samples, actuated):
    h = {"drift": rng.normal(0, 0.01, (n, samples)),
         "abs_acceleration": rng.normal(0, 2.0, (n, samples))}
    if actuated:
        h["force"] = rng.normal(0, 1e5, (n, samples))
        h["velocity"] = rng.normal(0, 0.1, (n, samples))
    return h


def _numpy_measures(masses, heights, h, stories):
    """The formulas of plumb-assess's criteria module, written again with numpy."""
    d, a = h["drift"], h["abs_acceleration"]
    rms = lambda x: np.sqrt(np.mean(x ** 2, axis=-1))  # noqa: E731
    v = np.asarray(masses) @ a
    out = {
        "peak_drift_ratio": np.max(np.abs(d).max(axis=1) / heights),
        "peak_drift_story": int(np.argmax(np.abs(d).max(axis=1) / heights)) + 1,
        "peak_acceleration_mps2": np.abs(a).max(),
        "peak_base_shear_N": np.abs(v).max(),
        "rms_drift_ratio": np.max(rms(d) / heights),
        "rms_acceleration_mps2": rms(a).max(),
        "rms_base_shear_N": rms(v),
    }
    if stories:
        f, vel = h["force"], h["velocity"]
        rel = vel - np.vstack([np.zeros(vel.shape[1]), vel[:-1]])
        p = sum(np.abs(f[s - 1] * rel[s - 1]) for s in stories)
        out.update(
            peak_force_over_weight=max(np.abs(f[s - 1]).max() for s in stories) / (G * sum(masses)),
            peak_stroke_m=max(np.abs(d[s - 1]).max() for s in stories),
            peak_power_W=p.max(),
            rms_power_W=rms(p),
        )
    return out


@pytest.mark.parametrize("stories", [[], [1, 3], [1, 2, 3]])
def test_benchmark_measures_against_numpy(stories):
    rng = np.random.default_rng(len(stories))
    masses, heights = [2.0e5, 1.8e5, 1.5e5], np.array([4.2, 3.6, 3.6])
    h = _run(rng, 3, 400, bool(stories))
    m = plumb.benchmark_measures(masses, heights, actuator_stories=stories, **h)
    want = _numpy_measures(masses, heights, h, stories)
    for k, v in want.items():
        assert m[k] == pytest.approx(v, rel=1e-12), k  # sums of 400 terms: rounding only
    if not stories:
        assert m["peak_force_over_weight"] == 0 and m["peak_force_story"] is None
    assert m["vs_uncontrolled"] is None


def test_benchmark_measures_closed_form_and_ratios():
    # the crate's doc example: one story, drift 0.03 m at 4 m, 2 m/s^2 on 1e5 kg
    m = plumb.benchmark_measures([1e5], [4.0], [0.0, 0.02, 0.0, -0.03], [0.0, -1.0, 0.5, 2.0])
    assert m["peak_drift_ratio"] == 0.03 / 4.0 and m["peak_base_shear_N"] == 2.0e5
    # a run with every history halved has every ratio 1/2
    rng = np.random.default_rng(5)
    h = _run(rng, 2, 300, False)
    base = plumb.benchmark_measures([1e5, 1e5], [3.0, 3.0], **h)
    half = plumb.benchmark_measures([1e5, 1e5], [3.0, 3.0], **{k: 0.5 * v for k, v in h.items()})
    r = plumb.benchmark_ratios(half, base, "uncontrolled")["vs_uncontrolled"]
    assert r["baseline"] == "uncontrolled"
    for k in ("peak_drift_ratio", "peak_acceleration", "peak_base_shear", "normed_drift_ratio",
              "normed_acceleration", "normed_base_shear"):
        assert r[k] == pytest.approx(0.5, rel=1e-14), k
    c = plumb.controller_criteria("half", [plumb.benchmark_ratios(half, base)], devices=0)
    assert c["controller"] == "half" and c["peak_drift_ratio"] == pytest.approx(0.5, rel=1e-14)


def test_benchmark_criteria_of_a_controlled_run():
    rng = np.random.default_rng(9)
    masses, heights = [1e5, 1e5, 1e5], [3.0, 3.0, 3.0]
    unc = _run(rng, 3, 200, False)
    ctl = _run(rng, 3, 200, True)
    c = plumb.benchmark_criteria(masses, heights, ctl, unc, actuator_stories=[1, 2],
                                 controller="k", sensors=3, controller_order=6)
    want_m = _numpy_measures(masses, np.array(heights), ctl, [1, 2])
    want_b = _numpy_measures(masses, np.array(heights), unc, [])
    assert c["peak_drift_ratio"] == pytest.approx(
        want_m["peak_drift_ratio"] / want_b["peak_drift_ratio"], rel=1e-12)
    assert c["peak_power_W"] == pytest.approx(want_m["peak_power_W"], rel=1e-12)
    assert (c["devices"], c["sensors"], c["controller_order"]) == (2, 3, 6)


def test_benchmark_input_errors_name_the_argument():
    with pytest.raises(plumb.DimensionError, match="abs_acceleration"):
        plumb.benchmark_measures([1e5, 1e5], [3, 3], np.zeros((2, 5)), np.zeros((1, 5)))
    with pytest.raises(plumb.DimensionError, match="abs_acceleration must have 5 samples"):
        plumb.benchmark_measures([1e5, 1e5], [3, 3], np.zeros((2, 5)), np.zeros((2, 4)))
    with pytest.raises(plumb.NonFiniteError, match="drift"):
        plumb.benchmark_measures([1e5], [3], [0.0, math.nan], [0.0, 1.0])
    with pytest.raises(plumb.InputError, match="heights_m"):
        plumb.benchmark_measures([1e5], [0.0], [0.0, 1.0], [0.0, 1.0])
    with pytest.raises(plumb.InputError, match="story 3"):
        h = _run(np.random.default_rng(1), 2, 10, True)
        plumb.benchmark_measures([1e5, 1e5], [3, 3], actuator_stories=[3], **h)
    with pytest.raises(plumb.DimensionError, match="masses_kg is empty"):
        plumb.benchmark_measures([], [], np.zeros((0, 3)), np.zeros((0, 3)))
    with pytest.raises(plumb.InputError, match="measures"):
        plumb.benchmark_ratios({"peak": 1}, {"peak": 2})


def test_percentiles_against_numpy():
    rng = np.random.default_rng(2)
    x = rng.lognormal(0, 1, 999)
    p = plumb.percentiles(x)
    np.testing.assert_allclose([p["p5"], p["p50"], p["p95"]], np.percentile(x, [5, 50, 95]),
                               rtol=1e-14)
    assert p["max"] == x.max() and plumb.percentiles([]) is None
    assert plumb.fractile_with_collapse([1.0, 2.0, 3.0, None], 50) == 2.5
    assert plumb.fractile_with_collapse([1.0, 2.0, 3.0, None], 90) is None
    with pytest.raises(plumb.InputError, match="p = 120"):
        plumb.fractile_with_collapse([1.0], 120)


def test_fragility_fit_of_two_stripes_is_their_probit_line():
    # two stripes, two parameters: the MLE reproduces both fractions, so
    # Phi^-1(f_j) = (ln x_j - ln theta) / beta (closed form by the stdlib's inverse CDF)
    f = plumb.fragility_fit([0.2, 0.6], 50, [10, 35])
    q1, q2 = statistics.NormalDist().inv_cdf(0.2), statistics.NormalDist().inv_cdf(0.7)
    beta = (math.log(0.6) - math.log(0.2)) / (q2 - q1)
    median = math.exp(math.log(0.2) - beta * q1)
    assert f.fitted and f.beta == pytest.approx(beta, rel=1e-9)
    assert f.median == pytest.approx(median, rel=1e-9)
    assert f(0.2) == pytest.approx(0.2, rel=1e-9) and f([0.6])[0] == pytest.approx(0.7, rel=1e-9)
    none = plumb.fragility_fit([0.1, 0.2], [10, 10], [0, 10])
    assert not none.fitted and "separate" in none.reason
    with pytest.raises(plumb.InputError, match="exceedances"):
        plumb.fragility_fit([0.1], [5], [6])


def test_fit_capacities_is_the_lognormal_mle():
    rng = np.random.default_rng(4)
    c = rng.lognormal(np.log(0.8), 0.5, 500)
    f = plumb.fit_capacities(c)
    assert f.median == pytest.approx(np.exp(np.mean(np.log(c))), rel=1e-12)
    assert f.beta == pytest.approx(np.std(np.log(c)), rel=1e-10)  # numpy's std: divisor n
    assert not plumb.fit_capacities([1.0, 1.0]).fitted


def test_intensity_and_linear_scaling():
    rec = plumb.el_centro()
    pga = plumb.intensity_g(rec)
    assert pga == np.abs(rec.accel_mps2).max() / G and abs(pga - 0.28) < 0.01
    np.testing.assert_allclose(plumb.scaled_drift_ratios(0.01, pga, [pga, 2 * pga]), [0.01, 0.02])
    with pytest.raises(plumb.InputError, match="im"):
        plumb.scaled_drift_ratios(0.01, 0.0, [1.0])


@needs_scipy
def test_spectral_acceleration_against_an_oscillator_by_scipy():
    from scipy import signal

    rec = plumb.el_centro()
    for period, zeta in [(0.5, 0.05), (1.2, 0.02)]:
        w = 2 * math.pi / period
        # u'' + 2 zeta w u' + w^2 u = -a_g, by scipy's lsim (linear interpolation of a_g:
        # exact for a piecewise-linear record, as Nigam-Jennings)
        osc = signal.StateSpace([[0, 1], [-w * w, -2 * zeta * w]], [[0], [-1]], [[1, 0]], [[0]])
        _, u, _ = signal.lsim(osc, rec.accel_mps2, rec.time)
        sa = w * w * np.abs(u).max() / G
        # peaks at the samples of both: agreement to the integrators' rounding
        assert plumb.intensity_g(rec, period, zeta) == pytest.approx(sa, rel=1e-6)


FRAGILITY_TOML = """
name = "fragility-binding"
[structure]
masses_kg = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3]
stiffnesses_n_per_m = [147e6, 113e6, 99e6, 89e6, 84e6]
heights_m = [4.2, 3.6, 3.6, 3.6, 3.6]
[structure.damping]
kind = "rayleigh"
ratios = [0.02, 0.02]
modes = [1, 2]
[actuators]
stories = [1, 2, 3, 4, 5]
unit_n = 1e6
[sensors]
kind = "absolute_acceleration"
floors = [1, 3, 5]
noise_gain = 0.01
[[controllers]]
name = "uncontrolled"
kind = "none"
[[controllers]]
name = "hinf-sync"
kind = "hinf"
sync = true
robustness = "off"
[[excitations]]
name = "elcentro"
kind = "record"
file = "{record}"
[controller_fragility]
buildings = 16
random_points = 8
max_vertices = 16
bisection_steps = 4
"""


def test_controller_fragility_of_an_experiment_file(tmp_path):
    record = REPO / "records" / "RSN6_IMPVALL_ELC180.AT2"
    if not record.exists():
        pytest.skip("needs the repository's records")
    cfg = tmp_path / "fragility.toml"
    cfg.write_text(FRAGILITY_TOML.replace("{record}", record.as_posix()))
    fr = plumb.controller_fragility(cfg)
    assert set(fr) == {"uncontrolled", "hinf-sync"} and fr.failures == {}
    for name, f in fr.items():
        assert f["buildings"] == 16 and 0 <= f["stable"] <= 16
        assert f["stability_rate"] == f["stable"] / 16
        assert f["vertices_checked"] == 16 and f["random_points_checked"] == 8
    # the seed building is stable on its own: every perturbed one is
    assert fr["uncontrolled"]["stable"] == 16
    assert fr["uncontrolled"]["destabilising_perturbation"] is None
    # the same check as the experiment's (summary.json), without its runs
    s = plumb.experiment(cfg, out=tmp_path / "out")
    by_name = {c["name"]: c["fragility"] for c in s["controllers"]}
    assert json.dumps(by_name, sort_keys=True) == json.dumps(dict(fr), sort_keys=True)
    cfg.write_text(FRAGILITY_TOML.replace("{record}", record.as_posix())
                   .replace("buildings = 16", "buildings = 0"))
    with pytest.raises(plumb.ConfigError, match="off"):
        plumb.controller_fragility(cfg)
