"""What the photo-collection test and bench/photo_collection.py share: the similarity
between two sets of camera centres, Middlebury's calibration files, and a zoom of an image
about its centre with the K that goes with it. numpy only."""
from pathlib import Path

import numpy as np


def umeyama(source, target):
    """The similarity s R x + t taking source's rows onto target's (least squares)."""
    mu_s, mu_t = source.mean(0), target.mean(0)
    a, b = source - mu_s, target - mu_t
    U, d, Vt = np.linalg.svd(b.T @ a / len(a))
    S = np.eye(3)
    S[2, 2] = np.sign(np.linalg.det(U @ Vt))
    R = U @ S @ Vt
    s = np.trace(np.diag(d) @ S) / (a ** 2).sum(1).mean()
    return s, R, mu_t - s * R @ mu_s


def read_middlebury(path):
    """name -> (K, centre) from a Middlebury calibration file (NAME K R t a line)."""
    out = {}
    for line in Path(path).read_text().split("\n")[1:]:
        fields = line.split()
        if len(fields) != 22:
            continue
        v = np.array([float(x) for x in fields[1:]])
        K, R, t = v[:9].reshape(3, 3), v[9:18].reshape(3, 3), v[18:]
        out[fields[0]] = (K, -R.T @ t)
    return out


def zoom_about_centre(image, s):
    """The image scaled by s about its centre and cropped back to its size (bilinear)."""
    h, w = image.shape[:2]
    cx, cy = (w - 1) / 2, (h - 1) / 2
    ys, xs = np.mgrid[0:h, 0:w].astype(float)
    sx, sy = cx + (xs - cx) / s, cy + (ys - cy) / s
    x0, y0 = np.floor(sx).astype(int), np.floor(sy).astype(int)
    ax, ay = (sx - x0)[..., None], (sy - y0)[..., None]
    x0c, x1c = np.clip(x0, 0, w - 1), np.clip(x0 + 1, 0, w - 1)
    y0c, y1c = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    out = ((1 - ay) * ((1 - ax) * image[y0c, x0c] + ax * image[y0c, x1c]) +
           ay * ((1 - ax) * image[y1c, x0c] + ax * image[y1c, x1c]))
    # x' = c + s (x - c): K' = [[s, 0, (1 - s) cx], [0, s, (1 - s) cy], [0, 0, 1]] K
    S = np.array([[s, 0, (1 - s) * cx], [0, s, (1 - s) * cy], [0, 0, 1]])
    return np.clip(out + 0.5, 0, 255).astype(np.uint8), S


def write_zoomed(pycolmap, images, truth, out):
    """The images of `truth` with every other one zoomed about its centre by 1.25, 1.375 or
    1.5 (in turn) and cropped back, written to the folder `out`; returns their truth, K
    changed to match."""
    zoomed = {}
    for i, name in enumerate(sorted(truth)):
        pixels = pycolmap.Bitmap.read(str(Path(images) / name), True).to_array().astype(float)
        K, centre = truth[name]
        if i % 2 == 1:
            pixels, S = zoom_about_centre(pixels, 1.25 + 0.125 * ((i // 2) % 3))
            K = S @ K
        else:
            pixels = pixels.astype(np.uint8)
        pycolmap.Bitmap.from_array(pixels).write(str(Path(out) / name))
        zoomed[name] = (K, centre)
    return zoomed


def extract_and_match(pycolmap, images, database):
    """pycolmap's SIFT extraction and exhaustive matching with its defaults, but one thread
    and a fixed seed: with several threads the image ids and the RANSAC samples change from
    run to run, and so does the database."""
    pycolmap.set_random_seed(0)
    extraction = pycolmap.FeatureExtractionOptions()
    extraction.num_threads = 1
    matching = pycolmap.FeatureMatchingOptions()
    matching.num_threads = 1
    pycolmap.extract_features(str(database), str(images), extraction_options=extraction,
                              device=pycolmap.Device.cpu)
    pycolmap.match_exhaustive(str(database), matching_options=matching, device=pycolmap.Device.cpu)
