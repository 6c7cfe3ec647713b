"""The evaluation of designs (plumb-assess, plumb's names): the ASCE structural-control
benchmark criteria, percentiles of Monte Carlo outcomes, IDA intensities and scaling, the
lognormal fragility fits, and the controller fragility check of an experiment file.

References (as plumb-assess's documentation): Spencer, Dyke & Deoskar, "Benchmark problems in
structural control: Part I - Active Mass Driver system", Earthquake Eng. Struct. Dyn. 27
(1998); Ohtori, Christenson, Spencer & Dyke, "Benchmark control problems for seismically
excited nonlinear buildings", J. Eng. Mech. 130(4) (2004) (criteria J1-J3, J7-J9, J11-J17);
Hyndman & Fan, "Sample quantiles in statistical packages", Am. Stat. 50(4) (1996),
definition 7 (numpy's default); Vamvatsikos & Cornell, "Incremental dynamic analysis",
Earthquake Eng. Struct. Dyn. 31(3) (2002); Baker, "Efficient analytical fragility function
fitting using dynamic structural analysis results", Earthquake Spectra 31(1) (2015).

Units: masses kg, heights and drifts m, accelerations m/s^2, forces N, velocities m/s (the
histories one row per story or floor, floor 1 first; columns the samples). Measures and
criteria come back as dicts with summary.json's field names (``runs[].benchmark``,
``criteria[]``, ``controllers[].fragility``).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import _plumb
from .errors import DimensionError
from .results import Result
from .statespace import matrix

__all__ = [
    "benchmark_measures",
    "benchmark_ratios",
    "benchmark_criteria",
    "controller_criteria",
    "percentiles",
    "fractile_with_collapse",
    "intensity_g",
    "scaled_drift_ratios",
    "FragilityFit",
    "fragility_fit",
    "fit_capacities",
    "controller_fragility",
]


def _rows(x: Any, name: str) -> np.ndarray:
    a = matrix(x, name)
    if np.ndim(x) == 1:  # one story: a single history
        a = a.reshape(1, -1)
    return a


def _floats(x: Any, name: str) -> List[float]:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise DimensionError(f"{name} must be a 1-D sequence, found {a.ndim} dimensions")
    return [float(v) for v in a]


def benchmark_measures(
    masses_kg: Sequence[float],
    heights_m: Sequence[float],
    drift: Any,
    abs_acceleration: Any,
    force: Any = None,
    velocity: Any = None,
    actuator_stories: Sequence[int] = (),
) -> Dict[str, Any]:
    """The benchmark measures of one run (summary.json ``runs[].benchmark``, without
    ``vs_uncontrolled``): peak and RMS drift ratio (max over stories of drift / height), peak
    and RMS absolute acceleration, peak and RMS base shear ``V = sum_i m_i a_i``, and, for an
    actuated run, the peak force over the weight ``g sum m_i``, the peak stroke and the peak
    and RMS power ``sum_l |f_l v_l|`` of the actuators in ``actuator_stories`` (1-based;
    ``force`` per story in N, ``velocity`` per floor relative to the ground). Errors:
    `DimensionError`, `NonFiniteError`, `InvalidOptionError` (a height that is not positive,
    an actuator story outside the building)."""
    s = _plumb.benchmark_measures(
        _floats(masses_kg, "masses_kg"),
        _floats(heights_m, "heights_m"),
        _rows(drift, "drift"),
        _rows(abs_acceleration, "abs_acceleration"),
        None if force is None else _rows(force, "force"),
        None if velocity is None else _rows(velocity, "velocity"),
        [int(k) for k in actuator_stories],
    )
    return json.loads(s)


def benchmark_ratios(measures: Dict[str, Any], uncontrolled: Dict[str, Any],
                     baseline: str = "none") -> Dict[str, Any]:
    """``measures`` with ``vs_uncontrolled`` attached: J1-J3 (peak drift ratio, acceleration,
    base shear) and J7-J9 (their RMS values) over the uncontrolled run's ``uncontrolled``
    under the same excitation (null where that one is 0); ``baseline`` names it."""
    return json.loads(_plumb.benchmark_ratios(json.dumps(measures), json.dumps(uncontrolled),
                                              str(baseline)))


def controller_criteria(controller: str, runs: Sequence[Dict[str, Any]], devices: int = 0,
                        sensors: int = 0, controller_order: int = 0) -> Dict[str, Any]:
    """A controller's criteria (summary.json ``criteria[]``) from the measures of its runs
    (with ratios attached by `benchmark_ratios` where there is a baseline): each ratio the
    largest over the runs, force, stroke and power the largest (J11-J14), and the counts
    J15-J17."""
    return json.loads(_plumb.controller_criteria(
        str(controller), [json.dumps(r) for r in runs], int(devices), int(sensors),
        int(controller_order)))


def benchmark_criteria(
    masses_kg: Sequence[float],
    heights_m: Sequence[float],
    controlled: Dict[str, Any],
    uncontrolled: Dict[str, Any],
    actuator_stories: Sequence[int] = (),
    controller: str = "controller",
    sensors: int = 0,
    controller_order: int = 0,
) -> Dict[str, Any]:
    """The criteria of a controller under one excitation, from the histories of its run and of
    the uncontrolled run: ``controlled`` and ``uncontrolled`` are dicts of the keyword
    arguments of `benchmark_measures` (``drift``, ``abs_acceleration``, and for the controlled
    run ``force`` and ``velocity``). Returns the controller's criteria (`controller_criteria`)
    with ``measures`` (the controlled run's, ratios attached) and ``uncontrolled_measures``."""
    base = benchmark_measures(masses_kg, heights_m, **uncontrolled)
    m = benchmark_measures(masses_kg, heights_m, actuator_stories=actuator_stories, **controlled)
    m = benchmark_ratios(m, base, "uncontrolled")
    c = controller_criteria(controller, [m], devices=len(actuator_stories), sensors=sensors,
                            controller_order=controller_order)
    c["measures"] = m
    c["uncontrolled_measures"] = base
    return c


def percentiles(values: Sequence[float]) -> Optional[Dict[str, float]]:
    """The 5th, 50th and 95th percentiles and the largest of ``values`` (linear interpolation
    between order statistics, numpy's default), None for no values."""
    p = _plumb.percentiles(_floats(values, "values"))
    return None if p is None else dict(zip(("p5", "p50", "p95", "max"), p))


def fractile_with_collapse(values: Sequence[Optional[float]], p: float) -> Optional[float]:
    """The percentile ``p`` (0 to 100) of IDA outcomes where None is a collapse: None when the
    percentile falls among the collapsed."""
    return _plumb.fractile_with_collapse([None if v is None else float(v) for v in values],
                                         float(p))


def intensity_g(record: Any, period_s: Optional[float] = None,
                damping_ratio: float = 0.05) -> float:
    """The intensity of a ground motion in g: its PGA (no ``period_s``) or the
    pseudo-spectral acceleration ``Sa(T, zeta)`` (Nigam-Jennings). ``record`` is a record of
    `plumb.record` / `plumb.read_at2` (``dt``, ``accel_mps2``) or a pair ``(dt,
    accel_mps2)``."""
    if isinstance(record, tuple):
        dt, acc = record
    else:
        dt, acc = record.dt, record.accel_mps2
    return _plumb.intensity_g(float(dt), _floats(acc, "accel_mps2"),
                              None if period_s is None else float(period_s),
                              float(damping_ratio))


def scaled_drift_ratios(r0: float, im: float, intensities: Sequence[float]) -> np.ndarray:
    """The peak drift ratios of a linear loop at ``intensities``, from its peak drift ratio
    ``r0`` under the unscaled record of intensity ``im`` (same unit): ``r0 x / im`` (a linear
    loop from rest scales exactly; Vamvatsikos-Cornell's IDA curve of a linear building)."""
    return np.asarray(_plumb.scaled_drift_ratios(float(r0), float(im),
                                                 _floats(intensities, "intensities")))


class FragilityFit(Result):
    """A lognormal fragility ``P(exceed | IM = x) = Phi(ln(x / median) / beta)``:
    ``median``, ``beta``, ``log_likelihood``, and ``fitted`` (False with ``reason`` when the
    data have no fit: no exceedance, stripes that separate, equal capacities). Call it with
    intensities for the probabilities."""

    def __call__(self, x: Any) -> np.ndarray:
        from math import erfc, log, sqrt

        if not self.fitted:
            raise ValueError(f"no fragility function: {self.reason}")
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        p = [0.5 * erfc(-log(v / self.median) / self.beta / sqrt(2.0)) for v in xs]
        return np.asarray(p) if np.ndim(x) else p[0]


def _fit(d: Dict[str, Any]) -> FragilityFit:
    if "none" in d:
        return FragilityFit(fitted=False, reason=d["none"], median=None, beta=None,
                            log_likelihood=None)
    return FragilityFit(fitted=True, reason=None, **d)


def fragility_fit(intensities: Sequence[float], analyses: Any, exceedances: Sequence[int],
                  unit: str = "g") -> FragilityFit:
    """The maximum-likelihood lognormal fragility of exceedance counts (Baker 2015, eq. 11):
    ``exceedances[j]`` of ``analyses[j]`` analyses (an int: the same number at every
    intensity) exceed the limit at ``intensities[j]``."""
    x = _floats(intensities, "intensities")
    n = [int(analyses)] * len(x) if np.ndim(analyses) == 0 else [int(v) for v in analyses]
    return _fit(_plumb.fragility_fit(x, n, [int(v) for v in exceedances], str(unit)))


def fit_capacities(capacities: Sequence[float]) -> FragilityFit:
    """The maximum-likelihood lognormal of known capacities (each analysis's intensity at the
    limit, as a linear IDA gives exactly): ``median = exp(mean ln c)``, ``beta`` the standard
    deviation of ln c (divisor n)."""
    return _fit(_plumb.fit_capacities(_floats(capacities, "capacities")))


def controller_fragility(path: "os.PathLike[str] | str") -> Dict[str, Optional[Dict[str, Any]]]:
    """The controller fragility check of the experiment file ``path`` (its
    ``[controller_fragility]`` section, configs/README.md): every controller designed on the
    nominal building and closed on the seeded perturbed buildings of the box, without the
    experiment's runs and without writing anything. Per controller name, summary.json's
    ``controllers[].fragility``: ``stability_rate``, ``stable`` of ``buildings``,
    ``max_peak_drift_m`` percentiles over the stable ones, ``vertices_checked``,
    ``random_points_checked`` and ``destabilising_perturbation`` (the smallest destabilising
    change found: ``box_scale``, ``max_relative_change``, ``stiffness_factors``,
    ``mass_factors``, ``found_at``), or None for a controller whose design failed (its
    reason in ``design_failure`` of the dict's ``failures`` attribute). Errors: `ConfigError`
    (the file, or no ``[controller_fragility]``), `InfeasibleError`, `ExperimentError`."""
    d = _plumb.controller_fragility(os.fspath(path))
    out = _Fragility()
    out.failures = {}
    for name, e in d.items():
        out[name] = None if e["fragility_json"] is None else json.loads(e["fragility_json"])
        if e["design_failure"] is not None:
            out.failures[name] = e["design_failure"]
    return out


class _Fragility(dict):
    """Per controller, its fragility (a dict) or None; ``failures`` the failed designs'
    reasons."""
