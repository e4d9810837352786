#!/usr/bin/env bash
# README "Scale-out on Slurm": the numbers, measured on the single-node test cluster (as root).
#   1. the speed-up from 1 to 2 array tasks (1 CPU each) of a 12-case sweep, submission to merge;
#   2. the per-task start-up cost, from one process running 3 and 12 cases (--jobs 1):
#      T(n) = start-up + n * per-case;
#   3. the merge alone (the job's own --timings line).
# Usage: measure.sh PREFLIGHT_BINARY SOURCE_DIR WORK_DIR
set -u
bin=$(readlink -f "$1")
src=$(readlink -f "$2")
work=$3
rm -rf "$work"; mkdir -p "$work"; work=$(readlink -f "$work")
trap 'bash "$src/tests/slurm/cluster.sh" stop "$work/cluster"' EXIT
bash "$src/tests/slurm/cluster.sh" start "$work/cluster" > "$work/cluster.env" || exit 3
source "$work/cluster.env"
export PREFLIGHT_ZERO_TIMINGS=1
sweep="$src/scenarios/examples/slurm_small_sweep.yaml"
now() { date +%s.%N; }
load() { cut -d' ' -f1 /proc/loadavg; }
state() { scontrol show job "$1" -o 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }
for tasks in 1 2; do
  out="$work/t$tasks"
  l0=$(load); t0=$(now)
  "$bin" slurm sweep "$sweep" --tasks $tasks --cpus-per-task 1 --out "$out" --submit -- --count 4 > "$work/submit$tasks.log" || exit 3
  merge=$(grep -o 'submitted merge job [0-9]*' "$work/submit$tasks.log" | grep -o '[0-9]*$')
  while :; do case "$(state "$merge")" in COMPLETED|FAILED|CANCELLED) break ;; esac; sleep 0.2; done
  t1=$(now)
  echo "tasks=$tasks: $(grep -o '[0-9]* clouds' "$out"/slurm/logs/merge-*.out) in $(echo "$t1 - $t0" | bc) s (merge job $(state "$merge"); load $l0 -> $(load))"
done
for count in 1 4; do
  l0=$(load); t0=$(now)
  "$bin" sweep "$sweep" --count $count --jobs 1 --out "$work/one$count" > "$work/one$count.log" 2>&1
  t1=$(now)
  echo "one process, --count $count: $(grep -o '[0-9]* clouds' "$work/one$count.log") in $(echo "$t1 - $t0" | bc) s (load $l0 -> $(load))"
done
l0=$(load)
"$bin" merge "$work"/t2/shards/* --out "$work/remerge" --timings | tail -1
echo "(load $l0)"
