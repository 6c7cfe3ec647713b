#!/usr/bin/env python3
"""Peer comparison for plumb: times SciPy, SLICOT (through slycot) and python-control on the
problems exported by benches' `export-problems` binary (bit-identical
matrices to the criterion benches), and judges every side's accuracy with the same yardstick.

  CARE   scipy.linalg.solve_continuous_are, SLICOT SB02MD       residual (scale-free, below)
  H-inf  SLICOT SB10AD (slycot; job 1, gtol 1e-6), python-control  achieved closed-loop norm
         hinfsyn (up to 20 states), on the seed study's designs and the
         synchronised 20-, 50- and 100-story buildings
  lsim   scipy.signal.lsim (linear interpolation = FOH)          max trajectory deviation, and
         each side's error against a 60-digit reference (mpmath)
  expm   scipy.linalg.expm                                       relative difference

CARE residual: ||A'X + XA - XGX + Q||_F / (||Q||_F + 2 ||A'X||_F + ||XGX||_F), for every side.
Closed-loop H-infinity norms are computed here for every controller (plumb's included): lower
LFT with u = K y (positive feedback, D22 handled), stability from the closed-loop eigenvalues,
the norm by SLICOT AB13DD (Bruinsma-Steinbuch) and checked against a dense frequency sweep.

Usage: compare.py --problems DIR --plumb-medians FILE --out DIR [--quick]
Sets up its own virtual environment in benches/peers/.venv on first use.
"""

import argparse
import json
import os
import subprocess
import sys
import timeit
from pathlib import Path

HERE = Path(__file__).resolve().parent
SB10AD_GAMMA0 = 1e6
SB10AD_JOB = 1
SB10AD_GTOL = 1e-6
CT_HINFSYN_MAX_STATES = 20
LONG_CALL_S = 1.0

sys.path.insert(0, str(HERE))
from venv_setup import ensure_venv  # noqa: E402

ensure_venv(__file__)

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402
import scipy.signal as ssig  # noqa: E402
import slycot  # noqa: E402
import control  # noqa: E402
import mpmath  # noqa: E402


PEER_CACHE = {}
PLUMB_TIMER = {"path": None, "budget": 1.0}


def plumb_adjacent(name):
    """plumb's times for a case measured now, right after the peers (benches time-case binary):
    {variant: median seconds}, or {} without a timer."""
    if not PLUMB_TIMER["path"]:
        return {}
    r = subprocess.run([PLUMB_TIMER["path"], name, str(PLUMB_TIMER["budget"])],
                       capture_output=True, text=True)
    if r.returncode != 0:
        print(f"compare.py: time-case {name} failed: {r.stderr.strip()}", file=sys.stderr)
        return {}
    return json.loads(r.stdout)


def use_adjacent(entry, adjacent, key):
    """Put the adjacent plumb time in median_s (the ratio's basis), keep criterion's aside."""
    entry["criterion_median_s"] = entry.get("median_s")
    if adjacent.get(key) is not None:
        entry["median_s"] = adjacent[key]


def arr(v):
    return np.array(v, dtype=float)


def median_time(fn, quick):
    """Median seconds per call: timeit with `number` chosen for ~0.1-0.2 s per repeat."""
    t0 = timeit.timeit(fn, number=1)
    if t0 > LONG_CALL_S:
        # A call this long is timed once (the CPU is shared; repeats would take minutes).
        return float(t0)
    budget = 0.05 if quick else 0.2
    number = max(1, int(budget / max(t0, 1e-7)))
    repeats = 3 if quick else 7
    if t0 > 2.0:
        repeats = 2
    times = timeit.repeat(fn, number=number, repeat=repeats)
    return float(np.median(np.array(times) / number))


def care_residual(a, g, q, x):
    atx = a.T @ x
    xgx = x @ g @ x
    res = atx + atx.T - xgx + q
    den = np.linalg.norm(q) + 2 * np.linalg.norm(atx) + np.linalg.norm(xgx)
    return float(np.linalg.norm(res) / den) if den > 0 else float(np.linalg.norm(res))


# ---------------------------------------------------------------- closed loop and norms
def lft_lower(a, b, c, d, nmeas, ncon, ak, bk, ck, dk):
    """Closed loop w -> z of P with u = K y (positive feedback)."""
    nx = a.shape[0]
    nw = b.shape[1] - ncon
    nz = c.shape[0] - nmeas
    b1, b2 = b[:, :nw], b[:, nw:]
    c1, c2 = c[:nz], c[nz:]
    d11, d12 = d[:nz, :nw], d[:nz, nw:]
    d21, d22 = d[nz:, :nw], d[nz:, nw:]
    nk = ak.shape[0]
    # u = (I - Dk D22)^-1 (Ck xk + Dk C2 x + Dk D21 w);  y = C2 x + D21 w + D22 u
    e = np.linalg.inv(np.eye(ncon) - dk @ d22)
    u_x, u_xk, u_w = e @ dk @ c2, e @ ck, e @ dk @ d21
    y_x, y_xk, y_w = c2 + d22 @ u_x, d22 @ u_xk, d21 + d22 @ u_w
    acl = np.block([[a + b2 @ u_x, b2 @ u_xk], [bk @ y_x, ak + bk @ y_xk]])
    bcl = np.vstack([b1 + b2 @ u_w, bk @ y_w])
    ccl = np.hstack([c1 + d12 @ u_x, d12 @ u_xk])
    dcl = d11 + d12 @ u_w
    assert acl.shape == (nx + nk, nx + nk)
    return acl, bcl, ccl, dcl


def sweep_norm(a, b, c, d, npts=3000):
    """Lower bound on ||.||_inf from a dense log sweep plus golden-section refinement."""
    ev = np.linalg.eigvals(a)
    wmax = max(1e2, 10 * np.max(np.abs(ev))) if ev.size else 1e2
    ws = np.concatenate([[0.0], np.logspace(-3, np.log10(wmax), npts)])
    n = a.shape[0]
    eye = np.eye(n)

    def sv(w):
        h = c @ np.linalg.solve(1j * w * eye - a, b) + d
        return np.linalg.norm(h, 2)

    vals = np.array([sv(w) for w in ws])
    k = int(np.argmax(vals))
    lo, hi = ws[max(k - 1, 0)], ws[min(k + 1, len(ws) - 1)]
    phi = (np.sqrt(5) - 1) / 2
    x1, x2 = hi - phi * (hi - lo), lo + phi * (hi - lo)
    f1, f2 = sv(x1), sv(x2)
    for _ in range(60):
        if f1 > f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - phi * (hi - lo)
            f1 = sv(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + phi * (hi - lo)
            f2 = sv(x2)
    return float(max(vals[k], f1, f2))


def closed_loop_report(plant, ak, bk, ck, dk):
    a, b, c, d = (arr(plant[k]) for k in "abcd")
    acl, bcl, ccl, dcl = lft_lower(a, b, c, d, plant["nmeas"], plant["ncon"], ak, bk, ck, dk)
    alpha = float(np.max(np.linalg.eigvals(acl).real))
    stable = alpha < 0
    out = {"closed_loop_stable": bool(stable), "spectral_abscissa": alpha}
    if stable:
        try:
            n, m, p = acl.shape[0], bcl.shape[1], ccl.shape[0]
            gpeak, fpeak = slycot.ab13dd("C", "I", "S", "D", n, m, p, acl, np.eye(n), bcl, ccl, dcl)
            out["hinf_norm_ab13dd"] = float(gpeak[0] if np.ndim(gpeak) else gpeak)
        except Exception as ex:  # noqa: BLE001
            out["ab13dd_error"] = str(ex)
        out["hinf_norm_sweep"] = sweep_norm(acl, bcl, ccl, dcl)
        out["achieved_norm"] = out.get("hinf_norm_ab13dd", out["hinf_norm_sweep"])
    else:
        out["achieved_norm"] = float("inf")
    return out


# ---------------------------------------------------------------- cases
def run_care(prob, medians, quick):
    a, b, g, q = arr(prob["a"]), arr(prob["b"]), arr(prob["g"]), arr(prob["q"])
    r = np.diag(arr(prob["r"]))
    n = prob["n"]
    case = {"case": prob["name"], "kind": "care", "n": n, "plumb": {}, "peers": {}}
    for method in ("schur", "sign"):
        sol = prob.get("plumb", {}).get(method)
        med = medians.get(f"{prob['kind']}/{method}/{n}")
        entry = {"median_s": med * 1e-9 if med is not None else None}
        if sol is not None and sol.get("x") is not None:
            entry["residual"] = care_residual(a, g, q, arr(sol["x"]))
        elif sol is not None:
            entry["error"] = sol.get("error")
        case["plumb"][method] = entry

    if prob["name"] in PEER_CACHE:
        case["peers"] = PEER_CACHE[prob["name"]]
        return case
    peers = {
        "scipy.solve_continuous_are": lambda: sla.solve_continuous_are(a, b, q, r),
        "SB02MD": lambda: slycot.sb02md(n, a, g, q, "C")[0],
    }
    for name, fn in peers.items():
        entry = {}
        try:
            x = fn()
            entry["residual"] = care_residual(a, g, q, np.asarray(x))
            entry["median_s"] = median_time(fn, quick)
        except Exception as ex:  # noqa: BLE001
            entry["error"] = f"{type(ex).__name__}: {ex}"
        case["peers"][name] = entry
    adjacent = plumb_adjacent(prob["name"])
    for method in ("schur", "sign"):
        use_adjacent(case["plumb"][method], adjacent, method)
    return case


def run_hinf(prob, medians, quick):
    plant = prob["plant"]
    n = arr(plant["a"]).shape[0]
    case = {"case": prob["name"], "kind": "hinfsyn", "n": n, "plumb": {}, "peers": {}}
    pl = prob.get("plumb", {})
    bench_id = "hinfsyn/seed" if prob["name"] == "hinfsyn_seed" else \
        "hinfsyn/" + prob["name"].removeprefix("hinfsyn_design_")
    entry = {"median_s": medians.get(bench_id, None), "levels": pl.get("levels")}
    if entry["median_s"] is not None:
        entry["median_s"] *= 1e-9
    if pl.get("controller"):
        k = pl["controller"]
        entry.update({"gamma": pl.get("gamma"), "gamma_opt": pl.get("gamma_opt"),
                      "reported_achieved_norm": pl.get("achieved_norm")})
        entry.update(closed_loop_report(plant, *(arr(k[x]) for x in "abcd")))
    else:
        entry["error"] = pl.get("error", "no plumb controller exported")
    case["plumb"]["hinfsyn"] = entry
    if prob["name"] in PEER_CACHE:
        case["peers"] = PEER_CACHE[prob["name"]]
    else:
        run_hinf_peers(case, prob, quick)
    adjacent = plumb_adjacent(prob["name"])
    use_adjacent(case["plumb"]["hinfsyn"], adjacent, "hinfsyn")
    # the same synthesis without plumb's conditioning step (SB10AD has none): like for like
    if adjacent.get("hinfsyn_conditioning_off") is not None:
        case["plumb"]["hinfsyn"]["conditioning_off_median_s"] = adjacent["hinfsyn_conditioning_off"]
    return case


def run_hinf_peers(case, prob, quick):
    """SB10AD (and python-control's hinfsyn on small plants) on the case, into case["peers"]."""
    plant = prob["plant"]
    a, b, c, d = (arr(plant[k]) for k in "abcd")
    nmeas, ncon = plant["nmeas"], plant["ncon"]
    n, m, p = a.shape[0], b.shape[1], c.shape[0]

    # SB10AD needs a starting level "sufficiently large"; 1e6 is far above any level of this
    # plant. (python-control starts from 1e100, which makes its scan much longer.)
    # job 1 (bisection) to gtol 1e-6, as the measurements and MATLAB's default
    def sb10ad():
        return slycot.sb10ad(n, m, p, ncon, nmeas, SB10AD_GAMMA0, a, b, c, d,
                             job=SB10AD_JOB, gtol=SB10AD_GTOL)

    def ct_hinfsyn():
        return control.hinfsyn(control.ss(a, b, c, d), nmeas, ncon)

    solvers = [("SB10AD", sb10ad)]
    # python-control starts SB10AD at gamma = 1e100: minutes per call on the tall buildings
    if n <= CT_HINFSYN_MAX_STATES:
        solvers.append(("control.hinfsyn", ct_hinfsyn))
    for name, fn in solvers:
        e = {}
        try:
            out = fn()
            if name == "SB10AD":
                gam, ak, bk, ck, dk = out[0], out[1], out[2], out[3], out[4]
            else:
                kk, _, gam, _ = out
                ak, bk, ck, dk = kk.A, kk.B, kk.C, kk.D
            e["gamma"] = float(gam)
            e.update(closed_loop_report(plant, np.asarray(ak), np.asarray(bk), np.asarray(ck), np.asarray(dk)))
            e["median_s"] = median_time(fn, quick)
            if name == "SB10AD":
                # Cross-check of the LFT above: SB10AD's own closed loop (Ac, Bc, Cc, Dc).
                ac, bc, cc, dc = (np.asarray(v) for v in out[5:9])
                try:
                    nn = ac.shape[0]
                    g2, _ = slycot.ab13dd("C", "I", "S", "D", nn, bc.shape[1], cc.shape[0], ac, np.eye(nn), bc, cc, dc)
                    e["own_closed_loop_norm_ab13dd"] = float(g2[0] if np.ndim(g2) else g2)
                except Exception as ex:  # noqa: BLE001
                    e["own_closed_loop_error"] = str(ex)
                e["gamma0"] = SB10AD_GAMMA0
                e["controller"] = {k: np.asarray(v).tolist() for k, v in zip("abcd", (ak, bk, ck, dk))}
        except Exception as ex:  # noqa: BLE001
            e["error"] = f"{type(ex).__name__}: {ex}"
        case["peers"][name] = e


def foh_matrices(a, b, dt, digits=None):
    """FOH (triangle-hold) discretisation from the block exponential
    exp([[A dt, B dt, 0], [0, 0, I], [0, 0, 0]]) = [[Phi, G1, G2], [0, I, I], [0, 0, I]],
    x[k+1] = Phi x[k] + (G1 - G2) u[k] + G2 u[k+1]; in `digits`-digit arithmetic (mpmath)
    when given, else scipy.linalg.expm."""
    n, m = a.shape[0], b.shape[1]
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n] = a * dt
    big[:n, n:n + m] = b * dt
    big[n:n + m, n + m:] = np.eye(m)
    if digits:
        with mpmath.workdps(digits):
            e = np.array(mpmath.expm(mpmath.matrix(big.tolist())).tolist(), dtype=float)
    else:
        e = sla.expm(big)
    phi, g1, g2 = e[:n, :n], e[:n, n:n + m], e[:n, n + m:]
    return phi, g1 - g2, g2


def foh_run(phi, g0, g1, c, d, u):
    """The FOH recursion in double precision (its own rounding is ~1e-14 here)."""
    steps = u.shape[0]
    x = np.zeros(phi.shape[0])
    y = np.zeros((steps, c.shape[0]))
    for k in range(steps):
        y[k] = c @ x + d @ u[k]
        if k + 1 < steps:
            x = phi @ x + g0 @ u[k] + g1 @ u[k + 1]
    return y


def run_lsim(prob, medians, quick):
    sysm = prob["system"]
    a, b, c, d = (arr(sysm[k]) for k in "abcd")
    u = arr(prob["u"])
    dt = prob["dt"]
    t = dt * np.arange(len(u))
    case = {"case": prob["name"], "kind": "lsim", "n": a.shape[0], "steps": len(u), "plumb": {}, "peers": {}}
    med = medians.get(prob.get("bench_id", "lsim_foh/seed_el_centro"))
    y_pl = arr(prob["plumb"]["y"]) if prob.get("plumb", {}).get("y") is not None else None
    fn = lambda: ssig.lsim((a, b, c, d), u, t, interp=True)  # noqa: E731
    _, y_sc, _ = fn()
    cached = PEER_CACHE.get(prob["name"], {}).get("scipy.signal.lsim")
    y_sc = np.asarray(y_sc).reshape(len(u), -1)
    peak = np.max(np.abs(y_sc), axis=0)
    peak[peak == 0] = 1.0

    def dev(y1, y2):
        return float(np.max(np.max(np.abs(y1 - y2), axis=0) / peak))

    # Reference: the exact FOH matrices in 60-digit arithmetic, then the recursion.
    u2 = u.reshape(len(u), -1)
    y_ref = foh_run(*foh_matrices(a, b, dt, digits=60), c, d, u2)
    # The problem's own conditioning: the same reference on A and B with every entry
    # perturbed by half an ulp (the rounding of the data when it was stored).
    rng = np.random.default_rng(1)
    a_p = a * (1 + 2.0**-53 * rng.choice([-1.0, 1.0], size=a.shape))
    b_p = b * (1 + 2.0**-53 * rng.choice([-1.0, 1.0], size=b.shape))
    data_cond = dev(foh_run(*foh_matrices(a_p, b_p, dt, digits=60), c, d, u2), y_ref)

    e_pl = {"median_s": med * 1e-9 if med is not None else None}
    if y_pl is not None:
        if y_pl.shape != y_sc.shape:
            y_pl = y_pl.T
        e_pl["max_rel_deviation_vs_scipy"] = dev(y_pl, y_sc)
        e_pl["max_rel_error_vs_reference"] = dev(y_pl, y_ref)
    case["plumb"]["lsim_foh"] = e_pl
    case["data_conditioning"] = data_cond
    case["peers"]["scipy.signal.lsim"] = {"median_s": cached["median_s"] if cached else median_time(fn, quick),
                                          "max_rel_deviation_vs_plumb": e_pl.get("max_rel_deviation_vs_scipy"),
                                          "max_rel_error_vs_reference": dev(y_sc, y_ref)}
    use_adjacent(e_pl, plumb_adjacent(prob["name"]), "lsim_foh")
    return case


def run_expm(prob, medians, quick):
    a = arr(prob["a"])
    n = a.shape[0]
    case = {"case": prob["name"], "kind": "expm", "n": n, "plumb": {}, "peers": {}}
    med = medians.get(f"expm/{n}")
    e = {"median_s": med * 1e-9 if med is not None else None}
    ref = sla.expm(a)
    if prob.get("plumb", {}).get("expm") is not None:
        e["rel_diff_vs_scipy"] = float(np.linalg.norm(arr(prob["plumb"]["expm"]) - ref) / np.linalg.norm(ref))
    case["plumb"]["expm"] = e
    cached = PEER_CACHE.get(prob["name"], {}).get("scipy.linalg.expm")
    case["peers"]["scipy.linalg.expm"] = cached or {"median_s": median_time(lambda: sla.expm(a), quick)}
    use_adjacent(e, plumb_adjacent(prob["name"]), "expm")
    return case


# ---------------------------------------------------------------- report
def fmt_t(s):
    if s is None:
        return "-"
    if s >= 1:
        return f"{s:.3g} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e6:.3g} us"


def fmt_x(v):
    if v is None:
        return "-"
    if isinstance(v, float) and not np.isfinite(v):
        return "inf"
    return f"{v:.2e}" if isinstance(v, float) else str(v)


def ratio(peer, mine):
    if peer is None or mine is None or mine <= 0:
        return None
    return peer / mine


def write_report(cases, out_dir, meta):
    lines = ["# plumb vs peers", "", meta, ""]
    care = [c for c in cases if c["kind"] == "care"]
    if care:
        lines += ["## CARE  A'X + XA - XGX + Q = 0", "",
                  "Residual: ||A'X+XA-XGX+Q||_F / (||Q||_F + 2||A'X||_F + ||XGX||_F). "
                  "Ratio = peer time / plumb time (> 1: plumb faster).", "",
                  "| case | plumb Schur | plumb Sign | SB02MD | scipy | SB02MD/Schur | SB02MD/Sign | scipy/Schur "
                  "| res Schur | res Sign | res SB02MD | res scipy |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for c in care:
            ps, pg = c["plumb"]["schur"], c["plumb"]["sign"]
            sb, sc = c["peers"]["SB02MD"], c["peers"]["scipy.solve_continuous_are"]
            row = [c["case"], fmt_t(ps.get("median_s")), fmt_t(pg.get("median_s")), fmt_t(sb.get("median_s")),
                   fmt_t(sc.get("median_s")),
                   fmt_x(ratio(sb.get("median_s"), ps.get("median_s"))),
                   fmt_x(ratio(sb.get("median_s"), pg.get("median_s"))),
                   fmt_x(ratio(sc.get("median_s"), ps.get("median_s"))),
                   fmt_x(ps.get("residual", ps.get("error"))), fmt_x(pg.get("residual", pg.get("error"))),
                   fmt_x(sb.get("residual", sb.get("error"))), fmt_x(sc.get("residual", sc.get("error")))]
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    for c in (c for c in cases if c["kind"] == "hinfsyn"):
        lines += [f"## H-infinity synthesis, {c['case']} ({c['n']} states)", "",
                  "Achieved norm: closed-loop ||T_zw||_inf of the returned controller, computed here "
                  "(lower LFT, SLICOT AB13DD; sweep = dense frequency sweep lower bound).", "",
                  "| solver | median | ratio vs plumb | gamma reported | achieved (AB13DD) | achieved (sweep) "
                  "| stable | achieved <= gamma |",
                  "|---|---|---|---|---|---|---|---|"]
        mine = c["plumb"]["hinfsyn"].get("median_s")
        for name, e in [("plumb hinfsyn", c["plumb"]["hinfsyn"])] + list(c["peers"].items()):
            if "error" in e and "achieved_norm" not in e:
                lines.append(f"| {name} | error: {e['error']} |  |  |  |  |  |  |")
                continue
            ok = e.get("achieved_norm") is not None and e.get("gamma") is not None and \
                e["achieved_norm"] <= e["gamma"] * (1 + 1e-6)
            lines.append("| " + " | ".join([
                name + (f" ({e['levels']} levels)" if e.get("levels") else ""), fmt_t(e.get("median_s")),
                "1" if name.startswith("plumb") else fmt_x(ratio(e.get("median_s"), mine)),
                fmt_x(e.get("gamma")), fmt_x(e.get("hinf_norm_ab13dd")), fmt_x(e.get("hinf_norm_sweep")),
                str(e.get("closed_loop_stable")), str(ok)]) + " |")
        sb = c["peers"].get("SB10AD", {})
        if "own_closed_loop_norm_ab13dd" in sb:
            lines += ["", f"SB10AD (started at gamma = {sb.get('gamma0'):g}) reports gamma = {fmt_x(sb.get('gamma'))}; "
                      f"the H-infinity norm of its own returned closed loop (Ac, Bc, Cc, Dc) is "
                      f"{fmt_x(sb['own_closed_loop_norm_ab13dd'])} (AB13DD), which cross-checks the LFT used here."]
        pl = c["plumb"]["hinfsyn"]
        if pl.get("conditioning_off_median_s") is not None:
            sbt = sb.get("median_s")
            lines += ["", f"plumb without its conditioning step (HinfOptions::conditioning = Off, "
                      f"the controller at gamma_opt as SB10AD's): {fmt_t(pl['conditioning_off_median_s'])}"
                      f"; SB10AD / plumb = {fmt_x(ratio(sbt, pl['conditioning_off_median_s']))}."]
        if pl.get("reported_achieved_norm") is not None:
            lines += ["", f"plumb reports gamma = {fmt_x(pl.get('gamma'))}, gamma_opt = {fmt_x(pl.get('gamma_opt'))}, "
                      f"achieved norm = {fmt_x(pl.get('reported_achieved_norm'))} (its own Bruinsma-Steinbuch); "
                      f"recomputed here: {fmt_x(pl.get('hinf_norm_ab13dd'))} (AB13DD)."]
        lines.append("")
    sims = [c for c in cases if c["kind"] == "lsim"]
    if sims:
        lines += ["## FOH simulation of the seed closed loop over El Centro", "",
                  "Deviations are max over outputs of max_k |y - y'| / peak |y|. Reference: the exact FOH "
                  "matrices computed in 60-digit arithmetic (mpmath), then the recursion. Data "
                  "conditioning: how far the reference itself moves when every entry of A and B is "
                  "perturbed by half an ulp (the rounding of the stored data): no double-precision "
                  "method can be expected closer to the reference than that.", "",
                  "| case | states, steps | plumb lsim (FOH) | scipy.signal.lsim (interp=True) | ratio "
                  "| plumb vs scipy | plumb vs reference | scipy vs reference | data conditioning |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for c in sims:
            p, s = c["plumb"]["lsim_foh"], c["peers"]["scipy.signal.lsim"]
            lines.append(f"| {c['case']} | {c['n']}, {c['steps']} | {fmt_t(p.get('median_s'))} | "
                         f"{fmt_t(s.get('median_s'))} | {fmt_x(ratio(s.get('median_s'), p.get('median_s')))} | "
                         f"{fmt_x(p.get('max_rel_deviation_vs_scipy'))} | {fmt_x(p.get('max_rel_error_vs_reference'))} | "
                         f"{fmt_x(s.get('max_rel_error_vs_reference'))} | {fmt_x(c.get('data_conditioning'))} |")
        lines.append("")
    ex = [c for c in cases if c["kind"] == "expm"]
    if ex:
        lines += ["## Matrix exponential", "", "| n | plumb expm | scipy.linalg.expm | ratio | rel. difference |",
                  "|---|---|---|---|---|"]
        for c in ex:
            p, s = c["plumb"]["expm"], c["peers"]["scipy.linalg.expm"]
            lines.append(f"| {c['n']} | {fmt_t(p.get('median_s'))} | {fmt_t(s.get('median_s'))} | "
                         f"{fmt_x(ratio(s.get('median_s'), p.get('median_s')))} | {fmt_x(p.get('rel_diff_vs_scipy'))} |")
        lines.append("")
    (out_dir / "compare.md").write_text("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", required=True, type=Path)
    ap.add_argument("--plumb-medians", required=True, type=Path, help="JSON {criterion full id: median ns}")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--plumb-timer", type=Path, default=None,
                    help="benches' time-case binary: re-time plumb on each case right after its peers")
    ap.add_argument("--only", default=None, help="substring filter on case names")
    ap.add_argument("--max-n", type=int, default=None, help="skip CARE cases larger than this")
    ap.add_argument("--reuse-peers", type=Path, default=None,
                    help="take peer timings/accuracies from an earlier compare-peers.json (re-report plumb only)")
    args = ap.parse_args()
    if args.reuse_peers is not None and args.reuse_peers.exists():
        PEER_CACHE.update({c["case"]: c["peers"] for c in json.loads(args.reuse_peers.read_text())["cases"]})

    if args.plumb_timer is not None:
        PLUMB_TIMER["path"] = str(args.plumb_timer)
        PLUMB_TIMER["budget"] = 0.3 if args.quick else 1.0
    medians = json.loads(args.plumb_medians.read_text()) if args.plumb_medians.exists() else {}
    files = sorted(args.problems.glob("*.json"))
    if not files:
        sys.exit(f"compare.py: no problem files in {args.problems}")

    def order(f):
        name = f.stem
        head = name.rsplit("_n", 1)
        return (head[0], int(head[1]) if len(head) == 2 and head[1].isdigit() else 0)

    cases = []
    for f in sorted(files, key=order):
        if args.only and args.only not in f.stem:
            continue
        if args.max_n is not None and f.stem.startswith("care_") and order(f)[1] > args.max_n:
            continue
        prob = json.loads(f.read_text())
        prob.setdefault("name", f.stem)
        kind = prob["kind"]
        print(f"compare.py: {f.stem}", file=sys.stderr, flush=True)
        if kind in ("care_random", "care_hinf"):
            cases.append(run_care(prob, medians, args.quick))
        elif kind == "hinfsyn":
            cases.append(run_hinf(prob, medians, args.quick))
        elif kind == "lsim":
            cases.append(run_lsim(prob, medians, args.quick))
        elif kind == "expm":
            cases.append(run_expm(prob, medians, args.quick))

    args.out.mkdir(parents=True, exist_ok=True)
    meta = (f"numpy {np.__version__}, scipy {scipy.__version__}, slycot {slycot.__version__}, "
            f"control {control.__version__}; BLAS threads: OPENBLAS_NUM_THREADS="
            f"{os.environ.get('OPENBLAS_NUM_THREADS')} (default 1, see venv_setup.py); "
            f"{'quick' if args.quick else 'full'} timing mode (timeit median). "
            + ("plumb times: measured by benches' time-case right after the peers on each case "
               "(same minute, same batching as timeit); criterion medians are in medians.md."
               if args.plumb_timer is not None else "plumb times: criterion medians."))

    def clean(o):
        if isinstance(o, float) and not np.isfinite(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items() if k != "controller"}
        if isinstance(o, list):
            return [clean(v) for v in o]
        return o

    (args.out / "compare.json").write_text(json.dumps({"meta": meta, "cases": clean(cases)}, indent=1))
    (args.out / "compare-peers.json").write_text(json.dumps({"meta": meta, "cases": [
        {"case": c["case"], "peers": c["peers"]} for c in clean(cases)]}))
    # SB10AD's controller, for a Rust-side check of its achieved norm.
    for c in cases:
        k = c.get("peers", {}).get("SB10AD", {}).get("controller")
        if k:
            (args.out / f"{c['case']}_sb10ad_controller.json").write_text(json.dumps(k))
    write_report(cases, args.out, meta)
    print(f"compare.py: wrote {args.out / 'compare.md'} and compare.json", file=sys.stderr)


if __name__ == "__main__":
    main()
