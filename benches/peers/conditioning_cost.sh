#!/usr/bin/env bash
# Instructions (callgrind) and medians (time-case) of one hinfsyn call, default options and
# the conditioning step off, on the seed's four designs and the synchronised 20- and 50-story
# buildings: the cost of the conditioning step (benches/results/conditioning.md).
# Usage: benches/peers/conditioning_cost.sh [CASE...]  (from the repository root; needs valgrind)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
target=${CARGO_TARGET_DIR:-$root/benches/target}
cargo build --release --manifest-path "$root/benches/Cargo.toml" --bin hinf-levels --bin time-case
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(hinfsyn_design_hinf hinfsyn_design_hinf-sync hinfsyn_design_robust-hinf
    hinfsyn_design_robust-hinf-sync hinfsyn_sync20 hinfsyn_sync50)
out=$(mktemp -d)
echo "load: $(uptime)"
echo "| case | options | instructions (M) | levels of the step | gamma / gamma_opt |"
echo "|---|---|---|---|---|"
for c in "${cases[@]}"; do
    for o in default conditioning_off; do
        valgrind --tool=callgrind --callgrind-out-file="$out/cg" "$target/release/hinf-levels" "$c" 1 \
            --options "$o" >"$out/json" 2>"$out/log"
        ir=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out/log")
        python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(f\"| {d['case']} | {d['options']} | {int(sys.argv[2])/1e6:.1f} | {d['conditioning_levels']} | {d['gamma']/d['gamma_opt']:.4f} |\")" "$out/json" "$ir"
    done
done
echo
echo "time-case medians (s), same minute per case:"
for c in "${cases[@]}"; do "$target/release/time-case" "$c" 1; done
rm -rf "$out"
