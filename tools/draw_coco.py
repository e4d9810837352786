#!/usr/bin/python3
"""Draws a few images of a `preflight dataset` with their COCO masks, read FROM THE JSON
(annotations/instances.json, compressed RLE decoded here), not from instance/: the README picture
of issue 19. Each mask is tinted and outlined in a colour per item, with its category and state.

Usage: draw_coco.py DATASET OUT.png [--images N] [--width PX] [--pick file_name_substring ...]
"""
import argparse
import json
import os

import sys

import cv2
import numpy as np

# The COCO RLE decoder of the independent reader test (Python, not preflight's C++ encoder).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "tools"))
from dataset_reader_test import rle_decode  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("out")
    ap.add_argument("--images", type=int, default=4)
    ap.add_argument("--width", type=int, default=480, help="width of each tile in pixels")
    ap.add_argument("--pick", nargs="*", default=[], help="images whose file_name contains one of these")
    a = ap.parse_args()
    coco = json.load(open(os.path.join(a.dataset, "annotations", "instances.json")))
    cats = {c["id"]: c["name"] for c in coco["categories"]}
    anns = {}
    for an in coco["annotations"]:
        anns.setdefault(an["image_id"], []).append(an)
    images = [im for im in coco["images"] if not a.pick or any(p in im["file_name"] for p in a.pick)]
    images = images[: a.images]
    palette = [(255, 80, 80), (80, 220, 80), (80, 160, 255), (255, 200, 40), (230, 80, 230), (40, 220, 220),
               (255, 140, 0), (160, 120, 255)]
    tiles = []
    for im in images:
        img = cv2.imread(os.path.join(a.dataset, im["file_name"]), cv2.IMREAD_COLOR)
        over = img.copy()
        labels = []
        for i, an in enumerate(sorted(anns.get(im["id"], []), key=lambda x: -x["area"])):
            m = rle_decode(an["segmentation"]).astype(bool)
            col = palette[i % len(palette)]
            over[m] = (0.45 * np.array(col) + 0.55 * over[m]).astype(np.uint8)
            contours, _ = cv2.findContours(m.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            cv2.drawContours(over, contours, -1, col, 3)
            at = an["attributes"]
            labels.append(("%s %s%s" % (cats[an["category_id"]], at["state"], " (irregular)" if at["irregular"] else ""), col))
        s = a.width / over.shape[1]
        tile = cv2.resize(over, (a.width, int(round(over.shape[0] * s))), interpolation=cv2.INTER_AREA)
        y = 16
        for text, col in labels[:6]:
            cv2.putText(tile, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(tile, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, col, 1, cv2.LINE_AA)
            y += 16
        cv2.putText(tile, os.path.basename(im["file_name"]), (6, tile.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.38,
                    (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    if not tiles:
        raise SystemExit("no image matched")
    rows = [np.hstack(tiles[i : i + 2] + ([np.zeros_like(tiles[0])] if len(tiles[i : i + 2]) < 2 else []))
            for i in range(0, len(tiles), 2)]
    cv2.imwrite(a.out, np.vstack(rows), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print("wrote %s (%d images)" % (a.out, len(tiles)))


if __name__ == "__main__":
    main()
