"""Bad input is refused with a ValueError naming the argument; plumb's failures are
PlumbError subclasses with plumb's messages; nothing crashes; the GIL is released."""

import threading
import time

import numpy as np
import pytest

import plumb
from plumb import errors


def test_hierarchy():
    for cls in (errors.DimensionError, errors.NonFiniteError, errors.NotSymmetricError,
                errors.InvalidOptionError, errors.ConfigError):
        assert issubclass(cls, errors.InputError)
        assert issubclass(cls, ValueError)
        assert issubclass(cls, errors.PlumbError)
    for cls in (errors.InfeasibleError, errors.NotStabilisableError, errors.NotDetectableError,
                errors.NoStabilisingSolutionError, errors.UnstableError, errors.DivergedError):
        assert issubclass(cls, errors.PlumbError) and not issubclass(cls, ValueError)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: plumb.care(np.eye(3)[:2], np.ones((2, 1)), np.eye(2)), "A"),
        (lambda: plumb.care(np.eye(2), np.ones((3, 1)), np.eye(2)), "B"),
        (lambda: plumb.care(np.eye(2), np.ones((2, 1)), np.eye(3)), "Q"),
        (lambda: plumb.care(np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(2)), "R"),
        (lambda: plumb.lqr(np.eye(2), np.ones((3, 1)), np.eye(2), 1.0), "B"),
        (lambda: plumb.forced_response(plumb.ss(-1.0, 1.0, 1.0, 0.0), np.linspace(0, 1, 5), np.ones(4)), "U"),
        (lambda: plumb.forced_response(plumb.ss(-1.0, 1.0, 1.0, 0.0), np.linspace(0, 1, 5), 0.0, [1.0, 2.0]), "X0"),
    ],
)
def test_bad_shapes_name_the_argument(call, name):
    with pytest.raises(ValueError, match=name) as e:
        call()
    assert isinstance(e.value, plumb.DimensionError)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_refused(bad):
    A = np.array([[0.0, 1.0], [0.0, bad]])
    with pytest.raises(plumb.NonFiniteError, match=r"A has a non-finite entry"):
        plumb.care(A, np.array([[0.0], [1.0]]), np.eye(2))
    with pytest.raises(plumb.NonFiniteError, match="sys.A"):
        plumb.hinfnorm((A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))
    u = np.ones(10)
    u[3] = bad
    with pytest.raises(ValueError, match="U"):
        plumb.forced_response(plumb.ss(-1.0, 1.0, 1.0, 0.0), np.arange(10) * 0.1, u)


def test_not_symmetric_and_not_positive_definite():
    with pytest.raises(plumb.NotSymmetricError, match="Q"):
        plumb.care(np.eye(2), np.eye(2), np.array([[2.0, 1.0], [-1.0, 2.0]]))
    with pytest.raises(plumb.PlumbError, match="R is not positive definite"):
        plumb.care(np.eye(2), np.eye(2), np.eye(2), -np.eye(2))


def test_no_stabilising_solution():
    # an unstable mode that B cannot move: (A, B) not stabilisable
    with pytest.raises(plumb.NoStabilisingSolutionError):
        plumb.care(np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), np.eye(2))


def test_hinfsyn_assumptions():
    # (A, B2) not stabilisable: the unstable state is not reached by u
    P = plumb.ss(np.diag([1.0, -1.0]), [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                 [[1.0, 0.0], [0.0, 0.0], [1.0, 1.0]],
                 [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    with pytest.raises(plumb.NotStabilisableError, match="not stabilisable"):
        plumb.hinfsyn(P, 1, 1)
    # D12 rank deficient
    Q = plumb.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                 [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(plumb.AssumptionError, match="D12"):
        plumb.hinfsyn(Q, 1, 1)
    with pytest.raises(plumb.InvalidOptionError, match="nmeas"):
        plumb.hinfsyn(Q, -1, 1)


def test_options_and_methods():
    with pytest.raises(plumb.InvalidOptionError, match="method"):
        plumb.care(np.eye(1), np.eye(1), np.eye(1), method="nosuchmethod")
    with pytest.raises(plumb.InvalidOptionError):
        plumb.c2d(plumb.ss(-1.0, 1.0, 1.0, 0.0), 0.1, "matched")
    with pytest.raises(plumb.InputError, match="Ts"):
        plumb.c2d(plumb.ss(-1.0, 1.0, 1.0, 0.0), -0.1)
    with pytest.raises(plumb.InputError, match="discrete-time"):
        plumb.hinfnorm(plumb.c2d(plumb.ss(-1.0, 1.0, 1.0, 0.0), 0.1))


def test_unstable_mu_loop_is_an_error():
    with pytest.raises(plumb.UnstableError):
        plumb.robstab(plumb.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]), 1)


def test_experiment_config_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[structure]\nnot_a_field = 3\n')
    with pytest.raises(plumb.ConfigError, match="bad.toml"):
        plumb.experiment(bad, out=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_gil_released_during_computation():
    # While plumb computes (a 400-state CARE, ~0.1-1 s), a Python thread keeps running: its
    # timestamps fall inside the call. Were the GIL held, none could (the thread cannot run
    # Python code while another thread holds it); the 20 ms margins cover the switches at
    # the call's ends.
    rng = np.random.default_rng(1)
    n = 300
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, 30))
    stamps = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            stamps.append(time.perf_counter())

    th = threading.Thread(target=tick)
    th.start()
    time.sleep(0.02)
    t0 = time.perf_counter()
    plumb.care(A, B, np.eye(n))
    t1 = time.perf_counter()
    stop.set()
    th.join()
    assert t1 - t0 > 0.05, "the call was too short to tell"
    inside = [s for s in stamps if t0 + 0.02 < s < t1 - 0.02]
    assert len(inside) > 100
