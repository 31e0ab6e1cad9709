#!/usr/bin/env bash
# A real scheduler test: starts a single-node Slurm on this machine (munged, slurmctld, slurmd,
# as root, proctrack/linuxproc, task/none), submits tools/slurm/sweep-array.sh (the script README
# shows) for a small sweep, waits for the array, merges, and checks that sweep.csv equals a local
# `impulse sweep` of the same points but for the wall-clock column. Cleans up every daemon it
# started. Usage: tests/slurm/test_slurm.sh path/to/impulse
set -euo pipefail
impulse=$(readlink -f "$1")
src=$(cd "$(dirname "$0")/../.." && pwd)
# Not root: nothing can start the daemons here; 77 is ctest's "skipped" (SKIP_RETURN_CODE). CI runs as root.
if [ "$(id -u)" -ne 0 ]; then echo "test_slurm: skipped: needs root (slurmctld and slurmd run as root here)" >&2; exit 77; fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
work=$(mktemp -d /tmp/impulse-slurm.XXXXXX)
pids=()
cleanup() {
    [ -n "${SLURM_CONF:-}" ] && scancel --user=root >/dev/null 2>&1 || true
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    for f in "$work"/slurmctld.pid "$work"/slurmd.pid "$work"/munged.pid; do
        [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
    done
    sleep 1
    rm -rf "$work"
}
trap cleanup EXIT

# munge: a fresh key and socket in the work folder.
mkdir -p "$work/munge"
chmod 700 "$work/munge"
mungekey --create --keyfile="$work/munge/munge.key" --force >/dev/null
munged --key-file="$work/munge/munge.key" --socket="$work/munge/socket" --pid-file="$work/munged.pid" \
       --log-file="$work/munge/log" --seed-file="$work/munge/seed" --force
host=$(hostname -s)
cat > "$work/slurm.conf" <<CONF
ClusterName=impulse-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed" && break; sleep 1; done
sinfo -h -o %T | grep -qE "idle|mixed" || { echo "test_slurm: the node never came up" >&2; cat "$work"/slurm*.log >&2; exit 1; }

extra="--set run.events=20000 --set run.discard=5000 --set run.discard_replacements=0 --set output.movie=false --set output.plots=false"
cd "$work"
sbatch --wait --export=ALL,IMPULSE="$impulse",OUT="$work/array",EXTRA="$extra" \
       --chdir="$work" "$src/tools/slurm/sweep-array.sh" >/dev/null
"$impulse" merge "$work/array" >/dev/null
# shellcheck disable=SC2086
"$impulse" sweep --vary hopper.opening=3,4,5,6,7,8,9,10 --jobs 2 --out "$work/local" -q $extra
drop_rate() { sed -E 's/,[^,]*$//' "$1"; }  # events_per_second: the wall-clock column
if ! diff <(drop_rate "$work/array/sweep.csv") <(drop_rate "$work/local/sweep.csv"); then
    echo "test_slurm: the job array's sweep.csv differs from the local sweep" >&2
    exit 1
fi
rows=$(($(wc -l < "$work/array/sweep.csv") - 1))
[ "$rows" -eq 8 ] || { echo "test_slurm: expected 8 points, got $rows" >&2; exit 1; }
echo "test_slurm: 8 points through a Slurm job array, merged sweep.csv equals the local sweep"
