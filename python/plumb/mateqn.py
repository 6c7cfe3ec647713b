"""Riccati equations, LQR and the Kalman filter with python-control's names and signatures.

References (as plumb-riccati's and plumb-synthesis's documentation):
A. J. Laub, "A Schur method for solving algebraic Riccati equations", IEEE TAC 24(6), 1979;
J. D. Roberts, "Linear model reduction and solution of the algebraic Riccati equation by use
of the sign function", Int. J. Control 32, 1980; R. Byers, "Solving the algebraic Riccati
equation with the matrix sign function", Linear Algebra Appl. 85, 1987; J. D. Gardiner and
A. J. Laub, "A generalization of the matrix-sign-function solution for algebraic Riccati
equations", Int. J. Control 44, 1986; D. L. Kleinman, "On an iterative technique for Riccati
equation computations", IEEE TAC 13, 1968; P. Benner, "Symplectic balancing of Hamiltonian
matrices", SIAM J. Sci. Comput. 22(5), 2000; R. E. Kalman, "Contributions to the theory of
optimal control", Bol. Soc. Mat. Mexicana 5, 1960.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from . import _plumb
from .errors import DimensionError, InputError, InvalidOptionError
from .results import CareResult, LqeResult, LqrResult
from .statespace import as_arrays, matrix

__all__ = ["care", "lqr", "lqe"]

# python-control's solver names are accepted; plumb solves with its own methods
_METHODS = {None: "sign", "sign": "sign", "schur": "schur", "slycot": "sign", "scipy": "sign"}


def _method(method: Optional[str]) -> str:
    if method not in _METHODS:
        raise InvalidOptionError(
            f"Unknown method {method!r}: plumb's are 'sign' (default) and 'schur' "
            "(python-control's 'slycot' and 'scipy' are accepted and solved by 'sign')"
        )
    return _METHODS[method]


def _square(x: np.ndarray, name: str, n: int) -> None:
    if x.shape != (n, n):
        raise DimensionError(
            f"{name} must be a square {n}x{n} matrix, found {x.shape[0]}x{x.shape[1]}"
        )


def care(
    A: Any,
    B: Any,
    Q: Any,
    R: Any = None,
    S: Any = None,
    E: Any = None,
    stabilizing: bool = True,
    method: Optional[str] = None,
) -> CareResult:
    """Continuous-time algebraic Riccati equation (python-control's ``care``).

    Solves ``A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q = 0`` for the stabilising X
    (``stabilizing=False``: the anti-stabilising one) and returns ``(X, L, G)``: X, the
    closed-loop eigenvalues L (of the pencil ``(A - B G, E)``) and the gain
    ``G = R^-1 (B'XE + S')``. R defaults to the identity, S to zero, E to the identity
    (an invertible E is reduced to the standard equation in ``E'XE``).

    plumb solves by the matrix sign function (``method='sign'``, default; Roberts 1980,
    Byers 1987, Gardiner-Laub 1986) or the ordered Schur form (``'schur'``, Laub 1979), after
    symplectic balancing (Benner 2000), refined by Newton's method (Kleinman 1968). The result
    carries ``residual``, the scale-free residual
    ``||A'X + XA - XGX + Q||_F / (||Q||_F + 2||A'X||_F + ||XGX||_F)`` of the equation solved,
    and ``method``, ``sign_steps``, ``refine_steps``, ``axis_distance``. Errors:
    `DimensionError`, `NonFiniteError`, `NotSymmetricError` (Q, R), `NoStabilisingSolutionError`.
    """
    solver = _method(method)
    a = matrix(A, "A")
    n = a.shape[0]
    _square(a, "A", n)
    b = matrix(B, "B")
    if b.shape[0] != n:
        if b.shape == (1, n) and n > 1 and np.ndim(B) == 1:
            b = b.T
        else:
            raise DimensionError(f"B must have {n} rows (as A), found {b.shape[0]}x{b.shape[1]}")
    m = b.shape[1]
    q = matrix(Q, "Q")
    _square(q, "Q", n)
    r = np.eye(m) if R is None else matrix(R, "R")
    _square(r, "R", m)
    s = None if S is None else matrix(S, "S")
    if s is not None and s.shape != (n, m):
        if s.shape == (1, n) and m == 1:
            s = s.T
        else:
            raise DimensionError(f"S must be {n}x{m}, found {s.shape[0]}x{s.shape[1]}")
    e = None if E is None else matrix(E, "E")
    if e is not None:
        _square(e, "E", n)
    X, L, G, certificate = _plumb.care(a, b, q, r, s, e, bool(stabilizing), solver)
    return CareResult.of((X, L, G), certificate)


def _is_system(x: Any) -> bool:
    if hasattr(x, "num") and hasattr(x, "den"):
        raise InvalidOptionError(
            "LTI system must be in state space form: a transfer function has no states for Q"
        )
    return hasattr(x, "A")


def lqr(*args: Any, **kwargs: Any) -> LqrResult:
    """Linear-quadratic regulator (python-control's ``lqr``): ``K, S, E = lqr(A, B, Q, R[, N])``
    or ``lqr(sys, Q, R[, N])``.

    Minimises ``int x'Qx + u'Ru + 2x'Nu dt`` with ``u = -K x``: ``K = R^-1 (B'S + N')``, S the
    stabilising solution of ``A'S + SA - (SB + N) R^-1 (B'S + N') + Q = 0`` (Kalman 1960), E
    the eigenvalues of ``A - B K``. The result carries ``residual`` (scale-free). plumb's
    Riccati solver is the sign-function method of `care`. ``method`` accepts
    python-control's names; ``integral_action`` and discrete-time systems (``dlqr``) are not
    provided by plumb.
    """
    method = kwargs.pop("method", None)
    _method(method)
    if kwargs.pop("integral_action", None) is not None:
        raise InputError("lqr: integral_action is not provided by plumb (augment the system yourself)")
    if kwargs:
        raise TypeError(f"lqr: unrecognized keywords: {sorted(kwargs)}")
    if len(args) == 0:
        raise InvalidOptionError("lqr: not enough input arguments")
    if _is_system(args[0]):
        a, b, _, _ = as_arrays(args[0], "sys")
        rest = args[1:]
    else:
        if len(args) < 2:
            raise InvalidOptionError("lqr: not enough input arguments")
        a, b = matrix(args[0], "A"), matrix(args[1], "B")
        rest = args[2:]
    if len(rest) < 2:
        raise InvalidOptionError("lqr: not enough input arguments (Q and R are required)")
    if len(rest) > 3:
        raise InvalidOptionError("lqr: too many input arguments")
    n = a.shape[0]
    _square(a, "A", n)
    if b.shape[0] != n:
        raise DimensionError(f"Incompatible dimensions: B must have {n} rows (as A), found {b.shape[0]}")
    m = b.shape[1]
    q, r = matrix(rest[0], "Q"), matrix(rest[1], "R")
    if q.shape != (n, n):
        raise DimensionError(f"Q must be a square {n}x{n} matrix, found {q.shape[0]}x{q.shape[1]}")
    _square(r, "R", m)
    nn = matrix(rest[2], "N") if len(rest) == 3 and rest[2] is not None else None
    if nn is not None and nn.shape != (n, m):
        raise DimensionError(f"N must be {n}x{m}, found {nn.shape[0]}x{nn.shape[1]}")
    K, S, E, certificate = _plumb.lqr(a, b, q, r, nn)
    return LqrResult.of((K, S, E), certificate)


def lqe(*args: Any, **kwargs: Any) -> LqeResult:
    """Kalman-Bucy filter gain (python-control's ``lqe``): ``L, P, E = lqe(A, G, C, QN, RN[, NN])``
    or ``lqe(sys, QN, RN[, NN])`` (G = sys.B).

    For ``x' = Ax + Bu + Gw``, ``y = Cx + Du + v`` with ``E[ww'] = QN``, ``E[vv'] = RN``,
    ``E[wv'] = NN``: ``L = (P C' + G NN) RN^-1``, P the stabilising solution of
    ``AP + PA' - (PC' + G NN) RN^-1 (CP + NN'G') + G QN G' = 0``, E the eigenvalues of
    ``A - L C``. The result carries ``residual`` (scale-free).
    """
    method = kwargs.pop("method", None)
    _method(method)
    if kwargs:
        raise TypeError(f"lqe: unrecognized keywords: {sorted(kwargs)}")
    if len(args) == 0:
        raise InvalidOptionError("lqe: not enough input arguments")
    if _is_system(args[0]):
        a, g, c, _ = as_arrays(args[0], "sys")
        rest = args[1:]
    else:
        if len(args) < 3:
            raise InvalidOptionError("lqe: not enough input arguments")
        a, g, c = matrix(args[0], "A"), matrix(args[1], "G"), matrix(args[2], "C")
        rest = args[3:]
    if len(rest) < 2 or len(rest) > 3:
        raise InvalidOptionError("lqe: not enough input arguments (expected QN, RN and optionally NN)")
    n = a.shape[0]
    _square(a, "A", n)
    if g.shape[0] != n:
        raise DimensionError(f"Incompatible dimensions: G must have {n} rows (as A), found {g.shape[0]}")
    if c.shape[1] != n:
        raise DimensionError(f"Incompatible dimensions: C must have {n} columns (as A), found {c.shape[1]}")
    qn, rn = matrix(rest[0], "QN"), matrix(rest[1], "RN")
    if qn.shape != (g.shape[1],) * 2 or rn.shape != (c.shape[0],) * 2:
        raise DimensionError(
            f"Incompatible dimensions: QN must be {g.shape[1]}x{g.shape[1]} and RN "
            f"{c.shape[0]}x{c.shape[0]}, found {qn.shape[0]}x{qn.shape[1]} and {rn.shape[0]}x{rn.shape[1]}"
        )
    nn = matrix(rest[2], "NN") if len(rest) == 3 and rest[2] is not None else None
    if nn is not None and nn.shape != (g.shape[1], c.shape[0]):
        raise DimensionError(f"NN must be {g.shape[1]}x{c.shape[0]}, found {nn.shape[0]}x{nn.shape[1]}")
    L, P, E, certificate = _plumb.lqe(a, g, c, qn, rn, nn)
    return LqeResult.of((L, P, E), certificate)
