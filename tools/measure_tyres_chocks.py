#!/usr/bin/env python3
"""Tyre (§3.7.2) and wheel chock (§3.7.3) rates of one `preflight sweep` output (issue 18).

Usage: python3 tools/measure_tyres_chocks.py SWEEP_OUT_DIR [--by-case-group N]

Prints, per item type: items (irregular / regular), detection success / false / not found,
TP FP TN FN, FPR and FNR over the verdicts given, FNR among the correctly detected items, and the
thesis's published rule on the same images (read from the verdict's reason: the chock's
"thesis: IN PLACE|REMOVED", the tyre's "thesis (4 grooves ...): X m" against the threshold).
With --by-case-group N the rows are also split by case index // N (the sweep's grid points, in
grid order: e.g. N = 2 for 5 conditions x 2 pose envelopes with 1 sample per point gives the 5
conditions... see the sweep file).
"""
import json
import re
import sys


def rate(a, b):
    return "%.1f %%" % (100.0 * a / b) if b else "n/a"


def summary(rows):
    n = len(rows)
    pos = sum(r["truth_irregular"] for r in rows)
    det = {k: sum(r["detection"] == k for r in rows) for k in ("success", "false", "not_found")}
    tp = sum(r["tp"] for r in rows); fp = sum(r["fp"] for r in rows)
    tn = sum(r["tn"] for r in rows); fn = sum(r["fn"] for r in rows)
    ok = [r for r in rows if r["detection"] == "success"]
    fn_ok = sum(r["fn"] for r in ok); tp_ok = sum(r["tp"] for r in ok)
    fp_ok = sum(r["fp"] for r in ok); tn_ok = sum(r["tn"] for r in ok)
    # The thesis's rule on the same images.
    th = {"tp": 0, "fp": 0, "tn": 0, "fn": 0}
    for r in rows:
        if r["outcome"] == "not_found":
            continue
        said = None
        m = re.search(r"thesis: (IN PLACE|REMOVED)", r["reason"])
        if m:
            said = m.group(1) == "IN PLACE"
        m = re.search(r"thesis \(4 grooves[^)]*\): ([0-9.]+) m", r["reason"])
        if m:
            said = float(m.group(1)) > r["threshold"]
        if said is None:
            continue
        key = ("t" if said == r["truth_irregular"] else "f") + ("p" if said else "n")
        th[key] += 1
    return ("%d (%d / %d) | %s | %s | %s | %d %d %d %d | %s / %s | %s (%d of %d detected irregular) / FPR %s | %s / %s" %
            (n, pos, n - pos, rate(det["success"], n), rate(det["false"], n), rate(det["not_found"], n),
             tp, fp, tn, fn, rate(fp, fp + tn), rate(fn, fn + tp), rate(fn_ok, fn_ok + tp_ok), fn_ok, fn_ok + tp_ok,
             rate(fp_ok, fp_ok + tn_ok), rate(th["fp"], th["fp"] + th["tn"]), rate(th["fn"], th["fn"] + th["tp"])))


def main():
    out = sys.argv[1]
    group = int(sys.argv[sys.argv.index("--by-case-group") + 1]) if "--by-case-group" in sys.argv else 0
    m = json.load(open(out + "/metrics.json"))
    rows = m["walkaround"]["verdicts"]
    print("| type | items (irregular / regular) | detection | false det. | not found | TP FP TN FN | FPR / FNR |"
          " FNR among detected / FPR among detected | thesis rule FPR / FNR |")
    print("|---|---|---|---|---|---|---|---|---|")
    for t in ("tyre", "wheel_chock"):
        rs = [r for r in rows if r["item_type"] == t]
        if not rs:
            continue
        print("| %s | %s |" % (t, summary(rs)))
        if group:
            ids = sorted({r["case_id"] for r in rs})
            for g in range(0, len(ids), group):
                sel = set(ids[g:g + group])
                print("|   cases %s | %s |" % (",".join(sorted(sel)), summary([r for r in rs if r["case_id"] in sel])))


if __name__ == "__main__":
    main()
