#!/usr/bin/python3
"""Issue 19: the PLY clouds of `preflight dataset --clouds` read by Open3D (Debian python3-open3d):
every cloud has the manifest's point count and the same points as its PCD twin (parsed here with
numpy), and the per-point labels of the PLY (Open3D 0.16 skips a "uint" property, so they are read
here from the binary body) count each defect's points as the cloud index says.

Usage: dataset_cloud_reader.py PREFLIGHT SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import sys

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # a reader that is truly absent: ctest SKIP_RETURN_CODE 77
    print("SKIP: %s (install python3-open3d)" % e)
    sys.exit(77)
from dataset_reader_test import fail, run  # noqa: E402  (same folder)


def body(path, end_marker):
    data = open(path, "rb").read()
    i = data.index(end_marker) + len(end_marker)
    return data[:i].decode("ascii"), data[i:]


def main():
    binary, src, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    with open(os.path.join(work, "clouds.yaml"), "w") as f:
        f.write("version: 1\nbase: %s/scenarios/examples/hangar_skin_scan.yaml\nseed: 3\nsamples: 1\n"
                "set:\n  robot.checkpoints: [P1]\n" % src)
    run([binary, "dataset", "clouds.yaml", "--clouds", "--views", "catalog", "--out", "out"], cwd=work)
    root = os.path.join(work, "out")
    man = json.load(open(os.path.join(root, "manifest.json")))
    if not man["clouds"]:
        fail("no cloud in the manifest")
    for c in man["clouds"]:
        ply = os.path.join(root, c["ply"])
        pc = o3d.io.read_point_cloud(ply)
        pts = np.asarray(pc.points)
        if len(pts) != c["points"]:
            fail("%s: Open3D reads %d points, the manifest says %d" % (c["ply"], len(pts), c["points"]))
        head, data = body(os.path.join(root, c["pcd"]), b"DATA binary\n")
        if "FIELDS x y z label" not in head:
            fail("%s: fields are not x y z label" % c["pcd"])
        pcd = np.frombuffer(data, dtype=np.dtype([("xyz", "<f4", 3), ("label", "<u4")]), count=c["points"])
        if not np.array_equal(pts.astype(np.float32), pcd["xyz"]):
            fail("%s and %s hold different points" % (c["ply"], c["pcd"]))
        head, data = body(ply, b"end_header\n")
        if "property uint label" not in head or "binary_little_endian" not in head:
            fail("%s: no little-endian uint label property" % c["ply"])
        rec = np.frombuffer(data, dtype=np.dtype([("xyz", "<f4", 3), ("label", "<u4")]), count=c["points"])
        for d in c["defects"]:
            n = int((rec["label"] == d["label"]).sum())
            if n != d["points"]:
                fail("%s: %d points labelled %d, the index says %d" % (c["ply"], n, d["label"], d["points"]))
    print("ok: %d clouds read by Open3D %s, labels match the defect index" % (len(man["clouds"]), o3d.__version__))


main()
