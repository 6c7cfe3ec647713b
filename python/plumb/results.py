"""Results that unpack as python-control's return values and carry plumb's certificate.

A `Certified` result is a tuple (``X, L, G = plumb.care(...)`` works as with python-control)
whose attributes hold what plumb verified: residuals, the level and its bracket, the
independently computed closed-loop norm. `NormValue` is a float with the same idea.
"""

from __future__ import annotations

from typing import Any, Dict, Tuple

__all__ = ["Certified", "CareResult", "LqrResult", "LqeResult", "HinfsynResult",
           "HinfNormResult", "MuBoundsResult", "NormValue", "Result"]


class Certified(tuple):
    """A tuple of return values with the certificate as attributes (`certificate()` lists
    them)."""

    _fields: Tuple[str, ...] = ()

    def __new__(cls, values: Tuple[Any, ...], **certificate: Any) -> "Certified":
        obj = super().__new__(cls, values)
        obj.__dict__.update(certificate)
        return obj

    @classmethod
    def of(cls, values: Tuple[Any, ...], certificate: Dict[str, Any]) -> "Certified":
        """The result of ``values`` whose attributes are the dict ``certificate`` itself (the
        extension module's, taken over without a copy)."""
        obj = tuple.__new__(cls, values)
        obj.__dict__ = certificate
        return obj

    def certificate(self) -> Dict[str, Any]:
        """The certificate's attributes as a dict."""
        return dict(self.__dict__)

    def __repr__(self) -> str:
        name = type(self).__name__
        cert = ", ".join(
            f"{k}={v!r}" for k, v in self.__dict__.items() if isinstance(v, (int, float, bool, str))
        )
        return f"{name}({', '.join(self._fields)}; {cert})"


class CareResult(Certified):
    """``(X, L, G)`` of `plumb.care`; attributes ``residual`` (scale-free, of the equation
    solved), ``method``, ``sign_steps``, ``refine_steps``, ``axis_distance``, ``stabilizing``."""

    _fields = ("X", "L", "G")


class LqrResult(Certified):
    """``(K, S, E)`` of `plumb.lqr`; attribute ``residual``."""

    _fields = ("K", "S", "E")


class LqeResult(Certified):
    """``(L, P, E)`` of `plumb.lqe`; attribute ``residual``."""

    _fields = ("L", "P", "E")


class HinfsynResult(Certified):
    """``(K, CL, gam, rcond)`` of `plumb.hinfsyn`.

    ``gam`` is the level the controller was built for (``level``); ``gamma_opt`` the
    smallest certified level (a controller with verified closed-loop norm at most
    ``gamma_opt (1 + norm_slack)`` exists); ``achieved_norm`` the closed-loop H-infinity norm
    of the returned controller, computed independently of the Riccati conditions
    (Bruinsma-Steinbuch), ``<= level (1 + norm_slack)``; ``bracket`` the final bracket of the
    gamma iteration (a level failing the Riccati conditions, gamma_opt). ``rcond`` holds the
    scale-free residuals of the X and Y Riccati equations at the last feasible level of the
    search (plumb does not form SLICOT SB10AD's four reciprocal condition numbers).
    """

    _fields = ("K", "CL", "gam", "rcond")


class HinfNormResult(Certified):
    """``(gpeak, fpeak)`` of `plumb.hinfnorm` (MATLAB's ``[ninf, fpeak] = hinfnorm(sys)``);
    attributes ``lower`` and ``upper`` bound the norm (``lower`` is ``gpeak``, attained at
    ``fpeak``), ``rel_tol``, ``stable``."""

    _fields = ("gpeak", "fpeak")


class MuBoundsResult(Certified):
    """``(upper, lower)`` bounds on the structured singular value; attributes
    ``complex_upper``, ``d``, ``g`` (the scalings of the upper bound)."""

    _fields = ("upper", "lower")


class NormValue(float):
    """A norm as a float, with ``lower`` / ``upper`` bounds and ``stable`` as attributes."""

    def __new__(cls, value: float, **certificate: Any) -> "NormValue":
        obj = super().__new__(cls, value)
        obj.__dict__.update(certificate)
        return obj


class Result:
    """A plain record of named results (plumb's own functions: musyn, robstab, lsim_batch)."""

    def __init__(self, **fields: Any) -> None:
        self.__dict__.update(fields)

    def __repr__(self) -> str:
        items = ", ".join(
            f"{k}={v!r}" for k, v in self.__dict__.items() if isinstance(v, (int, float, bool, str))
        )
        return f"{type(self).__name__}({items})"
