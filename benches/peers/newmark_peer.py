#!/usr/bin/env python3
"""The ASCE 20-story benchmark frame's elastic 100-s run (291 DOFs, 10,001 steps of 0.01 s,
El Centro at intensity 1.0): a numpy Newmark average-acceleration loop on the same model
against plumb (`newmark-case`), interleaved: each round times one numpy loop, then plumb
(`newmark-case time`, a median over its budget); the medians are over the rounds.

The numpy loop is the textbook one (Chopra, Dynamics of Structures, table 15.3.3) on the dense
291 x 291 M, C, K that plumb exports: K^ = K + 2/h C + 4/h^2 M inverted once, then per step two
dense products (M and C), one with K^-1 and the vector updates; the floor displacements and
absolute accelerations taken from the DOF histories. plumb's call goes from the same matrices to
the same outputs (its modal analysis included: the damping is Rayleigh, so plumb integrates in
modal coordinates, which for Newmark is the same method). plumb is timed three ways: one call
(what a user's single run costs, modal analysis included), the run of a plan built beforehand
(stepping and outputs only: what each further run of the same model costs) and the plan alone.

Usage: newmark_peer.py --plumb-timer NEWMARK_CASE [--out DIR] [--quick]
Writes DIR/newmark.md and newmark.json (default target/bench).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from venv_setup import ensure_venv  # noqa: E402

ensure_venv(__file__)

import numpy as np  # noqa: E402


def newmark_numpy(m, c, k, r, w, ag, h):
    """Average acceleration from rest; returns floor displacements and absolute accelerations
    (steps x floors each)."""
    beta, gamma = 0.25, 0.5
    khat_inv = np.linalg.inv(k + gamma / (beta * h) * c + m / (beta * h * h))
    mr = m @ r
    n = m.shape[0]
    u = np.zeros(n)
    v = np.zeros(n)
    a = np.linalg.solve(m, -mr * ag[0])
    steps = len(ag)
    us = np.empty((steps, n))
    acc = np.empty((steps, n))
    us[0], acc[0] = u, a
    c1, c2, c3 = 1 / (beta * h * h), 1 / (beta * h), 1 / (2 * beta) - 1
    d1, d2, d3 = gamma / (beta * h), gamma / beta - 1, h * (gamma / (2 * beta) - 1)
    for i in range(1, steps):
        p = -mr * ag[i] + m @ (c1 * u + c2 * v + c3 * a) + c @ (d1 * u + d2 * v + d3 * a)
        un = khat_inv @ p
        an = c1 * (un - u) - c2 * v - c3 * a
        v = v + h * ((1 - gamma) * a + gamma * an)
        u, a = un, an
        us[i], acc[i] = u, a
    disp = us @ w.T
    abs_acc = acc @ w.T + ag[:, None] * (w @ r)[None, :]
    return disp, abs_acc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plumb-timer", required=True, type=Path, help="benches' newmark-case binary")
    ap.add_argument("--out", type=Path, default=Path("target/bench"))
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "benchmark20.json"
        subprocess.run([str(args.plumb_timer), "export", str(model)], check=True, stdout=subprocess.DEVNULL)
        prob = json.loads(model.read_text())
    m, c, k = (np.array(prob[x], dtype=float) for x in ("m", "c", "k"))
    r = np.array(prob["r"], dtype=float)
    w = np.array(prob["floor_map"], dtype=float)
    ag = np.array(prob["ground"], dtype=float)
    h = prob["dt"]
    repeats = 3 if args.quick else 7
    budget = "0.3" if args.quick else "0.6"
    times, rounds = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        disp, abs_acc = newmark_numpy(m, c, k, r, w, ag, h)
        times.append(time.perf_counter() - t0)
        res = subprocess.run([str(args.plumb_timer), "time", budget], check=True, capture_output=True, text=True)
        rounds.append(json.loads(res.stdout))
    t_np = float(np.median(times))
    tags = [t for t in rounds[0] if not t.endswith(("_batches", "_per_batch"))]
    pl = {t: float(np.median([rd[t] for rd in rounds])) for t in tags}
    nf = w.shape[0]
    y = np.array(prob["plumb_newmark"], dtype=float).T  # steps x outputs
    ye = np.array(prob["plumb_exact"], dtype=float).T
    ref = np.hstack([disp, abs_acc])

    def dev(a, b):
        peak = np.max(np.abs(b), axis=0)
        peak[peak == 0] = 1.0
        return float(np.max(np.max(np.abs(a - b), axis=0) / peak))

    meta = (f"numpy {np.__version__}; {'quick' if args.quick else 'full'} mode; "
            f"BLAS threads {os.environ.get('OPENBLAS_NUM_THREADS', 'default')}; "
            f"run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    out = {
        "meta": meta, "ndof": int(m.shape[0]), "steps": int(len(ag)), "floors": int(nf),
        "numpy_newmark_s": t_np, "numpy_repeats": repeats,
        "plumb_newmark_s": pl.get("newmark"), "plumb_exact_s": pl.get("exact"), "plumb": pl,
        "plumb_rounds": rounds,
        "ratio_newmark": t_np / pl["newmark"], "ratio_exact": t_np / pl["exact"],
        "ratio_newmark_run": t_np / pl["newmark_run"], "ratio_exact_run": t_np / pl["exact_run"],
        "plumb_newmark_vs_numpy": dev(y, ref), "plumb_exact_vs_numpy_newmark": dev(ye, ref),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "newmark.json").write_text(json.dumps(out, indent=1))
    lines = ["# The benchmark frame's elastic 100-s run: plumb vs a numpy Newmark loop", "", meta, "",
             f"{out['ndof']} DOFs, {out['steps']} steps of {h} s, El Centro (the benchmark's record, intensity 1.0); "
             "outputs: 20 floor displacements and 20 absolute accelerations. Medians over "
             f"{repeats} rounds, each one numpy loop then plumb (`newmark-case time`, its median over a "
             "short budget); one call includes plumb's modal analysis (the plan), a plan's run does "
             "not.", "",
             "| | time | ratio numpy / plumb | max deviation from numpy's Newmark (of each output's peak) |",
             "|---|---|---|---|",
             f"| numpy Newmark loop (median of {repeats}) | {t_np * 1e3:.1f} ms | 1 | 0 |",
             f"| plumb Newmark (average acceleration, modal), one call | {pl['newmark'] * 1e3:.2f} ms | {out['ratio_newmark']:.0f}x | {out['plumb_newmark_vs_numpy']:.1e} |",
             f"| plumb Newmark, a plan's run (plan: {pl['newmark_plan'] * 1e3:.2f} ms) | {pl['newmark_run'] * 1e3:.2f} ms | {out['ratio_newmark_run']:.0f}x | same |",
             f"| plumb exact integration (modal FOH), one call | {pl['exact'] * 1e3:.2f} ms | {out['ratio_exact']:.0f}x | {out['plumb_exact_vs_numpy_newmark']:.1e} (the Newmark step's own error) |",
             f"| plumb exact integration, a plan's run (plan: {pl['exact_plan'] * 1e3:.2f} ms) | {pl['exact_run'] * 1e3:.2f} ms | {out['ratio_exact_run']:.0f}x | same |",
             "", f"Of a plan, the modal analysis (plumb-dense's `generalized_eigen` alone): {pl['eigen'] * 1e3:.2f} ms."]
    (args.out / "newmark.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
