#!/usr/bin/env python3
"""Re-measures the README's "Measured numbers" table and rewrites it in place (issue 25: a stale
row cannot survive a run of this script).

    python3 tools/readme_numbers.py [--only ID[,ID...]] [--jobs 2] [--dry-run] [--list]

Every row of the table between the markers `<!-- measured:begin -->` and `<!-- measured:end -->`
is produced here: the command that measures it (a Google Benchmark binary with
--benchmark_format=json, a test binary's printout, or a `preflight` closed-loop run whose
metrics.json is read), the parse of its output, the target. The row records the date and the
git revision it was measured at. `--only` re-measures some rows and keeps the others' last
generated text (their revision shows how old they are). Run it on a quiet machine (nothing else
building): the timing rows are wall-clock medians. The rows that cannot be produced by a
command on a built tree (fresh-clone times of the two README commands, the dependency install)
are kept by hand in the section below the table, each with the revision it was measured at.

Rows with a "held-out" note are measured on sweep seeds chosen once and never used while
developing (see each row); the README reports the worst over them.
"""
import argparse
import datetime
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.join(ROOT, "build")
CLI = os.path.join(BUILD, "tools", "preflight")
EX = os.path.join(ROOT, "scenarios", "examples")
README = os.path.join(ROOT, "README.md")
BEGIN, END = "<!-- measured:begin -->", "<!-- measured:end -->"


def sh(args, ok=(0,)):
    r = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    if r.returncode not in ok:
        sys.exit("%s failed (%d):\n%s\n%s" % (" ".join(args), r.returncode, r.stdout[-3000:], r.stderr[-3000:]))
    return r


def bench(binary, flt, reps=1):
    """Runs a Google Benchmark filter; returns {name: run} (the median aggregate when reps > 1)."""
    args = [os.path.join(BUILD, "bench", binary), "--benchmark_filter=" + flt, "--benchmark_format=json"]
    if reps > 1:
        args += ["--benchmark_repetitions=%d" % reps, "--benchmark_report_aggregates_only=true"]
    out = json.loads(sh(args).stdout)
    runs = {}
    for b in out["benchmarks"]:
        if reps > 1 and b.get("aggregate_name") != "median":
            continue
        runs[b.get("run_name", b["name"])] = b
    return runs


def pick(runs, prefix):
    """The run whose name is `prefix` or starts with `prefix/` (Google Benchmark appends
    /min_time:…, /iterations:…, /real_time)."""
    for k in sorted(runs):
        if k == prefix or k.startswith(prefix + "/"):
            return runs[k]
    sys.exit("no benchmark run named %s in %s" % (prefix, ", ".join(sorted(runs))))


def ms(run, key="real_time"):
    unit = run.get("time_unit", "ns")
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[unit]
    return run[key] * scale


def cli(*args, ok=(0,)):
    return sh([CLI] + list(args), ok=ok)


def metrics(out_dir):
    return json.load(open(os.path.join(out_dir, "metrics.json")))


# --- rows -------------------------------------------------------------------------------------
# Each returns (measured text). The table's other columns are static below.

def row_model(a):
    r = bench("preflight_model_bench", "BM_BuildA320", reps=3)
    return "%.1f ms (tessellation 2: %.0f ms)" % (ms(pick(r, "BM_BuildA320/1")), ms(pick(r, "BM_BuildA320/2")))


def row_sample(a):
    r = bench("preflight_sample_bench", "BM_SampleToDir")
    one, two = pick(r, "BM_SampleToDir/10000/1"), pick(r, "BM_SampleToDir/10000/2")
    return "%.2f s (1 job), %.2f s (2 jobs)" % (ms(one) / 1e3, ms(two) / 1e3)


def row_raster(a):
    r = bench("preflight_raster_bench", "BM_RasterFrame/1|BM_RasterFrameFullDetail/1|BM_RasterItemView", reps=3)
    get = lambda p: pick(r, p)
    return "full aircraft %.0f ms; full detail %.0f ms; walk-around item view %.0f ms (medians of 3)" % (
        ms(get("BM_RasterFrame/1")), ms(get("BM_RasterFrameFullDetail/1")), ms(get("BM_RasterItemView")))


def row_effects(a):
    r = bench("preflight_effects_bench", "BM_FullChain/", reps=5)
    get = lambda p: pick(r, p)
    return "%.1f ms (2 threads), %.1f ms (1 thread), median of 5" % (
        ms(get("BM_FullChain/2")), ms(get("BM_FullChain/1")))


def row_ray(a):
    r = bench("preflight_ray_bench", "BM_SceneBuild/1|BM_PrimaryRayDistances/1|BM_PrimaryRayFullHits|BM_OneShotScan|BM_Sweep150")
    get = lambda p: pick(r, p)
    def mrays(run):
        for k in ("Mrays/s", "mrays", "rays_per_second"):
            if k in run:
                v = run[k]
                return v / 1e6 if v > 1e4 else v
        return float("nan")
    return ("primary rays %.1f Mrays/s (distances), %.1f (full hits); scene build %.0f ms; one-shot scan %.1f ms; "
            "150-frame sweep %.0f ms" % (mrays(get("BM_PrimaryRayDistances/1")), mrays(get("BM_PrimaryRayFullHits")),
                                         ms(get("BM_SceneBuild/1")), ms(get("BM_OneShotScan")), ms(get("BM_Sweep150"))))


def row_inspector(a):
    r = bench("preflight_fuselage_inspector_bench", "pcl:0")
    get = lambda p: pick(r, p)
    s30, s170 = get("BM_OneShot30k/pcl:0"), get("BM_Scanning170k/pcl:0")
    return "%d points: %.1f ms wall, %.1f ms CPU; %d points: %.0f ms wall, %.0f ms CPU" % (
        s30.get("points", 0), ms(s30), ms(s30, "cpu_time"), s170.get("points", 0), ms(s170), ms(s170, "cpu_time"))


def parse_depth_lines(text, pattern):
    m = re.search(pattern, text)
    if not m:
        sys.exit("no match for %r in the test output" % pattern)
    return m


def row_analytic_depth(a):
    t = sh([os.path.join(BUILD, "tests", "inspect_fuselage_inspector_test"), "--gtest_filter=*KnownDepth*"]).stdout
    cyl = parse_depth_lines(t, r"cylinder R [\d.]+ m: (\d+) bumps, depth error mean ([\d.]+) % worst ([\d.]+) %")
    pla = parse_depth_lines(t, r"plane: (\d+) bumps, depth error mean ([\d.]+) % worst ([\d.]+) %")
    return "cylinder %s %% mean, %s %% worst; plane %s %% / %s %% (%s bumps, 0.5 mm spacing)" % (
        cyl.group(2), cyl.group(3), pla.group(2), pla.group(3), cyl.group(1))


def row_property(a):
    t = sh([os.path.join(BUILD, "tests", "inspect_cloud_property_test")], ok=(0, 1)).stdout
    d = parse_depth_lines(t, r"random dents, (\d+) seeds from (\d+) at ([\d.]+) mm: depth error mean ([\d.]+) % worst ([\d.]+) %")
    s = parse_depth_lines(t, r"bent scratch, (\d+) seeds: L ([\d.]+)–([\d.]+) mm of ([\d.]+); (\d+) within the bounds")
    clean = "passed" if re.search(r"\[       OK \] CloudProperty.CleanSkinGivesNoDefectForEverySeed", t) else "FAILED"
    return ("random dents (%s seeds from %s, %s mm spacing): depth error %s %% mean, %s %% worst; bent 132 mm scratch: "
            "L %s–%s mm, %s of %s seeds within the bounds; clean skin, %s seeds: %s" % (
                d.group(1), d.group(2), d.group(3), d.group(4), d.group(5), s.group(2), s.group(3), s.group(5),
                s.group(1), d.group(1), clean))


def with_seed(name, seed, out):
    """A copy of an example sweep with another seed (its base path made absolute)."""
    text = open(os.path.join(EX, name)).read()
    text, n = re.subn(r"^seed: *\d+", "seed: %d" % seed, text, count=1, flags=re.M)
    if n != 1:
        sys.exit("%s has no top-level seed" % name)
    text = re.sub(r"^base: *(\S+)", lambda m: "base: " + os.path.join(EX, m.group(1)), text, count=1, flags=re.M)
    path = os.path.join(out, "%s.seed%d.yaml" % (name[:-5], seed))
    open(path, "w").write(text)
    return path


def sweep_row(name, count=None, jobs=2, extra=(), seed=None):
    out = tempfile.mkdtemp(prefix="readme_")
    path = with_seed(name, seed, out) if seed is not None else os.path.join(EX, name)
    args = ["sweep", path, "--jobs", str(jobs), "--out", os.path.join(out, "o")]
    if count:
        args += ["--count", str(count)]
    cli(*args, *extra, ok=(0, 1))
    return metrics(os.path.join(out, "o"))


def fmt_scan_metrics(m):
    t = m["totals"]
    return ("%d/%d found, %d false defects, %d features as defects, %d wrong type, %d duplicate reports; depth error "
            "%.2f %% mean, %.2f %% worst (%d clouds)" % (
                t["detected"], t["defects"], t["false_defects"], t["features_as_defects"], t["wrong_type"],
                t["duplicate_reports"], t["depth_err_mean_pct"], t["depth_err_max_pct"], t["clouds"]))


def row_acceptance(a):
    return fmt_scan_metrics(sweep_row("hangar_acceptance_sweep.yaml", count=50, jobs=a.jobs))


# Held-out seeds of the acceptance sweep (issue 22), chosen once in session 10 before any was
# run, never tuned on: the row reports the worst over them.
ACCEPTANCE_HELD_OUT = [2801, 2802, 2803]


def row_acceptance_held_out(a):
    parts, worst_mean, worst_max, found, total, false, feats = [], 0.0, 0.0, 0, 0, 0, 0
    for seed in ACCEPTANCE_HELD_OUT:
        t = sweep_row("hangar_acceptance_sweep.yaml", count=50, jobs=a.jobs, seed=seed)["totals"]
        worst_mean, worst_max = max(worst_mean, t["depth_err_mean_pct"]), max(worst_max, t["depth_err_max_pct"])
        found, total = found + t["detected"], total + t["defects"]
        false, feats = false + t["false_defects"], feats + t["features_as_defects"]
        parts.append("seed %d: %.2f / %.2f %%, survey alone worst %.1f %%" % (
            seed, t["depth_err_mean_pct"], t["depth_err_max_pct"], t["survey_depth_err_max_pct"]))
    return ("%d/%d found, %d false defects, %d features as defects; worst over the seeds: depth error %.2f %% mean, "
            "%.2f %% worst (%s)" % (found, total, false, feats, worst_mean, worst_max, "; ".join(parts)))


def row_wide_acceptance(a):
    return fmt_scan_metrics(sweep_row("hangar_wide_acceptance_sweep.yaml", jobs=a.jobs))


def row_clean(a):
    t = sweep_row("hangar_clean_sweep.yaml", count=50, jobs=a.jobs)["totals"]
    return "%d clouds: %d false defects, %d features as defects" % (t["clouds"], t["false_defects"], t["features_as_defects"])


def nav_summary(m):
    t = m["totals"]
    notes = sum(len(c.get("closeup_notes", [])) for c in m["clouds"])
    retakes = t.get("survey_retakes", 0)
    return ("%s; %d inconclusive surveys; %d survey retakes; close-ups %d: %d merged, %d refuted, %d explained" % (
        fmt_scan_metrics(m), t["inconclusive_clouds"], retakes, t["closeups"], t["closeups_merged"],
        t["closeups_refuted"], notes))


def row_navigation(a):
    return nav_summary(sweep_row("hangar_navigation_error_sweep.yaml", jobs=a.jobs))


# Held-out seeds of the navigation-error sweep (issue 22), chosen once in session 12 before any
# was run, never tuned on.
NAVIGATION_HELD_OUT = [2711, 2712, 2713]


def row_navigation_held_out(a):
    parts, found, total, false, feats, inconc = [], 0, 0, 0, 0, 0
    for seed in NAVIGATION_HELD_OUT:
        m = sweep_row("hangar_navigation_error_sweep.yaml", jobs=a.jobs, seed=seed)
        t = m["totals"]
        found, total = found + t["detected"], total + t["defects"]
        false, feats, inconc = false + t["false_defects"], feats + t["features_as_defects"], inconc + t["inconclusive_clouds"]
        notes = sum(len(c.get("closeup_notes", [])) for c in m["clouds"])
        parts.append("seed %d: %d/%d, depth %.2f / %.2f %%, %d retakes, close-ups %d/%d merged (%d explained)" % (
            seed, t["detected"], t["defects"], t["depth_err_mean_pct"], t["depth_err_max_pct"], t["survey_retakes"],
            t["closeups_merged"], t["closeups"], notes))
    return ("%d/%d found, %d false defects, %d features as defects, %d inconclusive surveys (%s)" % (
        found, total, false, feats, inconc, "; ".join(parts)))


def row_pose(a):
    return fmt_scan_metrics(sweep_row("hangar_pose_sweep.yaml", jobs=a.jobs))


def row_walkaround(a):
    r = bench("preflight_walkaround_bench", "BM_Walkaround")
    get = lambda p: pick(r, p)
    rc, ro = get("BM_WalkaroundRobotSide/0"), get("BM_WalkaroundRobotSide/1")
    ec, eo = get("BM_WalkaroundItemEndToEnd/0"), get("BM_WalkaroundItemEndToEnd/1")
    return ("robot side %.0f / %.0f ms per image (closed / open); one item end to end (render + inspect, %.0f / %.0f "
            "images) %.2f / %.2f s" % (1e3 * rc["s_per_image"], 1e3 * ro["s_per_image"], ec["images"], eo["images"],
                                       ms(ec) / 1e3, ms(eo) / 1e3))


def run_row(name, *extra):
    out = tempfile.mkdtemp(prefix="readme_")
    cli("run", os.path.join(EX, name), "--out", os.path.join(out, "o"), *extra, ok=(0, 1))
    return metrics(os.path.join(out, "o"))


def row_hangar_example(a):
    one = run_row("hangar_skin_scan.yaml")
    scan = run_row("hangar_skin_scan.yaml", "--mode", "scanning")
    def scratch(m):
        for d in m["defects"]:
            if d["type"] == "scratch":
                return "scratch L %.1f mm (true %.1f), %.2f° off" % (d["measured_length_mm"], d["true_size_mm"],
                                                                  d["orientation_error_deg"] or 0)
        return "no scratch"
    return "one-shot: %s; %s. Scanning: %s; %s" % (fmt_scan_metrics(one), scratch(one), fmt_scan_metrics(scan), scratch(scan))


def row_radome_example(a):
    return fmt_scan_metrics(run_row("hangar_radome_scan.yaml"))


# id, what, target, command (as a person types it), function
ROWS = [
    ("model", "generate the A320", "≤ 1 s", "build/bench/preflight_model_bench --benchmark_filter=BM_BuildA320", row_model),
    ("sample", "sample a 10 000-case sweep", "≤ 2 s", "build/bench/preflight_sample_bench --benchmark_filter=BM_SampleToDir", row_sample),
    ("raster", "rasterize 1920×1080 with shadows, render + ground truth (A320 + tarmac; a walk-around item view)", "≤ 150 ms (full aircraft)",
     "build/bench/preflight_raster_bench --benchmark_filter='BM_RasterFrame/1|FullDetail|ItemView' --benchmark_repetitions=3", row_raster),
    ("effects", "camera effects chain, 1920×1080, all effects on", "≤ 30 ms", "build/bench/preflight_effects_bench --benchmark_filter=BM_FullChain/ --benchmark_repetitions=5", row_effects),
    ("ray", "Embree: primary rays (2 threads), scene build, one-shot scan, 150-frame sweep", "≥ 15 Mrays/s; ≤ 1 s; ≤ 50 ms; ≤ 3 s", "build/bench/preflight_ray_bench", row_ray),
    ("inspector", "fuselage inspector (grid backend), one-shot and scanning clouds", "≤ 100 ms; ≤ 1 s", "build/bench/preflight_fuselage_inspector_bench --benchmark_filter=pcl:0", row_inspector),
    ("walkaround", "walk-around, oxygen bay at P3: the robot's side per image; one item end to end", "≤ 50 ms per image; ≤ 0.5 s per item", "build/bench/preflight_walkaround_bench", row_walkaround),
    ("analytic_depth", "fuselage inspector depth error on analytic dents 0.3–3 mm × 15–100 mm, σ = 0.1 mm", "≤ 3 % mean / ≤ 8 % worst", "build/tests/inspect_fuselage_inspector_test --gtest_filter='*KnownDepth*'", row_analytic_depth),
    ("property", "property tests at the loop's 1.9 mm spacing, seeds 5000–5049 (dents and clean skin: every seed; the scratch: found once every seed, its length a rate)", "every seed; ≤ 3 % / ≤ 8 %", "build/tests/inspect_cloud_property_test", row_property),
    ("acceptance", "closed loop, hangar acceptance sweep (100 clouds; fixed defect positions)", "all found; ≤ 3 % mean, ≤ 8 % worst", "preflight sweep scenarios/examples/hangar_acceptance_sweep.yaml --count 50 --jobs 2 --out DIR", row_acceptance),
    ("acceptance_held_out", "the same sweep on held-out seeds 2801, 2802, 2803 (chosen once, never tuned on; 300 clouds)", "all found; ≤ 3 % mean, ≤ 8 % worst", "python3 tools/readme_numbers.py --only acceptance_held_out (the sweep with its seed replaced)", row_acceptance_held_out),
    ("wide_acceptance", "closed loop, WIDENED acceptance sweep (100 clouds: random positions, 15–100 mm dents and protrusions, rivet rows near defects, σ 0.07–0.13 mm; held-out seed 2501, chosen once)", "all found; ≤ 3 % mean, ≤ 8 % worst", "preflight sweep scenarios/examples/hangar_wide_acceptance_sweep.yaml --jobs 2 --out DIR", row_wide_acceptance),
    ("clean", "defect-free clouds with a screw row and a riveted doubler", "≤ 1 false defect per 10 clouds", "preflight sweep scenarios/examples/hangar_clean_sweep.yaml --count 50 --jobs 2 --out DIR", row_clean),
    ("hangar_example", "hangar example (2 clouds: 3 dents, protrusion, 132 mm polyline scratch, screws, rivets, doubler)", "scratches within 5°", "preflight run scenarios/examples/hangar_skin_scan.yaml --out DIR [--mode scanning]", row_hangar_example),
    ("radome_example", "radome example (3 clouds, CAD reference on the radome)", "≤ 3 % / ≤ 8 %", "preflight run scenarios/examples/hangar_radome_scan.yaml --out DIR", row_radome_example),
    ("navigation", "hangar loop under the full navigation error (SPEC §2: box 1 m × 0.5 m, ±5°; 54 clouds, seed 2701 chosen once)", "all found, no inconclusive survey, every close-up merged or explained", "preflight sweep scenarios/examples/hangar_navigation_error_sweep.yaml --jobs 2 --out DIR", row_navigation),
    ("navigation_held_out", "the same under held-out seeds 2711, 2712, 2713 (chosen once, never tuned on; 162 clouds)", "all found, no inconclusive survey", "python3 tools/readme_numbers.py --only navigation_held_out (the sweep with its seed replaced)", row_navigation_held_out),
    ("pose", "hangar pose robustness (0 → 0.2 m, 0 → 5°)", "depths unchanged", "preflight sweep scenarios/examples/hangar_pose_sweep.yaml --jobs 2 --out DIR", row_pose),
]


def revision():
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, cwd=ROOT)
    return (r.stdout.strip() or "unknown") + ("+" if dirty.stdout.strip() else "")


def parse_existing(text):
    """{id: line} of the generated table's current rows (id in a trailing HTML comment)."""
    rows = {}
    for line in text.splitlines():
        m = re.search(r"<!-- row:(\w+) -->\s*$", line)
        if m:
            rows[m.group(1)] = line
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default="", help="comma-separated row ids (default: all)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--dry-run", action="store_true", help="print the table, do not write README.md")
    ap.add_argument("--list", action="store_true", help="list the row ids")
    a = ap.parse_args()
    ids = [r[0] for r in ROWS]
    if a.list:
        print("\n".join(ids))
        return
    only = [x for x in a.only.split(",") if x]
    bad = [x for x in only if x not in ids]
    if bad:
        sys.exit("unknown row id(s) %s; valid: %s" % (", ".join(bad), ", ".join(ids)))
    readme = open(README).read()
    if BEGIN not in readme or END not in readme:
        sys.exit("README.md has no %s … %s markers" % (BEGIN, END))
    head, rest = readme.split(BEGIN, 1)
    body, tail = rest.split(END, 1)
    old = parse_existing(body)
    rev = revision()
    lines = ["", "| what | measured | target | command | measured at (date, revision, 1-min load) |",
             "|---|---|---|---|---|"]
    for rid, what, target, cmd, fn in ROWS:
        if only and rid not in only:
            if rid in old:
                lines.append(old[rid])
            elif not a.dry_run:
                sys.exit("row %s has never been measured: run without --only first" % rid)
            continue
        print("measuring %s …" % rid, file=sys.stderr, flush=True)
        load = os.getloadavg()[0]
        text = fn(a)
        stamp = "%s, %s, load %.1f" % (datetime.date.today().isoformat(), rev, load)
        lines.append("| %s | %s | %s | `%s` | %s | <!-- row:%s -->" % (what, text, target, cmd.replace("|", "\\|"), stamp, rid))
    table = "\n".join(lines) + "\n"
    if a.dry_run:
        print(table)
        return
    tmp = README + ".tmp"
    open(tmp, "w").write(head + BEGIN + table + END + tail)
    os.replace(tmp, README)
    print("README.md: %d rows written" % len(ROWS), file=sys.stderr)


if __name__ == "__main__":
    main()
