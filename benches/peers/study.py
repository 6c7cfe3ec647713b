#!/usr/bin/env python3
"""The seed study in python-control + slycot + SciPy, timed against plumb's run of the same
study (`plumb experiment benches/peers/study.toml`) with the same clock in the same run.

Both sides do the same work on the identical matrices (exported by `export-problems`):
- python side (what a user of those tools writes): the five designs (control.h2syn for `lqg`,
  control.hinfsyn, which calls SLICOT SB10AD, for `hinf`, `hinf-sync`, `robust-hinf`,
  `robust-hinf-sync`), then six closed-loop simulations of El Centro 1940 N-S (the
  uncontrolled building and the five controllers; the LFT (StateSpace.lft), then
  scipy.signal.lsim with linear interpolation of the record, i.e. first-order hold). It
  writes no file.
- plumb side: the whole `plumb experiment` process on benches/peers/study.toml (configs/
  paper.toml's building and weights, the same five designs with verified gamma iterations,
  the same six El Centro runs with their drift checks and criteria) and every output file a
  user gets: summary.json, report.md, the controllers and plants (JSON), the six CSV
  histories and the SVG figures. paper.toml's extras (the controller fragility checks of 200
  buildings per controller, the mu-synthesis design `mu-sync`, the runs with f(t), the
  frequency responses) are off there, as the python side does none of them.

Usage: study.py --problems DIR --xtask PATH_TO_PLUMB_BINARY --repo REPO_ROOT --out FILE
       [--config benches/peers/study.toml] [--repeats N]
Prints and writes {python_s, plumb_s, ratio, per-step python times, gamma per design}.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from venv_setup import ensure_venv  # noqa: E402

ensure_venv(__file__)

import numpy as np  # noqa: E402
import scipy.signal as ssig  # noqa: E402
import control  # noqa: E402


def load(problems):
    return json.loads((Path(problems) / "study_seed.json").read_text())


def python_study(study):
    """Runs the study once; returns (seconds, {step: seconds}, {design: gamma})."""
    steps, gammas = {}, {}
    t0 = time.perf_counter()
    loops = []
    first = study["designs"][0]["plant"]
    a, b, c, d = (np.array(first[k], dtype=float) for k in "abcd")
    nmeas, ncon = first["nmeas"], first["ncon"]
    nz = c.shape[0] - nmeas
    # uncontrolled: a_g -> z with u = 0
    loops.append(("uncontrolled", control.ss(a, b[:, :1], c[:nz], d[:nz, :1])))
    for des in study["designs"]:
        pl = des["plant"]
        a, b, c, d = (np.array(pl[k], dtype=float) for k in "abcd")
        nmeas, ncon = pl["nmeas"], pl["ncon"]
        P = control.ss(a, b, c, d)
        ts = time.perf_counter()
        if des["method"] == "h2":
            K = control.h2syn(P, nmeas, ncon)
        else:
            K, _, gam, _ = control.hinfsyn(P, nmeas, ncon)
            gammas[des["name"]] = float(gam)
        steps["design " + des["name"]] = time.perf_counter() - ts
        # python-control's K is u = K y and its LFT is Skogestad's (positive feedback), as
        # plumb's; the simulated channel is the ground acceleration, input 0
        cl = P.lft(K, nu=ncon, ny=nmeas)
        loops.append((des["name"], control.ss(cl.A, cl.B[:, :1], cl.C, cl.D[:, :1])))
    u = np.array(study["u"], dtype=float)
    t = np.arange(len(u)) * study["dt"]
    for name, sys_ in loops:
        ts = time.perf_counter()
        ssig.lsim((sys_.A, sys_.B, sys_.C, sys_.D), u, t, interp=True)
        steps["lsim " + name] = time.perf_counter() - ts
    return time.perf_counter() - t0, steps, gammas


def plumb_study(xtask, repo, config):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "study")
        t0 = time.perf_counter()
        subprocess.run([xtask, "experiment", config, "--quiet", "--out", out],
                       cwd=repo, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--problems", required=True)
    ap.add_argument("--xtask", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--config", default="benches/peers/study.toml",
                    help="plumb's experiment file, relative to --repo")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    study = load(args.problems)
    py, pl = [], []
    steps = gammas = None
    # interleaved, so both sides see the same machine load
    for _ in range(args.repeats):
        s, steps, gammas = python_study(study)
        py.append(s)
        pl.append(plumb_study(args.xtask, args.repo, args.config))
    res = {
        "python_s": float(np.median(py)), "plumb_s": float(np.median(pl)),
        "python_runs_s": py, "plumb_runs_s": pl,
        "ratio": float(np.median(py) / np.median(pl)),
        "plumb_config": args.config,
        "python_steps_s": steps, "python_gamma": gammas,
        "versions": {"control": control.__version__, "numpy": np.__version__},
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
    }
    text = json.dumps(res, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
