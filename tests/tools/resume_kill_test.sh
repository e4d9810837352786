#!/usr/bin/env bash
# Issue 24 acceptance: a sweep killed (SIGKILL, no clean-up) at 20 points of its run, then run again
# with the same command, ends byte-identical to an uninterrupted run — every file, compared by
# hash — whatever the thread count of each attempt; no staging folder is left beside --out; another
# command on the same --out is refused (exit 2) and --overwrite replaces it.
# Usage: resume_kill_test.sh PREFLIGHT_BINARY SOURCE_DIR WORK_DIR
set -u
bin=$1
src=$2
work=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
cat > "$work/sweep.yaml" <<YAML
version: 1
base: $src/scenarios/examples/hangar_skin_scan.yaml
seed: 5
samples: 6
set:
  scanner.targets: [{id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}]
YAML
# Wall times are the only run-dependent bytes of a sweep; written as 0 the trees compare whole.
export PREFLIGHT_ZERO_TIMINGS=1
args=(sweep "$work/sweep.yaml" --all-scans --no-closeup --depth-limit-pct 0.001)
# Both runs write `--out out` from their own folder: the command line (in report.html) is the same.
mkdir -p "$work/ref" "$work/res"
(cd "$work/ref" && "$bin" "${args[@]}" --jobs 2 --out out > ../ref.log 2>&1) || fail "uninterrupted run: $(cat "$work/ref.log")"
tree_hashes() { (cd "$1" && find . -type f -print0 | sort -z | xargs -0 sha256sum); }

# Kill points spread over the run (a run of this sweep takes a few seconds): some before the first
# case is finished, some between cases, some while cases are being written.
delays=(0.2 0.5 0.8 1.1 1.4 1.7 2.0 2.3 2.6 0.4 0.9 1.3 1.9 2.4 3.0 0.7 1.6 2.2 2.8 3.4)
killed=0
for i in "${!delays[@]}"; do
  (cd "$work/res" && timeout -s KILL "${delays[$i]}" "$bin" "${args[@]}" --jobs $((1 + i % 2)) --out out \
    > "../attempt_$i.log" 2>&1)
  rc=$?
  if [ $rc -eq 137 ]; then
    killed=$((killed + 1))
  elif [ $rc -ne 0 ]; then
    fail "attempt $i (killed after ${delays[$i]} s) exited $rc: $(cat "$work/attempt_$i.log")"
  fi
  resumed=$(grep -o 'resuming: [0-9]* of' "$work/attempt_$i.log" | grep -o '[0-9]*' || echo 0)
  echo "attempt $i: kill after ${delays[$i]} s, exit $rc, resumed ${resumed:-0} cases"
done
[ $killed -ge 10 ] || fail "only $killed of 20 attempts were killed (the kill points are too late for this machine)"
(cd "$work/res" && "$bin" "${args[@]}" --jobs 1 --out out > ../final.log 2>&1) || fail "final run: $(cat "$work/final.log")"
grep -o 'resuming: [0-9]* of [0-9]*' "$work/final.log" || echo "final run: nothing to resume (a kill came after the end)"
tree_hashes "$work/ref/out" > "$work/ref.sha"
tree_hashes "$work/res/out" > "$work/resumed.sha"
diff "$work/ref.sha" "$work/resumed.sha" > "$work/diff.txt" || fail "resumed tree differs: $(cat "$work/diff.txt")"
n=$(wc -l < "$work/ref.sha")
[ "$n" -ge 20 ] || fail "only $n files in the reference tree"
stale=$(find "$work/res" -mindepth 1 -maxdepth 1 ! -name out)
[ -z "$stale" ] || fail "left behind: $stale"
echo "ok: $killed of 20 attempts killed; $n files byte-identical to the uninterrupted run"

# Another command on the same --out: refused, untouched; --overwrite replaces it whole.
(cd "$work/res" && "$bin" "${args[@]}" --count 1 --out out > ../other.log 2>&1)
rc=$?
[ $rc -eq 2 ] || fail "another command on the same --out exited $rc: $(cat "$work/other.log")"
grep -q "was written by a different command" "$work/other.log" || fail "refusal message: $(cat "$work/other.log")"
tree_hashes "$work/res/out" | diff -q - "$work/ref.sha" > /dev/null || fail "the refused run touched --out"
(cd "$work/res" && "$bin" "${args[@]}" --count 1 --overwrite --out out > ../over.log 2>&1) || fail "--overwrite: $(cat "$work/over.log")"
[ ! -e "$work/res/out/scans/case-000005" ] || fail "--overwrite merged instead of replacing"
[ -e "$work/res/out/scans/case-000000" ] || fail "--overwrite wrote nothing"
echo "ok: another command refused (exit 2), --overwrite replaced the folder"

# `sample` resumes the same way: killed twice while writing 20 000 cases, then run to the end.
mkdir -p "$work/sref" "$work/sres"
sargs=(sample "$src/scenarios/examples/nominal_transit.yaml" --count 20000 --jobs 2 --out out)
(cd "$work/sref" && "$bin" "${sargs[@]}" > /dev/null 2>&1) || fail "uninterrupted sample"
skilled=0
for d in 0.8 1.6; do
  (cd "$work/sres" && timeout -s KILL $d "$bin" "${sargs[@]}" > /dev/null 2>&1)
  [ $? -eq 137 ] && skilled=$((skilled + 1))
done
(cd "$work/sres" && "$bin" "${sargs[@]}" > ../sfinal.log 2>&1) || fail "final sample: $(cat "$work/sfinal.log")"
tree_hashes "$work/sref/out" > "$work/sref.sha"
tree_hashes "$work/sres/out" | diff -q - "$work/sref.sha" > /dev/null || fail "resumed sample differs"
[ -z "$(find "$work/sres" -mindepth 1 -maxdepth 1 ! -name out)" ] || fail "sample left a staging folder"
echo "ok: sample killed $skilled of 2 times, $(grep -o 'resuming: [0-9]* of [0-9]*' "$work/sfinal.log" || echo 'nothing resumed'); $(wc -l < "$work/sref.sha") files byte-identical"
rm -rf "$work"
