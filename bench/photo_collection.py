#!/usr/bin/env python3
"""psfm against COLMAP's own incremental mapper on one COLMAP database of photos with known
cameras (docs/metric_upgrade.md, "Photo collections"): both reconstruct from the same
features and matches, and both are compared with the true cameras.

    python3 bench/photo_collection.py IMAGES TRUTH_PAR [--database DB] [--zoom] [--psfm PATH]

IMAGES: a folder of images; TRUTH_PAR: Middlebury's calibration (NAME K R t a line) of them.
Without --database, pycolmap's SIFT extraction and exhaustive matching (its defaults, on one
thread with a fixed seed, so that the database is the same every run) write one into a scratch
folder. --zoom first scales every other image about its centre by 1.25, 1.375
or 1.5 and crops it back (K changed to match), as python/tests/test_colmap_database.py does.
Prints, for each method: images registered, camera centres' rms after a similarity in % of the
cameras' largest distance (the ring's diameter), and the focal lengths' (K11) relative errors.
Needs pycolmap and numpy (the CI's virtual environment has both).
"""
import argparse
import json
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pycolmap

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "tests"))
from photo_collection_support import (extract_and_match, read_middlebury, umeyama,  # noqa: E402
                                      write_zoomed)


def score(names, centres, focals, truth):
    true_centres = np.array([truth[n][1] for n in names])
    s, R, t = umeyama(np.array(centres), true_centres)
    aligned = (s * (R @ np.array(centres).T)).T + t
    diameter = max(np.linalg.norm(a - b) for a in true_centres for b in true_centres)
    rms = np.sqrt(((aligned - true_centres) ** 2).sum(1).mean())
    errors = np.abs(np.array(focals) / np.array([truth[n][0][0, 0] for n in names]) - 1)
    return (f"{len(names)} of {len(truth)} registered; centres {100 * rms / diameter:.3f} % of the "
            f"diameter; focal error median {100 * np.median(errors):.2f} %, max "
            f"{100 * errors.max():.2f} %")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("images")
    parser.add_argument("truth")
    parser.add_argument("--database")
    parser.add_argument("--zoom", action="store_true")
    parser.add_argument("--psfm", default=str(Path(__file__).resolve().parents[1] / "build" / "psfm"))
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="psfm_photos_"))
    images, truth = Path(args.images), read_middlebury(args.truth)
    if args.zoom:
        zoomed = work / "images"
        zoomed.mkdir()
        truth = write_zoomed(pycolmap, images, truth, zoomed)
        images = zoomed
    database = Path(args.database) if args.database else work / "database.db"
    if not args.database:
        extract_and_match(pycolmap, images, database)

    start = time.time()
    out = work / "psfm"
    subprocess.run([args.psfm, "reconstruct", str(database), "--metric", "--quiet", "--out", str(out)],
                   check=True)
    report = json.loads((out / "report.json").read_text())
    db = sqlite3.connect(f"file:{database}?mode=ro", uri=True)
    names = [n for (n,) in db.execute("SELECT name FROM images ORDER BY image_id")]
    frames = report["metric"]["frames"]
    print(f"psfm ({time.time() - start:.1f} s; {report['metric']['focal_length_choice']}): "
          + score(names, [f["centre"] for f in frames], [f["focal_length_px"] for f in frames], truth))

    start = time.time()
    models = pycolmap.incremental_mapping(str(database), str(images), str(work / "colmap"))
    model = max(models.values(), key=lambda r: r.num_reg_images())
    names, centres, focals = [], [], []
    for image in model.images.values():
        names.append(image.name)
        centres.append(image.projection_center())
        focals.append(model.cameras[image.camera_id].focal_length)
    print(f"pycolmap incremental_mapping ({time.time() - start:.1f} s): "
          + score(names, centres, focals, truth))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
