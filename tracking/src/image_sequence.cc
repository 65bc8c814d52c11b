#include "psfm/tracking/image_sequence.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace psfm::tracking {
namespace {

bool IsImageFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* known : {".png", ".jpg", ".jpeg", ".ppm", ".pgm", ".pbm", ".bmp", ".tif",
                            ".tiff", ".webp"}) {
    if (ext == known) return true;
  }
  return false;
}

}  // namespace

Result<ImageSequence> ImageSequence::Open(const std::string& path) {
  namespace fs = std::filesystem;
  ImageSequence s;
  s.path_ = path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file(ec) && IsImageFile(e.path())) s.files_.push_back(e.path().string());
    }
    if (ec) return Status::IoError(path + ": cannot list the folder: " + ec.message());
    std::sort(s.files_.begin(), s.files_.end());
    if (s.files_.empty()) {
      return Status::IoError(path + ": the folder has no image files (png, jpg, ppm, pgm, bmp, tif, webp)");
    }
    return s;
  }
  if (!fs::exists(path, ec)) return Status::IoError(path + ": no such file or folder");
  s.video_ = std::make_shared<cv::VideoCapture>();
  // Exceptions from the backend (a truncated container) are errors like any other.
  try {
    s.video_->open(path);
  } catch (const cv::Exception& e) {
    return Status::IoError(path + ": cannot open as a video: " + e.what());
  }
  if (!s.video_->isOpened()) {
    return Status::IoError(path + ": neither a folder of images nor a video OpenCV can open");
  }
  return s;
}

Result<ImageSequence> ImageSequence::OpenWithList(const std::string& folder, const std::string& list) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return Status::IoError(folder + ": not a folder (a frame list needs one)");
  std::ifstream in(list);
  if (!in) return Status::IoError(list + ": cannot open the frame list");
  ImageSequence s;
  s.path_ = folder;
  std::string line;
  long long number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    const std::size_t last = line.find_last_not_of(" \t\r");
    const std::string name = line.substr(first, last - first + 1);
    const fs::path file = fs::path(folder) / name;
    if (!fs::is_regular_file(file, ec)) {
      return Status::InvalidInput(LocatedMessage(list, number, "no image " + file.string()));
    }
    s.files_.push_back(file.string());
  }
  if (s.files_.empty()) return Status::InvalidInput(list + ": the frame list names no image");
  return s;
}

int ImageSequence::size_hint() const {
  if (!video_) return static_cast<int>(files_.size());
  const double n = video_->get(cv::CAP_PROP_FRAME_COUNT);
  return n > 0 && n < 1e9 ? static_cast<int>(n) : 0;
}

std::string ImageSequence::frame_name(int i) const {
  if (!video_) {
    return i >= 0 && i < static_cast<int>(files_.size())
               ? std::filesystem::path(files_[static_cast<std::size_t>(i)]).filename().string()
               : "";
  }
  return "frame " + std::to_string(i);
}

bool ImageSequence::Next(cv::Mat* grey, cv::Mat* colour) {
  if (!status_.ok()) return false;
  cv::Mat image;
  std::string where;
  if (!video_) {
    if (next_ >= static_cast<int>(files_.size())) return false;
    where = files_[static_cast<std::size_t>(next_)];
    try {
      image = cv::imread(where, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
      status_ = Status::IoError(where + ": cannot read the image: " + e.what());
      return false;
    }
    if (image.empty()) {
      status_ = Status::IoError(where + ": cannot read the image");
      return false;
    }
  } else {
    where = path_ + ", frame " + std::to_string(next_);
    try {
      if (!video_->read(image) || image.empty()) return false;
    } catch (const cv::Exception& e) {
      status_ = Status::IoError(where + ": cannot decode: " + e.what());
      return false;
    }
  }
  if (next_ == 0) {
    size_ = image.size();
  } else if (image.size() != size_) {
    status_ = Status::InvalidInput(where + ": the frame is " + std::to_string(image.cols) + "x" +
                                   std::to_string(image.rows) + ", the first was " +
                                   std::to_string(size_.width) + "x" + std::to_string(size_.height));
    return false;
  }
  ++next_;
  if (image.channels() == 3) {
    cv::cvtColor(image, *grey, cv::COLOR_BGR2GRAY);
  } else {
    *grey = image;
  }
  if (grey->depth() != CV_8U) grey->convertTo(*grey, CV_8U);
  if (colour) *colour = image;
  return true;
}

}  // namespace psfm::tracking
