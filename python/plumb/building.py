"""Buildings, their synchronised generalised plants and the uncertain shear building
(plumb's names; plumb-structure and plumb-sync).

The synchronised plant regulates ``z = [error_weight (I + alpha T) q; effort_weight u]``:
``T`` the drift operator (row j: q_j - q_(j-1)), ``I + alpha T`` the coupling of each floor's
displacement with its story's drift, so that the stories' drifts are driven to zero together
(the seed paper's synchronisation of inter-story drifts; docs/SEED.md). Units: masses kg,
stiffnesses N/m, forces in units of ``unit_newtons`` (MN by default), accelerations m/s^2.
"""

from __future__ import annotations

from typing import Any, List, Optional, Sequence

import numpy as np

from . import _plumb
from ._plumb import ShearBuilding
from .lti import lft
from .results import Result
from .statespace import as_arrays, make_system, matrix, vector

__all__ = [
    "ShearBuilding",
    "seed_building",
    "synchronised_plant",
    "SynchronisedPlant",
    "UncertainBuilding",
    "uncertain_building",
    "record",
    "el_centro",
    "read_at2",
    "shipped_records",
]


def seed_building() -> ShearBuilding:
    """The seed building (5 stories; masses, stiffnesses and the damping matrix printed in
    the seed paper, docs/SEED.md)."""
    return ShearBuilding.seed()


def default_sensor_floors(n: int) -> List[int]:
    """The seed's floors 1, 3, 5 for a 5-story building; otherwise every third floor from 1
    and the roof."""
    if n == 5:
        return [1, 3, 5]
    return sorted(set(range(1, n + 1, 3)) | {n})


def _alpha(alpha: Any) -> Any:
    if np.ndim(alpha) == 0:
        return float(alpha)
    a = np.asarray(alpha, dtype=float)
    return np.ascontiguousarray(a)


class SynchronisedPlant:
    """A building's synchronised generalised plant: ``P`` (inputs ``[a_g; sensor noises;
    f...; u]``, outputs ``[z; y]``), ``nmeas``, ``ncon``, and ``physical`` (the same inputs,
    outputs ``[displacements; velocities; absolute accelerations; drifts; forces; y]``, named),
    whose lower LFT with a controller designed on P gives the controlled building's
    responses (`closed_loop`)."""

    def __init__(self, d: dict, building: ShearBuilding) -> None:
        self.P = make_system(d["P"])
        self.physical = make_system(d["physical"])
        self.nmeas = d["nmeas"]
        self.ncon = d["ncon"]
        self.building = building
        self.input_names = list(d["P"]["input_names"])
        self.output_names = list(d["P"]["output_names"])
        self.physical_output_names = list(d["physical"]["output_names"])

    def closed_loop(self, K: Any = None) -> Any:
        """The physical closed loop with controller K (u = K y), or the uncontrolled
        building (K None): inputs ``[a_g; noises; f...]``, the physical outputs."""
        if K is None:
            a, b, c, d = as_arrays(self.physical)
            keep_in = b.shape[1] - self.ncon
            keep_out = c.shape[0] - self.nmeas
            return make_system((a, b[:, :keep_in], c[:keep_out], d[:keep_out, :keep_in]))
        return lft(self.physical, K, self.nmeas, self.ncon)

    def __repr__(self) -> str:
        return (
            f"SynchronisedPlant({self.building.nfloors} floors, nmeas={self.nmeas}, "
            f"ncon={self.ncon}, inputs={self.input_names})"
        )


def synchronised_plant(
    building: Optional[ShearBuilding] = None,
    *,
    alpha: Any = 1.0,
    error_weight: float = 100.0,
    effort_weight: float = 1.0,
    sensor_floors: Optional[Sequence[int]] = None,
    noise_gain: float = 0.01,
    unit_newtons: float = 1e6,
    unmodelled: Any = None,
) -> SynchronisedPlant:
    """The synchronised generalised plant of ``building`` (default: the seed building) with
    actuators in every story and absolute-acceleration sensors at ``sensor_floors``
    (`default_sensor_floors`): ``z = [error_weight (I + alpha T) q; effort_weight u]``
    (``alpha = 0``: the plain design's displacements; a number, one value per story, or an
    n x n matrix). ``unmodelled`` (2n x nf) adds the robust designs' unmodelled input f
    acting through those columns of B1. Design with ``hinfsyn(sp.P, sp.nmeas, sp.ncon)``."""
    b = building if building is not None else seed_building()
    floors = list(sensor_floors) if sensor_floors is not None else default_sensor_floors(b.nfloors)
    bf = None if unmodelled is None else matrix(unmodelled, "unmodelled")
    if bf is not None and bf.shape[0] == 1 and bf.shape[1] == 2 * b.nfloors:
        bf = bf.T
    d = _plumb.synchronised_plant(
        b, floors, _alpha(alpha), float(error_weight), float(effort_weight),
        float(noise_gain), float(unit_newtons), bf,
    )
    return SynchronisedPlant(d, b)


class UncertainBuilding:
    """The shear building with story stiffness ``k_i (1 + r_k delta)`` and floor mass
    ``m_i (1 + r_m delta)``, ``|delta| <= 1``, as a linear fractional transformation of its
    synchronised generalised plant (plumb-structure's ``UncertainModel``, checked against
    directly built buildings): ``plant`` has inputs ``[w_delta; w; u]`` and outputs
    ``[z_delta; z; y]``, ``ndelta`` real scalar parameters (``blocks``), ``nmeas``, ``ncon``.
    """

    def __init__(self, native: Any) -> None:
        self._n = native
        self.plant = make_system(native.plant)
        self.ndelta = native.ndelta
        self.nmeas = native.nmeas
        self.ncon = native.ncon
        self.parameters = list(native.parameters)
        self.blocks = self.ndelta

    def nominal(self) -> Any:
        """The nominal generalised plant (delta = 0)."""
        return make_system(self._n.nominal())

    def uncertainty_loop(self, K: Any) -> Any:
        """The loop w_delta -> z_delta with controller K (what `robstab` analyses)."""
        return make_system(self._n.uncertainty_loop(as_arrays(K, "K")))

    def perturbed_plant(self, delta: Any) -> Any:
        """The generalised plant at parameter values delta (relative, |delta| <= 1 in the
        box), through the LFT."""
        return make_system(self._n.perturbed_plant(vector(delta, "delta", self.ndelta)))

    def direct_plant(self, delta: Any) -> Any:
        """The generalised plant of the building built directly at delta (not through the
        LFT)."""
        return make_system(self._n.direct_plant(vector(delta, "delta", self.ndelta)))

    def robstab(self, K: Any, **kwargs: Any) -> Result:
        """`plumb.robstab` of the uncertainty loop with K."""
        from .robust import robstab

        return robstab(self.uncertainty_loop(K), self.ndelta, **kwargs)

    def musyn(self, **kwargs: Any) -> Result:
        """`plumb.musyn` on this plant (the uncertainty channel of ``ndelta`` real
        parameters)."""
        from .robust import musyn

        return musyn(self.plant, self.ndelta, self.nmeas, self.ncon, **kwargs)

    def __repr__(self) -> str:
        return repr(self._n)


def uncertain_building(
    building: Optional[ShearBuilding] = None,
    *,
    stiffness: float = 0.2,
    mass: float = 0.1,
    alpha: Any = 1.0,
    error_weight: float = 100.0,
    effort_weight: float = 1.0,
    sensor_floors: Optional[Sequence[int]] = None,
    noise_gain: float = 0.01,
    unit_newtons: float = 1e6,
) -> UncertainBuilding:
    """The uncertain shear building (default: the seed building with story stiffness +-20 %
    and floor mass +-10 %) with the synchronised regulated outputs of `synchronised_plant`."""
    b = building if building is not None else seed_building()
    floors = list(sensor_floors) if sensor_floors is not None else default_sensor_floors(b.nfloors)
    native = _plumb.UncertainBuilding(
        b, floors, float(stiffness), float(mass), _alpha(alpha), float(error_weight),
        float(effort_weight), float(noise_gain), float(unit_newtons),
    )
    return UncertainBuilding(native)


def _record(d: dict) -> Result:
    acc = d["accel_mps2"]
    return Result(name=d["name"], dt=d["dt"], accel_mps2=acc, pga_mps2=d["pga_mps2"],
                  time=np.arange(acc.shape[0]) * d["dt"])


def shipped_records() -> List[str]:
    """Names of the ground-motion records plumb ships (records/README.md: PEER NGA AT2
    files, provenance there)."""
    return list(_plumb.shipped_records())


def record(name: str = "RSN6_IMPVALL_ELC180.AT2") -> Result:
    """A shipped record: ``name``, ``dt`` (s), ``accel_mps2``, ``time``, ``pga_mps2``."""
    return _record(_plumb.shipped_record(name))


def el_centro() -> Result:
    """El Centro 1940 N-S (Imperial Valley, array #9, 180; 5372 samples at 0.01 s, PGA
    0.2808 g), the seed study's record."""
    return record("RSN6_IMPVALL_ELC180.AT2")


def read_at2(path: str) -> Result:
    """A PEER AT2 record from a file (accelerations converted to m/s^2)."""
    return _record(_plumb.read_at2(str(path)))
