#!/usr/bin/env bash
# Issue 19: `preflight dataset` killed (SIGKILL) at points of its run — before, between and inside
# samples — then run again with the same command, ends byte-identical to an uninterrupted run
# (every file by SHA-256), whatever --jobs each attempt used; a kill leaves no sample half visible
# (nothing at --out until the end, and the staging folder's unjournaled files are dropped); another
# command on the same --out is refused (exit 2) and --overwrite replaces it.
# Usage: dataset_resume_kill_test.sh PREFLIGHT_BINARY SOURCE_DIR WORK_DIR
set -u
bin=$1
src=$2
work=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work/ref" "$work/res"
cp "$src/scenarios/examples/dataset_small.yaml" "$work/d.yaml"
args=(dataset ../d.yaml --count 3 --views catalog --positives 0.5)
(cd "$work/ref" && "$bin" "${args[@]}" --jobs 2 --out out > ../ref.log 2>&1) || fail "uninterrupted run: $(cat "$work/ref.log")"
tree_hashes() { (cd "$1" && find . -type f -print0 | sort -z | xargs -0 sha256sum); }

# Kill points by progress, not by the clock (a fixed delay misses the window on a fast or a loaded
# host): attempt 0 dies before any sample is finished; every later attempt is killed as soon as it
# has journaled one more finished sample (so the next sample is being written, with 2 jobs by the
# other worker) and resumes the previous attempts' samples, until one finishes by itself.
journal_size() {
  find "$work/res" -maxdepth 3 -path '*staging*/.journal/*' -type f -printf '%s\n' 2>/dev/null |
    awk '{s += $1} END {print s + 0}'
}
killed=0
resumed_any=0
for i in 0 1 2 3 4 5 6 7 8 9; do
  before=$(journal_size)
  (cd "$work/res" && exec "$bin" "${args[@]}" --jobs $((1 + i % 2)) --out out > "../attempt_$i.log" 2>&1) &
  pid=$!
  if [ $i -eq 0 ]; then
    sleep 1
    kill -KILL $pid 2>/dev/null
  else
    while kill -0 $pid 2>/dev/null; do
      if [ "$(journal_size)" -gt "$before" ]; then
        kill -KILL $pid 2>/dev/null
        break
      fi
      sleep 0.05
    done
  fi
  wait $pid
  rc=$?
  if [ $rc -eq 137 ]; then
    killed=$((killed + 1))
    [ -e "$work/res/out" ] && fail "attempt $i: killed, but --out exists (a partial dataset is visible)"
  elif [ $rc -ne 0 ]; then
    fail "attempt $i exited $rc: $(cat "$work/attempt_$i.log")"
  fi
  r=$(grep -o 'resuming: [0-9]*' "$work/attempt_$i.log" | grep -o '[0-9]*' || true)
  [ -n "$r" ] && [ "$r" -gt 0 ] && resumed_any=1
  echo "attempt $i: exit $rc, resumed ${r:-0} samples"
  [ $rc -eq 0 ] && break  # finished
done
[ $killed -ge 2 ] || fail "only $killed attempts were killed (the kill points are too late for this machine)"
(cd "$work/res" && "$bin" "${args[@]}" --jobs 1 --out out > ../final.log 2>&1) || fail "final run: $(cat "$work/final.log")"
r=$(grep -o 'resuming: [0-9]*' "$work/final.log" | grep -o '[0-9]*' || true)
[ -n "$r" ] && [ "$r" -gt 0 ] && resumed_any=1
[ $resumed_any -eq 1 ] || fail "no attempt resumed a finished sample (nothing was tested)"
tree_hashes "$work/ref/out" > "$work/ref.sha"
tree_hashes "$work/res/out" > "$work/resumed.sha"
diff "$work/ref.sha" "$work/resumed.sha" > "$work/diff.txt" || fail "resumed tree differs: $(cat "$work/diff.txt")"
n=$(wc -l < "$work/ref.sha")
[ "$n" -ge 20 ] || fail "only $n files in the reference tree"
stale=$(find "$work/res" -mindepth 1 -maxdepth 1 ! -name out)
[ -z "$stale" ] || fail "left behind: $stale"
echo "ok: $killed attempts killed; $n files byte-identical to the uninterrupted run"

# A run again on the finished folder verifies and rewrites nothing different.
(cd "$work/res" && "$bin" "${args[@]}" --out out > ../again.log 2>&1) || fail "re-run: $(cat "$work/again.log")"
tree_hashes "$work/res/out" > "$work/again.sha"
diff -q "$work/ref.sha" "$work/again.sha" > /dev/null || fail "a re-run changed the finished dataset"
# Another command on the same --out: refused (exit 2), untouched; --overwrite replaces it.
other=(dataset ../d.yaml --count 1 --views catalog --positives 0.5)
(cd "$work/res" && "$bin" "${other[@]}" --out out > ../other.log 2>&1)
rc=$?
[ $rc -eq 2 ] || fail "another command on the same --out exited $rc (expected 2): $(cat "$work/other.log")"
grep -q "different command" "$work/other.log" || fail "refusal does not say why: $(cat "$work/other.log")"
tree_hashes "$work/res/out" > "$work/after.sha"
diff -q "$work/ref.sha" "$work/after.sha" > /dev/null || fail "the refused command changed --out"
(cd "$work/res" && "$bin" "${other[@]}" --overwrite --out out > ../over.log 2>&1) || fail "--overwrite: $(cat "$work/over.log")"
[ "$(ls "$work/res/out/samples" | wc -l)" -eq 1 ] || fail "--overwrite did not replace the folder whole"
echo "ok: another command refused with exit 2, --overwrite replaced the folder"
