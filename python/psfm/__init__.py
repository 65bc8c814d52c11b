"""psfm: projective structure from motion from point tracks.

The same library as the ``psfm`` command line, with numpy in and out::

    import psfm
    tracks = psfm.read_tracks("data/oxford_merton1/merton_1.measurements.txt")
    result = psfm.reconstruct(tracks)              # or a 2F x N array, NaN = missing
    print(result.summary.brief_report())
    result.cameras.shape, result.points.shape      # (F, 3, 4), (N, 4)

``result.report`` is the dict ``psfm reconstruct`` writes to report.json for
the same input and options (times aside, identical to the last digit).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Union

import numpy as np

from . import _errors
from ._errors import Error, FailedError, InvalidInputError, IoError, UnsupportedError
from ._psfm import (
    ErrorStats,
    IterationRecord,
    OutputsWritten,
    ReconstructionOptions,
    ReconstructionSummary,
    StageSummary,
    Tracks,
    Warning,
    read_cameras,
    read_tracks,
    track_formats,
)
from . import _psfm

__version__ = "0.1.0"

__all__ = [
    "reconstruct", "read_tracks", "read_cameras", "track_formats", "Reconstruction",
    "ReconstructionOptions", "ReconstructionSummary", "StageSummary", "IterationRecord",
    "ErrorStats", "Warning", "Tracks", "OutputsWritten", "Error", "InvalidInputError", "IoError",
    "UnsupportedError", "FailedError",
]


@dataclass(repr=False)
class Reconstruction:
    """The result of :func:`reconstruct`.

    cameras: (F, 3, 4) camera matrices in pixels (NaN for a frame that sees fewer
        than 6 tracks); metric K [R | t] after a successful metric upgrade.
    points: (N, 4) homogeneous points, one row per track (NaN rows for tracks
        without a point).
    report: the dict report.json holds for the same run.
    summary: the typed summary (route, stages, warnings, errors).
    K, R, t: (F, 3, 3), (F, 3, 3), (F, 3) after a metric upgrade, else None.
    removed_observations: with remove_outliers, indices into the input's
        observations (in (frame, track) order) that were removed.
    lenses: (F, 5) each frame's radial distortion, the columns of
        distortion.txt (cx, cy, unit, k1, k2: x_d = c + (x_u - c)(1 + k1 rho^2
        + k2 rho^4), rho = |x_u - c| / unit, pixels), when lenses were fitted
        (distortion shared or per-frame) or given by the input (BAL); else None.
        The cameras project to undistorted pixels.

    write_outputs() writes the files ``psfm reconstruct`` writes for the run.
    """

    cameras: np.ndarray
    points: np.ndarray
    report: dict
    summary: ReconstructionSummary
    K: Optional[np.ndarray] = None
    R: Optional[np.ndarray] = None
    t: Optional[np.ndarray] = None
    removed_observations: list = field(default_factory=list)
    lenses: Optional[np.ndarray] = None
    # The compiled run, which write_outputs writes from.
    _run: Any = field(default=None, repr=False, compare=False)

    def write_outputs(self, out_dir: str = "psfm-out", report: Optional[str] = None,
                      colmap: Optional[str] = None) -> OutputsWritten:
        """Writes what ``psfm reconstruct --out OUT_DIR`` writes for this run.

        The same files to the last digit: report.json (at ``report`` when
        given; times aside), cameras.txt, points.ply, the SVG pictures, and
        distortion.txt and outliers.txt when there are lenses or removed
        outliers. colmap: also a COLMAP text model of the metric result into
        that folder, as --colmap does (reconstruct with metric=True; without a
        metric result the report warns colmap_not_written). The folders are
        created when missing. Returns the paths written; raises IoError
        naming a file that cannot be written.
        """
        if self._run is None:
            raise ValueError("this Reconstruction was not made by psfm.reconstruct")
        return _psfm._write_outputs(self._run, str(out_dir), "" if report is None else str(report),
                                    "" if colmap is None else str(colmap))

    @property
    def is_metric(self) -> bool:
        return self.K is not None

    def __repr__(self) -> str:
        kind = "metric" if self.is_metric else "projective"
        return (f"<psfm.Reconstruction ({kind}) {self.cameras.shape[0]} cameras, "
                f"{self.points.shape[0]} points: {self.summary.brief_report()}>")


def reconstruct(
    W: Union[np.ndarray, Tracks],
    method: str = "auto",
    gauge: str = "ortho",
    iterations: Optional[int] = None,
    threads: Optional[int] = None,
    metric: bool = False,
    callback: Optional[Callable[[IterationRecord], Any]] = None,
    options: Optional[ReconstructionOptions] = None,
    **kwargs: Any,
) -> Reconstruction:
    """Reconstructs cameras and points from point tracks.

    W: the 2F x N measurement matrix (rows x_f, y_f of frame f; NaN where a
        track is not seen, in x and y together), or Tracks from read_tracks.
        An array is validated as psfm reconstruct validates a matrix file.
    method, gauge, iterations, threads, metric: as the command line's --method,
        --gauge, --iterations, --threads, --metric (None: the defaults).
    callback: called with every IterationRecord of every stage; returning
        False stops the running stage with its best iterate and skips the rest.
        An exception raised in it stops the run and is raised again here.
    options: a ReconstructionOptions to start from; the keywords override it.
    **kwargs: any other ReconstructionOptions field (initialization, distortion, seed, loss,
        loss_scale, linear_solver, preconditioner, ortho_chart, focal_length,
        metric_loss, metric_loss_scale, remove_outliers (default: True for
        colmap-db input, else False), outlier_threshold,
        deterministic, initial_depths, motion).

    The solve runs without the GIL; Ctrl-C stops it (KeyboardInterrupt).
    Raises InvalidInputError for bad tracks, ValueError for bad options, and
    FailedError when no reconstruction could be made (the message says why;
    its .report and .summary say what ran).
    """
    tracks = W if isinstance(W, Tracks) else Tracks.from_matrix(np.asarray(W, dtype=float), "array")
    opts = options if options is not None else ReconstructionOptions()
    settings = dict(kwargs, method=method, gauge=gauge, iterations=iterations, metric=metric)
    if threads is not None:
        settings["threads"] = threads
    # Input that comes with gross outliers as a rule (matched features of a
    # COLMAP database) has them removed unless remove_outliers says otherwise.
    if (options is None and "remove_outliers" not in kwargs and isinstance(W, Tracks)
            and _psfm._outliers_expected(tracks.format)):
        opts.remove_outliers = True
    for name, value in settings.items():
        if not hasattr(opts, name) or name.startswith("_"):
            raise TypeError(f"reconstruct() got an unknown option '{name}'")
        setattr(opts, name, value)
    run = _psfm._run(tracks, opts, callback)
    if not run.summary.success:
        error = FailedError(run.summary.message)
        error.report = json.loads(run.report_json)  # what report.json would hold
        error.summary = run.summary
        raise error
    return Reconstruction(
        cameras=run.cameras,
        points=run.points,
        report=json.loads(run.report_json),
        summary=run.summary,
        K=run.K,
        R=run.R,
        t=run.t,
        removed_observations=list(run.removed_observations),
        lenses=run.lenses,
        _run=run,
    )
