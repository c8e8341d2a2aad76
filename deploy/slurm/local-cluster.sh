#!/bin/bash
# A throw-away single-node Slurm cluster on the loopback, for testing the job scripts here:
# munged, slurmctld and slurmd from Debian's `munge` and `slurm-wlm`, every file (config,
# key, sockets, spool, state, logs, pid files) under one directory, the daemons as root.
#   local-cluster.sh start DIR   # prints "export SLURM_CONF=DIR/slurm.conf" when ready
#   local-cluster.sh stop DIR    # stops the daemons this DIR started (by their pid files)
# Exit status 3: DIR cannot run programs (a noexec mount), so Slurm could run no batch script.
# Ports are picked from DIR's inode so that two clusters on one machine do not collide.
set -euo pipefail
cmd=${1:?usage: local-cluster.sh start|stop DIR}
dir=${2:?usage: local-cluster.sh start|stop DIR}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

stop() {
  # slurmd and slurmctld first (they talk to munged), each by its own pid file.
  for d in slurmd slurmctld munged; do
    f="$dir/run/$d.pid"
    [ -s "$f" ] || continue
    pid=$(cat "$f")
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$f"
  done
}

if [ "$cmd" = stop ]; then
  stop
  exit 0
fi
[ "$cmd" = start ] || { echo "local-cluster.sh: unknown command $cmd" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "local-cluster.sh: needs root (SlurmUser=root)" >&2; exit 2; }
for b in munged slurmctld slurmd sinfo; do
  command -v "$b" >/dev/null || { echo "local-cluster.sh: $b missing (apt-get install slurm-wlm munge)" >&2; exit 2; }
done

mkdir -p "$dir/run" "$dir/log" "$dir/state" "$dir/spool" "$dir/munge"
chmod 700 "$dir/munge"
# slurmd's step daemon runs each batch script from the spool directory: a spool on a noexec
# mount fails every job with "execve(): .../slurm_script: Permission denied", so say so now.
probe="$dir/spool/exec-probe"
printf '#!/bin/sh\nexit 0\n' > "$probe"
chmod 700 "$probe"
if ! "$probe" 2>/dev/null; then
  echo "local-cluster.sh: $dir/spool cannot run programs (mount: $(findmnt -no TARGET,OPTIONS -T "$dir/spool" 2>/dev/null || echo unknown)); pick a DIR on a filesystem without noexec" >&2
  rm -f "$probe"
  exit 3
fi
rm -f "$probe"
# munge: a fresh key, its own socket.
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1 count=1024 status=none
chmod 600 "$dir/munge/munge.key"
munged --force \
  --socket="$dir/munge/munge.socket" \
  --key-file="$dir/munge/munge.key" \
  --log-file="$dir/log/munged.log" \
  --pid-file="$dir/run/munged.pid" \
  --seed-file="$dir/munge/munged.seed"

host=$(hostname -s)
base=$(( 20000 + ($(stat -c %i "$dir") % 20000) ))
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
cat > "$dir/slurm.conf" <<CONF
ClusterName=graspdb-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$base
SlurmdPort=$((base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"
# -c: a clean start, no state from an earlier cluster in this directory.
slurmctld -c -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
# Ready when the node is idle.
for _ in $(seq 300); do
  state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
  case "$state" in
    idle*|mix*|alloc*) echo "export SLURM_CONF=$SLURM_CONF"; exit 0 ;;
  esac
  sleep 0.1
done
echo "local-cluster.sh: the node did not come up (state: ${state:-none}); logs in $dir/log" >&2
tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
exit 1
