"""Tests of the psfm Python package: numpy in and out, the command line's
results to the last digit, errors with the library's messages, the callback,
the GIL."""
import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import psfm

SOURCE = Path(os.environ.get("PSFM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
SAMPLE = SOURCE / "data" / "oxford_merton1" / "merton_1.measurements.txt"
CLI = os.environ.get("PSFM_CLI")


def without_times(value):
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if k not in ("time_s", "total_time_s")}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def test_read_tracks_gives_the_sample():
    tracks = psfm.read_tracks(str(SAMPLE))
    assert (tracks.num_frames, tracks.num_tracks, tracks.num_observations) == (3, 717, 1675)
    assert tracks.format == "matrix"
    W = tracks.measurement_matrix()
    assert W.shape == (6, 717)
    assert np.count_nonzero(~np.isnan(W[0])) + np.count_nonzero(~np.isnan(W[2])) + \
        np.count_nonzero(~np.isnan(W[4])) == 1675
    assert "3 frames, 717 tracks" in repr(tracks)


def test_reconstruct_from_an_array_returns_numpy_and_the_report():
    W = psfm.read_tracks(str(SAMPLE)).measurement_matrix()
    result = psfm.reconstruct(W)
    assert result.cameras.shape == (3, 3, 4)
    assert result.points.shape == (717, 4)
    assert result.K is None and not result.is_metric
    assert result.report["success"] is True
    assert result.report["final"]["observations"] == 1675
    assert result.report["final"]["normalized_cost_px"] == result.summary.final_stats.normalized_cost_px
    assert [s.name for s in result.summary.stages] == [s["name"] for s in result.report["stages"]]
    assert result.summary.final_stats.mean_px < 0.2
    assert "normalized cost" in repr(result.summary)


@pytest.mark.skipif(not CLI, reason="PSFM_CLI (the psfm command line) not given")
@pytest.mark.parametrize("extra", [[], ["--metric"], ["--remove-outliers", "--gauge", "free"],
                                   ["--metric", "--metric-loss", "cauchy", "--metric-loss-scale", "0.8"],
                                   ["--motion", "turntable"], ["--distortion", "shared"]])
def test_the_same_result_as_the_command_line_to_the_last_digit(tmp_path, extra):
    out = tmp_path / "out"
    run = subprocess.run([CLI, "reconstruct", str(SAMPLE), "--quiet", "--out", str(out), *extra],
                         check=True, capture_output=True, text=True)
    # --quiet prints errors only: nothing here, not even Ceres' log lines.
    assert run.stdout == "" and run.stderr == ""
    cli_report = json.loads((out / "report.json").read_text())
    kwargs = {"metric": "--metric" in extra}
    if "--remove-outliers" in extra:
        kwargs.update(remove_outliers=True, gauge="free")
    if "--metric-loss" in extra:
        kwargs.update(metric_loss="cauchy", metric_loss_scale=0.8)
        assert cli_report["metric"]["loss"] == "cauchy" and cli_report["metric"]["loss_scale_px"] == 0.8
    if "--motion" in extra:
        kwargs.update(motion="turntable")
        # Merton I's three views are no turntable: refused, the projective result kept.
        assert cli_report["turntable"]["success"] is False
        assert "turntable_failed" in [w["code"] for w in cli_report["warnings"]]
    if "--distortion" in extra:
        kwargs.update(distortion="shared")
    result = psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), **kwargs)
    assert without_times(result.report) == without_times(cli_report)
    if "--distortion" in extra:
        # distortion.txt's columns after the frame: cx cy unit k1 k2, one lens for all.
        rows = [line.split() for line in (out / "distortion.txt").read_text().splitlines()
                if line and not line.startswith("#")]
        assert np.array_equal(result.lenses, np.array([[float(v) for v in r[1:]] for r in rows]))
        assert np.all(result.lenses[:, 3] == result.lenses[0, 3]) and result.lenses[0, 3] != 0
        assert cli_report["distortion"]["model"] == "shared"
        assert cli_report["distortion"]["frames"][1]["k1"] == result.lenses[1, 3]
    else:
        assert result.lenses is None and not (out / "distortion.txt").exists()
    cli_cameras = psfm.read_cameras(str(out / "cameras.txt"))
    assert np.array_equal(result.cameras, cli_cameras)
    if "--metric" in extra:
        assert result.K.shape == (3, 3, 3) and result.R.shape == (3, 3, 3) and result.t.shape == (3, 3)
        P = result.K @ np.concatenate([result.R, result.t[:, :, None]], axis=2)
        assert np.allclose(P / np.linalg.norm(P, axis=(1, 2), keepdims=True),
                           result.cameras / np.linalg.norm(result.cameras, axis=(1, 2), keepdims=True))


def test_an_array_goes_through_the_same_validation_as_a_file():
    tracks = psfm.read_tracks(str(SAMPLE))
    W = tracks.measurement_matrix()
    from_array = psfm.reconstruct(W)
    from_file = psfm.reconstruct(tracks)
    assert np.array_equal(from_array.cameras, from_file.cameras)
    assert np.array_equal(from_array.points, from_file.points, equal_nan=True)


def test_errors_are_python_exceptions_with_the_library_messages(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("2 3\n1 2 3\n4 5 6\n1 2 x\n4 5 6\n")
    with pytest.raises(psfm.InvalidInputError, match=r"bad.txt:4: .*'x'") as caught:
        psfm.read_tracks(str(bad), format="matrix")
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, psfm.Error)
    with pytest.raises(psfm.IoError, match="missing.txt"):
        psfm.read_tracks(str(tmp_path / "missing.txt"))
    with pytest.raises(ValueError, match="unknown format 'xml'"):
        psfm.read_tracks(str(SAMPLE), format="xml")
    W = np.full((4, 8), 1.0)
    W[1, 3] = np.nan
    with pytest.raises(psfm.InvalidInputError, match="frame 0, track 3: x and y must be missing"):
        psfm.reconstruct(W)
    W = np.ones((4, 8))
    W[2, 1] = np.inf
    with pytest.raises(psfm.InvalidInputError, match="not finite|non-finite|inf"):
        psfm.reconstruct(W)
    with pytest.raises(ValueError, match="2F x N"):
        psfm.reconstruct(np.ones((3, 8)))
    with pytest.raises(ValueError, match="gauge must be one of"):
        psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), gauge="sideways")
    with pytest.raises(TypeError, match="unknown option 'colour'"):
        psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), colour="red")
    with pytest.raises(psfm.InvalidInputError, match="array: no usable observations"):
        psfm.reconstruct(np.random.default_rng(1).uniform(0, 100, (2, 30)))  # one frame
    with pytest.raises(psfm.FailedError, match="every track in every frame|complete") as failed:
        psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), method="sturm-triggs")  # 22 % missing
    assert failed.value.report["success"] is False
    assert failed.value.report["message"] == str(failed.value)


def test_the_callback_sees_every_record_and_can_stop_the_run():
    tracks = psfm.read_tracks(str(SAMPLE))
    seen = []
    psfm.reconstruct(tracks, callback=seen.append)
    assert seen and all(isinstance(r, psfm.IterationRecord) for r in seen)
    stopped = psfm.reconstruct(tracks, method="bilinear", iterations=100000,
                               callback=lambda r: r.iteration < 5)
    last = stopped.summary.stages[-1]
    assert last.termination == "user_stopped" and last.iterations <= 5

    def fails(record):
        if record.iteration == 3:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        psfm.reconstruct(tracks, method="bilinear", iterations=100000, callback=fails)


def test_the_gil_is_released_while_solving():
    tracks = psfm.read_tracks(str(SAMPLE))
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    start = time.perf_counter()
    psfm.reconstruct(tracks, method="bilinear", iterations=3000)
    end = time.perf_counter()
    done.set()
    counter.join()
    during = [t for t in ticks if start < t < end]
    # Held for the whole solve, the GIL would let the counter in only at the
    # interpreter's switch interval around Python code, not every millisecond.
    assert end - start > 0.05
    assert len(during) > 0.3 * (end - start) / 0.001


def test_options_are_typed_and_checked():
    o = psfm.ReconstructionOptions()
    assert o.gauge == "ortho" and o.iterations is None and o.deterministic
    o.gauge = "free"
    o.iterations = 10
    o.loss = "cauchy"
    assert "gauge='free'" in repr(o) and "iterations=10" in repr(o)
    o.method = "nonsense"
    with pytest.raises(ValueError, match="method"):
        o.check()
    result = psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), options=psfm.ReconstructionOptions(),
                              iterations=2, threads=2)
    assert result.summary.stages[-1].iterations <= 2


def read_ply(path):
    """(vertex rows, header comments) of an ASCII PLY that psfm writes."""
    lines = Path(path).read_text().splitlines()
    assert lines[:2] == ["ply", "format ascii 1.0"]
    end = lines.index("end_header")
    count = int(next(l for l in lines[:end] if l.startswith("element vertex")).split()[2])
    rows = [l.split() for l in lines[end + 1:]]
    assert len(rows) == count and all(len(r) == 4 for r in rows)
    return np.array([[float(v) for v in r] for r in rows]), lines[:end]


def test_write_outputs_writes_the_files_of_the_command_line(tmp_path):
    result = psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), remove_outliers=True)
    out = tmp_path / "new" / "out"  # folders are created
    written = result.write_outputs(str(out))
    assert written.report == str(out / "report.json")
    assert written.cameras == str(out / "cameras.txt") and written.points == str(out / "points.ply")
    assert [Path(p).name for p in written.pictures] == ["convergence.svg", "visibility.svg",
                                                        "residuals.svg"]
    assert written.distortion is None and written.colmap is None and not written.warnings
    assert written.brief_report().startswith(f"{out / 'report.json'}, {out / 'cameras.txt'}, ")

    report = json.loads((out / "report.json").read_text())
    assert without_times(report) == without_times(result.report)
    assert np.array_equal(psfm.read_cameras(written.cameras), result.cameras)
    vertices, header = read_ply(written.points)
    assert len(vertices) == written.points_written and written.points_skipped == 0
    finite = np.all(np.isfinite(result.points), axis=1)
    assert written.points_written == np.count_nonzero(finite)
    assert np.allclose(vertices[:, :3], result.points[finite, :3] / result.points[finite, 3:])
    assert any("projective reconstruction" in line for line in header)
    # remove_outliers ran, so outliers.txt lists what it removed (here nothing).
    assert written.outliers == str(out / "outliers.txt") and not result.removed_observations
    assert (out / "outliers.txt").read_text().startswith("# observations psfm reconstruct")

    # Writing again gives the same files, times included: the run's summary is not changed.
    again = result.write_outputs(str(tmp_path / "again"), report=str(tmp_path / "again.json"))
    assert again.report == str(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_text() == (out / "report.json").read_text()
    assert Path(again.points).read_text() == (out / "points.ply").read_text()

    with pytest.raises(psfm.IoError, match="report.json"):
        result.write_outputs(str(tmp_path / "x"), report=str(tmp_path / "missing" / "report.json"))


def test_write_outputs_with_a_colmap_model_of_a_metric_result(tmp_path):
    result = psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), metric=True)
    written = result.write_outputs(str(tmp_path / "out"), colmap=str(tmp_path / "colmap"))
    assert written.colmap == str(tmp_path / "colmap")
    for name in ("cameras.txt", "images.txt", "points3D.txt"):
        assert (tmp_path / "colmap" / name).exists()
    assert "(COLMAP model: 3 images, " in written.brief_report()
    vertices, header = read_ply(written.points)
    assert np.array_equal(vertices[-3:, 3], [-1, -1, -1])  # the camera centres
    assert any("metric reconstruction" in line for line in header)
    # A projective result has no COLMAP model: the report says so.
    projective = psfm.reconstruct(psfm.read_tracks(str(SAMPLE)))
    written = projective.write_outputs(str(tmp_path / "p"), colmap=str(tmp_path / "p-colmap"))
    assert written.colmap is None and [w.code for w in written.warnings] == ["colmap_not_written"]
    report = json.loads(Path(written.report).read_text())
    assert "colmap_not_written" in [w["code"] for w in report["warnings"]]
    assert not (tmp_path / "p-colmap").exists()


@pytest.mark.skipif(not CLI, reason="PSFM_CLI (the psfm command line) not given")
@pytest.mark.parametrize("extra", [[], ["--remove-outliers", "--distortion", "shared"],
                                   ["--metric"]])
def test_write_outputs_gives_the_command_lines_files_to_the_last_digit(tmp_path, extra):
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    subprocess.run([CLI, "reconstruct", str(SAMPLE), "--quiet", "--out", str(cli_out), *extra],
                   check=True, capture_output=True, text=True)
    kwargs = {"metric": "--metric" in extra}
    if "--remove-outliers" in extra:
        kwargs.update(remove_outliers=True, distortion="shared")
    written = psfm.reconstruct(psfm.read_tracks(str(SAMPLE)), **kwargs).write_outputs(str(py_out))
    cli_files = sorted(p.name for p in cli_out.iterdir())
    assert sorted(p.name for p in py_out.iterdir()) == cli_files
    for name in cli_files:
        if name == "report.json":
            assert without_times(json.loads((py_out / name).read_text())) == \
                without_times(json.loads((cli_out / name).read_text()))
        else:
            assert (py_out / name).read_text() == (cli_out / name).read_text(), name
    assert (written.distortion is not None) == ("--distortion" in extra)
