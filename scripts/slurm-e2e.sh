#!/usr/bin/env bash
# End-to-end check of plumb on Slurm. Brings up a one-node Slurm cluster on this machine
# (Debian's slurm-wlm and munge, a minimal slurm.conf, slurmctld and slurmd as background
# processes, no systemd), submits a sharded study with `plumb slurm --submit` (a job array
# and a merge job with --dependency=afterok), waits for both, and compares every merged
# output file with an unsharded run of the same config. Exits 0 only when all are equal.
#
#   scripts/slurm-e2e.sh [CONFIG] [TASKS]     (default: configs/fragility.toml, 4 tasks)
#
# Needs root or sudo (packages, munged, slurmd). Stops the daemons it started on exit.
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:-configs/fragility.toml}
tasks=${2:-4}
sudo=""
[ "$(id -u)" = 0 ] || sudo=sudo
t_start=$(date +%s)

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/plumb-slurm.XXXXXX)
chmod 755 "$work"
pids=()
started_munge=0
cleanup() {
    for p in "${pids[@]}"; do $sudo kill "$p" 2>/dev/null || true; done
    if [ "$started_munge" = 1 ]; then $sudo pkill -x munged 2>/dev/null || true; fi
}
trap cleanup EXIT

echo "== munge"
if [ ! -s /etc/munge/munge.key ]; then
    $sudo mungekey --create --force 2>/dev/null || $sudo /usr/sbin/create-munge-key -f
    $sudo chown munge:munge /etc/munge/munge.key
fi
if ! pgrep -x munged >/dev/null; then
    $sudo mkdir -p /run/munge
    $sudo chown munge:munge /run/munge
    if [ -z "$sudo" ]; then runuser -u munge -- /usr/sbin/munged; else sudo -u munge /usr/sbin/munged; fi
    started_munge=1
fi
munge -n | unmunge >/dev/null

echo "== slurm (one node: $(hostname -s), $(nproc) CPUs)"
host=$(hostname -s)
mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.8}' /proc/meminfo)
mkdir -p "$work/state" "$work/spool"
cat >"$work/slurm.conf" <<EOF
ClusterName=plumb-e2e
SlurmctldHost=$host
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=e2e Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
$sudo env SLURM_CONF="$SLURM_CONF" slurmctld -D -f "$SLURM_CONF" >"$work/ctld.out" 2>&1 &
pids+=($!)
$sudo env SLURM_CONF="$SLURM_CONF" slurmd -D -f "$SLURM_CONF" >"$work/d.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then break; fi
    sleep 1
done
sinfo -h -o %T | grep -qE '^(idle|mixed|allocated)' || {
    echo "slurm did not come up; logs in $work"
    exit 1
}

echo "== building plumb"
cargo build --release --quiet -p plumb --bin plumb
plumb=$(pwd)/target/release/plumb

echo "== unsharded run of $config"
t0=$(date +%s.%N)
"$plumb" experiment "$config" --quiet --out "$work/single"
t1=$(date +%s.%N)

echo "== sharded run: $tasks array tasks and a merge job"
"$plumb" slurm "$config" --tasks "$tasks" --partition e2e --time 00:30:00 --out "$work/merged" --submit
for _ in $(seq 1800); do
    [ -z "$(squeue -h 2>/dev/null)" ] && break
    sleep 1
done
t2=$(date +%s.%N)
if [ -n "$(squeue -h)" ]; then
    echo "jobs still queued after 30 min:"
    squeue
    exit 1
fi

echo "== comparing merged and unsharded outputs"
status=0
files=$(cd "$work/single" && find . -type f | sort)
for f in $files; do
    # timings.json holds wall-clock times: the one file two runs do not share
    [ "$f" = "./timings.json" ] && continue
    if ! cmp -s "$work/single/$f" "$work/merged/$f"; then
        echo "differs or missing: $f"
        status=1
    fi
done
extra=""
if [ -d "$work/merged" ]; then
    extra=$(cd "$work/merged" && find . -type f | sort | comm -13 <(echo "$files") -)
else
    echo "no merged outputs: the merge job wrote nothing"
fi
if [ -n "$extra" ]; then
    echo "only in the merged outputs: $extra"
    status=1
fi
if [ "$status" = 0 ]; then
    printf '%s files equal byte for byte; unsharded %.1f s, Slurm round trip (submit to merged) %.1f s, script %d s\n' \
        "$(echo "$files" | wc -l)" "$(awk "BEGIN{print $t1 - $t0}")" "$(awk "BEGIN{print $t2 - $t1}")" "$(($(date +%s) - t_start))"
else
    echo "task logs: $work/merged-slurm/logs"
    tail -n 20 "$work"/merged-slurm/logs/* || true
fi
exit $status
