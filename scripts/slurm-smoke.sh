#!/usr/bin/env bash
# A real Slurm run of sweeps/slurm.sbatch on this machine (as root, e.g. a fresh Debian
# CI machine): installs Slurm and munge from the distribution if they are missing, starts
# a private single-node cluster on localhost (munged, slurmctld, slurmd, all state under
# one scratch folder, private socket and ports, so a system munge or Slurm is left
# alone), submits a sweep as a job array of 4 shards, kills one shard with SIGKILL in the
# middle of its run and `scontrol requeue`s it (it resumes from its last whole batch),
# merges the shards and checks that the merged variants.csv is byte-identical to the
# unsharded run. Every daemon is stopped at the end, whatever happens.
#
#   scripts/slurm-smoke.sh            # uses cargo's release elevib (builds it if missing)
#   ELEVIB=/path/to/elevib scripts/slurm-smoke.sh
#   KEEP=1 scripts/slurm-smoke.sh     # keep the scratch folder (logs) afterwards
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SHARDS=4
VICTIM=3 # an eccentric shard: every one of its variants is integrated

log() { printf 'slurm-smoke: %s\n' "$*" >&2; }
fail() {
  log "FAILED: $*"
  exit 1
}

[ "$(id -u)" = 0 ] || fail "run as root (it starts munged, slurmctld and slurmd)"
if [ -z "${ELEVIB:-}" ]; then
  # Where cargo builds (CARGO_TARGET_DIR or a configured target-dir move it off target/).
  TARGET=$(cargo metadata --format-version 1 --no-deps | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')
  ELEVIB=${TARGET:-$ROOT/target}/release/elevib
fi
if [ ! -x "$ELEVIB" ]; then
  log "building elevib"
  cargo build --release --quiet
  [ -x "$ELEVIB" ] || fail "no executable at $ELEVIB after the build (set ELEVIB=/path/to/elevib)"
fi
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  log "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi

WORK=$(mktemp -d /tmp/elevib-slurm.XXXXXX)
chmod 755 "$WORK"
MUNGE_KEYS=$WORK/munge-keys # 0700, munge's key and seed
MUNGE_RUN=$WORK/munge-run   # 0755, its socket (clients must reach it)
SOCKET=$MUNGE_RUN/munge.socket

stop_pidfile() {
  local f=$1 pid
  [ -s "$f" ] || return 0
  pid=$(cat "$f")
  kill "$pid" 2>/dev/null || return 0
  for _ in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.1
  done
  kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
  local rc=$?
  if [ -n "${SLURM_CONF:-}" ] && [ -n "${JOB:-}" ]; then
    scancel "$JOB" 2>/dev/null || true
  fi
  stop_pidfile "$WORK/slurmd.pid"
  stop_pidfile "$WORK/slurmctld.pid"
  stop_pidfile "$MUNGE_RUN/munged.pid"
  if [ $rc -ne 0 ]; then
    for f in "$WORK"/slurmctld.log "$WORK"/slurmd.log "$WORK"/job/elevib-*.log; do
      [ -f "$f" ] && { log "--- tail of $f"; tail -n 20 "$f" >&2; }
    done
  fi
  if [ -n "${KEEP:-}" ] || [ $rc -ne 0 ]; then
    log "scratch folder kept: $WORK"
  else
    rm -rf "$WORK"
  fi
  exit $rc
}
trap cleanup EXIT

# munge: a private key and socket, run as the munge user.
mkdir -p "$MUNGE_KEYS" "$MUNGE_RUN"
dd if=/dev/urandom of="$MUNGE_KEYS/munge.key" bs=1024 count=1 status=none
chown -R munge:munge "$MUNGE_KEYS" "$MUNGE_RUN"
chmod 700 "$MUNGE_KEYS"
chmod 755 "$MUNGE_RUN"
chmod 400 "$MUNGE_KEYS/munge.key"
runuser -u munge -- munged --socket="$SOCKET" --key-file="$MUNGE_KEYS/munge.key" \
  --pid-file="$MUNGE_RUN/munged.pid" --log-file="$MUNGE_KEYS/munged.log" \
  --seed-file="$MUNGE_KEYS/munged.seed"
munge -n -S "$SOCKET" | unmunge -S "$SOCKET" | grep -q 'STATUS: *Success' || fail "munge does not work"

# Slurm: one node, this host, ports chosen to stay clear of a system Slurm.
HOST=$(hostname -s)
CPUS=$(nproc)
PORT=$((20000 + RANDOM % 20000))
mkdir -p "$WORK/state" "$WORK/spool" "$WORK/job"
export SLURM_CONF=$WORK/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=elevib-smoke
SlurmctldHost=$HOST
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCKET
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
JobRequeue=1
SchedulerType=sched/backfill
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
NodeName=$HOST CPUs=$CPUS State=UNKNOWN
PartitionName=smoke Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 150); do
  sinfo -h -o %T 2>/dev/null | grep -qx idle && break
  sleep 0.2
done
sinfo -h -o %T | grep -qx idle || fail "the node did not come up: $(sinfo 2>&1)"
log "cluster up: node $HOST, $CPUS CPUs, slurmctld port $PORT"

# The sweep: 2048 short variants; shards 1 and 3 are all eccentric (every one
# integrated), 2 and 4 all braking (mostly copies of identical variants).
cat >"$WORK/smoke.toml" <<'EOF'
name = "slurm-smoke"
scenarios = ["eccentric", "braking"]
[set]
"sim.duration" = 4.0
"sim.settle" = 1.0
[[axis]]
key = "car.load"
min = 0.0
max = 1.0
steps = 8
[[axis]]
key = "run.speed"
min = 1.0
max = 7.0
steps = 16
[[axis]]
key = "excitation.eccentric.eccentricity"
min = 0.001
max = 0.004
steps = 8
EOF
T0=$(date +%s)
"$ELEVIB" sweep "$WORK/smoke.toml" --out "$WORK/full" --quiet >/dev/null
log "unsharded reference run: $(($(date +%s) - T0)) s"

export PATH=$(dirname "$ELEVIB"):$PATH
cd "$WORK/job"
JOB=$(sbatch --parsable --array=1-$SHARDS --cpus-per-task=1 "$ROOT/sweeps/slurm.sbatch" "$WORK/smoke.toml")
log "submitted job array $JOB"
task_state() { scontrol -o show job "${JOB}_$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }
VDIR=$WORK/job/results/slurm-smoke/shard-$VICTIM-of-$SHARDS

# Kill the victim once two of its batches are in its journal.
for _ in $(seq 1200); do
  if [ -f "$VDIR/variants.partial" ] && [ "$(grep -c '^#frame ' "$VDIR/variants.partial" 2>/dev/null || true)" -ge 3 ]; then
    break
  fi
  [ -f "$VDIR/variants.csv" ] && fail "shard $VICTIM finished before it could be killed"
  sleep 0.05
done
PID=$(awk '{print $2}' "$VDIR/.elevib.lock")
kill -0 "$PID" 2>/dev/null || fail "no elevib process $PID for shard $VICTIM"
kill -9 "$PID"
log "killed shard $VICTIM (elevib pid $PID) after $(($(grep -c '^#frame ' "$VDIR/variants.partial") - 1)) batches"
for _ in $(seq 300); do
  case "$(task_state $VICTIM)" in FAILED | CANCELLED | COMPLETED) break ;; esac
  sleep 0.1
done
[ "$(task_state $VICTIM)" = FAILED ] || fail "the killed shard is $(task_state $VICTIM), not FAILED"
scontrol requeue "${JOB}_$VICTIM"
# A requeued job waits before it is eligible again; make it eligible now.
scontrol update JobId="${JOB}_$VICTIM" StartTime=now >/dev/null 2>&1 || true
log "requeued shard $VICTIM"

for _ in $(seq 1200); do
  done_count=0
  for k in $(seq $SHARDS); do
    s=$(task_state "$k")
    case "$s" in
      COMPLETED) done_count=$((done_count + 1)) ;;
      FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) fail "shard $k is $s" ;;
    esac
  done
  [ $done_count = $SHARDS ] && break
  sleep 0.2
done
[ $done_count = $SHARDS ] || fail "only $done_count of $SHARDS shards completed"
VLOG=$(ls "$WORK"/job/elevib-*_"$VICTIM".log)
grep -q "already done" "$VLOG" || fail "shard $VICTIM did not resume (see $VLOG)"
log "all $SHARDS shards completed; shard $VICTIM resumed: $(grep 'already done' "$VLOG")"

"$ELEVIB" merge "$WORK"/job/results/slurm-smoke/shard-*-of-$SHARDS --out "$WORK/merged" >&2
cmp "$WORK/merged/variants.csv" "$WORK/full/variants.csv" || fail "merged variants.csv differs from the unsharded run"
log "OK: merged variants.csv is byte-identical to the unsharded run ($(($(wc -l <"$WORK/full/variants.csv") - 1)) variants) in $(($(date +%s) - T0)) s"
