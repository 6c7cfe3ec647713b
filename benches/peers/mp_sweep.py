"""A high-precision check of plumb's certified H-infinity intervals on hinfsyn's closed loops.

For each case, the closed loop of the plant and plumb's controller (both as exported by the
benches `export-problems` binary, exact binary64 numbers) is formed here (compare.py's LFT), then:

1. a dense double-precision sweep of sigma_max(G(jw)) (w = 0 and `--points` log-spaced points
   from 1e-3 to 10 times the largest pole modulus), its local maxima refined by golden section;
2. the `--top` best refined maxima and plumb's own peak frequency evaluated again at `--dps`
   digits: the resolvent `(jwI - A)^-1 B` by iterative refinement with residuals in mpmath
   (checked against a full mpmath LU on loops up to 40 states), `C X + D` and sigma_max by
   mpmath's complex SVD, so that the values carry no rounding of the evaluation itself.

It reports, per case, plumb's interval [lower, upper] (from `hinf-levels` JSON lines), the best
high-precision value and where, and whether it lies inside the interval: a sampled check of the
upper bound (no sweep proves one) and of the lower bound's being attained.

Usage: mp_sweep.py --problems DIR --levels FILE [--cases a,b] [--points N] [--top K] [--dps D]
(FILE: `hinf-levels CASE 1 --options default` output lines, one JSON object per case), or
mp_sweep.py --closed-loop FILE --at W1,W2,... [--dps D] to evaluate plumb's own closed loop
(written by `hinf-check PLANT CONTROLLER FILE`) at given frequencies. Runs in
benches/peers/.venv (numpy, scipy, mpmath).
"""

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from venv_setup import ensure_venv  # noqa: E402

ensure_venv(__file__)

import mpmath as mp  # noqa: E402
import numpy as np  # noqa: E402

from compare import arr, lft_lower  # noqa: E402


def sigma_double(a, b, c, d, w):
    n = a.shape[0]
    h = c @ np.linalg.solve(1j * w * np.eye(n) - a, b) + d
    return float(np.linalg.norm(h, 2))


def golden(f, lo, hi, iters=80):
    phi = (np.sqrt(5) - 1) / 2
    x1, x2 = hi - phi * (hi - lo), lo + phi * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        if f1 > f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - phi * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + phi * (hi - lo)
            f2 = f(x2)
    return (x1, f1) if f1 > f2 else (x2, f2)


def sigma_mp(a, b, c, d, w):
    """sigma_max(C (jwI - A)^-1 B + D) in mpmath at the current precision (exact inputs)."""
    n = a.shape[0]
    jw = mp.mpc(0, w)
    m = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            m[i, j] = -mp.mpf(a[i, j])
        m[i, i] += jw
    # one LU of (jwI - A), then each column of B (mpmath's lu_solve takes one vector)
    lu, perm = mp.mp.LU_decomp(m)
    x = mp.matrix(n, b.shape[1])
    for j in range(b.shape[1]):
        col = mp.mp.U_solve(lu, mp.mp.L_solve(lu, mp.matrix([mp.mpf(v) for v in b[:, j]]), perm))
        for i in range(n):
            x[i, j] = col[i]
    cm = mp.matrix(c.tolist())
    h = cm * x + mp.matrix(d.tolist())
    s = mp.svd_c(h, compute_uv=False)
    return max(abs(s[i]) for i in range(len(s)))


def sigma_mp_refined(a, b, c, d, w, steps=6):
    """The same value by mixed-precision iterative refinement (Wilkinson; Higham, *Accuracy and
    Stability of Numerical Algorithms*, 2nd ed., ch. 12): `jwI - A` is factored once in double
    precision, the residual `B - (jwI - A) X` is computed in mpmath at the current precision
    with X held in mpmath, and each correction solved with the double factors, until the
    residual is below 10^-(dps - 5) of B; O(n^2 m) mpmath work per step instead of the LU's
    O(n^3). Returns the value and the last relative residual."""
    import scipy.linalg as sla

    n = a.shape[0]
    mmat = 1j * w * np.eye(n) - a  # exact in binary64: -A and w are
    lu = sla.lu_factor(mmat)
    to_mp = np.vectorize(mp.mpf, otypes=[object])
    a_mp, b_mp = to_mp(a), to_mp(b)
    jw = mp.mpc(0, w)
    x = np.vectorize(lambda z: mp.mpc(z.real, z.imag), otypes=[object])(sla.lu_solve(lu, b.astype(complex)))
    bnorm = max(abs(v) for v in b_mp.ravel()) or mp.mpf(1)
    rel = mp.mpf(1)
    for _ in range(steps):
        r = b_mp - (jw * x - a_mp.dot(x))
        rel = max(abs(v) for v in r.ravel()) / bnorm
        if rel < mp.mpf(10) ** (-(mp.mp.dps - 5)):
            break
        rd = np.array([[complex(v) for v in row] for row in r])
        dx = sla.lu_solve(lu, rd)
        x = x + np.vectorize(lambda z: mp.mpc(z.real, z.imag), otypes=[object])(dx)
    h = to_mp(c).dot(x) + to_mp(d)
    s = mp.svd_c(mp.matrix(h.tolist()), compute_uv=False)
    return max(abs(s[i]) for i in range(len(s))), float(rel)


def check_case(prob, lev, points, top, dps):
    plant = prob["plant"]
    k = prob["plumb"]["controller"]
    a, b, c, d = (arr(plant[x]) for x in "abcd")
    acl, bcl, ccl, dcl = lft_lower(a, b, c, d, plant["nmeas"], plant["ncon"],
                                   *(arr(k[x]) for x in "abcd"))
    ev = np.linalg.eigvals(acl)
    wmax = max(1e2, 10 * float(np.max(np.abs(ev))))
    ws = np.concatenate([[0.0], np.logspace(-3, np.log10(wmax), points)])
    t0 = time.time()
    vals = np.array([sigma_double(acl, bcl, ccl, dcl, w) for w in ws])
    # local maxima of the sampled curve, refined in double precision
    peaks = [i for i in range(len(ws))
             if vals[i] >= vals[max(i - 1, 0)] and vals[i] >= vals[min(i + 1, len(ws) - 1)]]
    peaks.sort(key=lambda i: -vals[i])
    refined = []
    for i in peaks[: 3 * top]:
        lo, hi = ws[max(i - 1, 0)], ws[min(i + 1, len(ws) - 1)]
        refined.append(golden(lambda w: sigma_double(acl, bcl, ccl, dcl, w), lo, hi))
    refined.sort(key=lambda p: -p[1])
    t_double = time.time() - t0
    mp.mp.dps = dps
    cand = [w for w, _ in refined[:top]]
    if lev.get("achieved_peak_frequency") is not None:
        cand.append(float(lev["achieved_peak_frequency"]))
    t0 = time.time()
    # direct mpmath LU below 40 states (and as the refinement's check), refinement above
    hp, residual, check = [], 0.0, None
    for w in cand:
        v, r = sigma_mp_refined(acl, bcl, ccl, dcl, w)
        residual = max(residual, r)
        hp.append((w, v))
    if acl.shape[0] <= 40:
        direct = sigma_mp(acl, bcl, ccl, dcl, cand[0])
        check = float(abs(direct / hp[0][1] - 1))
    t_mp = time.time() - t0
    best_w, best = max(hp, key=lambda p: p[1])
    lower, upper = lev["achieved_norm"], lev["achieved_upper_bound"]
    at_peak = hp[-1][1] if lev.get("achieved_peak_frequency") is not None else None
    return {
        "case": prob["name"], "states": int(acl.shape[0]), "gamma": lev["gamma"],
        "lower": lower, "upper": upper, "peak_frequency": lev.get("achieved_peak_frequency"),
        "sweep_double_max": refined[0][1] if refined else float(vals.max()),
        "sweep_double_at": refined[0][0] if refined else float(ws[int(vals.argmax())]),
        "mp_best": float(best), "mp_best_at": best_w,
        "mp_at_plumb_peak": float(at_peak) if at_peak is not None else None,
        "mp_best_minus_upper_rel": float(best / mp.mpf(upper) - 1),
        "mp_at_peak_minus_lower_rel": float(at_peak / mp.mpf(lower) - 1) if at_peak is not None else None,
        "inside": bool(best <= mp.mpf(upper)),
        "points": int(len(ws)), "mp_points": len(hp), "dps": dps,
        "refinement_rel_residual": residual, "refined_vs_direct_lu_rel": check,
        "seconds_double": t_double, "seconds_mp": t_mp,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", type=Path)
    ap.add_argument("--levels", type=Path)
    ap.add_argument("--closed-loop", type=Path, default=None)
    ap.add_argument("--at", default=None, help="frequencies (rad/s) for --closed-loop")
    ap.add_argument("--cases", default=None)
    ap.add_argument("--points", type=int, default=4000)
    ap.add_argument("--top", type=int, default=4)
    ap.add_argument("--dps", type=int, default=30)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    if args.closed_loop:
        mp.mp.dps = args.dps
        cl = json.loads(args.closed_loop.read_text())
        a, b, c, d = (np.array(cl[k], dtype=float) for k in "abcd")
        for w in (float(x) for x in args.at.split(",")):
            v, r = sigma_mp_refined(a, b, c, d, w)
            print(json.dumps({"w": w, "sigma_mp": mp.nstr(v, args.dps), "sigma_double": sigma_double(a, b, c, d, w),
                              "refinement_rel_residual": r}), flush=True)
        return
    if not (args.problems and args.levels):
        ap.error("--problems and --levels are required without --closed-loop")
    levels = {}
    for line in args.levels.read_text().splitlines():
        if line.strip().startswith("{"):
            d = json.loads(line)
            if d.get("options") == "default":
                levels[d["case"]] = d
    wanted = args.cases.split(",") if args.cases else sorted(levels)
    out = []
    for name in wanted:
        prob = json.loads((args.problems / f"{name}.json").read_text())
        r = check_case(prob, levels[name], args.points, args.top, args.dps)
        print(json.dumps(r), flush=True)
        out.append(r)
    if args.out:
        args.out.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
