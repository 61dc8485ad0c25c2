#!/usr/bin/env bash
# `aru sweep` on a real Slurm (README "Sweeps"): installs Debian's slurm-wlm and munge (apt,
# as root), starts munged, a one-node slurmctld and slurmd for this host (proctrack/linuxproc,
# task/none: no cgroups, no systemd), runs `aru sweep slurm` and its submit.sh (a 3-task array
# and a merge job afterok), waits, and compares the merged table with the unsharded sweep's,
# byte for byte. If Slurm cannot run here, it says why and runs the same shards with GNU
# parallel instead, still comparing with the unsharded table (ARU_SWEEP_NO_SLURM=1 forces that
# path). About ten seconds once the packages are installed.
#   ARU=path/to/aru .ci/sweep-cluster.sh     (default: builds target/release/aru)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
start=$SECONDS
target=${CARGO_TARGET_DIR:-$root/target}
if [[ -z "${ARU:-}" ]]; then
  cargo build --release -q -p aru-cli
  ARU=$target/release/aru
fi
ARU=$(readlink -f "$ARU")

need=()
command -v slurmctld >/dev/null 2>&1 || need+=(slurm-wlm)
command -v munged >/dev/null 2>&1 || need+=(munge)
command -v parallel >/dev/null 2>&1 || need+=(parallel)
if ((${#need[@]})); then
  echo "== installing ${need[*]} (apt)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi

work=$(mktemp -d /tmp/aru-sweep-cluster.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
# ARU_SWEEP_SPEC=examples/sweeps/study.toml runs the 1,000-run study instead (a few minutes).
spec_src=${ARU_SWEEP_SPEC:-examples/sweeps/small.toml}
cp "$spec_src" "$work/spec.toml"
# A spec's `config` is relative to it: keep the files it names reachable.
if grep -q '^config' "$spec_src"; then
  cfg=$(sed -n 's/^config *= *"\(.*\)".*/\1/p' "$spec_src")
  sed -i "s|^config *=.*|config = \"$(readlink -f "$(dirname "$spec_src")/$cfg")\"|" "$work/spec.toml"
fi
cd "$work"

echo "== unsharded sweep"
"$ARU" sweep run spec.toml --out unsharded --jobs 2
"$ARU" sweep merge unsharded --out unsharded.csv --no-times

host=$(hostname -s 2>/dev/null || cat /proc/sys/kernel/hostname)
cpus=$(nproc)
mem_mb=$(awk '/MemTotal/ {print int($2 / 1024 / 2)}' /proc/meminfo)
mkdir -p slurm/state slurm/spool slurm/log munge
cat >slurm/slurm.conf <<EOF
ClusterName=aru-ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$work/slurm/state
SlurmdSpoolDir=$work/slurm/spool
SlurmctldPidFile=$work/slurm/slurmctld.pid
SlurmdPidFile=$work/slurm/slurmd.pid
SlurmctldLogFile=$work/slurm/log/slurmctld.log
SlurmdLogFile=$work/slurm/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm/slurm.conf

slurm_ok=1
why=""
if [[ -n "${ARU_SWEEP_NO_SLURM:-}" ]]; then
  slurm_ok=0; why="ARU_SWEEP_NO_SLURM is set (testing the fallback)"
else
  echo "== starting munged, slurmctld, slurmd ($host, $cpus CPUs)"
fi
if ((slurm_ok)) && [[ ! -s /etc/munge/munge.key ]]; then
  (command -v mungekey >/dev/null && mungekey --create --force) || \
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
  chmod 400 /etc/munge/munge.key
fi
sock=$work/munge/munge.socket
# munged refuses to run as root without --force (it prefers the munge user); a private socket
# keeps it apart from any system munged.
if ((slurm_ok)) && ! munged --force --socket="$sock" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed" 2>"$work/munge/start.err"; then
  slurm_ok=0; why="munged did not start: $(cat "$work/munge/start.err" || true)"
fi
if ((slurm_ok)); then
  pids+=("$(cat "$work/munge/munged.pid")")
  # Slurm's munge plugins find the socket through AuthInfo.
  sed -i "1i AuthInfo=socket=$sock" slurm/slurm.conf
  slurmctld -D -f "$SLURM_CONF" >slurm/log/slurmctld.out 2>&1 &
  pids+=($!)
  slurmd -D -f "$SLURM_CONF" >slurm/log/slurmd.out 2>&1 &
  pids+=($!)
  for _ in $(seq 60); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then break; fi
    sleep 1
  done
  state=$(sinfo -h -o '%T' 2>&1 || true)
  if ! grep -qE '^(idle|mixed|allocated)' <<<"$state"; then
    slurm_ok=0
    why="the node did not come up (sinfo: $state); $(tail -q -n 3 slurm/log/*.out slurm/log/*.log 2>/dev/null | tr '\n' ' ' || true)"
  fi
fi

if ((slurm_ok)); then
  echo "== aru sweep slurm --shards 3, submit.sh"
  "$ARU" sweep slurm spec.toml --shards 3 --out cluster --jobs 1
  ./cluster/submit.sh
  deadline=$((SECONDS + ${ARU_SWEEP_TIMEOUT_S:-150}))
  while ((SECONDS < deadline)); do
    [[ -z "$(squeue -h 2>/dev/null)" && -s cluster/results.csv ]] && break
    sleep 2
  done
  if [[ ! -s cluster/results.csv ]]; then
    slurm_ok=0
    why="the jobs did not finish in ${ARU_SWEEP_TIMEOUT_S:-150} s: squeue: $(squeue 2>&1 | tr '\n' ' ' || true) logs: $(tail -q -n 5 cluster/logs/* slurm/log/*.log 2>/dev/null | tr '\n' ' ' || true)"
  else
    echo "== slurm: array and merge jobs done; $(($(wc -l <cluster/results.csv) - 1)) rows in results.csv"
    "$ARU" sweep merge cluster --out cluster.csv --no-times
    cmp unsharded.csv cluster.csv
    cmp <(cut -d, -f1-10 unsharded.csv) <(cut -d, -f1-10 cluster/results.csv)
    [[ -s cluster/report/report.html ]]
    echo "== slurm: the merged table equals the unsharded one byte for byte"
    # A built-in part of aru reproduce, by name, as an array of 2 (its scene is embedded).
    echo "== aru sweep slurm reproduce-quick:city --shards 2"
    "$ARU" sweep run reproduce-quick:city --out city-unsharded --jobs 2
    "$ARU" sweep merge city-unsharded --out city-unsharded.csv --no-times
    "$ARU" sweep slurm reproduce-quick:city --shards 2 --out city --jobs 1
    ./city/submit.sh
    deadline=$((SECONDS + ${ARU_SWEEP_TIMEOUT_S:-150}))
    while ((SECONDS < deadline)); do
      [[ -z "$(squeue -h 2>/dev/null)" && -s city/results.csv ]] && break
      sleep 2
    done
    [[ -s city/results.csv ]] || { echo "the city array did not finish: $(tail -q -n 5 city/logs/* 2>/dev/null | tr '\n' ' ')"; exit 1; }
    "$ARU" sweep merge city --out city.csv --no-times
    cmp city-unsharded.csv city.csv
    echo "== slurm: the built-in part's merged table equals the unsharded one byte for byte"
  fi
fi

if ((!slurm_ok)); then
  echo "== Slurm cannot run here: $why"
  echo "== falling back to GNU parallel over the shards"
  parallel -j 2 "$ARU" sweep run spec.toml --out parallel --jobs 1 --shard {}/3 ::: 0 1 2
  "$ARU" sweep merge parallel --out parallel.csv --no-times
  cmp unsharded.csv parallel.csv
  echo "== GNU parallel: the merged table equals the unsharded one byte for byte"
  "$ARU" sweep run reproduce-quick:city --out city-unsharded --jobs 2
  "$ARU" sweep merge city-unsharded --out city-unsharded.csv --no-times
  parallel -j 2 "$ARU" sweep run reproduce-quick:city --out city-parallel --jobs 1 --shard {}/2 ::: 0 1
  "$ARU" sweep merge city-parallel --out city-parallel.csv --no-times
  cmp city-unsharded.csv city-parallel.csv
  echo "== GNU parallel: the built-in part reproduce-quick:city too"
fi
echo "== sweep cluster test passed in $((SECONDS - start)) s"
cleanup
trap - EXIT
cd /
rm -rf "$work" 2>/dev/null || true
