#!/bin/bash
# End-to-end test with a real Slurm: a one-node cluster on this machine (as root, Debian 12;
# the setup of ../shared/design/SLURM_LOCAL.md), an 8-task job array of a reduced Figure 13
# and of a reduced chaos map (CPU backend) with dependent merge jobs, then the merged files
# compared by sha256 with single-process runs of the same scenes. Stops the daemons it
# started (by process id) at the end. Usage: contrib/slurm/test-local.sh [WORKDIR]
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
work="${1:-$(mktemp -d /tmp/maglev-bif-slurm.XXXXXX)}"
mkdir -p "$work"
bin="$repo/target/release/maglev-bif"
[ -x "$bin" ] || (cd "$repo" && cargo build --release)

if ! command -v slurmctld >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge
fi
H=$(hostname)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
[ -f /etc/munge/munge.key ] || { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
  chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key; }
chown munge:munge /run/munge && chmod 755 /run/munge
pids=()
stop() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap stop EXIT
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  su -s /bin/sh munge -c /usr/sbin/munged
  pids+=("$(pgrep -u munge -x munged | tail -1)")
fi
MEM=$(( $(free -m | awk '/Mem:/{print $2}') - 1024 ))
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$H
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$H CPUs=$(nproc) RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
printf 'CgroupPlugin=autodetect\nIgnoreSystemd=yes\n' > /etc/slurm/cgroup.conf
slurmctld && slurmd
for _ in $(seq 30); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 1; done
# The daemons' ids once they have forked into the background (stopped at exit).
pids+=($(pgrep -x slurmctld) $(pgrep -x slurmd))
sinfo

fig13=(--backend cpu --set plot.x.steps=48 --set plot.transient_periods=100 --set plot.samples=40
  --set plot.steps_per_period=64 --set plot.bins=120)
chaos=(--backend cpu --set plot.x.steps=8 --set plot.y.steps=6 --set plot.transient_periods=20
  --set plot.periods=40 --set plot.steps_per_period=64 --set plot.max_period=8)
status=0
for name in fig13 chaos; do
  case $name in
    fig13) scene="$repo/scenes/fig13_bifurcation_kp.toml"; flags=("${fig13[@]}") ;;
    chaos) scene="$repo/scenes/chaos_kp_kd_lyapunov.toml"; flags=("${chaos[@]}") ;;
  esac
  "$bin" render -q "$scene" "${flags[@]}" --out "$work/$name-single"
  cd "$work"
  ids=$(MAGLEV_BIF="$bin" "$repo/contrib/slurm/submit.sh" "$scene" "$work/$name-slurm" 8 "${flags[@]}")
  echo "$name: $ids"
  merge_id=${ids##* }
  while squeue -h | grep -q .; do sleep 1; done
  cat "$work"/maglev-bif-merge-"$merge_id".log
  a=$(cd "$work/$name-single" && find . -type f -not -name '.*' | sort | xargs sha256sum)
  b=$(cd "$work/$name-slurm" && find . -type f -not -name '.*' -not -path '*.shards/*' | sort | xargs sha256sum)
  if [ "$a" = "$b" ]; then
    echo "$name: the merged files equal the single run ($(echo "$a" | wc -l) files, sha256)"
  else
    echo "$name: MISMATCH"; diff <(echo "$a") <(echo "$b") || true; status=1
  fi
done
exit $status
