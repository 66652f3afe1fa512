#!/usr/bin/env bash
# Slurm: samples/cluster/bench.sbatch (a job array of 4 shards and a dependent merge job) on a
# one-node Slurm that this test starts and stops itself (munged, slurmctld, slurmd on localhost,
# a minimal slurm.conf in a temporary folder, free ports), then the merged result must equal
# the unsharded bench, run for run; then a small study through samples/cluster/study.sbatch, each
# cell equal to its unsharded bench. Needs root (slurmd starts the jobs as their user) and the
# Debian packages slurm-wlm and munge (docs/cli.md, `./run test --cluster`).
#   test_slurm.sh SEARCHSIM SOURCE_DIR WORK_DIR
set -euo pipefail
searchsim=$1 source=$2 work=$3
for tool in munged slurmctld slurmd sbatch sinfo squeue python3; do
  command -v "$tool" > /dev/null || { echo "test_slurm: $tool not found (apt-get install slurm-wlm munge)" >&2; exit 1; }
done
[ "$(id -u)" -eq 0 ] || { echo "test_slurm: needs root (slurmd runs the jobs)" >&2; exit 1; }
rm -rf "$work" && mkdir -p "$work"
# The daemons' folder is short (a munge socket path must fit in 108 bytes) and private.
state=$(mktemp -d /tmp/diffeomap-slurm.XXXXXX)
stop() {
  for pid in "$state"/slurmd.pid "$state"/slurmctld.pid "$state"/munged.pid; do
    [ -f "$pid" ] && kill "$(cat "$pid")" 2> /dev/null || true
  done
  sleep 1
  if [ "${keep_logs:-0}" = 1 ]; then cp "$state"/*.log "$work"/ 2> /dev/null || true; fi
  rm -rf "$state"
}
trap stop EXIT
mkdir -p "$state/spool" "$state/save"
head -c 1024 /dev/urandom > "$state/munge.key"
chmod 600 "$state/munge.key"
munged --key-file="$state/munge.key" --socket="$state/munge.socket" --pid-file="$state/munged.pid" \
  --log-file="$state/munged.log" --seed-file="$state/munge.seed" --force
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
host=$(hostname -s)
cat > "$state/slurm.conf" <<CONF
ClusterName=diffeomap-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$state/munge.socket
StateSaveLocation=$state/save
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
# 4 CPUs whatever the machine has (config_overrides: slurmd does not drain the node for it), so
# that the 4 shards start in one scheduling pass: each pass here waits about 3 s.
SlurmdParameters=config_overrides
NodeName=$host NodeAddr=127.0.0.1 CPUs=4 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$state/slurm.conf
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF" -N "$host"
keep_logs=1
for _ in $(seq 1 60); do
  [ "$(sinfo -h -o %T 2> /dev/null)" = idle ] && break
  sleep 0.5
done
[ "$(sinfo -h -o %T)" = idle ] || { echo "test_slurm: the node did not come up: $(sinfo -h -o %T)" >&2; exit 1; }

# Waits for the merge job's file; the file, an empty queue (a job failed) or 90 s end the wait.
wait_for() {
  for _ in $(seq 1 180); do
    [ -f "$1" ] && return 0
    [ -z "$(squeue -h -o %i)" ] && break
    sleep 0.5
  done
  [ -f "$1" ] && return 0
  echo "test_slurm: no $1; jobs: $(squeue -h -o '%i %T %r' | tr '\n' ';')" >&2
  cat "$(dirname "$1")"/*.log >&2 || true
  exit 1
}

bench=("$source/samples/scenario1.json" --runs 8 --horizon 150 --map "$source/tests/golden/scenario1-v1.dmap")
SHARDS=4 OUT=$work/slurm SEARCHSIM=$searchsim bash "$source/samples/cluster/bench.sbatch" "${bench[@]}"
wait_for "$work/slurm/scenario1_bench.json"
"$searchsim" bench "${bench[@]}" --threads 1 --quiet --out "$work/whole" > /dev/null
python3 "$source/tests/cluster/same_results.py" "$work/whole/scenario1_bench.json" "$work/slurm/scenario1_bench.json"

# A study through samples/cluster/study.sbatch: 2 cells x 2 shards, each cell equal to its own
# unsharded bench.
cat > "$work/spec.json" <<SPEC
{"scenarios": ["$source/samples/scenario1.json"], "grid": {"coverage.gain": [0.3, 1.0]},
 "algorithms": ["coverage"], "runs": 4, "shards": 2, "horizon_s": 150,
 "map": "$source/tests/golden/scenario1-v1.dmap"}
SPEC
"$searchsim" study "$work/spec.json" --dir "$work/study" > /dev/null
SEARCHSIM=$searchsim bash "$source/samples/cluster/study.sbatch" "$work/study/manifest.json"
wait_for "$work/study/results/study.json"
for k in 0 1; do
  gain=$(python3 -c "import json; print(json.load(open('$work/spec.json'))['grid']['coverage.gain'][$k])")
  python3 -c "import json, sys; json.dump(json.load(open('$work/study/results/study.json'))['cells'][$k], sys.stdout)" \
    > "$work/study/cell$k.json"
  "$searchsim" bench "$source/samples/scenario1.json" --runs 4 --horizon 150 --algorithms coverage \
    --map "$source/tests/golden/scenario1-v1.dmap" --set coverage.gain="$gain" --threads 1 --quiet --json \
    > "$work/study/whole$k.json"
  python3 "$source/tests/cluster/same_results.py" "$work/study/whole$k.json" "$work/study/cell$k.json"
done
keep_logs=${KEEP_SLURM_LOGS:-0}
