"""Exact simulation: `forced_response` (python-control's name and signature) and plumb's
`lsim_batch`.

A continuous-time system is simulated exactly for inputs linear between samples (the
first-order-hold discretisation, G. F. Franklin, J. D. Powell and M. L. Workman, *Digital
Control of Dynamic Systems*, 3rd ed., 1998, sec. 6.3.2; python-control's `forced_response`
makes the same assumption), by plumb-sim's dense or modal (block-diagonal) recursion with an
a posteriori error bound.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from . import _plumb
from . import statespace as _ss
from .errors import DimensionError, InputError
from .results import Result
from .statespace import as_arrays, vector

__all__ = ["forced_response", "lsim_batch", "TimeResponse"]

_ALIASES = {"T": "timepts", "U": "inputs", "X0": "initial_state", "return_x": "return_states"}


class TimeResponse:
    """A time response (plumb's light form of python-control's `TimeResponseData`):
    ``time``, ``outputs``, ``states``, ``inputs`` (signals x samples; squeezed to 1-D for a
    single-input single-output system unless ``squeeze=False``); unpacks as ``(t, y)`` or,
    with ``return_x``, ``(t, y, x)``. ``report`` says which recursion ran and its error
    bound."""

    def __init__(self, time, outputs, states, inputs, return_x, squeeze, transpose, report):
        siso = outputs.shape[0] == 1 and inputs.shape[0] == 1
        sq = siso if squeeze is None else bool(squeeze)

        def shape(a):
            if a is None:
                return None
            if sq and a.shape[0] == 1:
                a = a[0]
            return a.T if transpose and a.ndim == 2 else a

        self.time = time
        self.outputs = shape(outputs)
        self.states = states.T if (transpose and states is not None) else states
        self.inputs = shape(inputs)
        self.return_x = bool(return_x)
        self.report = report
        self.t, self.y, self.x, self.u = self.time, self.outputs, self.states, self.inputs

    def __iter__(self):
        if self.return_x:
            return iter((self.time, self.outputs, self.states))
        return iter((self.time, self.outputs))

    def __len__(self) -> int:
        return 3 if self.return_x else 2

    def __getitem__(self, i):
        return tuple(self)[i]


def _inputs(U: Any, m: int, n_steps: int, transpose: bool) -> np.ndarray:
    u = np.asarray(U, dtype=float)
    if u.ndim == 0:
        return np.full((m, n_steps), float(u))
    if transpose and u.ndim == 2:
        u = u.T
    if u.ndim == 1:
        if m != 1:
            raise DimensionError(
                f"Parameter `U`: Wrong shape: must be {m}x{n_steps} (one row per input), found a 1-D array"
            )
        u = u.reshape(1, -1)
    if u.shape != (m, n_steps):
        raise DimensionError(
            f"Parameter `U`: Wrong shape: must be {m}x{n_steps} (inputs x time points), "
            f"found {u.shape[0]}x{u.shape[1]}"
        )
    if not np.all(np.isfinite(u)):
        raise InputError("U has a non-finite entry")
    return np.ascontiguousarray(u)


def forced_response(
    sysdata: Any,
    T: Any = None,
    U: Any = 0.0,
    X0: Any = 0.0,
    transpose: bool = False,
    params: Any = None,
    interpolate: bool = False,
    return_x: Optional[bool] = None,
    squeeze: Optional[bool] = None,
    method: str = "auto",
    **kwargs: Any,
) -> Any:
    """Response of a linear system to an input (python-control's ``forced_response``):
    ``t, y = forced_response(sys, T, U, X0)``.

    ``T`` evenly spaced time points (mandatory for a continuous-time system), ``U`` the input
    (a scalar, one row per input, or one column with ``transpose``), ``X0`` the state at
    ``T[0]``. A continuous-time system is simulated exactly for inputs linear between the time
    points (first-order hold, Franklin-Powell-Workman sec. 6.3.2), a discrete-time one by its
    difference equation. Returns python-control's `TimeResponseData` when python-control is
    used, plumb's `TimeResponse` otherwise; either unpacks as ``(t, y)`` (``(t, y, x)`` with
    ``return_x``). ``method``: plumb's recursion (``'auto'``, ``'dense'``, ``'modal'``). Not
    provided: nonlinear systems, ``interpolate`` for discrete-time systems.
    """
    for alias, name in _ALIASES.items():
        if name in kwargs:
            v = kwargs.pop(name)
            if alias == "T":
                T = v
            elif alias == "U":
                U = v
            elif alias == "X0":
                X0 = v
            else:
                return_x = v
    if kwargs:
        raise TypeError(f"forced_response: unrecognized keyword(s): {sorted(kwargs)}")
    if isinstance(sysdata, (list, tuple)) and sysdata and not isinstance(sysdata[0], np.ndarray) \
            and hasattr(sysdata[0], "A"):
        return [forced_response(s, T, U, X0, transpose, params, interpolate, return_x, squeeze, method)
                for s in sysdata]
    if not (hasattr(sysdata, "A") or isinstance(sysdata, (tuple, list)) or hasattr(sysdata, "num")):
        raise TypeError("Parameter `sys`: must be a `StateSpace` or `TransferFunction`")
    sys = sysdata
    if hasattr(sys, "num") and np.any(np.asarray(X0) != 0):
        import warnings

        warnings.warn(
            "Non-zero initial condition given for transfer function system. Internal "
            "conversion to state space used; may not be consistent with given X0.",
            UserWarning,
            stacklevel=2,
        )
    if return_x is None and _ss._USE_CONTROL:
        import control

        return_x = control.config.defaults.get("forced_response.return_x", False)
    a, b, c, d = as_arrays(sys, "sys", continuous=False)
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    sys_dt = getattr(sys, "dt", 0)
    continuous = sys_dt == 0 and sys_dt is not None and sys_dt is not True
    if T is None:
        if continuous:
            raise ValueError("Parameter `T` is mandatory for continuous time systems.")
        uu = np.asarray(U, dtype=float)
        if uu.ndim == 0:
            raise ValueError("Parameters `T` and `U` can't both be zero for discrete-time simulation")
        steps = uu.shape[-1] if not transpose else uu.shape[0]
        step = 1.0 if sys_dt in (True, None) else float(sys_dt)
        T = np.arange(steps) * step
    t = np.asarray(T, dtype=float)
    if t.ndim == 2 and 1 in t.shape:
        t = t.reshape(-1)
    if t.ndim != 1 or t.shape[0] < 2:
        raise DimensionError("Parameter `T`: must be a 1-D array of at least two time points")
    if not np.all(np.isfinite(t)):
        raise InputError("Parameter `T` has a non-finite entry")
    n_steps = t.shape[0]
    dt = (t[-1] - t[0]) / (n_steps - 1)
    if not dt > 0 or not np.allclose(np.diff(t), dt):
        raise ValueError("Parameter `T`: time values must be equally spaced.")
    u = _inputs(U, m, n_steps, transpose)
    x0 = vector(X0, "X0", n)
    if continuous:
        out = _plumb.lsim((a, b, c, d), u, float(dt), x0, "foh", True, method)
    else:
        # a discrete-time system runs at its own sampling time; time points k samples apart
        # take every k-th sample, the input interpolated linearly in between (as scipy's dlsim)
        k = 1
        if sys_dt not in (True, None):
            sdt = float(sys_dt)
            if dt < sdt and not np.isclose(dt, sdt):
                raise ValueError("Time steps `T` must match sampling time")
            k = int(round(dt / sdt))
            if not np.isclose(k * sdt, dt):
                raise ValueError("Time steps `T` must be multiples of sampling time")
        if k > 1:
            fine = t[0] + np.arange((n_steps - 1) * k + 1) * (dt / k)
            uf = np.vstack([np.interp(fine, t, row) for row in u])
            out = _plumb.dlsim((a, b, c, d), np.ascontiguousarray(uf), float(dt / k), x0, True)
            out["x"], out["y"] = out["x"][:, ::k], out["y"][:, ::k]
        else:
            out = _plumb.dlsim((a, b, c, d), u, float(dt), x0, True)
    x, y = out["x"], out["y"]
    report = out["report"]
    if _ss._USE_CONTROL:
        import control

        labels = {}
        for key, attr in (("output_labels", "output_labels"), ("input_labels", "input_labels"),
                          ("state_labels", "state_labels")):
            if hasattr(sys, attr):
                labels[key] = getattr(sys, attr)
        issiso = (m == 1 and p == 1)
        res = control.TimeResponseData(
            t, y, x, u, issiso=issiso, transpose=transpose,
            return_x=bool(return_x) if return_x is not None else False,
            squeeze=squeeze, plot_inputs=True, params=params,
            sysname=getattr(sys, "name", None), trace_types=["forced"],
            title="Forced response (plumb)", **labels,
        )
        res.report = report
        return res
    return TimeResponse(t, y, x, u, bool(return_x), squeeze, transpose, report)


def lsim_batch(
    sys: Any,
    runs: Sequence[Any],
    dt: float,
    X0: Any = None,
    *,
    keep_histories: bool = False,
    threads: int = 0,
    method: str = "auto",
    hold: str = "foh",
) -> Result:
    """Many input histories through one continuous-time system in one call, on ``threads``
    threads (0: all cores): each run an array ``inputs x samples`` (a 1-D array for a
    single-input system; runs may differ in length), sampled every ``dt`` seconds, all from the
    same initial state X0 (default zero). Returns ``names`` (the outputs), ``peaks`` and
    ``rms`` (runs x outputs), ``final_states``, ``lengths``, ``histories`` (with
    ``keep_histories``: per run an outputs x samples array), ``dense_runs`` and ``report``
    (the recursion and its error bound)."""
    s = as_arrays(sys, "sys")
    m = s[1].shape[1]
    prepared = []
    for i, r in enumerate(runs):
        a = np.asarray(r, dtype=float)
        if a.ndim == 1:
            a = a.reshape(1, -1)
        if a.ndim != 2 or a.shape[0] != m:
            raise DimensionError(f"runs[{i}] must be {m} x samples (one row per input), found shape {a.shape}")
        prepared.append(np.ascontiguousarray(a))
    x0 = None if X0 is None else vector(X0, "X0", s[0].shape[0])
    out = _plumb.lsim_batch(s, prepared, float(dt), x0, hold, bool(keep_histories), int(threads), method)
    out["report"] = Result(**out["report"])
    return Result(**out)
