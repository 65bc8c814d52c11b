#!/usr/bin/env python3
"""Writes the small seed corpus of fuzz/corpus/ (one folder per fuzz target).

Each seed is a valid input of its format, a few frames of a random scene, so
that the fuzzer starts from inputs that get past the first line. Run from the
repository root; the output is deterministic (seeded).
"""
import bz2
import math
import os
import random

rng = random.Random(7)
F, N = 4, 10
points = [(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) for _ in range(N)]


def camera(i):
    a = 0.15 * i
    R = [[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]]
    t = [0.2 * i, 0.0, 5.0]
    K = [[500, 0, 320], [0, 500, 240], [0, 0, 1]]
    Rt = [R[r] + [t[r]] for r in range(3)]
    return [[sum(K[r][k] * Rt[k][c] for k in range(3)) for c in range(4)] for r in range(3)]


cams = [camera(i) for i in range(F)]


def project(P, X):
    h = [sum(P[r][c] * v for c, v in enumerate(X + (1.0,))) for r in range(3)]
    return h[0] / h[2], h[1] / h[2]


seen = [[(i + j) % 5 != 0 for j in range(N)] for i in range(F)]
obs = [[project(cams[i], points[j]) for j in range(N)] for i in range(F)]


def write(target, name, text, mode="w"):
    folder = os.path.join("fuzz", "corpus", target)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), mode) as f:
        f.write(text)


def fmt(v):
    return "%.3f" % v


# matrix: complete, and with nan for missing
for missing in (False, True):
    rows = ["# seed", "%d %d" % (F, N)]
    for i in range(F):
        for k in range(2):
            rows.append(" ".join("nan" if missing and not seen[i][j] else fmt(obs[i][j][k])
                                 for j in range(N)))
    write("matrix", "missing.txt" if missing else "complete.txt", "\n".join(rows) + "\n")

# psfm
lines = ["psfm-tracks 1", "frames %d" % F, "frame 0 17 640 480 img 0017.png"]
for i in range(F):
    for j in range(N):
        if seen[i][j]:
            lines.append("%d %d %s %s" % (i, 100 + j, fmt(obs[i][j][0]), fmt(obs[i][j][1])))
write("psfm", "seed.tracks", "\n".join(lines) + "\n")

# blender: a track a line, -1 -1 where unseen, one short row
lines = []
for j in range(N):
    pairs = ["%s %s" % (fmt(obs[i][j][0]), fmt(obs[i][j][1])) if seen[i][j] else "-1.00 -1.00"
             for i in range(F)]
    lines.append(" ".join(pairs[: F - 1] if j == 3 else pairs))
write("blender", "seed.txt", "\n".join(lines) + "\n")

# bal: cam pt x y, then 9 parameters per camera and 3 per point
bal_obs = [(i, j) for i in range(F) for j in range(N) if seen[i][j]]
lines = ["%d %d %d" % (F, N, len(bal_obs))]
for i, j in bal_obs:
    lines.append("%d %d %s %s" % (i, j, fmt(obs[i][j][0] - 320), fmt(240 - obs[i][j][1])))
for i in range(F):
    lines += ["0.01", str(0.15 * i), "0", str(0.2 * i), "0", "-5", "500", "0.001", "-0.0001"]
for X in points:
    lines += [fmt(v) for v in X]
bal = "\n".join(lines) + "\n"
write("bal", "seed.txt", bal)
write("bal", "seed.txt.bz2", bz2.compress(bal.encode()), "wb")

# colmap: cameras.txt @@@ images.txt @@@ points3D.txt
cams_txt = "1 PINHOLE 640 480 500 500 320 240\n2 SIMPLE_RADIAL 640 480 500 320 240 0.01\n"
images, tracks = [], {j: [] for j in range(N)}
for i in range(F):
    a = 0.15 * i
    images.append("%d %s 0 %s 0 %s 0 5 %d frame%d.png" % (
        i + 1, repr(math.cos(a / 2)), repr(math.sin(a / 2)), repr(0.2 * i), 1 + i % 2, i))
    pts, index = [], 0
    for j in range(N):
        if seen[i][j]:
            pts.append("%s %s %d" % (fmt(obs[i][j][0]), fmt(obs[i][j][1]), 200 + j))
            tracks[j].append("%d %d" % (i + 1, index))
            index += 1
    images.append(" ".join(pts))
pts3d = "".join("%d %s %s %s 255 0 0 0.5 %s\n" % (200 + j, *[fmt(v) for v in points[j]],
                                                  " ".join(tracks[j])) for j in range(N))
write("colmap", "seed.txt", cams_txt + "\n@@@\n" + "\n".join(images) + "\n" + "\n@@@\n" + pts3d)

# oxford: matches (corner index per view, * where unseen) @@@ one corners file per view
matches = []
for j in range(N):
    matches.append(" ".join(str(j) if seen[i][j] else "*" for i in range(F)))
corners = ["\n".join("%s %s" % (fmt(obs[i][j][0]), fmt(obs[i][j][1])) for j in range(N))
           for i in range(F)]
write("oxford", "seed.txt", "\n@@@\n".join(["\n".join(matches)] + corners) + "\n")
write("oxford", "camera.P", "\n".join(" ".join(fmt(v) for v in row) for row in cams[0]) + "\n")
write("oxford", "points.p3d", "\n".join(" ".join(fmt(v) for v in X) for X in points) + "\n")

# cameras: plain 3x4 rows, and Middlebury's "NAME K R t"
write("cameras", "plain.txt", "# cameras\n" + "\n".join(
    " ".join(fmt(v) for v in row) for P in cams for row in P) + "\n")
mid = ["%d" % F]
for i in range(F):
    a = 0.15 * i
    K = "500 0 320 0 500 240 0 0 1"
    R = " ".join(repr(v) for v in (math.cos(a), 0, math.sin(a), 0, 1, 0, -math.sin(a), 0,
                                   math.cos(a)))
    mid.append("img%02d.png %s %s %s 0 5" % (i, K, R, repr(0.2 * i)))
write("cameras", "middlebury.txt", "\n".join(mid) + "\n")

# json: what report.json looks like, in small
write("json", "report.json", '{"route": "auto", "stages": [{"name": "refinement", "iterations": 3, '
      '"cost": 1.25e-3, "ok": true, "start": null}], "warnings": [], "text": "a\\u00e9\\n"}\n')

# colmap_db: a COLMAP database (io/colmap_database.h) with the tables psfm
# reads: a keypoint per observation, every two frames' common points matched.
import sqlite3
import struct

db_path = os.path.join("fuzz", "corpus", "colmap_db", "seed.db")
os.makedirs(os.path.dirname(db_path), exist_ok=True)
if os.path.exists(db_path):
    os.remove(db_path)
db = sqlite3.connect(db_path)
db.executescript("""
CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY, model INTEGER, width INTEGER, height INTEGER,
                      params BLOB, prior_focal_length INTEGER);
CREATE TABLE images (image_id INTEGER PRIMARY KEY, name TEXT, camera_id INTEGER);
CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER, data BLOB);
CREATE TABLE matches (pair_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER, data BLOB);
CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER,
                                  data BLOB, config INTEGER);
""")
db.execute("INSERT INTO cameras VALUES (1, 0, 640, 480, ?, 0)", (struct.pack("3d", 500, 320, 240),))
db.execute("INSERT INTO cameras VALUES (2, 3, 640, 480, ?, 1)",
           (struct.pack("5d", 510, 320, 240, -0.05, 0.01),))
index = []
for i in range(F):
    db.execute("INSERT INTO images VALUES (?, ?, ?)", (i + 1, "img%02d.png" % i, 1 + i % 2))
    kp = [j for j in range(N) if seen[i][j]]
    index.append({j: k for k, j in enumerate(kp)})
    data = b"".join(struct.pack("2f", obs[i][j][0] + 0.5, obs[i][j][1] + 0.5) for j in kp)
    db.execute("INSERT INTO keypoints VALUES (?, ?, 2, ?)", (i + 1, len(kp), data))
for a in range(F):
    for b in range(a + 1, F):
        common = [j for j in range(N) if seen[a][j] and seen[b][j]]
        data = b"".join(struct.pack("2I", index[a][j], index[b][j]) for j in common)
        pair_id = (a + 1) * 2147483647 + b + 1
        db.execute("INSERT INTO matches VALUES (?, ?, 2, ?)", (pair_id, len(common), data))
        db.execute("INSERT INTO two_view_geometries VALUES (?, ?, 2, ?, 2)",
                   (pair_id, len(common), data))
db.commit()
db.close()
