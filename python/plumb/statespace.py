"""State-space systems in and out.

plumb accepts, wherever a system is expected, a `control.StateSpace` (or any python-control
LTI system, converted by `control.ss`), plumb's own `StateSpace`, or a tuple ``(A, B, C, D)``.
It returns `control.StateSpace` objects when python-control is installed (so that a script
changes one import) and plumb's light `StateSpace` otherwise; `use_control(False)` makes
plumb return its own class even with python-control installed.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import _plumb
from .errors import DimensionError, InputError, NonFiniteError, control_available

__all__ = ["StateSpace", "ss", "use_control", "as_arrays"]

_USE_CONTROL = control_available()


def use_control(on: bool = True) -> None:
    """Return `control.StateSpace` objects (``on``, the default when python-control is
    installed) or plumb's own `StateSpace` (``on=False``)."""
    global _USE_CONTROL
    if on and not control_available():
        raise InputError("use_control(True): python-control is not installed")
    _USE_CONTROL = bool(on)


def matrix(x: Any, name: str, *, allow_none: bool = False, finite: bool = False) -> Optional[np.ndarray]:
    """`x` as a C-contiguous 2-D float64 array: a scalar is 1 x 1, a 1-D array a row (as
    python-control reads matrices). Complex or non-numeric values and more than two
    dimensions are refused with an `InputError` naming ``name``; non-finite values too with
    ``finite`` (otherwise the extension module refuses them, naming ``name`` and the entry,
    before any work)."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 2 and x.flags.c_contiguous:
        a = x  # the common case, without a copy
    else:
        if x is None:
            if allow_none:
                return None
            raise InputError(f"{name} is required")
        try:
            a = np.asarray(x)
        except Exception as e:  # ragged lists and the like
            raise DimensionError(f"{name} is not an array: {e}") from None
        if a.dtype.kind == "c":
            if np.any(a.imag != 0):
                raise InputError(f"{name} must be real (it has complex entries)")
            a = a.real
        if a.dtype.kind not in "biuf":
            raise InputError(f"{name} must be numeric (found dtype {a.dtype})")
        if a.ndim == 0:
            a = a.reshape(1, 1)
        elif a.ndim == 1:
            a = a.reshape(1, -1)
        elif a.ndim > 2:
            raise DimensionError(f"{name} must be a matrix (2-D), found {a.ndim} dimensions")
        a = np.ascontiguousarray(a, dtype=np.float64)
    if finite and not np.isfinite(a).all():
        i, j = np.argwhere(~np.isfinite(a))[0]
        raise NonFiniteError(f"{name} has a non-finite entry {a[i, j]} at ({i}, {j})")
    return a


def vector(x: Any, name: str, n: Optional[int] = None) -> np.ndarray:
    """`x` as a finite 1-D float64 array (of length ``n`` when given; a scalar is repeated)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 and n is not None:
        a = np.full(n, float(a))
    a = a.reshape(-1)
    if n is not None and a.shape[0] != n:
        raise DimensionError(f"{name} must have {n} entries, found {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        k = int(np.argwhere(~np.isfinite(a))[0][0])
        raise NonFiniteError(f"{name} has a non-finite entry {a[k]} at index {k}")
    return np.ascontiguousarray(a)


class StateSpace:
    """A light continuous- or discrete-time state-space system ``x' = A x + B u``,
    ``y = C x + D u`` (``dt = 0``: continuous; ``dt > 0``: sampled at dt seconds).

    The matrices are numpy arrays; the attributes follow python-control's `StateSpace`
    (``A, B, C, D, dt, nstates, ninputs, noutputs, input_labels, output_labels``), so code
    written for either runs with both. Results that plumb certifies carry their certificate as
    further attributes.
    """

    def __init__(
        self,
        A: Any,
        B: Any = None,
        C: Any = None,
        D: Any = None,
        dt: float = 0,
        inputs: Optional[Sequence[str]] = None,
        outputs: Optional[Sequence[str]] = None,
    ) -> None:
        if B is None and C is None and D is None and hasattr(A, "A"):
            A, B, C, D, dt = A.A, A.B, A.C, A.D, getattr(A, "dt", 0)
        a = matrix(A, "A", finite=True) if np.size(A) else np.zeros((0, 0))
        n = a.shape[0]
        b = _shaped(B, "B", n, None)
        c = _shaped(C, "C", None, n)
        m = b.shape[1]
        p = c.shape[0]
        d = _shaped(D, "D", p, m) if D is not None else np.zeros((p, m))
        for name, x, shape in [("A", a, (n, n)), ("B", b, (n, m)), ("C", c, (p, n)), ("D", d, (p, m))]:
            if x.shape != shape:
                raise DimensionError(f"{name} must be {shape[0]}x{shape[1]}, found {x.shape[0]}x{x.shape[1]}")
        self.A, self.B, self.C, self.D = a, b, c, d
        self.dt = dt
        self.input_labels = list(inputs) if inputs else [f"u[{i}]" for i in range(m)]
        self.output_labels = list(outputs) if outputs else [f"y[{i}]" for i in range(p)]

    @property
    def nstates(self) -> int:
        return self.A.shape[0]

    @property
    def ninputs(self) -> int:
        return self.B.shape[1]

    @property
    def noutputs(self) -> int:
        return self.C.shape[0]

    def __call__(self, s: complex) -> np.ndarray:
        """The transfer matrix ``C (s I - A)^-1 B + D`` at the complex point s (z for a
        discrete-time system)."""
        n = self.nstates
        if n == 0:
            return self.D.astype(complex)
        return self.C @ np.linalg.solve(s * np.eye(n) - self.A, self.B) + self.D

    def isctime(self) -> bool:
        return not self.dt

    def isdtime(self) -> bool:
        return bool(self.dt)

    def poles(self) -> np.ndarray:
        """Eigenvalues of A (plumb-lti: after diagonal balancing)."""
        return _plumb.poles(as_arrays(self, "sys", continuous=False))

    def is_stable(self) -> bool:
        """Asymptotic stability by plumb-lti's rule (largest real part of the poles below
        ``-1e-12 max|a_ij|``); continuous time only."""
        return _plumb.is_stable(as_arrays(self, "sys"))

    def __repr__(self) -> str:
        kind = "continuous" if not self.dt else f"discrete, dt = {self.dt}"
        return (
            f"plumb.StateSpace({self.nstates} states, {self.ninputs} inputs, "
            f"{self.noutputs} outputs, {kind})"
        )


def _shaped(x: Any, name: str, rows: Optional[int], cols: Optional[int]) -> np.ndarray:
    if x is None or np.size(x) == 0:
        return np.zeros((rows or 0, cols or 0))
    a = matrix(x, name, finite=True)
    # a 1-D B of a one-state system is a row; of a one-input system a column
    if np.ndim(x) == 1 and rows is not None and rows != 1 and a.shape == (1, rows):
        a = a.T
    return a


def ss(A: Any, B: Any = None, C: Any = None, D: Any = None, dt: float = 0) -> Any:
    """A system in plumb's output type (python-control's `StateSpace` when installed)."""
    return make_system((matrix(A, "A"), matrix(B, "B"), matrix(C, "C"), matrix(D, "D")), dt)


def _dt_of(sys: Any) -> Any:
    return getattr(sys, "dt", 0)


def as_arrays(
    sys: Any, name: str = "sys", *, continuous: bool = True
) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The ``(A, B, C, D)`` float64 arrays of a system (python-control LTI object, plumb
    `StateSpace` or 4-tuple), refusing a discrete-time one when ``continuous``."""
    if isinstance(sys, (tuple, list)):
        if len(sys) != 4:
            raise DimensionError(f"{name} must be a system or the tuple (A, B, C, D)")
        mats = sys
    else:
        if continuous:
            dt = _dt_of(sys)
            if dt not in (0, None) and dt is not False:
                raise InputError(
                    f"{name} is a discrete-time system (dt = {dt}); plumb's function needs a "
                    "continuous-time one"
                )
        if not hasattr(sys, "A"):
            if control_available() and _is_control_lti(sys):
                import control

                sys = control.ss(sys)
            else:
                raise InputError(
                    f"{name} must be a state-space system (python-control LTI, plumb.StateSpace "
                    f"or (A, B, C, D)), found {type(sys).__name__}"
                )
        mats = (sys.A, sys.B, sys.C, sys.D)
    a, b, c, d = (matrix(m, f"{name}.{k}") if np.size(m) else None for m, k in zip(mats, "ABCD"))
    n = a.shape[0] if a is not None else 0
    if a is None:
        a = np.zeros((0, 0))
    if b is None:
        b = np.zeros((n, d.shape[1] if d is not None else 0))
    if c is None:
        c = np.zeros((d.shape[0] if d is not None else 0, n))
    if d is None:
        d = np.zeros((c.shape[0], b.shape[1]))
    return (a, b, c, d)


def _is_control_lti(sys: Any) -> bool:
    import control

    return isinstance(sys, control.LTI)


def labels(sys: Any) -> Tuple[Optional[list], Optional[list]]:
    return getattr(sys, "input_labels", None), getattr(sys, "output_labels", None)


def make_system(d: Any, dt: float = 0) -> Any:
    """A result system from the extension's dict ``{A, B, C, D, input_names, output_names}``
    or a 4-tuple: `control.StateSpace` when python-control is used, plumb's otherwise."""
    if isinstance(d, dict):
        a, b, c, dd = d["A"], d["B"], d["C"], d["D"]
        ins, outs = d.get("input_names"), d.get("output_names")
    else:
        a, b, c, dd = d
        ins = outs = None
    if _USE_CONTROL:
        import control

        kw = {}
        if ins and len(set(ins)) == len(ins):
            kw["inputs"] = list(ins)
        if outs and len(set(outs)) == len(outs):
            kw["outputs"] = list(outs)
        try:
            return control.ss(a, b, c, dd, dt, **kw)
        except Exception:
            return control.ss(a, b, c, dd, dt)
    return StateSpace(a, b, c, dd, dt, inputs=ins, outputs=outs)
