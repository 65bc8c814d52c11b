// The frames `psfm track` reads: a folder of images, sorted by file name, or
// a video file (anything OpenCV's VideoCapture opens). Frames come out as
// 8-bit grey images of one size; a frame that cannot be read, or whose size
// differs from the first's, is an error naming the file (and frame), never a
// silently skipped frame.
//
// Part of the tracking front end (psfm_tracking): the only part of psfm that
// depends on OpenCV.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "psfm/core/status.h"

namespace psfm::tracking {

class ImageSequence {
 public:
  // A folder: every file with an image extension OpenCV reads (png, jpg, jpeg,
  // ppm, pgm, pbm, bmp, tif, tiff, webp; any case), sorted by name. Anything
  // else: opened as a video. IoError when neither gives a frame.
  static Result<ImageSequence> Open(const std::string& path);
  // A folder's images in the order a list file gives: one file name per
  // line (relative to the folder; '#' comments and blank lines skipped), for
  // views whose names do not follow the camera path (Middlebury's templeRing).
  // InvalidInput naming the list's line for a file that is not there.
  static Result<ImageSequence> OpenWithList(const std::string& folder, const std::string& list);

  // Reads the next frame (grey) into *grey and, when given, the original (3
  // channels) into *colour; false at the end, or on error with status() set.
  bool Next(cv::Mat* grey, cv::Mat* colour = nullptr);
  const Status& status() const { return status_; }

  bool is_video() const { return video_ != nullptr; }
  // The frames of a folder; a video's frame count as its container says
  // (0 when unknown: OpenCV may not know before reading).
  int size_hint() const;
  // The name of frame i: its file name, or "frame i" of a video.
  std::string frame_name(int i) const;
  const std::string& path() const { return path_; }
  cv::Size frame_size() const { return size_; }  // of the first frame read

 private:
  std::string path_;
  std::vector<std::string> files_;
  std::shared_ptr<cv::VideoCapture> video_;
  int next_ = 0;
  cv::Size size_;
  Status status_;
};

}  // namespace psfm::tracking
