#!/usr/bin/env bash
# A single-node Slurm "cluster" on localhost, for the sweep tests and for
# trying `pathfollow sweep --launcher slurm` on one machine (docs/sweeps.md).
# Everything lives in DIR: a munge key and socket, slurm.conf, the daemons'
# state, logs and pid files. Nothing outside DIR is touched; no systemd.
#
#   scripts/local_slurm.sh start DIR   # starts munged, slurmctld, slurmd; waits for the node
#   export SLURM_CONF=DIR/slurm.conf   # then sbatch, squeue, pathfollow sweep --launcher slurm
#   scripts/local_slurm.sh stop DIR    # stops the daemons this script started in DIR
#
# Needs the Debian packages slurm-wlm and munge (scripts/install_deps.sh)
# and root (slurmd starts jobs as their user). Ports: SLURM_TEST_PORT
# (default derived from the pid) and the next one.
set -euo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
dir=$(mkdir -p "$2" && cd "$2" && pwd)

stop() {
  # Each daemon by the pid it wrote; slurmd first (it may have jobs), then
  # slurmctld, then munged, which both need for their last messages.
  for name in slurmd slurmctld munged; do
    local pidfile="$dir/$name.pid"
    [ -f "$pidfile" ] || continue
    local pid
    pid=$(cat "$pidfile")
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$pidfile"
  done
}

start() {
  for tool in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v "$tool" >/dev/null || { echo "local_slurm: $tool not found (apt-get install slurm-wlm munge)" >&2; exit 3; }
  done
  [ "$(id -u)" -eq 0 ] || { echo "local_slurm: needs root (slurmd runs jobs as their user)" >&2; exit 3; }
  chmod 755 "$dir"  # munged wants its socket's folder reachable
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
  chmod 755 "$dir/munge"
  head -c 1024 /dev/urandom > "$dir/munge/munge.key"
  chmod 600 "$dir/munge/munge.key"
  local port=${SLURM_TEST_PORT:-$((20000 + ($$ % 20000) * 2))}
  local host
  host=$(hostname -s)
  local cpus
  cpus=$(nproc)
  cat > "$dir/slurm.conf" <<EOF
# Written by scripts/local_slurm.sh: one node on localhost, no accounting.
ClusterName=pathfollow-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/state/slurmctld.pid
SlurmdPidFile=$dir/state/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
InactiveLimit=0
KillWait=10
MinJobAge=600
SchedulerParameters=sched_interval=1
NodeName=pfnode NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=pftest Nodes=pfnode Default=YES MaxTime=INFINITE State=UP
EOF
  # Each daemon in the foreground of a background job, so that $! is the
  # daemon itself; stop() ends exactly these pids.
  munged -F -f --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munged.seed" \
    > "$dir/log/munged.out" 2>&1 &
  echo $! > "$dir/munged.pid"
  for _ in $(seq 50); do [ -S "$dir/munge/munge.socket" ] && break; sleep 0.1; done
  [ -S "$dir/munge/munge.socket" ] || { echo "local_slurm: munged did not start; see $dir/log" >&2; stop; exit 1; }
  slurmctld -D -f "$dir/slurm.conf" > "$dir/log/slurmctld.out" 2>&1 &
  echo $! > "$dir/slurmctld.pid"
  slurmd -D -f "$dir/slurm.conf" -N pfnode > "$dir/log/slurmd.out" 2>&1 &
  echo $! > "$dir/slurmd.pid"
  export SLURM_CONF="$dir/slurm.conf"
  for _ in $(seq 200); do
    if [ "$(sinfo -h -n pfnode -o %t 2>/dev/null)" = "idle" ]; then
      echo "local_slurm: node pfnode idle; export SLURM_CONF=$dir/slurm.conf"
      return 0
    fi
    sleep 0.1
  done
  echo "local_slurm: the node did not become idle in 20 s; see $dir/log" >&2
  stop
  exit 1
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
