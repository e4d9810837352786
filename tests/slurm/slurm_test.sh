#!/usr/bin/env bash
# Issue 20 acceptance, on a real Slurm started here (tests/slurm/cluster.sh: munged, slurmctld and
# slurmd of a single node `localhost` with 2 CPUs, all state in WORK/cluster, stopped by pid at
# the end, also on failure). As root.
#  (a) `preflight slurm sweep` of scenarios/examples/slurm_small_sweep.yaml (hangar scan +
#      walk-around) in 4 array tasks + its merge job (afterok) gives the bytes of the same sweep
#      run in one process, and the same gate verdict (the gate fails in both: exit 1);
#  (b) one task preempted after its first case (scontrol requeue: killed and queued again) resumes
#      that case by itself; cancelled then while it runs its second (scancel), it leaves no shard
#      folder but a staging folder, `preflight merge` refuses naming that shard, `--resume`
#      submits only it (which resumes the finished case again) and a new merge, and the result
#      is again byte-identical.
# Usage: slurm_test.sh PREFLIGHT_BINARY SOURCE_DIR WORK_DIR
set -u
bin=$(readlink -f "$1")
src=$(readlink -f "$2")
work=$3
t_start=$(date +%s)
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
work=$(readlink -f "$work")
cluster="$work/cluster"
trap 'bash "$src/tests/slurm/cluster.sh" stop "$cluster"' EXIT
bash "$src/tests/slurm/cluster.sh" start "$cluster" > "$work/cluster.env" || fail "cluster did not start"
# shellcheck disable=SC1091
source "$work/cluster.env"
echo "cluster up in $(( $(date +%s) - t_start )) s: $(sinfo -h -o '%N %T %c CPUs')"

export PREFLIGHT_ZERO_TIMINGS=1  # the jobs inherit it (sbatch exports the environment)
sweep="$src/scenarios/examples/slurm_small_sweep.yaml"
gate='walkaround.fnr<=0'
out="$work/run/out"  # every run writes this path (it is in report.html's command line)
tree() { (cd "$1" && find . -path ./shards -prune -o -path ./slurm -prune -o -type f -print0 | sort -z | xargs -0 sha256sum); }

# One job's state from scontrol (no accounting database): PENDING, RUNNING, COMPLETED, FAILED …
state() { scontrol show job "$1" -o 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }
wait_job() {  # id timeout_s -> prints the final state
  local s
  for _ in $(seq $(( $2 * 2 ))); do
    s=$(state "$1")
    case "$s" in COMPLETED|FAILED|CANCELLED|TIMEOUT|OUT_OF_MEMORY|NODE_FAIL|PREEMPTED) echo "$s"; return 0 ;; esac
    sleep 0.5
  done
  echo "TIMEOUT_WAITING($s)"
}
wait_array_gone() {  # array_id timeout_s: until no task of it is queued or running
  for _ in $(seq $(( $2 * 2 ))); do
    [ -z "$(squeue -h -r -j "$1" -o %i 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  fail "array job $1 still queued after $2 s: $(squeue -r -j "$1")"
}
ids() {  # the job ids `preflight slurm --submit` printed
  array=$(grep -o 'submitted array job [0-9]*' "$1" | grep -o '[0-9]*$')
  merge=$(grep -o 'submitted merge job [0-9]*' "$1" | grep -o '[0-9]*$')
}

# ---- the reference: the same sweep in one process ------------------------------------------
mkdir -p "$work/run"
t0=$(date +%s)
"$bin" sweep "$sweep" --gate "$gate" --jobs 2 --out "$out" > "$work/single.log" 2>&1
rc_single=$?
[ $rc_single -eq 0 ] || [ $rc_single -eq 1 ] || fail "single-process sweep exited $rc_single: $(cat "$work/single.log")"
echo "single process: exit $rc_single in $(( $(date +%s) - t0 )) s"
mv "$out" "$work/single"
tree "$work/single" > "$work/single.sha"
[ "$(wc -l < "$work/single.sha")" -ge 20 ] || fail "the reference has only $(wc -l < "$work/single.sha") files"
grep -q '"clouds": [1-9]' "$work/single/metrics.json" || fail "the reference has no hangar clouds"
grep -q '"walkaround"' "$work/single/metrics.json" || fail "the reference has no walk-around"

# ---- (a) 4 tasks + merge ------------------------------------------------------------------
t0=$(date +%s)
"$bin" slurm sweep "$sweep" --tasks 4 --cpus-per-task 1 --time 15 --out "$out" --submit -- --gate "$gate" \
  > "$work/submit_a.log" 2>&1 || fail "slurm sweep --submit: $(cat "$work/submit_a.log")"
cat "$work/submit_a.log"
ids "$work/submit_a.log"
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids printed"
grep -q "^#SBATCH --array=0-3$" "$out/slurm/sweep.sbatch" || fail "sweep.sbatch has no --array=0-3"
scontrol show job "$merge" -o | grep -q "Dependency=afterok:${array}" || fail "merge job does not depend on afterok:$array"
s=$(wait_job "$merge" 600)
echo "(a) merge job $merge: $s (the gate fails: exit 1, as in one process) after $(( $(date +%s) - t0 )) s"
merge_exit=$(scontrol show job "$merge" -o | grep -o ' ExitCode=[0-9]*' | cut -d= -f2)
[ "$merge_exit" = "$rc_single" ] || fail "merge exit $merge_exit, one process $rc_single: $(cat "$out"/slurm/logs/merge-*.out)"
for i in 0 1 2 3; do [ -f "$out/shards/$i/shard/shard.json" ] || fail "shard $i missing"; done
tree "$out" > "$work/a.sha"
diff "$work/single.sha" "$work/a.sha" > "$work/a.diff" || fail "(a) merged tree differs: $(cat "$work/a.diff")"
echo "(a) ok: $(wc -l < "$work/a.sha") files byte-identical to the one-process sweep, same exit code $rc_single"
mv "$out" "$work/merged_a"

# ---- (b) a task preempted, then cancelled while it runs; merge refuses; --resume ----------
t0=$(date +%s)
"$bin" slurm sweep "$sweep" --tasks 4 --cpus-per-task 1 --time 15 --out "$out" --submit -- --gate "$gate" \
  > "$work/submit_b.log" 2>&1 || fail "slurm sweep --submit (b): $(cat "$work/submit_b.log")"
ids "$work/submit_b.log"
victim=""
for _ in $(seq 1200); do
  # A running task that has finished one case of its two (its resume journal is not empty) and
  # is on the next: killed there, it leaves a staging folder with one finished case.
  for k in $(squeue -h -r -j "$array" -t RUNNING -o %K); do
    # Shards 0 and 1 hold two of the 6 cases (k mod 4), shards 2 and 3 one.
    if [ "$k" -le 1 ] && [ -n "$(find "$out/shards" -path "*/.$k.staging-*/.journal/*" -type f -size +0 2>/dev/null)" ]; then
      victim=$k
      break
    fi
  done
  [ -n "$victim" ] && break
  sleep 0.1
done
[ -n "$victim" ] || fail "no running task of array $array with a finished case to preempt"
# Preempted first: requeued (Slurm kills it and queues it again), then started at once (a requeue
# delays the restart by a begin time); the same command resumes the finished case by itself.
scontrol requeue "${array}_${victim}" || fail "scontrol requeue ${array}_${victim}"
for _ in $(seq 300); do
  [ "$(squeue -h -r -j "${array}_${victim}" -o '%T %r')" = "PENDING BeginTime" ] && break
  sleep 0.1
done
scontrol update JobId="${array}_${victim}" StartTime=now || fail "scontrol update StartTime=now"
echo "(b) preempted (requeued) task ${array}_${victim}"
log="$out/slurm/logs/sweep-${array}_${victim}.out"
for _ in $(seq 1200); do
  grep -q "resuming: 1 of 2 cases already finished" "$log" 2>/dev/null && break
  sleep 0.1
done
grep -q "resuming: 1 of 2 cases already finished" "$log" || fail "the requeued task did not resume its finished case: $(cat "$log")"
# Then cancelled while it runs the second case.
scancel "${array}_${victim}"
echo "(b) the requeued task resumed 1 of 2 cases; cancelled it (${array}_${victim})"
wait_array_gone "$array" 600
[ ! -e "$out/shards/$victim" ] || fail "the cancelled task left shards/$victim (a shard must appear whole or not at all)"
ls -a "$out/shards" | grep -q "^\.$victim\.staging-" || fail "the cancelled task left no staging folder"
[ "$(state "$merge")" = PENDING ] || fail "merge job $merge is $(state "$merge"), expected PENDING (dependency never satisfied)"
"$bin" merge "$out"/shards/* --out "$out" > "$work/refused.log" 2>&1
rc=$?
[ $rc -eq 2 ] || fail "merge of an incomplete set exited $rc (expected 2): $(cat "$work/refused.log")"
grep -q "missing shards.* $victim/4" "$work/refused.log" || grep -q "missing shards.*[ :]$victim/4" "$work/refused.log" \
  || fail "merge's refusal does not name shard $victim/4: $(cat "$work/refused.log")"
echo "(b) merge refused: $(cat "$work/refused.log")"
old_merge=$merge
"$bin" slurm sweep "$sweep" --tasks 4 --cpus-per-task 1 --time 15 --out "$out" --submit --resume -- --gate "$gate" \
  > "$work/resume.log" 2>&1 || fail "--resume: $(cat "$work/resume.log")"
cat "$work/resume.log"
ids "$work/resume.log"
grep -q "submitted array job $array (tasks $victim)" "$work/resume.log" || fail "--resume did not submit exactly task $victim"
s=$(wait_job "$merge" 600)
echo "(b) resumed: merge job $merge $s (the gate fails: exit 1, as in one process) after $(( $(date +%s) - t0 )) s"
grep -q "resuming: 1 of 2 cases already finished" "$out/slurm/logs/sweep-${array}_${victim}.out" \
  || fail "the resubmitted task did not resume the cancelled one's finished case: $(cat "$out/slurm/logs/sweep-${array}_${victim}.out")"
[ "$(state "$old_merge")" = CANCELLED ] || fail "the old merge job $old_merge is $(state "$old_merge"), expected CANCELLED"
merge_exit=$(scontrol show job "$merge" -o | grep -o ' ExitCode=[0-9]*' | cut -d= -f2)
[ "$merge_exit" = "$rc_single" ] || fail "(b) merge exit $merge_exit, one process $rc_single"
tree "$out" > "$work/b.sha"
diff "$work/single.sha" "$work/b.sha" > "$work/b.diff" || fail "(b) merged tree differs: $(cat "$work/b.diff")"
echo "ok: (a) and (b) byte-identical to the one-process sweep ($(wc -l < "$work/b.sha") files)"

# (c) A dataset as a job array (`preflight slurm dataset`): the merge job's dataset equals the
# one-process dataset file for file (command.json aside: the merge's names its shards).
ds="$src/scenarios/examples/dataset_small.yaml"
ds_args=(--count 2 --views catalog --positives 0.5)
dsout="$work/ds/out"
mkdir -p "$work/ds"
t0=$(date +%s)
"$bin" dataset "$ds" "${ds_args[@]}" --jobs 2 --out "$dsout" > "$work/ds_single.log" 2>&1 \
  || fail "one-process dataset: $(cat "$work/ds_single.log")"
mv "$dsout" "$work/ds_single"
"$bin" slurm dataset "$ds" --tasks 2 --cpus-per-task 1 --time 15 --out "$dsout" --submit -- "${ds_args[@]}" \
  > "$work/submit_c.log" 2>&1 || fail "slurm dataset --submit: $(cat "$work/submit_c.log")"
cat "$work/submit_c.log"
ids "$work/submit_c.log"
[ -n "$array" ] && [ -n "$merge" ] || fail "(c) no job ids printed"
s=$(wait_job "$merge" 900)
[ "$s" = COMPLETED ] || fail "(c) dataset merge job $merge: $s: $(cat "$dsout"/slurm/logs/*merge*.out 2>/dev/null)"
for f in annotations/instances.json manifest.json; do
  cmp -s "$work/ds_single/$f" "$dsout/$f" || fail "(c) $f differs from the one-process dataset's"
done
dstree() { (cd "$1" && find . -path ./shards -prune -o -path ./slurm -prune -o -type f ! -name command.json -print0 | sort -z | xargs -0 sha256sum); }
dstree "$work/ds_single" > "$work/ds_single.sha"
dstree "$dsout" > "$work/c.sha"
[ "$(wc -l < "$work/c.sha")" -ge 10 ] || fail "(c) the merged dataset has only $(wc -l < "$work/c.sha") files"
diff "$work/ds_single.sha" "$work/c.sha" > "$work/c.diff" || fail "(c) merged dataset differs: $(head -5 "$work/c.diff")"
echo "(c) ok: the dataset array's merge equals the one-process dataset ($(wc -l < "$work/c.sha") files) after $(( $(date +%s) - t0 )) s"
echo "ok: (a), (b) and (c); test took $(( $(date +%s) - t_start )) s"
