"""plumb's functions against closed forms (each with its derivation in a line)."""

import math

import numpy as np
import pytest

import plumb

S3 = math.sqrt(3.0)


def test_care_double_integrator():
    # x'' = u, Q = I, R = 1: X = [[sqrt 3, 1], [1, sqrt 3]], G = B'X = [1, sqrt 3],
    # closed-loop poles (-sqrt 3 +- j) / 2
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    X, L, G = res = plumb.care(A, B, np.eye(2))
    np.testing.assert_allclose(X, [[S3, 1.0], [1.0, S3]], rtol=1e-12)
    np.testing.assert_allclose(G, [[1.0, S3]], rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(L), np.sort_complex([(-S3 + 1j) / 2, (-S3 - 1j) / 2]), atol=1e-12)
    assert res.residual < 1e-14  # scale-free, rounding level
    assert res.stabilizing and res.method in ("sign", "schur")


@pytest.mark.parametrize("method", ["sign", "schur"])
def test_care_scalar_both_solutions(method):
    # a x^2 ... : 2 a X - X^2 b^2 / r + q = 0, X = r (a +- sqrt(a^2 + b^2 q / r)) / b^2;
    # the stabilising root has a - b^2 X / r = -sqrt(a^2 + b^2 q / r) < 0
    a, b, q, r = 2.0, 3.0, 5.0, 7.0
    root = math.sqrt(a * a + b * b * q / r)
    X, L, G = plumb.care(a, b, q, r, method=method)
    assert X[0, 0] == pytest.approx(r * (a + root) / b**2, rel=1e-13)
    assert L[0].real == pytest.approx(-root, rel=1e-13)
    Xa, La, Ga = plumb.care(a, b, q, r, stabilizing=False, method=method)
    assert Xa[0, 0] == pytest.approx(r * (a - root) / b**2, rel=1e-12)
    assert La[0].real == pytest.approx(root, rel=1e-12)


def test_care_descriptor_and_cross_term():
    # with invertible E: Y = E'XE solves the standard equation of (E^-1 A, E^-1 B); check the
    # generalised residual A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q directly
    A = np.array([[-2.0, -1.0], [-1.0, -1.0]])
    B = np.array([[1.0], [0.0]])
    Q = np.array([[0.0, 0.0], [0.0, 1.0]])
    R = np.array([[1.0]])
    S = np.array([[1.0], [0.0]])
    E = np.array([[2.0, 1.0], [1.0, 2.0]])
    X, L, G = plumb.care(A, B, Q, R, S, E)
    Gref = np.linalg.solve(R, B.T @ X @ E + S.T)
    np.testing.assert_allclose(G, Gref, atol=1e-13)
    M = A.T @ X @ E + E.T @ X @ A - (E.T @ X @ B + S) @ Gref + Q
    assert np.abs(M).max() < 1e-13
    # L: eigenvalues of the pencil (A - B G, E)
    lam = np.linalg.eigvals(np.linalg.solve(E, A - B @ G))
    np.testing.assert_allclose(np.sort_complex(L), np.sort_complex(lam), atol=1e-12)
    assert all(L.real < 0)


def test_lqr_and_lqe_duality():
    # LQR of x'' = u (Q = I, R = 1): K = [1, sqrt 3]; the Kalman filter of the dual system
    # (A', C' = B, G = I) has L = K'
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K, S, E = res = plumb.lqr(A, B, np.eye(2), 1.0)
    np.testing.assert_allclose(K, [[1.0, S3]], rtol=1e-12)
    assert res.residual < 1e-14
    L, P, E2 = plumb.lqe(A.T, np.eye(2), B.T, np.eye(2), np.eye(1))
    np.testing.assert_allclose(L, K.T, rtol=1e-12)
    np.testing.assert_allclose(P, S, rtol=1e-12)


def test_hinfsyn_gamma_opt_one_plus_sqrt3():
    # x' = x + w1 + u, z = [x; u], y = x + w2: gamma_opt = 1 + sqrt 3 (plumb-synthesis's
    # documented closed form); the level is certified on the closed loop
    P = plumb.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                 [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    K, CL, gam, rcond = res = plumb.hinfsyn(P, 1, 1)
    exact = 1.0 + S3
    assert exact * (1 - 1e-9) <= res.gamma_opt <= exact * (1 + 2 * res.rel_tol)
    assert gam == res.level >= res.gamma_opt
    assert res.closed_loop_stable and res.certified
    assert res.achieved_norm <= gam * (1 + res.norm_slack)
    # the achieved norm is the closed loop's, by an independent frequency sweep
    from conftest import sigma_max_sweep

    sweep = sigma_max_sweep(CL, np.logspace(-3, 3, 2000))
    assert sweep <= gam * (1 + res.norm_slack)
    # the achieved norm is within the verification's tolerance of the sweep's peak (the grid
    # resolves the peak to 1e-3)
    assert res.achieved_norm * (1 - 1e-3) <= sweep <= res.achieved_norm * (1 + 1e-6)


def test_hinfsyn_fixed_level_and_infeasible():
    P = plumb.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                 [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    res = plumb.hinfsyn(P, 1, 1, gamma=3.0)
    assert res.level == 3.0 and res.achieved_norm <= 3.0 * (1 + res.norm_slack)
    with pytest.raises(plumb.InfeasibleError, match="infeasible"):
        plumb.hinfsyn(P, 1, 1, gamma=2.0)  # below 1 + sqrt 3


def test_h2syn_scalar():
    # python-control's h2syn case: x' = -x + w + u, z = x + u, y = x + w: X2 = Y2 = 0 and the
    # closed loop is exactly zero (the controller cancels w), K = -1 / (s + 3)
    P = plumb.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    K = plumb.h2syn(P, 1, 1)
    np.testing.assert_allclose([K.A[0, 0], K.B[0, 0] * K.C[0, 0], K.D[0, 0]], [-3.0, -1.0, 0.0], atol=1e-12)
    assert K.h2_norm < 1e-7 and K.closed_loop_stable


def test_norms_first_and_second_order():
    # ||k/(s+a)||_inf = k/a at w = 0, ||k/(s+a)||_2 = k / sqrt(2a);
    # ||wn^2/(s^2 + 2 zeta wn s + wn^2)||_inf = 1 / (2 zeta sqrt(1 - zeta^2)), ||.||_2^2 = wn / (4 zeta)
    k, a = 3.0, 2.0
    g = plumb.ss([[-a]], [[1.0]], [[k]], [[0.0]])
    gpeak, fpeak = h = plumb.hinfnorm(g)
    assert gpeak == pytest.approx(k / a, rel=1e-12) and h.lower <= k / a * (1 + 1e-12) <= h.upper * (1 + 1e-12)
    # a first-order roll-off is not flat: the upper bound is the level test's proof
    assert h.upper_basis == "level_test"
    assert plumb.norm(g, 2) == pytest.approx(k / math.sqrt(2 * a), rel=1e-12)
    zeta, wn = 0.05, 7.0
    g2 = plumb.ss([[0.0, 1.0], [-wn**2, -2 * zeta * wn]], [[0.0], [wn**2]], [[1.0, 0.0]], [[0.0]])
    ninf = plumb.norm(g2, "inf")
    exact = 1 / (2 * zeta * math.sqrt(1 - zeta**2))
    assert ninf == pytest.approx(exact, rel=1e-9) and ninf.lower <= exact * (1 + 1e-12) <= ninf.upper * (1 + 1e-9)
    assert plumb.norm(g2, 2) == pytest.approx(math.sqrt(wn / (4 * zeta)), rel=1e-11)
    # unstable: infinite, with a warning
    with pytest.warns(plumb.PlumbWarning):
        assert plumb.norm(plumb.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]), np.inf) == math.inf


def test_c2d_scalar_closed_forms():
    # x' = -a x + u: ZOH Phi = e^{-a dt}, Gamma = (1 - e^{-a dt}) / a; Tustin
    # Phi = (1 - a dt/2) / (1 + a dt/2)
    a, dt = 2.0, 0.1
    g = plumb.ss([[-a]], [[1.0]], [[1.0]], [[0.0]])
    d = plumb.c2d(g, dt)
    assert d.A[0, 0] == pytest.approx(math.exp(-a * dt), rel=1e-14)
    assert d.B[0, 0] == pytest.approx((1 - math.exp(-a * dt)) / a, rel=1e-13)
    assert d.dt == dt
    t = plumb.c2d(g, dt, "tustin")
    assert t.A[0, 0] == pytest.approx((1 - a * dt / 2) / (1 + a * dt / 2), rel=1e-14)


def test_forced_response_ramp_is_exact():
    # x' = -x + u, y = x, u = t from rest: y = t - 1 + e^-t; a ramp is linear between samples,
    # so the first-order hold is exact even at a coarse step
    g = plumb.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    T = np.linspace(0, 10, 41)
    t, y = plumb.forced_response(g, T, T)
    np.testing.assert_allclose(y, T - 1 + np.exp(-T), atol=1e-13)
    # from X0 with zero input: y = x0 e^-t
    t, y = plumb.forced_response(g, T, 0.0, 2.0)
    np.testing.assert_allclose(y, 2.0 * np.exp(-T), atol=1e-13)


def test_lsim_batch_matches_single_runs_and_linearity():
    g = plumb.ss([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    dt = 0.01
    rng = np.random.default_rng(7)
    runs = [rng.standard_normal(n) for n in (500, 800, 300)]
    b = plumb.lsim_batch(g, runs, dt, keep_histories=True)
    for i, u in enumerate(runs):
        T = np.arange(u.shape[0]) * dt
        _, y = plumb.forced_response(g, T, u)
        np.testing.assert_allclose(b.histories[i][0], y, atol=1e-12 * np.abs(y).max())
        assert b.peaks[i][0] == pytest.approx(np.abs(y).max(), rel=1e-12)
        assert b.rms[i][0] == pytest.approx(np.sqrt(np.mean(y**2)), rel=1e-12)
    assert b.lengths == [500, 800, 300]


def test_balred_bound_and_optimality():
    # ||G - Gr||_inf <= 2 sum(discarded sigma) (Glover 1984), and >= sigma_(k+1) for any
    # order-k approximation; a sum of first-order modes has distinct Hankel singular values
    poles = [-1.0, -3.0, -10.0, -30.0, -100.0]
    A = np.diag(poles)
    B = np.ones((5, 1))
    C = np.array([[1.0, 2.0, 1.5, 3.0, 5.0]])
    g = plumb.ss(A, B, C, np.zeros((1, 1)))
    hsv = plumb.hsvd(g)
    assert np.all(np.diff(hsv) < 0)
    for method in ("truncate", "matchdc"):
        r = plumb.balred(g, 2, method=method)
        assert r.nstates == 2
        err = plumb.ss(
            np.block([[A, np.zeros((5, 2))], [np.zeros((2, 5)), r.A]]),
            np.vstack([B, r.B]),
            np.hstack([C, -r.C]),
            -r.D,
        )
        h = plumb.hinfnorm(err)
        # the true error norm lies in [lower, upper]; the bound is tight on this system (all
        # residues of one sign), so compare each end with the side it can refute
        assert h.upper >= hsv[2] * (1 - 1e-9)
        assert h.lower <= r.error_bound * (1 + 1e-9)
        assert r.error_bound == pytest.approx(2 * hsv[2:].sum(), rel=1e-12)


def test_mu_bounds_closed_forms():
    # complex scalar blocks: mu(diag(d)) = max |d_i|; mu of a rank-one u v^* = sum |u_i v_i|
    d = np.diag([0.5, -2.0, 1.0 + 1.0j])
    up, lo = plumb.mu_bounds(d, ["complex"] * 3)
    assert lo <= 2.0 * (1 + 1e-9) and up >= 2.0 * (1 - 1e-9)
    assert up == pytest.approx(2.0, rel=1e-6) and lo == pytest.approx(2.0, rel=1e-6)
    u = np.array([1.0, 2.0j, -0.5])
    v = np.array([0.3, 1.0, 2.0])
    m = np.outer(u, v.conj())
    up, lo = plumb.mu_bounds(m, ["complex"] * 3)
    exact = np.sum(np.abs(u * v))
    assert lo == pytest.approx(exact, rel=1e-6) and up == pytest.approx(exact, rel=1e-6)
    # a full block: mu = sigma_max
    f = np.array([[1.0, 2.0], [3.0, 4.0]])
    up, lo = plumb.mu_bounds(f, [(2, 2)])
    assert up == pytest.approx(np.linalg.svd(f, compute_uv=False)[0], rel=1e-9)


def test_robstab_one_real_parameter():
    # the loop M = k / (s + 1) closed by a real delta: pole at -1 + k delta, marginal at
    # delta = 1 / k (at w = 0): margin 1 / k, mu peak k
    k = 4.0
    m = plumb.ss([[-1.0]], [[1.0]], [[k]], [[0.0]])
    rs = plumb.robstab(m, 1)
    assert rs.mu_peak == pytest.approx(k, rel=1e-6)
    assert rs.margin_lower == pytest.approx(1 / k, rel=1e-6)
    assert rs.margin_upper == pytest.approx(1 / k, rel=1e-6)
    assert rs.destabilising is not None
    assert abs(rs.destabilising.parameters[0]) == pytest.approx(1 / k, rel=1e-6)
