#!/usr/bin/env python3
"""Peer comparison of plumb's modal and batched FOH lsim (run by `cargo xtask bench --compare`
after compare.py, in the same virtual environment): scipy.signal.lsim(..., interp=True) against
plumb's dense, modal and Auto paths on the problems exported by `lsim-case export` (the seed
closed loop at gamma_opt, 20 states; the 50-story building, 100 states, 50 outputs), each
side's error against the exact FOH recursion, and the throughput of 1,000 runs of the
50-story building against 1,000 scipy calls.

References (deviations are max over outputs of max_k |y - y_ref| / peak |y_ref|):
  exact recursion   plumb's FOH matrices (Phi, Gamma0, Gamma1) taken as exact, the recursion
                    x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1] in extended precision
                    (numpy longdouble): what the modal path must reproduce to 1e-9;
  exact FOH (seed)  the FOH matrices computed in 60-digit arithmetic (mpmath) from A and B,
                    then the recursion: the error of the discretisation included.

Usage: lsim_peers.py --problems DIR --out DIR --plumb-timer LSIM_CASE [--quick]
Writes DIR/lsim_compare.md and lsim_compare.json.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
VENV = HERE / ".venv"
if Path(sys.prefix).resolve() != VENV.resolve():
    # compare.py's virtual environment (created by running compare.py once)
    PY = VENV / "bin" / "python"
    if not PY.exists():
        subprocess.run([sys.executable, str(HERE / "compare.py"), "--help"], stdout=subprocess.DEVNULL)
    os.execv(str(PY), [str(PY), __file__, *sys.argv[1:]])
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.signal as ssig  # noqa: E402

from compare import foh_matrices, median_time, fmt_t, fmt_x, ratio  # noqa: E402

THROUGHPUT_RUNS = 1000


def arr(v):
    return np.array(v, dtype=float)


def plumb_times(timer, name, budget):
    r = subprocess.run([timer, "time", name, str(budget)], capture_output=True, text=True)
    if r.returncode != 0:
        print(f"lsim_peers.py: lsim-case time {name} failed: {r.stderr.strip()}", file=sys.stderr)
        return {}
    return json.loads(r.stdout)


def recursion(phi, g0, g1, c, d, u, dtype):
    """The FOH recursion in `dtype` arithmetic; outputs y[k] = C x[k] + D u[k]."""
    phi, g0, g1, c, d, u = (np.asarray(m, dtype=dtype) for m in (phi, g0, g1, c, d, u))
    steps = u.shape[0]
    x = np.zeros(phi.shape[0], dtype=dtype)
    y = np.zeros((steps, c.shape[0]), dtype=dtype)
    for k in range(steps):
        y[k] = c @ x + d @ u[k]
        if k + 1 < steps:
            x = phi @ x + g0 @ u[k] + g1 @ u[k + 1]
    return y.astype(float)


def dev(y, ref):
    peak = np.max(np.abs(ref), axis=0)
    peak[peak == 0] = 1.0
    return float(np.max(np.max(np.abs(y - ref), axis=0) / peak))


def run_case(prob, timer, quick):
    sysm, foh = prob["system"], prob["foh"]
    a, b, c, d = (arr(sysm[k]) for k in "abcd")
    u = arr(prob["u"]).reshape(-1, b.shape[1])
    dt = prob["dt"]
    t = dt * np.arange(u.shape[0])
    fn = lambda: ssig.lsim((a, b, c, d), u, t, interp=True)  # noqa: E731
    _, y_sc, _ = fn()
    y_sc = np.asarray(y_sc).reshape(u.shape[0], -1)
    t_sc = median_time(fn, quick)
    ref = recursion(arr(foh["phi"]), arr(foh["gamma0"]), arr(foh["gamma1"]), c, d, u, np.longdouble)
    case = {"case": prob["name"], "n": a.shape[0], "outputs": c.shape[0], "steps": u.shape[0],
            "scipy": {"median_s": t_sc, "vs_exact_recursion": dev(y_sc, ref)}, "plumb": {}}
    if prob["system_name"] == "seed":
        ref60 = recursion(*foh_matrices(a, b, dt, digits=60), c, d, u, float)
        case["scipy"]["vs_exact_foh"] = dev(y_sc, ref60)
    for tag in ("dense", "modal", "auto"):
        p = prob["plumb"][tag]
        y = arr(p["y"])
        e = {"vs_exact_recursion": dev(y, ref), "vs_scipy": dev(y, y_sc), "path": p.get("path"),
             "report": p.get("report")}
        if prob["system_name"] == "seed":
            e["vs_exact_foh"] = dev(y, ref60)
        case["plumb"][tag] = e
    adjacent = plumb_times(timer, prob["name"], 0.3 if quick else 1.0)
    for tag in ("dense", "modal", "auto", "modal_run"):
        case["plumb"].setdefault(tag, {})["median_s"] = adjacent.get(tag)
    return case


def run_throughput(timer, quick):
    """1,000 scipy calls on the 50-story building (white-noise inputs of El Centro's length)
    against plumb's 1,000-run batch; in quick mode scipy is timed on 20 calls and scaled."""
    prob = json.loads((PROBLEMS / "lsim_modal_building50.json").read_text())
    sysm = prob["system"]
    a, b, c, d = (arr(sysm[k]) for k in "abcd")
    steps, dt = len(prob["u"]), prob["dt"]
    t = dt * np.arange(steps)
    rng = np.random.default_rng(1)
    calls = 20 if quick else THROUGHPUT_RUNS
    t0 = time.perf_counter()
    for _ in range(calls):
        ssig.lsim((a, b, c, d), rng.standard_normal(steps), t, interp=True)
    scipy_s = (time.perf_counter() - t0) * THROUGHPUT_RUNS / calls
    pl = plumb_times(timer, "lsim_batch_building50", 1.0)
    return {"case": "lsim_batch_building50", "runs": THROUGHPUT_RUNS, "scipy_calls_timed": calls,
            "scipy_s": scipy_s, "scipy_runs_per_s": THROUGHPUT_RUNS / scipy_s, "plumb": pl}


def write_report(cases, thr, out, meta):
    lines = ["# plumb lsim (modal and batched) vs scipy.signal.lsim", "", meta, "",
             "Deviations: max over outputs of max_k |y - y_ref| / peak |y_ref|. Exact recursion: "
             "plumb's FOH matrices taken as exact, the recursion in extended precision "
             "(numpy longdouble). Exact FOH (seed only): the FOH matrices in 60-digit arithmetic "
             "(mpmath), then the recursion. Ratios: scipy time / plumb time, the plumb time "
             "measured by `lsim-case` right after scipy (same minute). One call includes the "
             "discretisation (and, on the modal path, the block diagonalisation); the reused "
             "plan is one run of an `LsimPlan` built once.", "",
             "| system | states, outputs | scipy | plumb dense | plumb modal | plumb Auto | "
             "plumb modal, reused plan | ratio dense / modal / Auto / reused | Auto path |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in cases:
        s, p = c["scipy"], c["plumb"]
        ts = s["median_s"]
        rs = " / ".join(fmt_x(ratio(ts, p[k].get("median_s"))) for k in ("dense", "modal", "auto", "modal_run"))
        lines.append(f"| {c['case']} | {c['n']}, {c['outputs']} | {fmt_t(ts)} | {fmt_t(p['dense'].get('median_s'))} | "
                     f"{fmt_t(p['modal'].get('median_s'))} | {fmt_t(p['auto'].get('median_s'))} | "
                     f"{fmt_t(p['modal_run'].get('median_s'))} | {rs} | {p['auto'].get('path')} |")
    lines += ["", "| system | scipy vs exact recursion | plumb dense vs exact recursion | plumb modal vs exact "
              "recursion | plumb modal vs scipy | scipy vs exact FOH | plumb dense vs exact FOH | "
              "plumb modal vs exact FOH |", "|---|---|---|---|---|---|---|---|"]
    for c in cases:
        s, p = c["scipy"], c["plumb"]
        lines.append(f"| {c['case']} | {fmt_x(s['vs_exact_recursion'])} | {fmt_x(p['dense']['vs_exact_recursion'])} | "
                     f"{fmt_x(p['modal']['vs_exact_recursion'])} | {fmt_x(p['modal']['vs_scipy'])} | "
                     f"{fmt_x(s.get('vs_exact_foh'))} | {fmt_x(p['dense'].get('vs_exact_foh'))} | "
                     f"{fmt_x(p['modal'].get('vs_exact_foh'))} |")
    lines += ["", "Reports of the modal and the Auto calls:", ""]
    for c in cases:
        for tag in ("modal", "auto"):
            lines.append(f"- {c['case']}, {tag}: `{c['plumb'][tag].get('report')}`")
    if thr:
        pl = thr["plumb"]
        lines += ["", f"## Throughput: {thr['runs']} runs of the 50-story building (El Centro's length, "
                  "white noise)", "",
                  f"scipy: {thr['runs']} calls of scipy.signal.lsim ({thr['scipy_calls_timed']} timed"
                  f"{', scaled' if thr['scipy_calls_timed'] != thr['runs'] else ''}), one core for the "
                  f"Python loop. plumb: `LsimPlan::run_batch` of all runs on {pl.get('threads')} threads, "
                  "peaks and RMS kept, plan included.", "",
                  "| | time | runs per second | ratio |", "|---|---|---|---|",
                  f"| scipy.signal.lsim | {fmt_t(thr['scipy_s'])} | {thr['scipy_runs_per_s']:.3g} | 1 |"]
        for tag in ("modal", "dense"):
            if pl.get(f"{tag}_batch") is not None:
                lines.append(f"| plumb batch, {tag} path ({pl.get(f'{tag}_path')}) | {fmt_t(pl[f'{tag}_batch'])} | "
                             f"{pl[f'{tag}_runs_per_s']:.3g} | {fmt_x(ratio(thr['scipy_s'], pl[f'{tag}_batch']))} |")
    (out / "lsim_compare.md").write_text("\n".join(lines) + "\n")


def main():
    global PROBLEMS
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--plumb-timer", required=True, type=Path, help="benches' lsim-case binary")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    PROBLEMS = args.problems
    files = sorted(args.problems.glob("lsim_modal_*.json"))
    if not files:
        sys.exit(f"lsim_peers.py: no lsim_modal_*.json in {args.problems} (run `lsim-case export`)")
    cases = []
    for f in files:
        print(f"lsim_peers.py: {f.stem}", file=sys.stderr, flush=True)
        cases.append(run_case(json.loads(f.read_text()), str(args.plumb_timer), args.quick))
    print("lsim_peers.py: throughput", file=sys.stderr, flush=True)
    thr = run_throughput(str(args.plumb_timer), args.quick)
    meta = (f"numpy {np.__version__}, scipy {scipy.__version__}; "
            f"{'quick' if args.quick else 'full'} timing mode (timeit median); "
            f"run started {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "lsim_compare.json").write_text(json.dumps({"meta": meta, "cases": cases, "throughput": thr}, indent=1))
    write_report(cases, thr, args.out, meta)
    print(f"lsim_peers.py: wrote {args.out / 'lsim_compare.md'}", file=sys.stderr)


PROBLEMS = None

if __name__ == "__main__":
    main()
