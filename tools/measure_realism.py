#!/usr/bin/python3
"""Measures the PTZ-realism acceptance of issue 23 on images rendered by `preflight render`, and
prints the README table rows ("PTZ realism: measured").

    /usr/bin/python3 tools/measure_realism.py [--bin build/tools/preflight] [--out /tmp/realism]
                                              [--only tyres,backlight] [--pictures docs/realism]

Needs /usr/bin/python3 with cv2 and numpy. Every number is measured on `image.png` (8-bit, after
the camera effects chain) with the geometry of `frame.json` (K, distortion, X_AC_true) and the
instance ids of `instance.png`; nothing is read from the renderer's internals.

  tyres      groove contrast against tread depth: both left main tyres in the same worn state
             (tread_depth_fraction 0 .. 0.95, and new), seen from P7 at zoom 2 on a clear day with
             a low sun from ahead-left (the inner tyre sunlit, the outer in the gear's shade).
             Contrast = mean over the 4 grooves of (mean DN of the two neighbouring rib centres -
             DN of the groove centre), sampled at the projections of the grooves and ribs over
             the visible front of the tread (psi 55..125 deg, 120 samples); noise = robust std of the rib samples' row-to-row differences / sqrt 2.
  static_port  static_port_left_fwd from P4 at zoom 4, the port side in shade (sun starboard),
             in sun and overcast: the largest DN step per pixel across the plate's outline
             (median over the outline) and the plate and skin DN; covered (types 1 and 2): the
             cover's and the frame's mean colour and their CIELAB Delta E.
  backlight  scenarios/examples/failure_tyre_backlight.yaml from its station under_fuselage
             (sun 1-4 deg high, 12-18 deg from the axis): the same contrast on the outer tyre
             against the noise, the tyre's rib DN and the sky's (top 60 rows), with
             camera.auto_exposure on (the example), off, and on with veiling_glare 1.0; the
             metering shift and the glare from each frame.json.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Main tyre 46x17R20 (assets/a320_gear.cc MainTyreGeometry).
MAIN = dict(radius=0.584, width=0.43, rim=0.30, groove_hw=0.0055)
TYRES = {"tyre_main_left_outer": (17.71, -4.26, 0.58), "tyre_main_left_inner": (17.71, -3.33, 0.58)}


def crown_radius(g, w):
    a = 0.5 * g["width"]
    rho_m = g["rim"] + 0.47 * (g["radius"] - g["rim"])
    b_up = g["radius"] - rho_m
    u = min(1.0, abs(w) / a)
    return rho_m + b_up * (1.0 - u ** 4) ** 0.25


def groove_offsets(g):
    tw = 0.35 * g["width"]
    return [0.62 * tw, 0.21 * tw, -0.21 * tw, -0.62 * tw]


def rib_offsets(g):
    tw = 0.35 * g["width"]
    o = groove_offsets(g)
    return [0.5 * (tw + o[0]), 0.5 * (o[0] + o[1]), 0.0, 0.5 * (o[2] + o[3]), 0.5 * (o[3] - tw)]


def run(binary, args):
    r = subprocess.run([binary] + args, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("preflight %s failed (%d): %s" % (" ".join(args), r.returncode, r.stderr))
    return r


def render(binary, scenario, out, checkpoint, item, zoom=None, seed=None):
    args = ["render", scenario, "--checkpoint", checkpoint, "--item", item, "--out", out]
    if zoom:
        args += ["--zoom", str(zoom)]
    if seed is not None:
        args += ["--seed", str(seed)]
    run(binary, args)
    frame = json.load(open(os.path.join(out, "frame.json")))
    img = cv2.imread(os.path.join(out, "image.png"), cv2.IMREAD_COLOR)
    ids = cv2.imread(os.path.join(out, "instance.png"), cv2.IMREAD_UNCHANGED)
    return frame, img, ids


def project(frame, pts_A):
    """Pixel (u, v) of points in A through the true camera and the frame's distortion."""
    X_AC = np.array(frame["X_AC_true"], dtype=np.float64).reshape(4, 4)
    X_CA = np.linalg.inv(X_AC)
    p = (X_CA[:3, :3] @ np.asarray(pts_A, dtype=np.float64).T).T + X_CA[:3, 3]
    K = np.array(frame["K"], dtype=np.float64)
    d = frame["distortion"]
    dist = np.array([d["k1"], d["k2"], d["p1"], d["p2"], d["k3"]], dtype=np.float64)
    uv, _ = cv2.projectPoints(p.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, dist)
    return uv.reshape(-1, 2), p[:, 2]


def bilinear(grey, uv):
    u, v = uv[:, 0], uv[:, 1]
    ok = (u >= 0) & (v >= 0) & (u < grey.shape[1] - 1) & (v < grey.shape[0] - 1)
    out = np.full(len(u), np.nan)
    u0, v0 = np.floor(u[ok]).astype(int), np.floor(v[ok]).astype(int)
    fu, fv = u[ok] - u0, v[ok] - v0
    g = grey.astype(np.float64)
    out[ok] = ((1 - fu) * (1 - fv) * g[v0, u0] + fu * (1 - fv) * g[v0, u0 + 1] + (1 - fu) * fv * g[v0 + 1, u0] +
               fu * fv * g[v0 + 1, u0 + 1])
    return out


def part_ids(frame, item):
    return {e["id"] for e in frame["instance_ids"] if e["item_id"] == item}


def tread_samples(frame, img, ids, item, centre, g=MAIN, psi_deg=(55, 125), n=120):
    """Grey DN at the groove centres and rib centres of one tyre's visible tread front.
    Returns (groove[n, 4], rib[n, 5]); samples not on the tyre's own pixels are NaN."""
    grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    mine = np.isin(ids, list(part_ids(frame, item)))
    cx, cy, cz = centre
    psis = np.radians(np.linspace(psi_deg[0], psi_deg[1], n))

    def sample(offsets, inset):
        pts = []
        for psi in psis:
            for w in offsets:
                r = crown_radius(g, w) - inset
                pts.append((cx - r * math.sin(psi), cy + w, cz - r * math.cos(psi)))
        uv, z = project(frame, pts)
        vals = bilinear(grey, uv)
        ui = np.clip(np.round(uv[:, 0]).astype(int), 0, grey.shape[1] - 1)
        vi = np.clip(np.round(uv[:, 1]).astype(int), 0, grey.shape[0] - 1)
        vals[~mine[vi, ui]] = np.nan
        return vals.reshape(n, len(offsets))

    return sample(groove_offsets(g), 0.002), sample(rib_offsets(g), 0.0)


def contrast_and_noise(groove, rib):
    # Local contrast: each groove against the mean of its two neighbouring ribs, sample by
    # sample (the crown's curvature shades ribs and grooves at different offsets differently).
    local = 0.5 * (rib[:, :-1] + rib[:, 1:]) - groove
    c = np.nanmean(local)
    d = np.diff(rib, axis=0).ravel()
    d = d[np.isfinite(d)]
    noise = 1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2) if len(d) else float("nan")
    return c, noise, np.nanmean(rib)


TYRE_YAML = """version: 1
description: tyre wear series (tools/measure_realism.py)
seed: 5
robot:
  checkpoints: [P7]
  pose_error: {shape: disk, disk_radius_m: 0.0, max_heading_deg: 0}
items:
  all tyres: %s
environment:
  site: tarmac
  time: day
  sky: clear
  sun_elevation_deg: 20
  sun_azimuth_deg: 200
"""

FRACTIONS = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, "new"]


def measure_tyres(args):
    rows = []
    for f in FRACTIONS:
        state = "new" if f == "new" else "{state: worn, tread_depth_fraction: %g}" % f
        d = os.path.join(args.out, "tyres", str(f))
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "scenario.yaml")
        open(path, "w").write(TYRE_YAML % state)
        frame, img, ids = render(args.bin, path, os.path.join(d, "render"), "P7", "tyre_main_left_outer", zoom=2)
        row = [str(f)]
        for item in ("tyre_main_left_inner", "tyre_main_left_outer"):
            gr, rb = tread_samples(frame, img, ids, item, TYRES[item])
            c, noise, level = contrast_and_noise(gr, rb)
            row += [c, noise, level]
        rows.append(row)
    print("\n| tread_depth_fraction | inner (sunlit): groove contrast DN | noise DN | rib DN | "
          "outer (shaded): groove contrast DN | noise DN | rib DN |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |" % tuple(r))
    for k, name in ((1, "inner"), (4, "outer")):
        cs = [r[k] for r in rows]
        mono = all(b > a for a, b in zip(cs, cs[1:]))
        print("%s: contrast strictly increasing with tread depth: %s" % (name, "yes" if mono else "NO"))
    return rows


def centre_weighted_luminance(img, step=8, sigma=0.35):
    """Gaussian centre-weighted mean linear luminance (Rec. 709) on a step-px grid: what a
    centre-weighted auto-exposure meters."""
    x = img[step // 2::step, step // 2::step, ::-1].astype(np.float64) / 255.0
    lin = np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)
    lum = lin @ np.array([0.2126, 0.7152, 0.0722])
    h, w = img.shape[:2]
    v, u = np.mgrid[step // 2:h:step, step // 2:w:step]
    r2 = ((u - (w - 1) / 2) / (w / 2)) ** 2 + ((v - (h - 1) / 2) / (h / 2)) ** 2
    wt = np.exp(-r2 / (2 * sigma ** 2))
    return float((lum * wt).sum() / wt.sum())


def measure_backlight(args):
    src = os.path.join(ROOT, "scenarios", "examples", "failure_tyre_backlight.yaml")
    print("\n| failure_tyre_backlight.yaml | seed | sun az / el (deg) | outer tyre DN | sky DN (top rows) | "
          "groove contrast DN | noise DN | contrast / noise | centre-weighted luminance of image.png (EV to 0.18) | "
          "metering shift (EV) | sun from axis / visible / veil (G) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    # The camera as configured (metering auto-exposure, veiling glare 0.25), on manual exposure,
    # and with a dusty dome (4x the default glare).
    variants = [("auto_exposure on", "ae_on", ""),
                ("auto_exposure off", "ae_off", "camera:\n  auto_exposure: false\n"),
                ("auto_exposure on, veiling_glare 1.0", "ae_on_glare1", "camera:\n  veiling_glare: 1.0\n")]
    for label, sub, extra in variants:
        text = open(src).read() + extra
        d = os.path.join(args.out, "backlight", sub)
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "scenario.yaml")
        open(path, "w").write(text)
        for seed in args.seeds:
            frame, img, ids = render(args.bin, path, os.path.join(d, "s%d" % seed), "under_fuselage",
                                     "tyre_main_left_outer", zoom=1, seed=seed)
            item = "tyre_main_left_outer"
            gr, rb = tread_samples(frame, img, ids, item, TYRES[item])
            c, noise, level = contrast_and_noise(gr, rb)
            grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
            sky = ids[:60] == 0
            sky_dn = float(np.mean(grey[:60][sky])) if sky.any() else float("nan")
            env = frame["world"]["environment"]
            sun_s = "%.1f / %.1f" % (env["sun_azimuth_deg"], env["sun_elevation_deg"])
            cw = centre_weighted_luminance(img)
            ae = frame.get("auto_exposure", {})
            vg = frame.get("veiling_glare", {})
            print("| %s | %d | %s | %.1f | %.1f | %.1f | %.1f | %.2f | %.3f (%+.2f) | %+.2f | %.1f° / %.2f / %.4f |" %
                  (label, seed, sun_s, level, sky_dn, c, noise, c / noise if noise > 0 else float("nan"),
                   cw, math.log2(0.18 / cw), ae.get("correction_ev", 0.0), vg.get("sun_angle_deg", float("nan")),
                   vg.get("sun_visible_fraction", float("nan")), (vg.get("veil_rgb") or [0, 0, 0])[1]))


SP_YAML = """version: 1
description: static port in sun and shade (tools/measure_realism.py)
seed: 5
robot:
  checkpoints: [P4]
  pose_error: {shape: disk, disk_radius_m: 0.0, max_heading_deg: 0}
items:
  static_port_left_fwd: %s
environment:
  site: tarmac
  time: day
  sky: %s
  sun_elevation_deg: 35
  sun_azimuth_deg: %g
"""


def plate_edge(frame, img, ids, item):
    """Median over the plate's outline of the largest DN step between neighbouring pixels along
    the outward normal (within 4 px of the outline), and the mean DN of the plate and of the
    skin within 25 px outside it (not the item's other parts)."""
    grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float64)
    pid = [e["id"] for e in frame["instance_ids"] if e["part"] == item + "/plate"][0]
    mine = part_ids(frame, item)
    plate = (ids == pid).astype(np.uint8)
    cs, _ = cv2.findContours(plate, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(cs, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    m = cv2.moments(plate)
    centre = np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])
    steps = []
    for p in c[::2]:
        nrm = p - centre
        nrm /= np.linalg.norm(nrm) + 1e-9
        prof = bilinear(grey, np.array([p + t * nrm for t in np.arange(-4, 5)]))
        if np.all(np.isfinite(prof)):
            steps.append(np.max(np.abs(np.diff(prof))))
    ring = cv2.dilate(plate, np.ones((51, 51), np.uint8)) - cv2.dilate(plate, np.ones((11, 11), np.uint8))
    skin = (ring > 0) & ~np.isin(ids, list(mine))
    return float(np.median(steps)), float(grey[plate > 0].mean()), float(grey[skin].mean())


def cover_colours(frame, img, ids, item):
    """Mean RGB and CIELAB of the cover and of the frame, and their Delta E (CIE76)."""
    lab = cv2.cvtColor(img, cv2.COLOR_BGR2LAB).astype(np.float64)
    out = {}
    for part in ("cover", "frame"):
        # The cover: the item's cover part(s) with pixels in view ("/cover", and "/cup" for the
        # type-2 cup after issue 23), eroded.
        names = [item + "/frame"] if part == "frame" else [item + "/cover", item + "/cup"]
        pids = [e["id"] for e in frame["instance_ids"] if e["part"] in names]
        msk = cv2.erode(np.isin(ids, pids).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        bgr = img[msk].mean(axis=0)
        L, a, b = lab[msk].mean(axis=0)
        out[part] = (bgr[::-1], np.array([L * 100 / 255, a - 128, b - 128]))
    de = float(np.linalg.norm(out["cover"][1] - out["frame"][1]))
    return out, de


def measure_static_port(args):
    print("\n| static_port_left_fwd (P4, zoom 4) | plate edge step DN/px (median) | plate DN | skin DN |")
    print("|---|---|---|---|")
    for name, sky, az in (("shade (sun starboard, clear)", "clear", 90), ("sun (port side, clear)", "clear", 250),
                          ("overcast", "overcast", 90)):
        d = os.path.join(args.out, "static_port", name.split()[0])
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "scenario.yaml")
        open(path, "w").write(SP_YAML % ("uncovered", sky, az))
        frame, img, ids = render(args.bin, path, os.path.join(d, "render"), "P4", "static_port_left_fwd", zoom=4)
        g, pl, sk = plate_edge(frame, img, ids, "static_port_left_fwd")
        print("| %s | %.1f | %.1f | %.1f |" % (name, g, pl, sk))
    print("\n| cover (shade, P4, zoom 4) | cover RGB | frame RGB | Delta E (CIE76) cover vs frame |")
    print("|---|---|---|---|")
    for st in ("covered_type1", "covered_type2"):
        d = os.path.join(args.out, "static_port", st)
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "scenario.yaml")
        open(path, "w").write(SP_YAML % (st, "clear", 90))
        frame, img, ids = render(args.bin, path, os.path.join(d, "render"), "P4", "static_port_left_fwd", zoom=4)
        cols, de = cover_colours(frame, img, ids, "static_port_left_fwd")
        f3 = lambda v: "(%.0f, %.0f, %.0f)" % tuple(v)
        print("| %s | %s | %s | %.1f |" % (st, f3(cols["cover"][0]), f3(cols["frame"][0]), de))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "tools", "preflight"))
    ap.add_argument("--out", default="/tmp/realism")
    ap.add_argument("--only", default="tyres,static_port")
    ap.add_argument("--seeds", default="1,2,3", type=lambda t: [int(x) for x in t.split(",")],
                    help="backlight: scenario seeds")
    args = ap.parse_args()
    only = args.only.split(",")
    if "tyres" in only:
        measure_tyres(args)
    if "backlight" in only:
        measure_backlight(args)
    if "static_port" in only:
        measure_static_port(args)


if __name__ == "__main__":
    main()
