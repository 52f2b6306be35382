#!/usr/bin/env bash
# A one-node Slurm cluster on localhost for testing `stcs slurm`: installs
# Debian's slurm-wlm and munge if missing, writes a minimal slurm.conf
# (1 node, no cgroups), and starts munged, slurmctld and slurmd.
#
# Idempotent: run it again and it only starts what is not running. Needs
# root (it installs packages and runs the daemons). Everything it writes
# lives under $STCS_SLURM_ROOT (default /var/tmp/stcs-slurm) plus
# /etc/slurm/slurm.conf and the munge key.
#
#   scripts/slurm-test-cluster.sh          # install, configure, start
#   scripts/slurm-test-cluster.sh stop     # stop the three daemons
#
# See docs/SLURM.md.
set -euo pipefail

root=${STCS_SLURM_ROOT:-/var/tmp/stcs-slurm}
conf=/etc/slurm/slurm.conf
cpus=${STCS_SLURM_CPUS:-2}

log() { echo "slurm-test-cluster: $*" >&2; }

pidof_file() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

stop() {
  for d in slurmd slurmctld; do
    if pidof_file "$root/$d.pid"; then
      log "stopping $d"
      kill "$(cat "$root/$d.pid")" || true
    fi
  done
  if pidof_file /run/munge/munged.pid; then
    log "stopping munged"
    kill "$(cat /run/munge/munged.pid)" || true
  fi
}

if [ "${1:-}" = stop ]; then
  stop
  exit 0
fi

if [ "$(id -u)" != 0 ]; then
  log "must run as root (installs packages and starts daemons)"
  exit 1
fi

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
  || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  log "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

# munge: a key and its runtime directories.
mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  log "creating the munge key"
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge
chmod 0700 /etc/munge /var/lib/munge /var/log/munge
chmod 0755 /run/munge
chmod 0400 /etc/munge/munge.key
if ! pidof_file /run/munge/munged.pid; then
  log "starting munged"
  runuser -u munge -- munged
fi

host=$(hostname -s)
mkdir -p "$root/spool/ctld" "$root/spool/d" /etc/slurm
want=$(cat <<EOF
# Written by scripts/slurm-test-cluster.sh: a one-node test cluster.
ClusterName=stcs-test
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
StateSaveLocation=$root/spool/ctld
SlurmdSpoolDir=$root/spool/d
SlurmctldPidFile=$root/slurmctld.pid
SlurmdPidFile=$root/slurmd.pid
SlurmctldLogFile=$root/slurmctld.log
SlurmdLogFile=$root/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=30
Waittime=0
JobRequeue=1
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
)
if [ ! -f "$conf" ] || [ "$(cat "$conf")" != "$want" ]; then
  log "writing $conf"
  printf '%s\n' "$want" >"$conf.tmp"
  mv "$conf.tmp" "$conf"
  # A changed config needs the daemons restarted.
  for d in slurmd slurmctld; do
    if pidof_file "$root/$d.pid"; then
      kill "$(cat "$root/$d.pid")" || true
      sleep 1
    fi
  done
fi

if ! pidof_file "$root/slurmctld.pid"; then
  log "starting slurmctld"
  slurmctld
fi
if ! pidof_file "$root/slurmd.pid"; then
  log "starting slurmd"
  slurmd
fi

# Wait until the node takes jobs.
for _ in $(seq 60); do
  state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
  case "$state" in
    idle* | mix* | alloc*) log "node $host is $state"; exit 0 ;;
    down* | drain*) scontrol update nodename="$host" state=resume 2>/dev/null || true ;;
  esac
  sleep 1
done
log "the node did not come up: see $root/slurmctld.log and $root/slurmd.log"
sinfo >&2 || true
exit 1
