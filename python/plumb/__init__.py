"""plumb: robust seismic control of buildings, from Python.

A Rust core (plumb's library crates, no Fortran) with python-control's names and
signatures where python-control has the function, so that a script changes one import::

    import plumb as ct           # instead of: import control as ct
    K, CL, gam, rcond = ct.hinfsyn(P, nmeas, ncon)
    res = ct.hinfsyn(P, nmeas, ncon)
    print(res.gamma_opt, res.achieved_norm)   # the certificate

python-control's names: `care`, `lqr`, `lqe`, `hinfsyn`, `h2syn`, `balred`, `c2d` /
`sample_system`, `norm`, `forced_response` (and `hinfnorm`, MATLAB's). plumb's own:
`musyn`, `robstab`, `mu_bounds`, `ShearBuilding`, `seed_building`, `synchronised_plant`,
`uncertain_building`, `lsim_batch`, `experiment`, the shipped earthquake records; the
evaluation of designs (plumb-assess): `benchmark_measures` / `benchmark_criteria` (the ASCE
benchmark criteria), `percentiles`, `intensity_g`, `fragility_fit`, `fit_capacities`, and
`controller_fragility` (the check of an experiment file's controllers on perturbed buildings).

Systems go in as python-control LTI objects, plumb's `StateSpace` or ``(A, B, C, D)``
tuples, and come out as `control.StateSpace` when python-control is installed (plumb's light
`StateSpace` otherwise; `use_control(False)` chooses it). Every result that plumb certifies
carries its certificate as attributes: ``hinfsyn(...).gamma_opt``, ``.achieved_norm``,
``care(...).residual``, ``hinfnorm(sys).upper``. Errors are `PlumbError` subclasses with
plumb's messages (bad input: `InputError`, also a `ValueError`, naming the argument); see
`plumb.errors`. Every computation releases the GIL.
"""

from __future__ import annotations

from . import errors
from ._plumb import __version__
from .assess import (
    FragilityFit,
    benchmark_criteria,
    benchmark_measures,
    benchmark_ratios,
    controller_criteria,
    controller_fragility,
    fit_capacities,
    fractile_with_collapse,
    fragility_fit,
    intensity_g,
    percentiles,
    scaled_drift_ratios,
)
from .building import (
    ShearBuilding,
    SynchronisedPlant,
    UncertainBuilding,
    el_centro,
    read_at2,
    record,
    seed_building,
    shipped_records,
    synchronised_plant,
    uncertain_building,
)
from .errors import (
    AccuracyError,
    AssumptionError,
    ConfigError,
    ConvergenceError,
    DimensionError,
    DivergedError,
    ExperimentError,
    InfeasibleError,
    InputError,
    InvalidOptionError,
    NoStabilisingSolutionError,
    NonFiniteError,
    NotDetectableError,
    NotStabilisableError,
    NotSymmetricError,
    NumericalError,
    PlumbError,
    PlumbWarning,
    RecordError,
    SimulationError,
    SingularError,
    UnstableError,
)
from .experiment import ExperimentSummary, experiment
from .lti import balred, c2d, hinfnorm, hsvd, lft, norm, poles, sample_system
from .mateqn import care, lqe, lqr
from .robust import h2syn, hinfsyn, mu_bounds, musyn, robstab
from .statespace import StateSpace, ss, use_control
from .timeresp import TimeResponse, forced_response, lsim_batch

__all__ = [
    "__version__",
    "errors",
    # python-control's names
    "care",
    "lqr",
    "lqe",
    "hinfsyn",
    "h2syn",
    "balred",
    "hsvd",
    "c2d",
    "sample_system",
    "norm",
    "hinfnorm",
    "forced_response",
    "ss",
    "StateSpace",
    # plumb's
    "musyn",
    "robstab",
    "mu_bounds",
    "lft",
    "poles",
    "lsim_batch",
    "TimeResponse",
    "ShearBuilding",
    "seed_building",
    "synchronised_plant",
    "SynchronisedPlant",
    "uncertain_building",
    "UncertainBuilding",
    "record",
    "el_centro",
    "read_at2",
    "shipped_records",
    "experiment",
    "ExperimentSummary",
    # plumb-assess: the evaluation of designs
    "benchmark_measures",
    "benchmark_ratios",
    "benchmark_criteria",
    "controller_criteria",
    "percentiles",
    "fractile_with_collapse",
    "intensity_g",
    "scaled_drift_ratios",
    "fragility_fit",
    "fit_capacities",
    "FragilityFit",
    "controller_fragility",
    "use_control",
    # errors
    "PlumbError",
    "PlumbWarning",
    "InputError",
    "DimensionError",
    "NonFiniteError",
    "NotSymmetricError",
    "InvalidOptionError",
    "ConfigError",
    "RecordError",
    "InfeasibleError",
    "AssumptionError",
    "NotStabilisableError",
    "NotDetectableError",
    "NoStabilisingSolutionError",
    "UnstableError",
    "SingularError",
    "ConvergenceError",
    "AccuracyError",
    "NumericalError",
    "SimulationError",
    "DivergedError",
    "ExperimentError",
]
