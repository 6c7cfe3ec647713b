#!/usr/bin/env python3
"""plumb from Python against its peers, in the same process and the same minute.

- ``plumb.hinfsyn`` against ``control.hinfsyn`` (SLICOT SB10AD through slycot) on the four
  seed designs (hinf, hinf-sync, robust-hinf, robust-hinf-sync: docs/SEED.md), plumb with
  its default conditioning step and without it (SB10AD's job); each side's reported gamma
  and the closed-loop norm its controller really achieves (plumb.hinfnorm of the loop).
- ``plumb.care`` against ``scipy.linalg.solve_continuous_are`` at n = 10 ... 400 on random
  LQR problems (A Gaussian / sqrt(n), B Gaussian with n / 10 columns, Q = I, R = I), with
  both residuals.
- ``plumb.forced_response`` against ``control.forced_response`` on the seed closed loop
  (hinf-sync, El Centro 1940 N-S, 5372 samples, the physical outputs), with their agreement.
- the call overhead of plumb (numpy in, numpy out): 1 x 1 problems, where the solve itself
  is a few operations.

Every ratio is peer time / plumb time from timings interleaved in the same run (medians).
Runs in benches/peers/.venv (venv_setup.py: numpy, scipy, slycot, control, one BLAS thread)
with the repository's python/ installed into it (``pip install ./python``, once; --reinstall
rebuilds it). Writes benches/results/python.md and python.json (or --out).

Usage: python3 benches/peers/python_api.py [--quick] [--reinstall] [--out FILE.md]
"""

import argparse
import gc
import json
import os
import platform
import subprocess
import sys
import time
import timeit
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
from venv_setup import VENV, ensure_venv  # noqa: E402

ensure_venv(__file__)


def ensure_plumb(reinstall):
    try:
        import plumb  # noqa: F401

        if not reinstall:
            return
    except ImportError:
        pass
    print("python_api.py: pip install ./python into", VENV, file=sys.stderr)
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--force-reinstall",
                        "--no-deps", str(REPO / "python")])
    if r.returncode != 0:
        sys.exit("python_api.py: pip install ./python failed")
    os.execv(sys.executable, [sys.executable, __file__, *[a for a in sys.argv[1:] if a != "--reinstall"]])


parser = argparse.ArgumentParser()
parser.add_argument("--quick", action="store_true", help="fewer repeats")
parser.add_argument("--reinstall", action="store_true", help="rebuild and reinstall ./python")
parser.add_argument("--out", default=str(REPO / "benches" / "results" / "python.md"))
args = parser.parse_args()
ensure_plumb(args.reinstall)

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg  # noqa: E402
import control  # noqa: E402
import slycot  # noqa: E402

import plumb  # noqa: E402

REPEATS = 5 if args.quick else 11


def sample(fn, min_time=0.05):
    """Seconds per call of fn: one call, or the mean of a batch lasting at least min_time
    when one call is shorter (timeit's autorange)."""
    t = timeit.Timer(fn)
    t0 = time.perf_counter()
    fn()
    one = time.perf_counter() - t0
    if one >= min_time:
        return one
    number, total = t.autorange()
    while total < min_time:
        number *= 2
        total = t.timeit(number)
    return total / number


def cpu_sample(fn, min_time=0.05):
    """CPU seconds per call of fn (time.thread_time over a batch, the garbage collector off as
    in timeit): the call's own cost, which a loaded shared machine does not inflate the way it
    inflates wall-clock time (the process waits for a core between its time slices)."""
    gc_was = gc.isenabled()
    gc.disable()
    try:
        number = 1
        while True:
            t0 = time.thread_time()
            for _ in range(number):
                fn()
            total = time.thread_time() - t0
            if total >= min_time:
                return total / number
            number *= 2
    finally:
        if gc_was:
            gc.enable()


def interleaved_cpu(fns, repeats=REPEATS):
    """Medians of interleaved samples of each function: wall-clock and CPU time per call."""
    wall = {k: [] for k in fns}
    cpu = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            wall[k].append(sample(f))
            cpu[k].append(cpu_sample(f))
    return ({k: float(np.median(v)) for k, v in wall.items()},
            {k: float(np.median(v)) for k, v in cpu.items()})


def interleaved(fns, repeats=REPEATS):
    """Medians of interleaved samples of each function (same minute)."""
    times = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            times[k].append(sample(f))
    return {k: float(np.median(v)) for k, v in times.items()}


def fmt(s):
    return f"{s * 1e6:.1f} us" if s < 1e-3 else (f"{s * 1e3:.2f} ms" if s < 1 else f"{s:.2f} s")


results = {"meta": {}, "hinfsyn": [], "care": [], "forced_response": [], "overhead": []}
results["meta"] = {
    "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    "machine": f"{platform.machine()}, {os.cpu_count()} cores",
    "python": platform.python_version(),
    "numpy": np.__version__, "scipy": scipy.__version__, "control": control.__version__,
    "slycot": slycot.__version__, "plumb": plumb.__version__,
    "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
    "repeats": REPEATS,
    "load_average_start": os.getloadavg()[0],
}

# --- hinfsyn on the seed designs
bf = np.array([[1.0, 1, 1, 1, 0, 0, 0, 0, 0, 0]]).T
designs = {
    "hinf": dict(alpha=0.0),
    "hinf-sync": dict(alpha=1.0),
    "robust-hinf": dict(alpha=0.0, unmodelled=bf),
    "robust-hinf-sync": dict(alpha=1.0, unmodelled=bf),
}
for name, kw in designs.items():
    sp = plumb.synchronised_plant(**kw)
    P, nm, nc = sp.P, sp.nmeas, sp.ncon
    t = interleaved({
        "plumb": lambda: plumb.hinfsyn(P, nm, nc),
        "plumb_off": lambda: plumb.hinfsyn(P, nm, nc, conditioning=False),
        "control": lambda: control.hinfsyn(P, nm, nc),
    })
    r = plumb.hinfsyn(P, nm, nc)
    roff = plumb.hinfsyn(P, nm, nc, conditioning=False)
    Kc, CLc, gamc, _ = control.hinfsyn(P, nm, nc)
    ach_c = plumb.hinfnorm(CLc)
    results["hinfsyn"].append({
        "design": name, "states": P.nstates,
        "plumb_s": t["plumb"], "plumb_conditioning_off_s": t["plumb_off"], "control_s": t["control"],
        "ratio": t["control"] / t["plumb"], "ratio_conditioning_off": t["control"] / t["plumb_off"],
        "plumb_gamma_opt": r.gamma_opt, "plumb_level": r.level, "plumb_achieved": r.achieved_norm,
        "plumb_off_level": roff.level, "plumb_off_achieved": roff.achieved_norm,
        "control_gamma": float(gamc),
        "control_achieved": ach_c.lower if ach_c.stable else float("inf"),
    })
    print(f"hinfsyn {name}: plumb {fmt(t['plumb'])} (off {fmt(t['plumb_off'])}), control "
          f"{fmt(t['control'])}: {t['control'] / t['plumb']:.1f}x / {t['control'] / t['plumb_off']:.1f}x",
          flush=True)

# --- care against scipy
ns = [10, 20, 50, 100, 200, 400]
for n in ns:
    rng = np.random.default_rng(n)
    m = max(2, n // 10)
    # spectral radius about 1: a Gaussian A of radius sqrt(n) with m << n inputs has a
    # stabilising X of size 1e13 that neither solver can compute (python/tests/test_peers.py)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, m))
    Q, R = np.eye(n), np.eye(m)
    reps = REPEATS if n <= 100 else max(3, REPEATS // 3)
    t = interleaved({
        "plumb": lambda: plumb.care(A, B, Q, R),
        "scipy": lambda: scipy.linalg.solve_continuous_are(A, B, Q, R),
    }, reps)

    def res(X):
        G = B @ np.linalg.solve(R, B.T)
        r_ = A.T @ X + X @ A - X @ G @ X + Q
        return float(np.linalg.norm(r_) / (np.linalg.norm(Q) + 2 * np.linalg.norm(A.T @ X)
                                           + np.linalg.norm(X @ G @ X)))

    Xp = plumb.care(A, B, Q, R)[0]
    Xs = scipy.linalg.solve_continuous_are(A, B, Q, R)
    results["care"].append({"n": n, "m": m, "plumb_s": t["plumb"], "scipy_s": t["scipy"],
                            "ratio": t["scipy"] / t["plumb"], "plumb_residual": res(Xp),
                            "scipy_residual": res(Xs)})
    print(f"care n={n}: plumb {fmt(t['plumb'])}, scipy {fmt(t['scipy'])}: {t['scipy'] / t['plumb']:.2f}x",
          flush=True)

# --- forced_response on the seed closed loop
sp = plumb.synchronised_plant()
K = plumb.hinfsyn(sp.P, sp.nmeas, sp.ncon)[0]
cl = sp.closed_loop(K)
rec = plumb.el_centro()
U = np.zeros((cl.ninputs, rec.accel_mps2.shape[0]))
U[0] = rec.accel_mps2
T = rec.time
t = interleaved({
    "plumb": lambda: plumb.forced_response(cl, T, U),
    "control": lambda: control.forced_response(cl, T, U),
})
yp = np.asarray(plumb.forced_response(cl, T, U).outputs)
yc = np.asarray(control.forced_response(cl, T, U).outputs)
agree = float(np.max(np.abs(yp - yc) / np.abs(yc).max(axis=1, keepdims=True)))
results["forced_response"].append({"case": "seed closed loop (hinf-sync), El Centro", "states": cl.nstates,
                                   "outputs": cl.noutputs, "samples": int(T.shape[0]),
                                   "plumb_s": t["plumb"], "control_s": t["control"],
                                   "ratio": t["control"] / t["plumb"], "max_rel_difference": agree})
print(f"forced_response: plumb {fmt(t['plumb'])}, control {fmt(t['control'])}: "
      f"{t['control'] / t['plumb']:.1f}x (agree to {agree:.1e} of each output's peak)", flush=True)

# --- call overhead: 1 x 1 problems (numpy in, numpy out, GIL released and taken back);
# wall-clock and CPU time per call, the load average beside them
one = np.ones((1, 1))
g1p = plumb.StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
cases = {
    "plumb.poles(1x1 plumb.StateSpace)": lambda: plumb.poles(g1p),
    "plumb.care(1x1), solve included": lambda: plumb.care(one, one, one, one),
    "plumb.lqr(1x1), solve included": lambda: plumb.lqr(one, one, one, one),
    "plumb._plumb.poles(1x1 tuple), the extension alone": lambda: plumb._plumb.poles((one, one, one, one)),
    "scipy.linalg.solve_continuous_are(1x1)": lambda: scipy.linalg.solve_continuous_are(one, one, one, one),
    "control.lqr(1x1)": lambda: control.lqr(one, one, one, one),
}
load = os.getloadavg()[0]
t, tc = interleaved_cpu(cases)
for k, v in t.items():
    results["overhead"].append({"call": k, "seconds": v, "cpu_seconds": tc[k], "load_average": load})
    print(f"overhead {k}: {fmt(v)} wall, {fmt(tc[k])} CPU", flush=True)
results["meta"]["load_average_end"] = os.getloadavg()[0]

# --- write
out = Path(args.out)
out.parent.mkdir(parents=True, exist_ok=True)
out.with_suffix(".json").write_text(json.dumps(results, indent=1))
m = results["meta"]
lines = [
    "# plumb from Python against its peers (same process, interleaved)",
    "",
    f"{m['date_utc']}, {m['machine']}, Python {m['python']}; numpy {m['numpy']}, scipy {m['scipy']}, "
    f"control {m['control']}, slycot {m['slycot']}, plumb {m['plumb']} (pip install ./python, release); "
    f"OPENBLAS_NUM_THREADS={m['blas_threads']}; medians of {m['repeats']} interleaved samples "
    "(`benches/peers/python_api.py`). Ratio = peer / plumb. "
    f"Load average (1 min) {m['load_average_start']:.1f} at the start, {m['load_average_end']:.1f} at "
    "the end, on a machine shared with other builds: wall-clock times include the waits for a core.",
    "",
    "## hinfsyn, seed designs (plumb.hinfsyn vs control.hinfsyn = SLICOT SB10AD)",
    "",
    "| design | states | plumb (default) | plumb (conditioning off) | control | ratio default / off | plumb gamma_opt, level, achieved | control gamma reported, achieved |",
    "|---|---|---|---|---|---|---|---|",
]
for h in results["hinfsyn"]:
    lines.append(
        f"| {h['design']} | {h['states']} | {fmt(h['plumb_s'])} | {fmt(h['plumb_conditioning_off_s'])} | "
        f"{fmt(h['control_s'])} | {h['ratio']:.1f}x / {h['ratio_conditioning_off']:.1f}x | "
        f"{h['plumb_gamma_opt']:.4f}, {h['plumb_level']:.4f}, {h['plumb_achieved']:.4f} | "
        f"{h['control_gamma']:.4f}, {h['control_achieved']:.4g} |")
lines += ["", "## care, random LQR (plumb.care vs scipy.linalg.solve_continuous_are)", "",
          "| n | m | plumb | scipy | ratio | residual plumb / scipy |", "|---|---|---|---|---|---|"]
for c in results["care"]:
    lines.append(f"| {c['n']} | {c['m']} | {fmt(c['plumb_s'])} | {fmt(c['scipy_s'])} | {c['ratio']:.2f}x | "
                 f"{c['plumb_residual']:.1e} / {c['scipy_residual']:.1e} |")
lines += ["", "## forced_response (plumb.forced_response vs control.forced_response)", "",
          "| case | states / outputs / samples | plumb | control | ratio | max difference / peak |",
          "|---|---|---|---|---|---|"]
for f in results["forced_response"]:
    lines.append(f"| {f['case']} | {f['states']} / {f['outputs']} / {f['samples']} | {fmt(f['plumb_s'])} | "
                 f"{fmt(f['control_s'])} | {f['ratio']:.1f}x | {f['max_rel_difference']:.1e} |")
lines += ["", "## Call overhead (1 x 1 problems: numpy in, numpy out)", "",
          "Wall-clock: medians of timeit batches. CPU: medians of `time.thread_time` per call over "
          "batches of at least 50 ms (the garbage collector off, as timeit), the call's own cost "
          "whatever the machine's load.", "",
          "| call | wall-clock | CPU |", "|---|---|---|"]
for o in results["overhead"]:
    lines.append(f"| {o['call']} | {fmt(o['seconds'])} | {fmt(o['cpu_seconds'])} |")
out.write_text("\n".join(lines) + "\n")
print(f"wrote {out} and {out.with_suffix('.json')}")
