"""H-infinity and H2 synthesis (python-control's names), mu analysis and mu-synthesis
(plumb's names).

References (as plumb-synthesis's and plumb-robust's documentation): J. C. Doyle, K. Glover,
P. P. Khargonekar and B. A. Francis, "State-space solutions to standard H2 and H-infinity
control problems", IEEE TAC 34(8), 1989; K. Glover and J. C. Doyle, "State-space formulae
for all stabilizing controllers that satisfy an H-infinity norm bound", Syst. Control Lett.
11, 1988; K. Zhou, J. C. Doyle and K. Glover, *Robust and Optimal Control*, 1996 (Theorems
14.7 and 17.1); N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the
H-infinity-norm of a transfer function matrix", Syst. Control Lett. 14, 1990 (the
independent verification of every level); P. M. Young, M. P. Newlin and J. C. Doyle,
"Practical computation of the mixed mu problem", ACC 1992 and A. Packard and J. C. Doyle,
"The complex structured singular value", Automatica 29(1), 1993 (mu bounds); G. J. Balas et
al., mu-Analysis and Synthesis Toolbox, 1993 (D-K iteration).
"""

from __future__ import annotations

from typing import Any, List, Optional, Sequence, Union

import numpy as np

from . import _plumb
from .errors import DimensionError, InputError, InvalidOptionError
from .results import HinfsynResult, MuBoundsResult, Result
from .statespace import as_arrays, make_system, vector

__all__ = ["hinfsyn", "h2syn", "musyn", "robstab", "mu_bounds", "blocks"]


def _count(x: Any, name: str) -> int:
    if isinstance(x, bool) or int(x) != x or int(x) < 0:
        raise InvalidOptionError(f"{name} must be a non-negative integer, found {x!r}")
    return int(x)


def hinfsyn(
    P: Any,
    nmeas: int,
    ncon: int,
    *,
    gamma: Optional[float] = None,
    rel_tol: Optional[float] = None,
    backoff: Optional[float] = None,
    conditioning: bool = True,
    gamma_max: Optional[float] = None,
    norm_slack: Optional[float] = None,
) -> HinfsynResult:
    """H-infinity output-feedback synthesis (python-control's ``hinfsyn``):
    ``K, CL, gam, rcond = hinfsyn(P, nmeas, ncon)``.

    The last ``nmeas`` outputs of P are the measurements y, the last ``ncon`` inputs the
    controls u; K maps y to u (``u = K y``, positive feedback, as python-control and MATLAB);
    CL is the closed loop w -> z. plumb's gamma iteration brackets the optimum by the Riccati
    conditions (Doyle-Glover-Khargonekar-Francis 1989; Zhou-Doyle-Glover Thm 17.1, which
    allows D11 and cross terms) and accepts a level only when the closed loop built with its
    controller is stable and its H-infinity norm, computed independently (Bruinsma-Steinbuch
    1990), is at most ``level (1 + norm_slack)``. By default (``conditioning=True``) the
    controller is built at the smallest level in ``[gamma_opt, 1.25 gamma_opt]`` whose
    controller has no needlessly fast poles (the central controller at gamma_opt itself can
    have poles near 1e9 rad/s); ``conditioning=False`` returns the central controller at
    ``backoff * gamma_opt``; ``gamma`` fixes the level.

    ``gam`` is the level the controller was built for. The result's attributes carry the
    certificate: ``gamma_opt``, ``level``, ``achieved_norm`` (verified), ``peak_frequency``,
    ``closed_loop_stable``, ``bracket``, ``iterations``, ``history``, ``x_residual``,
    ``y_residual``, ``rho_xy_over_gamma2``, ``norm_slack``, ``rel_tol``, ``conditioning``,
    ``controller_stable``, ``fastest_pole``. Errors: `InfeasibleError` (a fixed gamma, or
    nothing up to gamma_max), `NotStabilisableError`, `NotDetectableError`,
    `AssumptionError` (rank of D12 / D21, imaginary-axis zeros), `InputError`.
    """
    p = as_arrays(P, "P")
    out = _plumb.hinfsyn(
        p, _count(nmeas, "nmeas"), _count(ncon, "ncon"), gamma, rel_tol, backoff,
        bool(conditioning), gamma_max, norm_slack,
    )
    K = make_system(out["K"])
    CL = make_system(out["CL"])
    xr, yr = out["x_residual"], out["y_residual"]
    rcond = np.array([v for v in (xr, yr) if v is not None], dtype=float)
    return HinfsynResult(
        (K, CL, out["gamma"], rcond),
        level=out["gamma"],
        gamma=out["gamma"],
        gamma_opt=out["gamma_opt"],
        achieved_norm=out["achieved_norm"],
        peak_frequency=out["peak_frequency"],
        closed_loop_stable=out["closed_loop_stable"],
        controller_stable=out["controller_stable"],
        fastest_pole=out["fastest_pole"],
        bracket=out["bracket"],
        iterations=out["iterations"],
        history=out["history"],
        x_residual=xr,
        y_residual=yr,
        rho_xy_over_gamma2=out["rho_xy_over_gamma2"],
        norm_slack=out["norm_slack"],
        rel_tol=out["rel_tol"],
        conditioning=out["conditioning"],
        certified=bool(
            out["closed_loop_stable"]
            and out["achieved_norm"] <= out["gamma"] * (1 + out["norm_slack"])
        ),
    )


def h2syn(P: Any, nmeas: int, ncon: int) -> Any:
    """H2-optimal (LQG) output feedback (python-control's ``h2syn``): ``K = h2syn(P, nmeas, ncon)``.

    On the normalised plant (``D12 = [0; I]``, ``D21 = [0 I]``) ``K = [A + B2 F2 + L2 C2, -L2;
    F2, 0]`` with the stabilising solutions of the two H2 Riccati equations (Zhou-Doyle-Glover
    Thm 14.7, the cross terms of sec. 14.9); D22 is put back. K carries the certificate as
    attributes: ``h2_norm`` (the closed loop's H2 norm computed independently, by a Lyapunov
    equation), ``h2_norm_formula`` (``sqrt(tr(B1'X2B1) + tr(F2 Y2 F2'))``),
    ``closed_loop`` and ``closed_loop_stable``. D11 must be zero (`AssumptionError`).
    """
    p = as_arrays(P, "P")
    out = _plumb.h2syn(p, _count(nmeas, "nmeas"), _count(ncon, "ncon"))
    K = make_system(out["K"])
    K.h2_norm = out["h2_norm"]
    K.h2_norm_formula = out["h2_norm_formula"]
    K.closed_loop = make_system(out["CL"])
    K.closed_loop_stable = out["closed_loop_stable"]
    return K


BlockSpec = Union[int, Sequence[Any]]


def blocks(spec: BlockSpec) -> List[tuple]:
    """A block structure: an int n (n real scalar parameters, the uncertain building's) or a
    list whose items are ``"real"``, ``"complex"`` (scalars) or ``(rows, cols)`` (a full
    complex block)."""
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        return [("real", 1, 1)] * int(spec)
    out = []
    for i, b in enumerate(spec):
        if b in ("real", "complex"):
            out.append((b, 1, 1))
        elif isinstance(b, (tuple, list)) and len(b) == 2:
            out.append(("full", int(b[0]), int(b[1])))
        elif isinstance(b, (tuple, list)) and len(b) == 3 and b[0] == "full":
            out.append(("full", int(b[1]), int(b[2])))
        else:
            raise InputError(
                f"blocks[{i}] = {b!r}: expected 'real', 'complex' or (rows, cols)"
            )
    return out


def mu_bounds(M: Any, structure: BlockSpec) -> MuBoundsResult:
    """Bounds on the structured singular value of the complex matrix M for the block
    structure: ``upper, lower = mu_bounds(M, blocks)``. The upper bound by D (and, for real
    blocks, G) scalings, the lower by power iteration (Young-Newlin-Doyle 1992,
    Packard-Doyle 1993); attributes ``complex_upper``, ``d``, ``g``."""
    m = np.asarray(M, dtype=complex)
    if m.ndim != 2:
        raise DimensionError(f"M must be a matrix (2-D), found {m.ndim} dimensions")
    out = _plumb.mu_bounds(np.ascontiguousarray(m), blocks(structure))
    return MuBoundsResult(
        (out["upper"], out["lower"]),
        complex_upper=out["complex_upper"],
        d=out["d"],
        g=out["g"],
    )


def _analysis(d: dict) -> Result:
    return Result(**d)


def robstab(
    sys: Any,
    structure: BlockSpec,
    *,
    frequencies: Any = None,
    points_per_decade: Optional[int] = None,
) -> Result:
    """Robust stability of the stable loop ``sys`` seen by the uncertainty (w_delta ->
    z_delta; MATLAB's ``robstab``): the loop stays stable for every perturbation of size below
    ``margin_lower = 1 / max mu`` (guaranteed by the mu upper bound over frequency) and a
    perturbation of size ``margin_upper`` destabilises it (``destabilising``: its size,
    frequency and, for real parameters, their values). Attributes: ``margin_lower``,
    ``margin_upper``, ``critical_frequency``, ``mu_peak``, ``destabilising``, ``analysis``
    (frequencies, upper, lower)."""
    s = as_arrays(sys, "sys")
    f = None if frequencies is None else vector(frequencies, "frequencies")
    out = _plumb.robstab(s, blocks(structure), f, points_per_decade)
    out["analysis"] = _analysis(out["analysis"])
    if out["destabilising"] is not None:
        out["destabilising"] = Result(**out["destabilising"])
    return Result(**out)


def musyn(
    P: Any,
    structure: BlockSpec,
    nmeas: int,
    ncon: int,
    *,
    max_iter: Optional[int] = None,
    filter_order: Optional[int] = None,
    rel_tol: Optional[float] = None,
    backoff: Optional[float] = None,
) -> Result:
    """mu-synthesis by D-K iteration: P has inputs ``[w_delta; w; u]`` and outputs
    ``[z_delta; z; y]``, the uncertainty channel sized by ``structure`` (a full performance
    block is added for w -> z). Each K-step is plumb's verified `hinfsyn` on the D-scaled
    plant, each D-step a mu analysis over frequency with fitted D filters. Attributes: ``K``,
    ``CL`` (the closed loop), ``mu_peak`` (robust-performance mu upper bound), ``best``,
    ``history`` (per iteration: gamma, gamma_opt, mu_peak, order, ...), ``stop``,
    ``analysis``."""
    p = as_arrays(P, "P")
    out = _plumb.musyn(
        p, blocks(structure), _count(nmeas, "nmeas"), _count(ncon, "ncon"),
        max_iter, filter_order, rel_tol, backoff,
    )
    out["K"] = make_system(out["K"])
    out["CL"] = make_system(out["CL"])
    out["analysis"] = _analysis(out["analysis"])
    return Result(**out)
