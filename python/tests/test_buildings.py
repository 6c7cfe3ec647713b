"""The seed building, its synchronised plant, the uncertain shear building, mu analysis and
synthesis, the shipped records and experiment files, from Python."""

import math
import pathlib

import numpy as np
import pytest

import plumb
from conftest import sigma_max_sweep

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_seed_building_frequencies_against_numpy():
    b = plumb.seed_building()
    assert b.nfloors == 5
    # sqrt of the generalised eigenvalues of (K, M), by numpy
    w = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(b.mass, b.stiffness)).real))
    np.testing.assert_allclose(b.natural_frequencies(), w, rtol=1e-10)


def test_custom_building_and_input_errors():
    b = plumb.ShearBuilding([1e5, 1e5], [2e7, 2e7], damping_ratio=[0.05])
    assert b.nfloors == 2
    with pytest.raises(plumb.InputError, match="masses"):
        plumb.ShearBuilding([1e5, -1.0], [2e7, 2e7])
    with pytest.raises(plumb.NonFiniteError, match="stiffnesses"):
        plumb.ShearBuilding([1e5, 1e5], [2e7, math.nan])


def test_synchronised_plant_partition_and_design(seed_plant):
    sp = seed_plant
    assert (sp.nmeas, sp.ncon) == (3, 5)
    assert sp.P.ninputs == 1 + 3 + 5 and sp.P.noutputs == 10 + 3
    res = plumb.hinfsyn(sp.P, sp.nmeas, sp.ncon)
    assert res.certified and res.gamma_opt <= res.level <= 1.25 * res.gamma_opt
    # the physical closed loop is stable and its drifts are in the outputs
    cl = sp.closed_loop(res[0])
    assert plumb.StateSpace(cl).is_stable()
    names = sp.physical_output_names
    assert "drift_story1" in names and "acc_abs_floor5" in names


def test_uncertain_building_lft_against_direct_build():
    ub = plumb.uncertain_building()
    assert ub.ndelta == 10 and (ub.nmeas, ub.ncon) == (3, 5)
    rng = np.random.default_rng(3)
    delta = rng.uniform(-1, 1, ub.ndelta)
    via_lft = ub.perturbed_plant(delta)
    direct = ub.direct_plant(delta)
    for w in (0.0, 5.0, 30.0):
        g1, g2 = via_lft(1j * w), direct(1j * w)
        assert np.abs(g1 - g2).max() <= 1e-9 * np.abs(g2).max()


def test_robstab_and_a_short_dk_iteration():
    ub = plumb.uncertain_building()
    mu = ub.musyn(max_iter=2)
    assert len(mu.history) >= 1 and mu.K.nstates > 0
    rs = ub.robstab(mu.K)
    assert rs.margin_lower <= rs.margin_upper * (1 + 1e-9)
    if rs.destabilising is not None:
        # the destabilising parameters applied to the directly built building put a pole
        # on the axis: the loop there is (nearly) marginally stable
        d = rs.destabilising.parameters
        cl = plumb.lft(ub.direct_plant(d), mu.K, ub.nmeas, ub.ncon)
        assert np.max(plumb.poles(cl).real) > -1e-3 * np.abs(plumb.poles(cl)).max()


def test_records():
    assert "RSN6_IMPVALL_ELC180.AT2" in plumb.shipped_records()
    r = plumb.el_centro()
    # records/README.md: 5372 samples at 0.01 s, PGA 0.2808 g
    assert r.accel_mps2.shape == (5372,) and r.dt == 0.01
    assert r.pga_mps2 / 9.80665 == pytest.approx(0.2808, abs=5e-5)
    r2 = plumb.read_at2(REPO / "records" / "RSN6_IMPVALL_ELC180.AT2")
    np.testing.assert_array_equal(r2.accel_mps2, r.accel_mps2)


@pytest.mark.skipif(not (REPO / "benches" / "peers" / "study.toml").exists(), reason="needs the repository")
def test_experiment_returns_the_summary(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    s = plumb.experiment(REPO / "benches" / "peers" / "study.toml", out=tmp_path / "study")
    assert s["experiment"] == "study"
    assert pathlib.Path(s.out_dir) == tmp_path / "study"
    assert (tmp_path / "study" / "summary.json").exists()
    names = {c["name"]: c for c in s["controllers"]}
    hs = names["hinf-sync"]
    # the same design as plumb.hinfsyn on the synchronised plant
    res = plumb.hinfsyn(plumb.synchronised_plant().P, 3, 5)
    assert hs["gamma_opt"] == pytest.approx(res.gamma_opt, rel=1e-12)
    assert hs["achieved_hinf_norm"] <= hs["gamma"] * (1 + 1e-6)
