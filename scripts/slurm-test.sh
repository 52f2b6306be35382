#!/usr/bin/env bash
# End-to-end test of `stcs slurm` against a real Slurm (one node on
# localhost, started by scripts/slurm-test-cluster.sh):
#
#  1. `stcs slurm smoke --submit` submits a 2-task job array and its
#     dependent report job;
#  2. in mid-run, task 0 is requeued from outside (`scontrol requeue`:
#     SIGTERM, what preemption does) and task 1's batch script gets USR1
#     (what `--signal=B:USR1@grace` sends before the time limit), so it
#     checkpoints and requeues itself;
#  3. once the report job has run, both tasks must have resumed from their
#     checkpoints, and the merged run must equal a local `stcs run smoke`
#     bit for bit outside the timing (`elapsed_s`, `phase_seconds`) of
#     metrics.csv, population.json and result.json.
#
# Needs root (see slurm-test-cluster.sh). Uses target/release/stcs (built
# if missing; STCS_BIN overrides). Prints the time it took. See docs/SLURM.md.
set -euo pipefail
cd "$(dirname "$0")/.."

t0=$(date +%s)
trials=${STCS_SLURM_TEST_TRIALS:-6000}
stcs=${STCS_BIN:-$PWD/target/release/stcs}
say() { echo "slurm-test: [$(($(date +%s) - t0))s] $*" >&2; }
fail() { say "FAILED: $*"; exit 1; }

if [ ! -x "$stcs" ]; then
  say "building $stcs"
  cargo build --release -q -p stcs-cli
fi
scripts/slurm-test-cluster.sh

work=$(mktemp -d /var/tmp/stcs-slurm-test.XXXXXX)
run=$work/run
jobs=()
cleanup() {
  local rc=$?
  if [ "$rc" -ne 0 ]; then
    [ "${#jobs[@]}" -gt 0 ] && scancel "${jobs[@]}" 2>/dev/null || true
    say "kept $work for inspection (logs in $run/slurm/logs)"
  else
    rm -rf "$work"
  fi
}
trap cleanup EXIT

# Poll `cond` (a shell expression) every 0.5 s for at most $1 seconds.
wait_until() {
  local limit=$1 what=$2
  shift 2
  local end=$(($(date +%s) + limit))
  until eval "$@"; do
    [ "$(date +%s)" -lt "$end" ] || fail "timed out after ${limit}s waiting for $what"
    sleep 0.5
  done
}

field() { scontrol show job "$1" 2>/dev/null | grep -o "$2=[^ ]*" | head -1 | cut -d= -f2; }
last_trial() { tail -n 1 "$run/repeat-$1/metrics.csv" 2>/dev/null | cut -d, -f1; }
mid_run() {
  local t
  t=$(last_trial "$1")
  [[ "$t" =~ ^[0-9]+$ ]] && [ "$t" -ge 200 ] && [ "$t" -lt "$trials" ]
}

"$stcs" slurm smoke --out "$run" --trials "$trials" --time 20:00 --grace 30 --submit | tee "$work/submit.out"
array=$(awk '/array job/ {print $4}' "$work/submit.out")
report=$(awk '/^report: job/ {print $3}' "$work/submit.out")
[[ "$array" =~ ^[0-9]+$ && "$report" =~ ^[0-9]+$ ]] || fail "no job ids in the sbatch output"
jobs=("$array" "$report")

wait_until 300 "both repeats to be mid-run" 'mid_run 0 && mid_run 1'
say "task 0 at trial $(last_trial 0): scontrol requeue ${array}_0"
scontrol requeue "${array}_0"
say "task 1 at trial $(last_trial 1): USR1 to its batch script (the time-limit warning)"
scancel --signal=USR1 --batch "${array}_1"

# Slurm holds a requeued job for a while (BeginTime): release each early,
# until its batch script has started again (its log says restart 1). Not
# within the second of its requeue: slurmd refuses a start whose credential
# dates from the second the requeue revoked ("Job credential revoked"), and
# the task then ends instead of restarting. So release a task only once it
# has been seen pending for 2 s.
release_when_pending() {
  local job=$1 mark=$work/pending-$2 now
  [ "$(field "$job" JobState)" = PENDING ] || return 0
  now=$(date +%s)
  [ -f "$mark" ] || echo "$now" >"$mark"
  if [ "$now" -ge $(($(cat "$mark") + 2)) ]; then
    scontrol update jobid="$job" StartTime=now 2>/dev/null || true
  fi
}
for k in 0 1; do
  wait_until 180 "task $k to restart" '
    grep -q "restart 1," "$run/slurm/logs/stcs-smoke-${array}_$k.out" 2>/dev/null || {
      release_when_pending "${array}_$k" "$k"
      false
    }'
  say "task $k restarted"
done
for k in 0 1; do
  wait_until 600 "task $k to finish" '[ "$(field "${array}_$k" JobState)" = COMPLETED ]'
done
say "both tasks finished"
wait_until 600 "the report job" '
  case "$(field "$report" JobState)" in
    COMPLETED) true ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) fail "report job $(field "$report" JobState)" ;;
    *) false ;;
  esac'
t_slurm=$(($(date +%s) - t0))
say "report job done"

logs=$run/slurm/logs
for k in 0 1; do
  log=$logs/stcs-smoke-${array}_$k.out
  [ "$(field "${array}_$k" JobState)" = COMPLETED ] || fail "task $k ended $(field "${array}_$k" JobState)"
  grep -q "repeat $k: resuming from the checkpoint at trial" "$log" \
    || fail "task $k did not resume from its checkpoint (see $log)"
  grep -q "repeat $k exited with 143" "$log" || fail "task $k did not stop on SIGTERM with exit code 143"
done
grep -q "repeat 1 checkpointed before the time limit: requeueing" "$logs/stcs-smoke-${array}_1.out" \
  || fail "task 1 did not requeue itself after USR1"
grep -q "2 of 2 repeats finished" "$run/report/summary.md" || fail "the report does not hold both repeats"
grep -q '"repeats_finished": 2' "$run/summary.json" || fail "summary.json does not hold both repeats"

say "local reference: stcs run smoke --trials $trials"
"$stcs" run smoke --trials "$trials" --quiet --out "$work/local" 2>/dev/null
no_elapsed_csv() { sed 's/,[^,]*$//' "$1"; }
# result.json without its timing: final_row.elapsed_s and phase_seconds.
no_elapsed_json() {
  python3 -c 'import json, sys
r = json.load(open(sys.argv[1]))
r.pop("phase_seconds", None)
(r.get("final_row") or {}).pop("elapsed_s", None)
print(json.dumps(r, sort_keys=True))' "$1"
}
for k in 0 1; do
  a=$run/repeat-$k
  b=$work/local/repeat-$k
  cmp -s <(no_elapsed_csv "$a/metrics.csv") <(no_elapsed_csv "$b/metrics.csv") \
    || fail "repeat $k: metrics.csv differs from the local run"
  cmp -s "$a/population.json" "$b/population.json" || fail "repeat $k: population.json differs"
  cmp -s <(no_elapsed_json "$a/result.json") <(no_elapsed_json "$b/result.json") \
    || fail "repeat $k: result.json differs"
done
t_all=$(($(date +%s) - t0))
say "passed: requeued tasks resumed and match the local run bit for bit outside elapsed_s"
say "took ${t_all}s (${t_slurm}s until the report job finished); CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
