"""The seed study's synchronised H-infinity design from Python, notebook style.

1. the seed building (docs/SEED.md) and its synchronised generalised plant
   z = [100 (I + T) q; 1.0 u];
2. hinfsyn with plumb's verified gamma iteration, and its certificate;
3. the controller's fragility: 200 buildings with story stiffness +-10 % and floor mass
   +-5 % (uniform, built directly) closed with the controller, and the mu-based guaranteed
   stability radius (robstab) of the same box;
4. El Centro 1940 N-S: the peak drift of every story with and without the controller, the
   ASCE benchmark criteria of the run (plumb-assess), and a figure of the drifts (matplotlib,
   when installed).

Run from anywhere after ``pip install ./python``::

    python python/examples/seed_sync.py [--out FIGURE.png]
"""

import argparse
import time

import numpy as np

import plumb

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="seed_sync_drifts.png", help="figure file (PNG)")
parser.add_argument("--buildings", type=int, default=200, help="buildings of the fragility check")
args = parser.parse_args()

# %% 1. the building and the synchronised plant
building = plumb.seed_building()
print(f"seed building: {building.nfloors} floors, natural frequencies "
      f"{np.round(building.natural_frequencies(), 2)} rad/s")
sp = plumb.synchronised_plant(building, alpha=1.0, error_weight=100.0, effort_weight=1.0)
print(sp)

# %% 2. H-infinity synthesis; every level is verified on the closed loop
t0 = time.perf_counter()
K, CL, gam, rcond = res = plumb.hinfsyn(sp.P, sp.nmeas, sp.ncon)
print(f"hinfsyn in {1e3 * (time.perf_counter() - t0):.1f} ms: gamma_opt {res.gamma_opt:.4f}, "
      f"controller level {gam:.4f}, achieved closed-loop norm {res.achieved_norm:.4f} "
      f"(independent, at {res.peak_frequency:.2f} rad/s), certified: {res.certified}")
print(f"  controller: {K.nstates} states, fastest pole {res.fastest_pole:.3g} rad/s, "
      f"stable: {res.controller_stable}")

# %% 3. fragility: buildings sampled in the box, built directly, and the guaranteed radius
ub = plumb.uncertain_building(building, stiffness=0.10, mass=0.05)
rng = np.random.default_rng(2016)
stable = 0
for _ in range(args.buildings):
    delta = rng.uniform(-1.0, 1.0, ub.ndelta)
    cl = plumb.lft(ub.direct_plant(delta), K, ub.nmeas, ub.ncon)
    stable += bool(np.max(plumb.poles(cl).real) < 0)
rs = ub.robstab(K)
print(f"fragility: {stable} of {args.buildings} buildings with stiffness +-10 % and mass +-5 % "
      f"stable; guaranteed stable for {rs.margin_lower:.3f} times the box "
      f"(mu peak {rs.mu_peak:.3f} at {rs.critical_frequency:.1f} rad/s)")
if stable < args.buildings:
    print("  WARNING: the controller destabilises some buildings of the box (fragile design)")

# %% 4. El Centro: peak drifts with and without the controller
rec = plumb.el_centro()
names = sp.physical_output_names


def histories(sys):
    """The drifts (m), absolute accelerations (m/s^2), forces (N) and floor velocities (m/s)
    under El Centro."""
    u = np.zeros((sys.ninputs, rec.accel_mps2.shape[0]))
    u[0] = rec.accel_mps2  # ground acceleration; sensor noises zero
    _, y = plumb.forced_response(sys, rec.time, u, squeeze=False)
    y = np.asarray(y)
    rows = lambda prefix: [names.index(f"{prefix}{j}") for j in range(1, building.nfloors + 1)]  # noqa: E731
    return {"drift": y[rows("drift_story")], "abs_acceleration": y[rows("acc_abs_floor")],
            "force": y[rows("force_u")],  # the actuator forces, N
            "velocity": y[rows("vel_floor")]}


h0, h1 = histories(sp.closed_loop(None)), histories(sp.closed_loop(K))
open_loop, closed = h0["drift"], h1["drift"]
p0, p1 = np.abs(open_loop).max(axis=1), np.abs(closed).max(axis=1)
print("\npeak drift per story (m)")
print("story  uncontrolled  hinf-sync  reduction")
for j in range(building.nfloors):
    print(f"{j + 1:>5}  {p0[j]:>12.3e}  {p1[j]:>9.3e}  {100 * (1 - p1[j] / p0[j]):>8.0f} %")
print(f"largest: {p0.max():.3e} m uncontrolled, {p1.max():.3e} m with hinf-sync "
      f"({100 * (1 - p1.max() / p0.max()):.0f} % less)")

# %% 5. the ASCE benchmark criteria of the run (ratios to the uncontrolled run: J1-J3, J7-J9)
masses = np.diag(building.mass)
c = plumb.benchmark_criteria(masses, building.heights, h1, {k: h0[k] for k in ("drift", "abs_acceleration")},
                             actuator_stories=range(1, building.nfloors + 1), controller="hinf-sync",
                             sensors=sp.nmeas, controller_order=K.nstates)
print(f"benchmark criteria: J1 peak drift ratio {c['peak_drift_ratio']:.3f}, J2 peak acceleration "
      f"{c['peak_acceleration']:.3f}, J3 peak base shear {c['peak_base_shear']:.3f}, J7 normed drift "
      f"{c['normed_drift_ratio']:.3f}; peak force {100 * c['peak_force_over_weight']:.2f} % of the weight")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib not installed: no figure)")
else:
    fig, axes = plt.subplots(building.nfloors, 1, sharex=True, figsize=(8, 9))
    for j, ax in enumerate(axes[::-1]):
        ax.plot(rec.time, 100 * open_loop[j], lw=0.7, label="uncontrolled")
        ax.plot(rec.time, 100 * closed[j], lw=0.9, label="hinf-sync")
        ax.set_ylabel(f"story {j + 1}\ndrift (cm)")
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Seed building under El Centro 1940 N-S: inter-story drifts")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure: {args.out}")
