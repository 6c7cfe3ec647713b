"""SLICOT's and python-control's answers on the four H-infinity designs of configs/paper.toml,
recorded beside the test reference (crates/synthesis/tests/common/oracle.rs) in
docs/TESTING.md. The Rust tests do not run this script.

    python3 benches/peers/sb10ad_optima.py [EXPERIMENT_DIR]

EXPERIMENT_DIR (default target/experiments/paper) holds the plants written by
`cargo xtask experiment configs/paper.toml` (plants/<name>.json). For each design it reports
- SB10AD job 1 (its own bisection from gamma = 1e6, gtol 1e-9): the gamma it reports and the
  H-infinity norm (AB13DD) of the closed loop it returns;
- python-control's hinfsyn (SB10AD job 3 from gamma = 1e100): the same two numbers;
- SB10AD job 4 (the controller at one fixed level) at the levels given with --levels
  NAME=LO,HI (the test reference's DGKF bracket): whether it builds a controller there, and
  the lowest level where it does, by bisection of job 4 to 1e-9 relative.
"""

import argparse
import json
import sys
from pathlib import Path

from venv_setup import ensure_venv

ensure_venv(__file__)

import numpy as np  # noqa: E402
import slycot  # noqa: E402
import control  # noqa: E402

DESIGNS = ["hinf", "hinf-sync", "robust-hinf", "robust-hinf-sync"]


def load(folder, name):
    p = json.loads((Path(folder) / "plants" / f"{name}.json").read_text())
    a, b, c, d = (np.array(p[k], dtype=float) for k in "abcd")
    return a, b, c, d, p["nmeas"], p["ncon"]


def sb10ad(plant, gamma, job, gtol=1e-9):
    a, b, c, d, nmeas, ncon = plant
    n, m, np_ = a.shape[0], b.shape[1], c.shape[0]
    return slycot.sb10ad(n, m, np_, ncon, nmeas, gamma, a, b, c, d, job=job, gtol=gtol)


def hinf_norm(ac, bc, cc, dc):
    n = ac.shape[0]
    g, _ = slycot.ab13dd("C", "I", "S", "D", n, bc.shape[1], cc.shape[0], ac, np.eye(n), bc, cc, dc)
    return float(g[0] if np.ndim(g) else g)


def closed_loop_of(plant, ak, bk, ck, dk):
    a, b, c, d, nmeas, ncon = plant
    p = control.ss(a, b, c, d)
    k = control.ss(ak, bk, ck, dk)
    # u = K y, positive feedback: the lower LFT with K (python-control's lft takes it so)
    cl = control.lft(p, k, nu=ncon, ny=nmeas)
    return cl


def job4_feasible(plant, gamma):
    try:
        sb10ad(plant, gamma, 4)
        return True
    except Exception:  # noqa: BLE001  (slycot raises SlycotArithmeticError with SB10AD's INFO)
        return False


def job4_boundary(plant, lo, hi, rel=1e-9):
    if job4_feasible(plant, lo) or not job4_feasible(plant, hi):
        return None
    while hi / lo > 1 + rel:
        mid = (lo * hi) ** 0.5
        if job4_feasible(plant, mid):
            hi = mid
        else:
            lo = mid
    return hi


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("folder", nargs="?", default="target/experiments/paper")
    ap.add_argument("--levels", nargs="*", default=[], help="NAME=LO,HI")
    args = ap.parse_args()
    levels = {}
    for item in args.levels:
        name, pair = item.split("=")
        lo, hi = (float(v) for v in pair.split(","))
        levels[name] = (lo, hi)
    print(f"slycot {slycot.__version__}, python-control {control.__version__}, numpy {np.__version__}")
    for name in DESIGNS:
        plant = load(args.folder, name)
        out = {"design": name}
        g, ak, bk, ck, dk, ac, bc, cc, dc, _ = sb10ad(plant, 1e6, 1)
        out["sb10ad_job1_gamma"] = float(g)
        out["sb10ad_job1_closed_loop_norm"] = hinf_norm(ac, bc, cc, dc)
        try:
            k, cl, gam, _ = control.hinfsyn(control.ss(*plant[:4]), plant[4], plant[5])
            out["control_hinfsyn_gamma"] = float(gam)
            out["control_hinfsyn_closed_loop_norm"] = hinf_norm(cl.A, cl.B, cl.C, cl.D)
        except Exception as ex:  # noqa: BLE001
            out["control_hinfsyn_error"] = f"{type(ex).__name__}: {ex}"
        if name in levels:
            lo, hi = levels[name]
            out["sb10ad_job4_at_lo"] = job4_feasible(plant, lo)
            out["sb10ad_job4_at_hi"] = job4_feasible(plant, hi)
            out["sb10ad_job4_boundary"] = job4_boundary(plant, lo / 2, hi * 2)
        print(json.dumps(out))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
