"""Model reduction, discretisation, norms and interconnection (python-control's names).

References (as plumb-lti's documentation): B. C. Moore, "Principal component analysis in
linear systems", IEEE TAC 26(1), 1981; M. S. Tombs and I. Postlethwaite, "Truncated balanced
realization of a stable non-minimal state-space system", Int. J. Control 46(4), 1987 (the
square-root method); Y. Liu and B. D. O. Anderson, "Singular perturbation approximation of
balanced systems", Int. J. Control 50(4), 1989; K. Glover, "All optimal Hankel-norm
approximations", Int. J. Control 39(6), 1984 (the error bound); C. F. Van Loan, "Computing
integrals involving the matrix exponential", IEEE TAC 23(3), 1978; G. F. Franklin, J. D.
Powell and M. L. Workman, *Digital Control of Dynamic Systems*, 3rd ed., sec. 6.3.2 (first-
order hold); N. A. Bruinsma and M. Steinbuch, Syst. Control Lett. 14, 1990 and S. Boyd and
V. Balakrishnan, Syst. Control Lett. 15, 1990 (the H-infinity norm); K. Zhou, J. C. Doyle and
K. Glover, *Robust and Optimal Control*, 1996, Lemma 4.4 (the H2 norm).
"""

from __future__ import annotations

import math
import warnings
from typing import Any, List, Optional, Sequence, Union

import numpy as np

from . import _plumb
from .errors import InputError, InvalidOptionError, PlumbWarning
from .results import HinfNormResult, NormValue
from .statespace import as_arrays, make_system

__all__ = ["balred", "hsvd", "c2d", "sample_system", "hinfnorm", "norm", "lft", "poles"]


def _order(x: Any) -> int:
    if isinstance(x, bool) or int(x) != x or int(x) < 0:
        raise InvalidOptionError(f"orders must be non-negative integers, found {x!r}")
    return int(x)


def balred(
    sys: Any,
    orders: Union[int, Sequence[int]],
    method: str = "truncate",
    alpha: Optional[float] = None,
) -> Any:
    """Balanced reduction (python-control's ``balred``): the system of order ``orders`` (or a
    list, one per order) by balanced truncation (``method='truncate'``, Moore 1981, exact at
    infinite frequency) or singular-perturbation approximation (``'matchdc'``, Liu-Anderson
    1989, exact at s = 0), by the square-root method (Tombs-Postlethwaite 1987). Unstable
    poles are separated first and kept unchanged (the order counts them). The result carries
    ``hsv`` (Hankel singular values of the stable part), ``error_bound``
    (``||G - Gr||_inf <= 2 * sum of the discarded ones``) and ``unstable``. ``alpha`` (SLICOT's
    stability boundary) is not used by plumb and must be None or 0.
    """
    if alpha not in (None, 0, 0.0):
        raise InvalidOptionError("balred: alpha is not supported by plumb (use None)")
    if method not in ("truncate", "matchdc"):
        raise InvalidOptionError(f"balred: method = {method!r}: expected 'truncate' or 'matchdc'")
    s = as_arrays(sys, "sys")
    if np.ndim(orders) == 0:
        return _balred_one(s, _order(orders), method)
    return [_balred_one(s, _order(k), method) for k in orders]


def _balred_one(s: tuple, k: int, method: str) -> Any:
    out = _plumb.balred(s, k, method)
    r = make_system(out["sys"])
    r.hsv = out["hsv"]
    r.error_bound = out["bound"]
    r.unstable = out["unstable"]
    return r


def hsvd(sys: Any) -> np.ndarray:
    """Hankel singular values of the stable part, non-increasing (MATLAB's ``hsvd``; an
    unstable pole counts as an infinite value, listed first as ``inf``)."""
    out = _plumb.hsvd(as_arrays(sys, "sys"))
    return np.concatenate([np.full(out["unstable"], np.inf), out["hsv"]])


def c2d(
    sysc: Any,
    Ts: float,
    method: str = "zoh",
    prewarp_frequency: Optional[float] = None,
    **kwargs: Any,
) -> Any:
    """Discretisation (python-control's ``c2d`` / ``sample_system``) at sampling time Ts:
    ``'zoh'`` (Van Loan 1978), ``'foh'`` (the triangle hold, Franklin-Powell-Workman sec.
    6.3.2, in scipy's standard-form realisation) or ``'tustin'`` / ``'bilinear'``
    (``prewarp_frequency`` in rad/s). python-control's other methods are not provided."""
    for k in ("name", "copy_names", "alpha"):
        kwargs.pop(k, None)
    if kwargs:
        raise TypeError(f"c2d: unrecognized keywords: {sorted(kwargs)}")
    s = as_arrays(sysc, "sysc")
    try:
        ts = float(Ts)
    except (TypeError, ValueError):
        raise InputError(f"Ts must be a number, found {Ts!r}") from None
    out = _plumb.c2d(s, ts, method, prewarp_frequency)
    return make_system((out["A"], out["B"], out["C"], out["D"]), out["dt"])


sample_system = c2d


def hinfnorm(sys: Any, tol: float = 1e-9) -> HinfNormResult:
    """H-infinity norm of a stable continuous-time system (MATLAB's ``hinfnorm``):
    ``gpeak, fpeak = hinfnorm(sys)``, ``gpeak = sigma_max(G(j fpeak))``, a lower bound within
    the relative tolerance ``tol`` of the norm; attributes ``lower`` (= gpeak) and ``upper``
    (a level certified to exceed the norm) bound it (Bruinsma-Steinbuch 1990); ``upper_basis``
    says what ``upper`` rests on: ``"level_test"`` or ``"exact"`` (a proof), or
    ``"flat_band_sampling"`` (a nearly all-pass band where it rests on sampling, not a proof).
    An unstable system has an infinite norm (``stable = False``, fpeak None)."""
    out = _plumb.hinfnorm(as_arrays(sys, "sys"), float(tol))
    return HinfNormResult(
        (out["lower"], out["peak_frequency"]),
        lower=out["lower"],
        upper=out["upper"],
        stable=out["stable"],
        rel_tol=out["rel_tol"],
        iterations=out["iterations"],
        upper_basis=out["upper_basis"],
    )


def norm(system: Any, p: Union[int, float, str] = 2, tol: float = 1e-9, **kwargs: Any) -> NormValue:
    """System norm (python-control's ``norm``): ``p = 2`` (the H2 norm from the
    controllability Gramian) or ``p = 'inf'`` / ``np.inf`` (the H-infinity norm, `hinfnorm`).
    A continuous-time system only. An unstable system (or, for p = 2, a nonzero D) has an
    infinite norm: plumb returns ``inf`` with a warning. The value carries ``lower`` and
    ``upper`` bounds (equal for p = 2)."""
    for k in ("print_warning", "method", "use_slycot"):
        kwargs.pop(k, None)
    if kwargs:
        raise TypeError(f"norm: unrecognized keywords: {sorted(kwargs)}")
    s = as_arrays(system, "system")
    if p == 2:
        v, finite = _plumb.h2norm(s)
        if not finite:
            warnings.warn("System is unstable or has a nonzero D: its H2 norm is infinite", PlumbWarning, stacklevel=2)
        return NormValue(v, lower=v, upper=v, stable=finite)
    if p in ("inf", math.inf) or (isinstance(p, float) and math.isinf(p)):
        h = hinfnorm(s, tol)
        if not h.stable:
            warnings.warn("System is unstable: its H-infinity norm is infinite", PlumbWarning, stacklevel=2)
        return NormValue(h.lower, lower=h.lower, upper=h.upper, stable=h.stable, peak_frequency=h[1])
    raise InvalidOptionError(f"norm: p = {p!r}: plumb computes p = 2 and p = 'inf'")


def lft(P: Any, K: Any, nmeas: int, ncon: int) -> Any:
    """The lower LFT ``Fl(P, K)`` with ``u = K y`` (positive feedback, as `hinfsyn`'s K): the
    last ``nmeas`` outputs of P feed K, whose outputs are the last ``ncon`` inputs of P."""
    out = _plumb.lft_lower(as_arrays(P, "P"), as_arrays(K, "K"), int(nmeas), int(ncon))
    return make_system(out)


def poles(sys: Any) -> np.ndarray:
    """Eigenvalues of A after diagonal balancing (plumb-lti)."""
    return _plumb.poles(as_arrays(sys, "sys", continuous=False))
