#!/usr/bin/env bash
# `cargo install --path xtask` into a temporary root, then the installed `plumb` run from
# another folder on a config that names shipped records (one by the repository's relative
# path, one by file name): they must come from the binary itself, not from the clone.
# With --locked the install reuses the workspace's release build (seconds after
# `cargo xtask ...`).
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd -P)"
root="$(mktemp -d)"
work="$(mktemp -d)"
trap 'rm -rf "$root" "$work"' EXIT

cargo install --quiet --locked --path xtask --root "$root"
bin="$root/bin/plumb"
[ -x "$bin" ] || { echo "install-check: no plumb in $root/bin" >&2; exit 1; }
"$bin" --version >/dev/null

# No path of the clone's records compiled in (plumb-excitation used to locate records/ from
# its manifest folder at compile time).
for p in "$repo/records" "$repo/crates/excitation"; do
    if grep -aqF "$p" "$bin"; then
        echo "install-check: the binary holds the clone's path $p" >&2
        exit 1
    fi
done

cat >"$work/study.toml" <<'TOML'
name = "installed"
[structure]
stories = 3
masses_kg = 2.0e5
stiffnesses_n_per_m = 1.0e8
heights_m = 3.5
[structure.damping]
kind = "rayleigh"
ratios = [0.02, 0.02]
modes = [1, 2]
[sensors]
kind = "absolute_acceleration"
floors = [1, 3]
[controller_fragility]
buildings = 0
[[controllers]]
name = "uncontrolled"
kind = "none"
[[controllers]]
name = "lqg"
kind = "lqg"
[[excitations]]
name = "elcentro"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 4.0]
[[excitations]]
name = "pacoima"
kind = "record"
file = "RSN77_SFERN_PUL164.AT2"
window_s = [0.0, 4.0]
TOML

# Outside cargo and the clone, without PLUMB_RECORDS_DIR.
(cd "$work" && env -u CARGO -u PLUMB_RECORDS_DIR "$bin" experiment study.toml --quiet)
summary="$work/target/experiments/installed/summary.json"
python3 - "$summary" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
runs = {(r["controller"], r["excitation"]): r for r in s["runs"]}
assert len(runs) == 4, runs.keys()
for r in runs.values():
    assert r.get("status", "ok") == "ok", r
    assert max(r["peak_drift_m"]) > 0, r
desc = {e["name"]: e["description"] for e in s["excitations"]}
assert "RSN6_IMPVALL_ELC180.AT2" in desc["elcentro"], desc
assert "RSN77_SFERN_PUL164.AT2" in desc["pacoima"], desc
print("install-check: the installed plumb ran shipped records from", sys.argv[1].rsplit("/target", 1)[0])
PY
