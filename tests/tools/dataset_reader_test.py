#!/usr/bin/python3
"""Issue 19: reads a `preflight dataset` the way users' tools do, with code written here and not
shared with preflight: the COCO file with Python's json and a compressed-RLE decoder written from
pycocotools' definition (common/maskApi.c rleFrString + rleDecode), images and instance ids with
OpenCV's Python reader, every file against the manifest with hashlib. Checks every mask against
instance/ (pixel for pixel), every bbox and area against the mask, every category id against the
item's type in the case record, and that every item with pixels has its annotation. Then the
shards: `--shard 0/2` and `1/2` merged give instances.json and manifest.json byte-identical to the
unsharded run, and the achieved positives in the manifest are those of the case records.

Usage: dataset_reader_test.py PREFLIGHT SOURCE_DIR WORK_DIR
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys

try:
    import cv2
    import numpy as np
except ImportError as e:  # a reader that is truly absent: ctest SKIP_RETURN_CODE 77
    print("SKIP: %s (install python3-opencv python3-numpy)" % e)
    sys.exit(77)


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def rle_counts(s):
    """pycocotools rleFrString: 5 bits per char (+48), 0x20 continues, 0x10 of the last char is the
    sign; counts after the third are deltas to the count two before."""
    counts, p = [], 0
    while p < len(s):
        x, k, more = 0, 0, True
        while more:
            c = ord(s[p]) - 48
            x |= (c & 0x1F) << (5 * k)
            more = bool(c & 0x20)
            p += 1
            k += 1
            if not more and (c & 0x10):
                x |= -1 << (5 * k)
        if len(counts) > 2:
            x += counts[-2]
        counts.append(x)
    return counts


def rle_decode(seg):
    h, w = seg["size"]
    counts = rle_counts(seg["counts"])
    if sum(counts) != h * w:
        fail("RLE counts sum to %d, not %d" % (sum(counts), h * w))
    values = np.zeros(len(counts), dtype=np.uint8)
    values[1::2] = 1
    flat = np.repeat(values, counts)  # column-major (Fortran) order
    return flat.reshape((w, h)).T


def run(args, cwd=None):
    r = subprocess.run(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        fail("%s exited %d: %s" % (" ".join(args), r.returncode, r.stderr))
    return r.stdout


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def check_dataset(root):
    coco = json.load(open(os.path.join(root, "annotations", "instances.json")))
    man = json.load(open(os.path.join(root, "manifest.json")))
    for key in ("info", "licenses", "images", "annotations", "categories"):
        if key not in coco:
            fail("instances.json has no '%s'" % key)
    cat_by_name = {c["name"]: c["id"] for c in coco["categories"]}
    if len(cat_by_name) != len(coco["categories"]):
        fail("category names are not unique")
    # Every file on disk is in the manifest with its sha256 and size, and nothing else is.
    listed = {f["path"]: f for f in man["files"]}
    on_disk = set()
    for d, _, files in os.walk(root):
        for name in files:
            rel = os.path.relpath(os.path.join(d, name), root)
            if rel not in ("manifest.json", "command.json"):
                on_disk.add(rel)
    if on_disk != set(listed):
        fail("files on disk and in the manifest differ: %s" % sorted(on_disk ^ set(listed))[:5])
    for rel, f in listed.items():
        p = os.path.join(root, rel)
        if os.path.getsize(p) != f["size"] or sha256(p) != f["sha256"]:
            fail("%s does not match its manifest entry" % rel)
    # Case records: item types and states.
    cases = {}
    for s in man["samples"]:
        cases[s["sample_index"]] = json.load(open(os.path.join(root, s["case_file"])))
    samples = {s["sample_index"]: json.load(open(os.path.join(root, s["sample_file"]))) for s in man["samples"]}
    anns_by_image = {}
    ids = set()
    for a in coco["annotations"]:
        if a["id"] in ids:
            fail("annotation id %d twice" % a["id"])
        ids.add(a["id"])
        anns_by_image.setdefault(a["image_id"], []).append(a)
    checked = 0
    image_ids = set()
    for im in coco["images"]:
        if im["id"] in image_ids:
            fail("image id %d twice" % im["id"])
        image_ids.add(im["id"])
        photo = cv2.imread(os.path.join(root, im["file_name"]), cv2.IMREAD_UNCHANGED)
        inst = cv2.imread(os.path.join(root, im["instance_file"]), cv2.IMREAD_UNCHANGED)
        if photo is None or inst is None or inst.dtype != np.uint16:
            fail("cannot read %s / %s as 8-bit colour and 16-bit ids" % (im["file_name"], im["instance_file"]))
        if photo.shape[:2] != (im["height"], im["width"]) or inst.shape != (im["height"], im["width"]):
            fail("%s: size differs from its image entry" % im["file_name"])
        case = cases[im["sample_index"]]
        world = case["world"]
        id_item = {e["id"]: e["item_id"] for e in samples[im["sample_index"]]["instance_ids"]}
        lut = np.array([id_item.get(i, "") for i in range(65536)], dtype=object)
        item_img = lut[inst]
        present = set(np.unique(item_img)) - {""}
        annotated = set()
        for a in anns_by_image.get(im["id"], []):
            item = a["attributes"]["item_id"]
            annotated.add(item)
            mask = rle_decode(a["segmentation"])
            truth = (item_img == item).astype(np.uint8)
            if not np.array_equal(mask, truth):
                fail("%s: mask of %s differs from instance/ in %d pixels" % (im["file_name"], item, int((mask != truth).sum())))
            ys, xs = np.nonzero(mask)
            bbox = [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)]
            if a["bbox"] != bbox or a["area"] != int(mask.sum()):
                fail("%s %s: bbox %s area %s, the mask says %s %d" % (im["file_name"], item, a["bbox"], a["area"], bbox, mask.sum()))
            want = cat_by_name[world["items"][item]["type"]]
            if a["category_id"] != want:
                fail("%s %s: category %d, the case says %s" % (im["file_name"], item, a["category_id"], world["items"][item]))
            if a["attributes"]["state"] != world["items"][item]["state"]:
                fail("%s %s: state %s, the case says %s" % (im["file_name"], item, a["attributes"]["state"], world["items"][item]))
            checked += 1
        if present != annotated:
            fail("%s: items with pixels %s, annotated %s" % (im["file_name"], sorted(present), sorted(annotated)))
    if checked == 0:
        fail("no annotation checked")
    # Achieved positives = the dataset items' states in the case records.
    achieved = {}
    for k, s in samples.items():
        for it in s["items"]:
            st = cases[k]["world"]["items"][it["item_id"]]["state"]
            a = achieved.setdefault(it["type"], {"items": 0, "states": {}})
            a["items"] += 1
            a["states"][st] = a["states"].get(st, 0) + 1
    for t, a in achieved.items():
        m = man["positives"]["achieved"][t]
        if m["items"] != a["items"] or m["states"] != a["states"]:
            fail("manifest positives for %s: %s, the cases say %s" % (t, m, a))
    return len(coco["images"]), checked


def main():
    binary, src, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scenario = os.path.join(src, "scenarios", "examples", "dataset_small.yaml")
    run([binary, "dataset", scenario, "--count", "2", "--positives", "0.5", "--jobs", "2", "--out", "full"], cwd=work)
    images, anns = check_dataset(os.path.join(work, "full"))
    # Shards of another command (catalog views only, to keep the test short).
    base = [binary, "dataset", scenario, "--count", "2", "--positives", "0.5", "--views", "catalog"]
    run(base + ["--jobs", "2", "--out", "whole"], cwd=work)
    run(base + ["--shard", "0/2", "--out", "s0"], cwd=work)
    run(base + ["--shard", "1/2", "--out", "s1"], cwd=work)
    run([binary, "dataset", "merge", "s1", "s0", "--out", "merged"], cwd=work)
    for rel in ("annotations/instances.json", "manifest.json"):
        a = open(os.path.join(work, "whole", rel), "rb").read()
        b = open(os.path.join(work, "merged", rel), "rb").read()
        if a != b:
            fail("merged %s differs from the unsharded run's" % rel)
    check_dataset(os.path.join(work, "merged"))
    print("ok: %d images, %d annotations checked against instance/; shards 0/2 + 1/2 merged byte-identical" % (images, anns))


if __name__ == "__main__":
    main()
