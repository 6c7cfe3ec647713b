"""plumb's exceptions.

Every error of plumb's library crates reaches Python as one of these classes, with the
crate's own message (which names the argument, the matrix or the condition at fault)::

    PlumbError
    +-- InputError (also ValueError): bad input, refused before any work
    |   +-- DimensionError        a shape that does not fit (also control.ControlDimension)
    |   +-- NonFiniteError        a NaN or an infinity in an argument
    |   +-- NotSymmetricError     a matrix that must be symmetric (also control.ControlArgument)
    |   +-- InvalidOptionError    an option, a parameter or an argument list out of its range
    |                             (also control.ControlArgument)
    |   +-- ConfigError           an experiment file (file:line:column, field, hint)
    |   +-- RecordError           a ground-motion record that cannot be read
    +-- InfeasibleError           no controller achieves the level (fixed gamma, gamma_max)
    +-- AssumptionError           a synthesis assumption fails (rank of D12 / D21, zeros on
    |   |                         the imaginary axis, D11 != 0 for H2, an ill-posed loop)
    |   +-- NotStabilisableError  (A, B2) is not stabilisable
    |   +-- NotDetectableError    (C2, A) is not detectable
    +-- NoStabilisingSolutionError  a Riccati equation has no stabilising solution
    +-- UnstableError             a norm or a mu analysis of an unstable system
    +-- SingularError             a matrix that must be inverted is singular
    +-- ConvergenceError          an iteration did not converge
    +-- AccuracyError             a solution whose residual exceeds its tolerance
    +-- NumericalError            another numerical failure
    +-- SimulationError
    |   +-- DivergedError         a simulation whose state grew beyond its bound
    +-- ExperimentError           an experiment failed while running

When python-control is installed, `DimensionError` also derives from
`control.ControlDimension`, and `NotSymmetricError` and `InvalidOptionError` from
`control.ControlArgument` (a `TypeError`), so that
code (and python-control's own tests) catching those catches plumb's. Set the environment
variable ``PLUMB_CONTROL=0`` before importing plumb to leave python-control out.
"""

from __future__ import annotations

import importlib.util
import os

__all__ = [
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


def control_available() -> bool:
    """Whether python-control is installed and not switched off by ``PLUMB_CONTROL=0``."""
    if os.environ.get("PLUMB_CONTROL", "1") == "0":
        return False
    return importlib.util.find_spec("control") is not None


if control_available():
    from control.exception import ControlArgument as _ControlArgument
    from control.exception import ControlDimension as _ControlDimension

    _dimension_bases: tuple = (_ControlDimension,)
    _symmetry_bases: tuple = (_ControlArgument,)
else:
    _dimension_bases = ()
    _symmetry_bases = ()


class PlumbError(Exception):
    """Base class of every error plumb raises."""


class PlumbWarning(UserWarning):
    """A valid but implausible input, or a verdict a user must know (plumb's warnings)."""


class InputError(PlumbError, ValueError):
    """Bad input, refused before any work: the message names the argument."""


class DimensionError(InputError, *_dimension_bases):
    """An argument's shape does not fit its place."""


class NonFiniteError(InputError):
    """An argument holds a NaN or an infinity."""


class NotSymmetricError(InputError, *_symmetry_bases):
    """A matrix that must be symmetric is not (beyond the tolerance)."""


class InvalidOptionError(InputError, *_symmetry_bases):
    """An option or a parameter is outside its range."""


class ConfigError(InputError):
    """An experiment file is invalid (the message locates the field)."""


class RecordError(InputError):
    """A ground-motion record cannot be read."""


class InfeasibleError(PlumbError):
    """No controller achieves the requested level."""


class AssumptionError(PlumbError):
    """An assumption of the synthesis fails (the message says which)."""


class NotStabilisableError(AssumptionError):
    """(A, B2) is not stabilisable."""


class NotDetectableError(AssumptionError):
    """(C2, A) is not detectable."""


class NoStabilisingSolutionError(PlumbError):
    """A Riccati equation has no stabilising solution (Hamiltonian eigenvalues on the
    imaginary axis, or a stable subspace that is not a graph)."""


class UnstableError(PlumbError):
    """A computation that needs a stable system was given an unstable one."""


class SingularError(PlumbError):
    """A matrix that must be inverted is singular to working precision."""


class ConvergenceError(PlumbError):
    """An iteration did not converge."""


class AccuracyError(PlumbError):
    """A solution was found but its residual exceeds the accepted tolerance."""


class NumericalError(PlumbError):
    """Another numerical failure."""


class SimulationError(PlumbError):
    """A simulation failed."""


class DivergedError(SimulationError):
    """A simulation's state grew beyond its divergence bound."""


class ExperimentError(PlumbError):
    """An experiment failed while running."""
