// A COLMAP sparse model in text form (docs/formats.md): a folder with
//   cameras.txt    CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]
//   images.txt     IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then a line of
//                  POINTS2D[] as (X, Y, POINT3D_ID) triples, -1 = not triangulated
//   points3D.txt   POINT3D_ID X Y Z R G B ERROR TRACK[] as (IMAGE_ID, POINT2D_IDX) pairs
//
// Frames are the images in increasing IMAGE_ID (label IMAGE_ID, name NAME, the
// size of its camera); tracks are the 3D points (label POINT3D_ID), seen where
// an image's 2D point refers to them; 2D points of no 3D point are skipped.
// Each observation cites its POINTS2D line of images.txt. The TRACK lists must
// agree with the images' 2D points (each element points back at its point, and
// as many as the images have).
//
// Pixel convention: COLMAP puts the centre of the top-left pixel at (0.5, 0.5),
// psfm at (0, 0) (the Oxford convention); 0.5 is subtracted from every 2D point
// and from the principal point.
//
// Ground truth: P = K [R | t] per image, R from the world-to-camera quaternion
// (QW QX QY QZ), K from the camera's focal length(s) and principal point; and
// the 3D points. Models: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL,
// OPENCV, FULL_OPENCV. The 2D points are taken as given, so for a distorting
// camera P is only the pinhole part of the model. A SIMPLE_RADIAL or RADIAL
// camera's distortion is the frame's FrameInfo::lens (about the principal
// point, ρ in focal lengths), which psfm reconstruct then fits per frame;
// OPENCV's and FULL_OPENCV's (tangential, thin prism) are not read. Other
// models (fisheye, FOV, ...) are refused as Unsupported.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"

namespace psfm::io {

// The three files' texts; messages cite `folder`/cameras.txt and so on.
Result<RawTracks> ParseColmap(std::string_view cameras_txt, std::string_view images_txt,
                              std::string_view points3d_txt, const std::string& folder);
// `path` is the model folder, or one of the three files in it.
Result<RawTracks> ReadColmap(const std::string& path);

}  // namespace psfm::io
