"""plumb against python-control + slycot and SciPy on the same problems. Where the peers are
right plumb agrees with them; where slycot is wrong (its H-infinity controllers on the seed
plant miss the gamma it reports) the independent closed-loop norm says so."""

import numpy as np
import pytest

import plumb
from conftest import needs_control, needs_scipy, needs_slycot, sigma_max_sweep


def random_lqr(n, m, seed):
    """A Gaussian with spectral radius about 1, B Gaussian, Q = I, R = I (the family of
    benches/peers/python_api.py)."""
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, n)) / np.sqrt(n), rng.standard_normal((n, m)), np.eye(n), np.eye(m)


def residual(A, B, Q, R, X):
    """||A'X + XA - XBR^-1B'X + Q||_F / (||Q||_F + 2||A'X||_F + ||XGX||_F)."""
    G = B @ np.linalg.solve(R, B.T)
    r = A.T @ X + X @ A - X @ G @ X + Q
    return np.linalg.norm(r) / (np.linalg.norm(Q) + 2 * np.linalg.norm(A.T @ X) + np.linalg.norm(X @ G @ X))


@needs_scipy
@pytest.mark.parametrize("n", [2, 10, 50])
def test_care_against_scipy(n):
    import scipy.linalg

    A, B, Q, R = random_lqr(n, max(2, n // 10), n)
    X, L, G = res = plumb.care(A, B, Q, R)
    Xs = scipy.linalg.solve_continuous_are(A, B, Q, R)
    rp, rs = residual(A, B, Q, R, X), residual(A, B, Q, R, Xs)
    # observed: residuals 1e-11 and 1.2e-11 at n = 50, X agreeing to 1.7e-10 (100x margins)
    assert rp < 1e-9 and rp <= 10 * rs
    assert res.residual == pytest.approx(rp, rel=0.5, abs=1e-15)
    assert np.linalg.norm(X - Xs) / np.linalg.norm(Xs) < 2e-8
    assert np.all(np.linalg.eigvals(A - B @ G).real < 0)


@needs_scipy
def test_care_refuses_what_scipy_gets_wrong():
    # A Gaussian of spectral radius ~7 with two inputs: the stabilising X is of size ~1e13 and
    # U1 singular to 1e-14; scipy returns an X that does not stabilise (and a residual of 1e-3),
    # plumb says there is no stabilising solution it can compute
    import scipy.linalg

    rng = np.random.default_rng(50)
    A, B = rng.standard_normal((50, 50)), rng.standard_normal((50, 2))
    Xs = scipy.linalg.solve_continuous_are(A, B, np.eye(50), np.eye(2))
    assert np.linalg.eigvals(A - B @ B.T @ Xs).real.max() > 0
    with pytest.raises(plumb.NoStabilisingSolutionError, match="not a graph"):
        plumb.care(A, B, np.eye(50), np.eye(2))


@needs_slycot
def test_lqr_against_control_slycot():
    import control

    A, B, Q, R = random_lqr(8, 3, 3)
    K, S, E = plumb.lqr(A, B, Q, R)
    Kc, Sc, Ec = control.lqr(A, B, Q, R, method="slycot")
    np.testing.assert_allclose(K, Kc, rtol=1e-8, atol=1e-10)
    # E: plumb's are the eigenvalues of A - B K; slycot's (SB02MD's) agree to 3.5e-8 only
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(np.linalg.eigvals(A - B @ K)), rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(Ec), rtol=1e-6)


@needs_slycot
def test_hinfsyn_where_slycot_is_right():
    # a random plant where SB10AD's controller does achieve its gamma: both optima agree to
    # plumb's rel_tol (1e-4) and SLICOT's own tolerance
    import control

    np.random.seed(11)  # control.rss draws from numpy's global generator
    while True:
        g = control.rss(4, 1, 1)
        if np.all(g.poles().real < -0.05):
            break
    # mixed sensitivity-like plant: z = [x-weight; u], y = G x + w2
    n = 4
    A = g.A
    B1 = np.hstack([g.B, np.zeros((n, 1))])
    B2 = g.B
    C1 = np.vstack([g.C, np.zeros((1, n))])
    C2 = g.C
    P = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                   np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]))
    K, CL, gam, _ = res = plumb.hinfsyn(P, 1, 1, conditioning=False)
    Kc, CLc, gamc, _ = control.hinfsyn(P, 1, 1)
    achieved_c = plumb.hinfnorm(CLc).lower
    if achieved_c <= gamc * (1 + 1e-6):  # slycot right here
        assert res.gamma_opt <= gamc * (1 + 2e-4) + 1e-9
        assert res.gamma_opt >= achieved_c * (1 - 2e-4) - 1e-9 or res.gamma_opt >= gamc * (1 - 2e-4)
    assert res.achieved_norm <= gam * (1 + res.norm_slack)
    # the certificate (norm <= level (1 + norm_slack)) against an independent sweep; the
    # achieved norm itself is a lower bound within the verification's tolerance
    assert sigma_max_sweep(CL, np.logspace(-3, 3, 400)) <= gam * (1 + res.norm_slack)


@needs_slycot
def test_hinfsyn_seed_plant_slycot_misses_its_gamma(seed_plant):
    # the seed's synchronised plant: SB10AD (python-control) reports a gamma below plumb's
    # verified optimum, but its own controller's closed loop is far above it
    import control

    sp = seed_plant
    K, CL, gam, _ = res = plumb.hinfsyn(sp.P, sp.nmeas, sp.ncon)
    assert res.certified and res.level <= 1.25 * res.gamma_opt
    Kc, CLc, gamc, _ = control.hinfsyn(sp.P, sp.nmeas, sp.ncon)
    achieved_c = plumb.hinfnorm(CLc)
    assert gamc < res.gamma_opt  # the reported level
    assert achieved_c.lower > 2 * gamc  # ... is missed by a factor of about 4
    # plumb's certificate, checked by an independent sweep around the closed loop's peak
    w = np.concatenate([np.logspace(-1, 3, 3000), [res.peak_frequency]])
    assert sigma_max_sweep(CL, w) <= gam * (1 + res.norm_slack)
    assert res.achieved_norm <= gam * (1 + res.norm_slack)


@needs_slycot
def test_h2syn_against_control_slycot(seed_plant):
    import control

    sp = seed_plant
    K = plumb.h2syn(sp.P, sp.nmeas, sp.ncon)
    Kc = control.h2syn(sp.P, sp.nmeas, sp.ncon)
    cl_c = plumb.lft(sp.P, Kc, sp.nmeas, sp.ncon)
    # the same optimum: the closed-loop H2 norms agree (realisations may differ)
    assert K.h2_norm == pytest.approx(plumb.norm(cl_c, 2), rel=1e-6)
    assert K.h2_norm == pytest.approx(K.h2_norm_formula, rel=1e-8)


@needs_slycot
def test_balred_against_control_slycot():
    import control

    np.random.seed(5)
    while True:
        g = control.rss(8, 2, 2)
        if np.all(g.poles().real < -1e-2):
            break
    for method in ("truncate", "matchdc"):
        r = plumb.balred(g, 4, method=method)
        rc = control.balred(g, 4, method=method)
        for w in (0.0, 0.3, 1.0, 7.0):
            np.testing.assert_allclose(r(1j * w), rc(1j * w), rtol=1e-6, atol=1e-9)


@needs_control
@pytest.mark.parametrize("method", ["zoh", "foh", "tustin"])
def test_c2d_against_control(method):
    import control

    np.random.seed(3)
    g = control.rss(5, 2, 3)
    d = plumb.c2d(g, 0.05, method)
    dc = control.c2d(g, 0.05, method)
    np.testing.assert_allclose(d.A, dc.A, rtol=1e-10, atol=1e-12)
    if method == "tustin":
        # another realisation of the same transfer function (plumb splits the scaling between
        # B and C): compare the frequency responses on the unit circle
        for th in (0.1, 0.7, 2.0):
            z = np.exp(1j * th)
            np.testing.assert_allclose(d(z), dc(z), rtol=1e-10, atol=1e-12)
        return
    for k, kc in zip((d.B, d.C, d.D), (dc.B, dc.C, dc.D)):
        np.testing.assert_allclose(k, kc, rtol=1e-10, atol=1e-12)


@needs_control
def test_forced_response_seed_closed_loop_against_control(seed_plant):
    import control

    sp = seed_plant
    K = plumb.hinfsyn(sp.P, sp.nmeas, sp.ncon)[0]
    cl = sp.closed_loop(K)
    rec = plumb.el_centro()
    u = np.zeros((cl.ninputs, rec.accel_mps2.shape[0]))
    u[0] = rec.accel_mps2
    t, y = plumb.forced_response(cl, rec.time, u)
    tc, yc = control.forced_response(cl, rec.time, u)
    scale = np.abs(yc).max(axis=1, keepdims=True)
    # both are the exact FOH recursion; they differ by rounding, amplified by the data's
    # conditioning (4e-11 of the peak on this loop, benches/results/compare.md)
    assert np.max(np.abs(y - yc) / scale) < 1e-8


@needs_slycot
def test_hinfnorm_against_ab13dd(seed_plant):
    import slycot

    sp = seed_plant
    K = plumb.hinfsyn(sp.P, sp.nmeas, sp.ncon)[0]
    cl = plumb.lft(sp.P, K, sp.nmeas, sp.ncon)
    h = plumb.hinfnorm(cl)
    n = cl.nstates
    gpeak, _ = slycot.ab13dd("C", "I", "S", "D", n, cl.ninputs, cl.noutputs,
                             cl.A, np.eye(n), cl.B, cl.C, cl.D)
    assert h.lower == pytest.approx(gpeak, rel=1e-6)
