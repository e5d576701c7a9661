#!/bin/bash
# A granmix sweep through a real Slurm job array, on a one-node cluster that this script
# starts on this machine and stops again (ctest slurm_array; runnable by hand):
#   scripts/slurm_array_test.sh GRANMIX_EXE
# 1. munged, slurmctld and slurmd (Debian's munge and slurm-wlm) on 127.0.0.1, with a munge key,
#    slurm.conf, state and spool directories in a fresh temporary directory, on free ports, with
#    no cgroup plugin (proctrack/linuxproc, task/none, select/cons_tres); everything is stopped
#    and removed by the EXIT trap, whatever happens.
# 2. A tiny grid (N_A = 120, n_b = 6 and 12, seeds 1 and 2, one state) runs locally with
#    `granmix sweep`, and on the cluster with examples/slurm/submit.sh (an sbatch --array of
#    `granmix sweep --point I` tasks and a dependent --combine-only job).
# 3. One task is cancelled (scancel) in the middle of its run: the combine step tables the other
#    three and names the missing point; submit.sh again submits only that point, which resumes,
#    and the finished runs are not touched.
# 4. The combined table equals the local sweep's: the same rows and the same value in every
#    column but the wall times (the runs are deterministic).
# 5. A grid over another key (sweep.grid over mixture.x_s at mixture.size_ratio = 0.5) goes
#    through submit.sh the same way and gives the local sweep's table (its sweep_point and
#    mixture.x_s columns first).
# Needs root (slurmd starts the job steps as their user) and the programs munged, slurmctld,
# slurmd, sbatch, squeue, scontrol, scancel, sinfo (scripts/setup installs them). Exit status:
# 0 passed, 1 failed, 77 not runnable here (the reason is printed). It stops itself (and cleans
# up) after SLURM_ARRAY_TEST_LIMIT seconds (default 240).
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 GRANMIX_EXE" >&2
  exit 2
fi
EXE=$(realpath "$1")
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PATH=$PATH:/usr/sbin:/sbin
for p in munged munge slurmctld slurmd sbatch squeue scontrol scancel sinfo python3; do
  command -v "$p" >/dev/null || { echo "slurm_array_test: $p not found (scripts/setup installs munge and slurm-wlm)"; exit 77; }
done
if [ "$(id -u)" -ne 0 ]; then
  echo "slurm_array_test: needs root (slurmd runs job steps as their user and must be able to switch to it)"
  exit 77
fi

T=$(mktemp -d /tmp/granmix_slurm_test.XXXXXX)
chmod 755 "$T"  # munged wants every directory above its socket searchable by all
export SLURM_CONF=$T/slurm.conf
started_munge=0
started_slurm=0
t_start=$SECONDS

log() { echo "slurm_array_test [$((SECONDS - t_start))s]: $*"; }
fail() {
  echo "slurm_array_test: FAILED: $*"
  for f in "$T"/log/*.log; do [ -f "$f" ] && { echo "--- tail of $f"; tail -n 15 "$f"; }; done
  exit 1
}

# the pid in FILE, when that process is alive
alive_pid() { local p; p=$(cat "$1" 2>/dev/null) && [ -n "$p" ] && kill -0 "$p" 2>/dev/null && echo "$p"; }
# waits up to $2 seconds for the process of pid file $1 to end; kills it when it does not
stop_pid() {
  local pid
  pid=$(alive_pid "$1") || return 0
  for _ in $(seq 1 $(($2 * 10))); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  echo "slurm_array_test: $1 (pid $pid) did not stop: SIGKILL"
  kill -KILL "$pid" 2>/dev/null || true
}

cleanup() {
  local rc=$?
  set +eu
  kill "$watchdog" 2>/dev/null
  if [ $started_slurm = 1 ]; then
    # the jobs first (their steps are processes of their own), then the daemons
    jobs=$(squeue -h -o %i 2>/dev/null)
    [ -n "$jobs" ] && scancel $jobs 2>/dev/null
    for _ in $(seq 1 100); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2; done
    scontrol shutdown >/dev/null 2>&1
    stop_pid "$T/slurmd.pid" 15
    stop_pid "$T/slurmctld.pid" 15
  fi
  if [ $started_munge = 1 ]; then
    munged --stop --socket="$T/munge/munge.socket" >/dev/null 2>&1
    stop_pid "$T/munge/munged.pid" 10
  fi
  rm -rf "$T"
  exit $rc
}
trap cleanup EXIT
trap 'echo "slurm_array_test: interrupted (or over the time limit)"; exit 1' INT TERM
# the script's own time limit, inside ctest's (a test killed from outside could not clean up)
( trap 'kill $sleeper 2>/dev/null; exit 0' TERM; sleep "${SLURM_ARRAY_TEST_LIMIT:-240}" & sleeper=$!; wait $sleeper;
  kill -TERM $$ ) &
watchdog=$!

free_ports() {
  python3 -c '
import socket
ss = [socket.socket() for _ in range(2)]
for s in ss: s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in ss])'
}

# ---- 1. the cluster ----
mkdir -p "$T/munge" "$T/key" "$T/state" "$T/spool/gmnode" "$T/log"
chmod 755 "$T/munge"
chmod 700 "$T/key"
dd if=/dev/urandom of="$T/key/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/key/munge.key"
munged --key-file="$T/key/munge.key" --socket="$T/munge/munge.socket" --pid-file="$T/munge/munged.pid" \
  --log-file="$T/log/munged.log" --seed-file="$T/munge/munged.seed" || fail "munged did not start"
started_munge=1
munge -S "$T/munge/munge.socket" -n | unmunge -S "$T/munge/munge.socket" >/dev/null || fail "munge does not work"

read -r ctld_port slurmd_port < <(free_ports)
host=$(hostname -s)
cat >"$SLURM_CONF" <<EOF
ClusterName=granmixtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool/%n
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
MinJobAge=600
KillWait=5
NodeName=gmnode NodeAddr=127.0.0.1 NodeHostname=$host CPUs=2 State=UNKNOWN
PartitionName=test Nodes=gmnode Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
started_slurm=1
slurmd -f "$SLURM_CONF" -N gmnode || fail "slurmd did not start"
for _ in $(seq 1 150); do
  [ "$(sinfo -h -n gmnode -o %T 2>/dev/null)" = idle ] && break
  sleep 0.2
done
[ "$(sinfo -h -n gmnode -o %T 2>/dev/null)" = idle ] || fail "the node did not come up (sinfo: $(sinfo 2>&1))"
log "cluster up: slurmctld on port $ctld_port, slurmd on $slurmd_port, node gmnode with 2 CPUs"

# ---- 2. the grid, locally and on the cluster ----
cat >"$T/grid.toml" <<'EOF'
[mixture]
n_a = 120
[protocol]
nu_states = [0.80]
remove_fines_state = false
relax_max_tc = 3000
bulk_modulus_crosscheck = false
[sweep]
n_b = [6, 12]
seeds = [1, 2]
jobs = 2
EOF
timeout 150 "$EXE" sweep "$T/grid.toml" --out "$T/local" --quiet >"$T/local.log" 2>&1 || { cat "$T/local.log"; fail "local sweep"; }
log "local sweep done: $(($(wc -l <"$T/local/states.csv") - 1)) rows"
"$EXE" sweep "$T/grid.toml" --out "$T/cluster" --list >"$T/list.txt"
cat "$T/list.txt"
[ "$(wc -l <"$T/list.txt")" = 4 ] || fail "--list: expected 4 points"

# the --threads option of granmix, when this build has it, gets SLURM_CPUS_PER_TASK
extra=()
if "$EXE" sweep --help 2>&1 | grep -q -- '--threads'; then extra=(--cpus-per-task=1); fi
export GRANMIX=$EXE
submit() { "$REPO/examples/slurm/submit.sh" "$T/grid.toml" "$T/cluster" "${extra[@]}"; }
out=$(submit) || fail "submit.sh: $out"
echo "$out"
array=$(awk '$1 == "array" { print $2 }' <<<"$out")
combine=$(awk '$1 == "combine" { print $2 }' <<<"$out")
[ -n "$array" ] && [ -n "$combine" ] || fail "submit.sh printed no job ids"

# ---- 3. cancel one task in the middle of its run ----
victim=
for _ in $(seq 1 600); do
  for i in 0 1 2 3; do
    d=$(awk -v i=$i '$1 == i { print $2 }' "$T/list.txt")
    if [ -f "$d/checkpoint/prepared.h5" ] && [ ! -f "$d/states.csv" ]; then
      victim=$i
      scancel "${array}_$i"
      break 2
    fi
  done
  sleep 0.1
done
[ -n "$victim" ] || fail "no task was caught between its preparation and its end"
victim_dir=$(awk -v i=$victim '$1 == i { print $2 }' "$T/list.txt")
log "cancelled task ${array}_$victim ($victim_dir) after its preparation"

wait_jobs() {  # until no job is left in the queue (at most $1 seconds)
  for _ in $(seq 1 $(($1 * 5))); do [ -z "$(squeue -h -o %i)" ] && return 0; sleep 0.2; done
  fail "jobs still queued after $1 s: $(squeue)"
}
wait_jobs 90
state=$(scontrol -o show job "${array}_$victim" | grep -o 'JobState=[A-Z_]*')
[ "$state" = JobState=CANCELLED ] || fail "task $victim: $state, expected CANCELLED"
[ ! -f "$victim_dir/states.csv" ] || fail "the cancelled task finished its run before the cancel"
[ -f "$victim_dir/checkpoint/prepared.h5" ] || fail "the cancelled run lost its checkpoint"
rows=$(($(wc -l <"$T/cluster/states.csv") - 1))
[ $rows = 3 ] || fail "combine after the cancel: $rows rows, expected 3"
grep -q -- "--point $victim " "$T/cluster/slurm/granmix-combine-$combine.out" ||
  fail "the combine step does not name the missing point: $(cat "$T/cluster/slurm/granmix-combine-$combine.out")"
log "combine step (job $combine) after the cancel: 3 rows; it says: $(grep 'not finished' "$T/cluster/slurm/granmix-combine-$combine.out")"

# ---- resubmit: only the cancelled point runs again, and resumes ----
stamps() { for i in 0 1 2 3; do [ $i = "$victim" ] || stat -c %Y.%y "$(awk -v i=$i '$1 == i { print $2 }' "$T/list.txt")/states.csv"; done; }
before=$(stamps)
prepared_before=$(stat -c %y "$victim_dir/checkpoint/prepared.h5")
out=$(submit) || fail "submit.sh again: $out"
echo "$out"
array2=$(awk '$1 == "array" { print $2 }' <<<"$out")
combine2=$(awk '$1 == "combine" { print $2 }' <<<"$out")
[ -n "$array2" ] || fail "the second submit submitted no array"
wait_jobs 90
tasks=$(scontrol -o show job "$array2" | grep -o 'ArrayTaskId=[0-9,-]*' | sort -u | tr '\n' ' ')
[ "$tasks" = "ArrayTaskId=$victim " ] || fail "the second array is not the cancelled point alone: $tasks"
[ "$(scontrol -o show job "$combine2" | grep -o 'JobState=[A-Z_]*')" = JobState=COMPLETED ] || fail "combine job $combine2"
[ "$(stamps)" = "$before" ] || fail "finished runs were written again"
[ "$(stat -c %y "$victim_dir/checkpoint/prepared.h5")" = "$prepared_before" ] || fail "the cancelled run was not resumed: its preparation was computed again"
log "resubmitted: array $array2 ran point $victim only, combine $combine2 COMPLETED"

# ---- 4. the combined table is the local one ----
python3 - "$T/local/states.csv" "$T/cluster/states.csv" <<'EOF' || fail "the tables differ"
import csv, re, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
# wall times differ from run to run; every other column is the result of a deterministic run
timing = re.compile(r"_seconds$")
cols = list(a[0].keys())
skipped = [c for c in cols if timing.search(c)]
assert list(b[0].keys()) == cols, "columns differ"
assert len(a) == len(b) == 4, (len(a), len(b))
compared = [c for c in cols if c not in skipped]
for i, (ra, rb) in enumerate(zip(a, b)):
    diff = [(c, ra[c], rb[c]) for c in compared if ra[c] != rb[c]]
    assert not diff, f"row {i}: {diff[:5]}"
print(f"slurm_array_test: the Slurm table equals the local one: {len(a)} rows x {len(compared)} columns "
      f"compared as text ({len(skipped)} wall-time columns left out: {' '.join(skipped)})")
EOF
# ---- 5. a grid over other keys (sweep.grid): submitted the same way, the same table as locally ----
cat >"$T/keys.toml" <<'EOF'
[mixture]
n_a = 120
size_ratio = 0.5
[protocol]
nu_states = [0.80]
remove_fines_state = false
relax_max_tc = 3000
bulk_modulus_crosscheck = false
[sweep]
seeds = [1]
jobs = 2
grid = { "mixture.x_s" = [0.02, 0.04] }
EOF
timeout 150 "$EXE" sweep "$T/keys.toml" --out "$T/keys_local" --quiet >"$T/keys_local.log" 2>&1 ||
  { cat "$T/keys_local.log"; fail "local sweep of the key grid"; }
"$EXE" sweep "$T/keys.toml" --out "$T/keys_cluster" --list >"$T/keys_list.txt"
cat "$T/keys_list.txt"
grep -q "^1 .*/runs/x_s0.04_seed1 mixture.x_s=0.04 n_b=40 seed=1 status=todo$" "$T/keys_list.txt" ||
  fail "--list of the key grid"
out=$("$REPO/examples/slurm/submit.sh" "$T/keys.toml" "$T/keys_cluster" "${extra[@]}") || fail "submit.sh of the key grid: $out"
echo "$out"
wait_jobs 90
python3 - "$T/keys_local/states.csv" "$T/keys_cluster/states.csv" <<'EOF' || fail "the key grid's tables differ"
import csv, re, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
cols = list(a[0].keys())
assert cols[:3] == ["sweep_point", "mixture.x_s", "N_B_total"], cols[:3]
assert list(b[0].keys()) == cols, "columns differ"
assert len(a) == len(b) == 2, (len(a), len(b))
assert [r["mixture.x_s"] for r in b] == ["0.02", "0.04"] and [r["N_B_total"] for r in b] == ["20", "40"]
compared = [c for c in cols if not re.search(r"_seconds$", c)]
for i, (ra, rb) in enumerate(zip(a, b)):
    diff = [(c, ra[c], rb[c]) for c in compared if ra[c] != rb[c]]
    assert not diff, f"row {i}: {diff[:5]}"
print(f"slurm_array_test: the key grid's Slurm table equals the local one: {len(a)} rows x {len(compared)} columns")
EOF
log "key grid (sweep.grid over mixture.x_s) on the cluster: the local table"

log "PASSED"
