"""COLMAP databases in (io/colmap_database.h): a database written here with
sqlite3, and real photos end to end through pycolmap's SIFT and matching
(skipped without pycolmap or ../shared/data)."""
import json
import os
import sqlite3
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

import psfm
from photo_collection_support import extract_and_match, read_middlebury, umeyama, write_zoomed

SOURCE = Path(os.environ.get("PSFM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
DATA = Path(os.environ.get("PSFM_SHARED_DATA_DIR", SOURCE.parent / "shared" / "data"))
TEMPLE = DATA / "middlebury_templeRing"
CLI = os.environ.get("PSFM_CLI")
MAX_IMAGES = 2147483647


def write_database(path, keypoints, pairs):
    """keypoints: per image an (n, 2) array (COLMAP's pixels); pairs: {(i, j): [(a, b)]},
    image indices from 0 (image_id = index + 1)."""
    db = sqlite3.connect(path)
    db.executescript("""
        CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY, model INTEGER, width INTEGER,
                              height INTEGER, params BLOB, prior_focal_length INTEGER);
        CREATE TABLE images (image_id INTEGER PRIMARY KEY, name TEXT, camera_id INTEGER);
        CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER, data BLOB);
        CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER,
                                          data BLOB, config INTEGER);""")
    db.execute("INSERT INTO cameras VALUES (1, 0, 640, 480, ?, 1)", (struct.pack("3d", 600, 320, 240),))
    for i, xy in enumerate(keypoints):
        db.execute("INSERT INTO images VALUES (?, ?, 1)", (i + 1, f"img{i}.png"))
        data = np.asarray(xy, dtype=np.float32).tobytes()
        db.execute("INSERT INTO keypoints VALUES (?, ?, 2, ?)", (i + 1, len(xy), data))
    for (i, j), matches in pairs.items():
        data = np.asarray(matches, dtype=np.uint32).tobytes()
        db.execute("INSERT INTO two_view_geometries VALUES (?, ?, 2, ?, 2)",
                   ((i + 1) * MAX_IMAGES + j + 1, len(matches), data))
    db.commit()
    db.close()


def test_a_database_reads_as_the_tracks_its_matches_chain(tmp_path):
    rng = np.random.default_rng(3)
    frames, points = 5, 30
    keypoints = [rng.uniform(10, 600, size=(points, 2)) for _ in range(frames)]
    # Consecutive images matched: point k of image i is point k of image i + 1.
    pairs = {(i, i + 1): [(k, k) for k in range(points)] for i in range(frames - 1)}
    path = tmp_path / "chain.db"
    write_database(path, keypoints, pairs)
    before = path.read_bytes()
    tracks = psfm.read_tracks(str(path))
    assert tracks.format == "colmap-db"
    assert (tracks.num_frames, tracks.num_tracks, tracks.num_observations) == (5, 30, 150)
    assert tracks.frame_names == [f"img{i}.png" for i in range(frames)]
    W = tracks.measurement_matrix()
    # psfm's pixels: COLMAP's minus 0.5; the database keeps float32.
    first = np.sort(W[0])
    assert np.allclose(first, np.sort(keypoints[0][:, 0].astype(np.float32) - 0.5), atol=1e-4)
    assert path.read_bytes() == before  # read-only
    with pytest.raises(ValueError, match="matches must be"):
        psfm.read_tracks(str(path), matches="all")


def reconstruct_photos(pycolmap, images, database, truth, **options):
    """pycolmap's SIFT and exhaustive matching into `database` (deterministic), then psfm's metric
    reconstruction from it: (tracks, result, centre rms / ring diameter, focal errors)."""
    extract_and_match(pycolmap, images, database)
    tracks = psfm.read_tracks(str(database))
    result = psfm.reconstruct(tracks, metric=True, **options)  # outliers removed: the default here
    names = tracks.frame_names
    true_centres = np.array([truth[n][1] for n in names])
    centres = np.array([-R.T @ t for R, t in zip(result.R, result.t)])
    s, R, t = umeyama(centres, true_centres)
    aligned = (s * (R @ centres.T)).T + t
    diameter = max(np.linalg.norm(a - b) for a in true_centres for b in true_centres)
    rms = np.sqrt(((aligned - true_centres) ** 2).sum(1).mean())
    focal = np.array([K[0, 0] for K in result.K])
    true_focal = np.array([truth[n][0][0, 0] for n in names])
    return tracks, result, rms / diameter, np.abs(focal / true_focal - 1)


def require_temple_ring():
    """Skips without the shared set, or fails when PSFM_REQUIRE_SHARED_DATA is set
    (.ci/run sets it where ../shared/data is present, as for the C++ tests)."""
    if TEMPLE.is_dir():
        return
    if os.environ.get("PSFM_REQUIRE_SHARED_DATA", "0") not in ("", "0"):
        pytest.fail(f"{TEMPLE} is absent (PSFM_REQUIRE_SHARED_DATA is set)")
    pytest.skip(f"{TEMPLE} is absent")


def test_temple_ring_photos_through_pycolmap_to_a_metric_model(tmp_path):
    require_temple_ring()
    pycolmap = pytest.importorskip("pycolmap")
    database = tmp_path / "temple.db"
    tracks, result, centre_error, focal_errors = reconstruct_photos(
        pycolmap, TEMPLE, database, read_middlebury(TEMPLE / "templeR_par.txt"))
    assert tracks.num_frames == 47
    assert result.report["input"]["format"] == "colmap-db"
    assert result.report["outliers"]["observations_removed"] > 0
    assert np.isfinite(result.cameras).all()  # all 47 registered
    assert centre_error < 0.005, centre_error
    assert np.median(focal_errors) < 0.01, np.median(focal_errors)

    if CLI:
        # The COLMAP export carries the database's image ids and names.
        out = tmp_path / "out"
        subprocess.run([CLI, "reconstruct", str(database), "--metric", "--quiet", "--out", str(out),
                        "--colmap", str(out / "colmap")], check=True)
        model = pycolmap.Reconstruction(str(out / "colmap"))
        db = sqlite3.connect(f"file:{database}?mode=ro", uri=True)
        names_of = dict(db.execute("SELECT image_id, name FROM images"))
        assert len(model.images) == 47
        assert all(names_of[i] == image.name for i, image in model.images.items())
        report = json.loads((out / "report.json").read_text())
        assert report["input"]["reader"]["image_pairs"] > 0


def test_zoomed_temple_ring_gets_a_focal_length_per_frame(tmp_path):
    require_temple_ring()
    pycolmap = pytest.importorskip("pycolmap")
    images = tmp_path / "images"
    images.mkdir()
    zoomed = write_zoomed(pycolmap, TEMPLE, read_middlebury(TEMPLE / "templeR_par.txt"), images)
    tracks, result, centre_error, focal_errors = reconstruct_photos(
        pycolmap, images, tmp_path / "zoomed.db", zoomed)
    metric = result.report["metric"]
    assert metric["focal_lengths"] == 47, metric["focal_length_choice"]  # auto: per frame
    assert np.isfinite(result.cameras).all()
    assert centre_error < 0.02, centre_error
    assert np.max(focal_errors) < 0.02, np.max(focal_errors)
