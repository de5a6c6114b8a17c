#!/usr/bin/env bash
# The Slurm recipe on a real Slurm: installs Debian's slurm-wlm and munge if needed, starts
# munged, slurmctld and slurmd for a one-node cluster on this machine, submits the smoke-budget
# maze2d study through submit.sh (data job, a 3-task array over its 10 runs, report job), waits,
# and checks that its results.json and every checkpoint equal a single-process
# `mpdt reproduce` of the same study byte for byte.
#
#   scripts/slurm/test_local.sh            # MPDT defaults to target/debug/mpdt
#
# Where the daemons cannot be started (not root, no apt, no munge) it prints SKIPPED and the
# reason and exits 0; MPDT_REQUIRE_SLURM=1 turns that into a failure.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
MPDT=${MPDT:-$root/target/debug/mpdt}
export MPDT
skip() {
    if [[ "${MPDT_REQUIRE_SLURM:-0}" == 1 ]]; then
        echo "slurm test: FAILED: $*" >&2
        exit 1
    fi
    echo "slurm test: SKIPPED: $*"
    exit 0
}
[[ -x "$MPDT" ]] || { echo "slurm test: no mpdt binary at $MPDT (cargo build first)" >&2; exit 1; }
[[ $(id -u) == 0 ]] || skip "starting munged, slurmctld and slurmd here needs root"
if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
    command -v apt-get > /dev/null || skip "no slurmctld/munged and no apt-get to install them"
    install() {
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            slurm-wlm munge > /dev/null
    }
    # a fresh machine may have no package lists yet
    install || { apt-get update -qq > /dev/null && install; } ||
        skip "apt-get could not install slurm-wlm and munge"
fi

work=$(mktemp -d /tmp/mpdt-slurm.XXXXXX)
chmod 755 "$work"
export SLURM_CONF=$work/slurm.conf
host=$(hostname -s)
passed=0
cleanup() {
    local pid
    for pid in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
        [[ -f $pid ]] && kill "$(cat "$pid")" 2> /dev/null || true
    done
    sleep 1
    if [[ $passed == 1 ]]; then
        rm -rf "$work"
    else
        echo "slurm test: daemon logs and the study are kept in $work" >&2
    fi
}
trap cleanup EXIT

# munge: a key of our own and a daemon on our own socket, so a host's munged is never touched.
mkdir -p "$work/munge"
chown munge: "$work/munge" && chmod 755 "$work/munge"
runuser -u munge -- mungekey --create --keyfile="$work/munge/munge.key" > /dev/null
runuser -u munge -- munged --key-file="$work/munge/munge.key" --socket="$work/munge/socket" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
    --seed-file="$work/munge/seed" || skip "munged would not start ($(tail -1 "$work/munge/munged.log" 2> /dev/null))"

mkdir -p "$work/state" "$work/spool"
cat > "$SLURM_CONF" <<CONF
ClusterName=mpdt-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
MinJobAge=3600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$(free -m | awk '/^Mem:/ {print $2}') State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld || skip "slurmctld would not start ($(tail -1 "$work/slurmctld.log" 2> /dev/null))"
slurmd || skip "slurmd would not start ($(tail -1 "$work/slurmd.log" 2> /dev/null))"
for _ in $(seq 60); do
    sinfo -h -o %T 2> /dev/null | grep -q idle && break
    sleep 1
done
sinfo -h -o %T | grep -q idle || skip "the node did not come up: $(sinfo -h -o '%T %E' 2>&1)"
echo "slurm test: one-node cluster up on $host ($(sinfo --version))"

study=(--env maze2d --preset smoke --out "$work/study")
start=$(date +%s)
ids=$("$root/scripts/slurm/submit.sh" --shards 3 -- "${study[@]}")
echo "slurm test: submitted: $ids"
report_job=$(sed -n 's/.* report \([0-9]*\);.*/\1/p' <<< "$ids")
jobs=$(sed -n 's/^data \([0-9]*\) runs \([0-9]*\) .*/\1 \2/p' <<< "$ids")
while squeue -h -j "$report_job" 2> /dev/null | grep -q .; do
    (( $(date +%s) - start < 1800 )) || { echo "slurm test: timed out after 30 min" >&2; squeue >&2; exit 1; }
    sleep 5
done
for job in $jobs $report_job; do
    states=$(scontrol show job "$job" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u)
    if [[ "$states" != COMPLETED ]]; then
        echo "slurm test: job $job ended $states" >&2
        tail -n 20 "$work"/study/slurm/*.out >&2
        exit 1
    fi
done
echo "slurm test: the Slurm study finished in $(( $(date +%s) - start )) s"

"$MPDT" reproduce --env maze2d --preset smoke --out "$work/single" > "$work/single.log" 2>&1
cmp "$work/study/results.json" "$work/single/results.json"
n=0
for ck in "$work"/single/runs/*/checkpoint.safetensors; do
    run=$(basename "$(dirname "$ck")")
    cmp "$ck" "$work/study/runs/$run/checkpoint.safetensors"
    n=$((n + 1))
done
(( n == 10 )) || { echo "slurm test: expected 10 runs, found $n" >&2; exit 1; }
passed=1
echo "slurm test: PASSED: results.json and all $n checkpoints equal a single-process run byte for byte"
