#!/usr/bin/env python3
"""Opens a COLMAP text model written by psfm (io/colmap_writer.h) with pycolmap.

    pycolmap_open.py MODEL_DIR --images N --cameras N --points N [--max-error PX]

Writes nothing. Checks that pycolmap reads the folder, that it holds the
expected numbers of images, cameras and 3D points, and that projecting every
3D point through pycolmap's own camera model and pose lands on the 2D points
its track refers to (within --max-error pixels; the ctest model is exact).
That holds only if the writer's pose (quaternion order and direction), camera
parameters and pixel convention agree with COLMAP's.

Exit codes: 0 passed, 1 failed, 2 usage, 77 pycolmap not importable (ctest
SKIP_RETURN_CODE).
"""
import argparse
import math
import sys


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("model_dir")
    parser.add_argument("--images", type=int, required=True)
    parser.add_argument("--cameras", type=int, required=True)
    parser.add_argument("--points", type=int, required=True)
    parser.add_argument("--max-error", type=float, default=1e-6)
    args = parser.parse_args()

    try:
        import pycolmap
        import numpy as np
    except ImportError as error:
        print(f"SKIPPED: pycolmap (with numpy) is not importable ({error})")
        return 77

    print(f"pycolmap {getattr(pycolmap, '__version__', '?')}")
    reconstruction = pycolmap.Reconstruction(args.model_dir)
    failures = []
    counts = {
        "images": (reconstruction.num_images(), args.images),
        "cameras": (reconstruction.num_cameras(), args.cameras),
        "points3D": (reconstruction.num_points3D(), args.points),
    }
    for name, (found, expected) in counts.items():
        if found != expected:
            failures.append(f"{found} {name}, expected {expected}")

    worst = 0.0
    projections = 0
    for point_id, point in reconstruction.points3D.items():
        for element in point.track.elements:
            image = reconstruction.images[element.image_id]
            camera = reconstruction.cameras[image.camera_id]
            # cam_from_world is a method from pycolmap 3.12 on, a property before.
            pose = image.cam_from_world
            pose = pose() if callable(pose) else pose
            in_camera = pose * point.xyz
            if in_camera[2] <= 0:
                failures.append(f"point {point_id} is behind camera {image.image_id}")
                continue
            projected = camera.img_from_cam(in_camera)
            observed = image.points2D[element.point2D_idx]
            if observed.point3D_id != point_id:
                failures.append(f"image {image.image_id} 2D point {element.point2D_idx} "
                                f"refers to {observed.point3D_id}, not {point_id}")
            error = float(np.linalg.norm(np.asarray(projected)[:2] - np.asarray(observed.xy)))
            worst = max(worst, error if math.isfinite(error) else math.inf)
            projections += 1
    if projections == 0:
        failures.append("no projection to check")
    if worst > args.max_error:
        failures.append(f"worst projection error {worst:g} px > {args.max_error:g} px")
    print(f"{reconstruction.num_images()} images, {reconstruction.num_cameras()} cameras, "
          f"{reconstruction.num_points3D()} points3D; {projections} projections, "
          f"worst error {worst:g} px")

    for failure in failures:
        print("FAILED:", failure)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
