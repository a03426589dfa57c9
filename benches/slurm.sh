#!/usr/bin/env bash
# The README's Slurm recipe on a real Slurm: a single-node cluster on this
# machine (Debian's slurm-wlm: munged, slurmctld and slurmd as root), a job
# array of three shards of a heuristics-only Experiment 1 (`--requeue`, each
# task `bodygen run --shard i/3 --resume`), one task requeued (killed) in the
# middle of its shard, which then resumes, the merge, and a `cmp` of the
# merged tables against one unsharded run. What a lab adapts: the job
# script in $WORK/job.sh (the array, --requeue, --resume, the merge).
#
#   benches/slurm.sh [WORK]          (default target/slurm; needs root and apt)
#
# Environment: BODYGEN (a built binary; default: cargo build --release).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(realpath -m "${1:-$root/target/slurm}")"
rm -rf "$work"
mkdir -p "$work"
if [ -z "${BODYGEN:-}" ]; then
  cargo build --release --manifest-path "$root/Cargo.toml"
  BODYGEN="$root/target/release/bodygen"
fi
bodygen="$(realpath "$BODYGEN")"

if ! command -v slurmctld >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm >/dev/null
fi

# --- a single-node cluster -------------------------------------------------
host="$(hostname -s)"
cpus="$(nproc)"
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat >/etc/slurm/slurm.conf <<EOF
ClusterName=bodygen
SlurmctldHost=$host
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SchedulerType=sched/backfill
JobRequeue=1
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge
  dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chown -R munge:munge /etc/munge /run/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
pkill -x slurmctld 2>/dev/null || true
pkill -x slurmd 2>/dev/null || true
pgrep -x munged >/dev/null || munged --force
slurmctld -c
slurmd -c
stop_cluster() { scancel --quiet --user=root 2>/dev/null || true; pkill -x slurmd || true; pkill -x slurmctld || true; }
trap stop_cluster EXIT
for _ in $(seq 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mix|alloc'; then break; fi
  sleep 1
done
sinfo

# --- the recordings and the job ---------------------------------------------
"$bodygen" synth --experiment exp1 --out "$work/recordings" >/dev/null 2>"$work/synth.log"
cat >"$work/job.sh" <<EOF
#!/bin/bash
#SBATCH --array=1-3 --cpus-per-task=1 --requeue --open-mode=append --output=$work/task-%a.log
# A requeued task resumes its shard: --resume skips the trials it finished.
exec "$bodygen" run --experiment exp1 --recordings "$work/recordings" --models distance,linh,paramh \\
  --out "$work/shards/\$SLURM_ARRAY_TASK_ID" --shard "\$SLURM_ARRAY_TASK_ID/3" --resume
EOF
job="$(sbatch --parsable "$work/job.sh")"
echo "submitted job array $job (3 tasks)"

# --- kill task 2 in the middle of its shard, and requeue it -----------------
trials="$work/shards/2/trials"
finished() { find "$trials" -name '*.json' 2>/dev/null | wc -l || true; }
for _ in $(seq 3000); do
  if [ "$(finished)" -ge 3 ]; then break; fi
  sleep 0.1
done
killed_at="$(finished)"
scontrol requeue "${job}_2"
echo "requeued task 2 with $killed_at of its 36 trials done"

# --- wait for the array, merge, compare ---------------------------------------
for _ in $(seq 1200); do
  if [ -z "$(squeue -h -j "$job" 2>/dev/null)" ]; then break; fi
  sleep 0.5
done
sacct -j "$job" -o JobID,State,ExitCode 2>/dev/null || true
for i in 1 2 3; do echo "task $i: $(tail -n 1 "$work/task-$i.log")"; done
grep -h "already done" "$work"/task-2.log || true
"$bodygen" merge --out "$work/merged" "$work"/shards/1 "$work"/shards/2 "$work"/shards/3 2>&1 | tail -n 1
"$bodygen" run --experiment exp1 --recordings "$work/recordings" --models distance,linh,paramh \
  --out "$work/whole" 2>&1 | tail -n 1
same=0
for t in posteriors.csv summary.csv steps.csv targets.csv; do
  if cmp "$work/merged/$t" "$work/whole/$t"; then echo "cmp $t: identical"; else same=1; fi
done
exit "$same"
