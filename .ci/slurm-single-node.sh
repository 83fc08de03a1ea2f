#!/usr/bin/env bash
# A single-node Slurm on this machine, for the opt-in test of the Slurm
# array recipe (recipes/slurm-array.sbatch):
#   sudo apt-get install slurm-wlm munge      # Debian 12: Slurm 22.05
#   .ci/slurm-single-node.sh start
#   SLURM_CONF=/tmp/deltatol-slurm/slurm.conf cargo test --test it recipes:: -- --ignored
#   .ci/slurm-single-node.sh stop
# Runs as root (slurmd must); everything lives in /tmp/deltatol-slurm.
set -euo pipefail
dir=/tmp/deltatol-slurm
export SLURM_CONF=$dir/slurm.conf
case "${1:-}" in
start)
  mkdir -p "$dir"/{state,spool,log} /run/munge
  chown munge:munge /run/munge
  pgrep -x munged >/dev/null || su -s /bin/sh munge -c /usr/sbin/munged
  host=$(hostname -s)
  cpus=$(nproc)
  cat >"$SLURM_CONF" <<CONF
ClusterName=deltatol
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
NodeName=$host CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  slurmctld
  slurmd
  for _ in $(seq 1 30); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && { sinfo; exit 0; }
    sleep 1
  done
  echo "slurm did not come up; see $dir/log" >&2
  exit 1
  ;;
stop)
  for pid in "$dir"/slurmd.pid "$dir"/slurmctld.pid; do
    [ -f "$pid" ] && kill "$(cat "$pid")" 2>/dev/null || true
  done
  ;;
*)
  echo "usage: $0 start|stop" >&2
  exit 2
  ;;
esac
