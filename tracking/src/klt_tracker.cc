#include "psfm/tracking/klt_tracker.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"
#include "psfm/tracking/patch_alignment.h"

namespace psfm::tracking {
namespace {

struct TrackPoint {
  int frame;
  float x, y;
};

// A live feature: its track and where it is in the previous frame.
struct LiveFeature {
  std::size_t track;
  cv::Point2f at;
};

// SIFT keypoints and descriptors of one frame.
struct Descriptors {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

// Matches of a to b that pass the ratio test and RANSAC on the fundamental
// matrix: their positions in a and the motion a → b.
void GuideMatches(const Descriptors& a, const Descriptors& b, const TrackerOptions& options,
                  std::vector<cv::Point2f>* from, std::vector<cv::Point2f>* motion) {
  from->clear();
  motion->clear();
  if (a.keypoints.size() < 8 || b.keypoints.size() < 8) return;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(a.descriptors, b.descriptors, knn, 2);
  std::vector<cv::Point2f> pa, pb;
  for (const std::vector<cv::DMatch>& m : knn) {
    if (m.size() < 2 || m[0].distance > options.guide_ratio * m[1].distance) continue;
    pa.push_back(a.keypoints[static_cast<std::size_t>(m[0].queryIdx)].pt);
    pb.push_back(b.keypoints[static_cast<std::size_t>(m[0].trainIdx)].pt);
  }
  if (pa.size() < 15) return;
  std::vector<unsigned char> inlier;
  // Keypoint positions are coarser than LK's: a looser threshold.
  const cv::Mat F = cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, 2.0 * options.ransac_threshold_px,
                                           options.ransac_confidence, inlier);
  if (F.empty()) return;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    if (!inlier[i]) continue;
    from->push_back(pa[i]);
    motion->push_back(pb[i] - pa[i]);
  }
}

// The median motion of the (up to 8) nearest matches within the radius, or
// false when none is that close.
bool PredictMotion(const cv::Point2f& p, const std::vector<cv::Point2f>& from,
                   const std::vector<cv::Point2f>& motion, double radius, cv::Point2f* predicted) {
  std::vector<std::pair<float, std::size_t>> near;
  const float r2 = static_cast<float>(radius * radius);
  for (std::size_t i = 0; i < from.size(); ++i) {
    const cv::Point2f d = from[i] - p;
    const float d2 = d.dot(d);
    if (d2 <= r2) near.emplace_back(d2, i);
  }
  if (near.empty()) return false;
  const std::size_t k = std::min<std::size_t>(8, near.size());
  std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(k), near.end());
  std::vector<float> dx, dy;
  for (std::size_t i = 0; i < k; ++i) {
    dx.push_back(motion[near[i].second].x);
    dy.push_back(motion[near[i].second].y);
  }
  std::nth_element(dx.begin(), dx.begin() + static_cast<std::ptrdiff_t>(k / 2), dx.end());
  std::nth_element(dy.begin(), dy.begin() + static_cast<std::ptrdiff_t>(k / 2), dy.end());
  *predicted = p + cv::Point2f(dx[k / 2], dy[k / 2]);
  return true;
}

bool Inside(const cv::Point2f& p, const cv::Size& size, int border) {
  return p.x >= border && p.y >= border && p.x <= size.width - 1 - border &&
         p.y <= size.height - 1 - border;
}

}  // namespace

const char* ToString(MotionGuide guide) { return EnumToName(guide); }

bool ParseMotionGuide(const std::string& name, MotionGuide* guide) {
  return ParseEnumName(name, guide);
}

const char* ToString(Refinement refinement) { return EnumToName(refinement); }

bool ParseRefinement(const std::string& name, Refinement* refinement) {
  return ParseEnumName(name, refinement);
}

bool TrackerOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "TrackerOptions: ");
  if (max_features < 8) return fail("max_features must be >= 8");
  if (!(quality_level > 0 && quality_level < 1)) return fail("quality_level must be in (0, 1)");
  if (!(min_distance_px >= 0 && std::isfinite(min_distance_px))) return fail("min_distance_px must be >= 0");
  if (block_size < 3) return fail("block_size must be >= 3");
  if (window_px < 5 || window_px % 2 == 0) return fail("window_px must be odd and >= 5");
  if (pyramid_levels < 0 || pyramid_levels > 8) return fail("pyramid_levels must be in [0, 8]");
  if (!(forward_backward_px > 0 && std::isfinite(forward_backward_px))) {
    return fail("forward_backward_px must be > 0");
  }
  if (!(ransac_threshold_px > 0 && std::isfinite(ransac_threshold_px))) {
    return fail("ransac_threshold_px must be > 0");
  }
  if (!(ransac_confidence > 0 && ransac_confidence < 1)) return fail("ransac_confidence must be in (0, 1)");
  if (border_px < 0) return fail("border_px must be >= 0");
  if (guide != MotionGuide::kNone && guide != MotionGuide::kSift) return fail("unknown motion guide");
  if (!(guide_ratio > 0 && guide_ratio <= 1)) return fail("guide_ratio must be in (0, 1]");
  if (!(guide_radius_px > 0 && std::isfinite(guide_radius_px))) return fail("guide_radius_px must be > 0");
  if (!(max_unaligned_rotation_deg > 0 && max_unaligned_rotation_deg <= 180)) {
    return fail("max_unaligned_rotation_deg must be in (0, 180]");
  }
  if (refine != Refinement::kNone && refine != Refinement::kAffine) return fail("unknown refinement");
  if (!(refine_max_shift_px > 0 && std::isfinite(refine_max_shift_px))) {
    return fail("refine_max_shift_px must be > 0");
  }
  if (!(refine_min_correlation > -1 && refine_min_correlation <= 1)) {
    return fail("refine_min_correlation must be in (-1, 1]");
  }
  if (min_track_length < 1 && min_track_length != kAuto) {
    return fail("min_track_length must be >= 1 (or kAuto)");
  }
  if (drop_last < 0 && drop_last != kAuto) return fail("drop_last must be >= 0 (or kAuto)");
  return true;
}

std::string TrackerSummary::Report() const {
  std::ostringstream o;
  o << frames << " frames (" << width << "x" << height << "): " << features_detected
    << " features detected, " << steps_tracked << " frame-to-frame steps kept";
  if (steps_guided > 0) o << " (" << steps_guided << " predicted by SIFT matches)";
  if (frames_aligned > 0) o << ", " << frames_aligned << " frames tracked against a rotated or zoomed copy";
  if (tracks_seeded > 0) o << ", " << tracks_seeded << " tracks started from SIFT matches";
  if (steps_refined + steps_reanchored > 0) {
    o << "\n  refined: " << steps_refined << " steps aligned to their track's first patch, "
      << steps_reanchored << " kept as Lucas–Kanade found them (the track took a new patch)";
  }
  o << "\n  lost: " << lost_by_lk << " by Lucas–Kanade or at the border, " << lost_forward_backward
    << " by the forward–backward check, " << lost_ransac << " by RANSAC on the fundamental matrix\n"
    << "  filter: " << observations_dropped_at_end << " observations dropped at track ends (--drop-last "
    << drop_last << "), " << tracks_too_short << " tracks too short (--min-track-length "
    << min_track_length << ")";
  if (filter_chosen) {
    o << "; chosen for a median raw track length of " << median_raw_track_length << " frames";
  }
  o << "\n"
    << "  kept: " << tracks_kept << " tracks, " << observations_kept << " observations, mean length "
    << mean_track_length << ", longest " << longest_track;
  if (stopped) o << "\n  stopped before the end of the sequence";
  return o.str();
}

Result<Tracks> TrackSequence(ImageSequence* sequence, const TrackerOptions& options,
                             TrackerSummary* summary) {
  PSFM_CHECK(sequence != nullptr && summary != nullptr);
  std::string why;
  PSFM_CHECK_MSG(options.Check(&why), why);
  const auto start = SteadyNow();
  *summary = TrackerSummary();
  TrackerSummary& s = *summary;

  const cv::Size window(options.window_px, options.window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  cv::Ptr<cv::SIFT> sift;
  if (options.guide == MotionGuide::kSift) sift = cv::SIFT::create(4000);

  std::vector<std::vector<TrackPoint>> tracks;
  std::vector<LiveFeature> live;
  // Per track, the patch its observations are aligned to (empty when the
  // track is not live, or its patch did not fit in the image).
  const bool refine = options.refine == Refinement::kAffine;
  const int radius = options.window_px / 2;
  std::vector<PatchTemplate> patches;
  cv::Mat image, gx, gy, previous_image;
  auto take_patch = [&](const cv::Mat& from, std::size_t track, const cv::Point2f& at) {
    if (patches.size() <= track) patches.resize(track + 1);
    if (!SampleTemplate(from, at, radius, &patches[track])) patches[track] = PatchTemplate();
  };
  // Where `track`'s patch aligns near `at` in this frame: that, else `at`
  // itself with a new patch taken there.
  auto refined = [&](std::size_t track, const cv::Point2f& at) {
    PatchTemplate& patch = patches[track];
    if (!patch.values.empty()) {
      const PatchAlignment a = AlignPatch(image, gx, gy, patch, at);
      if (a.converged && a.correlation >= options.refine_min_correlation &&
          cv::norm(a.at - at) <= options.refine_max_shift_px &&
          Inside(a.at, image.size(), options.border_px)) {
        std::copy(a.a, a.a + 4, patch.a);
        ++s.steps_refined;
        return a.at;
      }
    }
    take_patch(image, track, at);
    ++s.steps_reanchored;
    return at;
  };
  std::vector<FrameInfo> frames;
  cv::Mat grey;
  std::vector<cv::Mat> previous_pyramid, pyramid, aligned_pyramid;
  Descriptors previous_descriptors, descriptors;

  // New features in `image` away from the live ones.
  auto detect = [&](const cv::Mat& grey_frame, int frame) {
    const int wanted = options.max_features - static_cast<int>(live.size());
    if (wanted <= 0) return;
    cv::Mat mask(grey_frame.size(), CV_8UC1, cv::Scalar(0));
    const int b = options.border_px;
    mask(cv::Rect(b, b, std::max(0, grey_frame.cols - 2 * b), std::max(0, grey_frame.rows - 2 * b))).setTo(255);
    for (const LiveFeature& f : live) {
      cv::circle(mask, f.at, static_cast<int>(std::ceil(options.min_distance_px)), cv::Scalar(0), -1);
    }
    std::vector<cv::Point2f> corners;
    cv::goodFeaturesToTrack(grey_frame, corners, wanted, options.quality_level, options.min_distance_px,
                            mask, options.block_size);
    for (const cv::Point2f& c : corners) {
      if (refine) take_patch(image, tracks.size(), c);
      live.push_back({tracks.size(), c});
      tracks.push_back({{frame, c.x, c.y}});
    }
    s.features_detected += static_cast<std::int64_t>(corners.size());
  };

  int frame = 0;
  while (sequence->Next(&grey)) {
    frames.push_back(FrameInfo{frame, sequence->frame_name(frame), grey.cols, grey.rows, std::nullopt});
    cv::buildOpticalFlowPyramid(grey, pyramid, window, options.pyramid_levels);
    if (refine) {
      std::swap(previous_image, image);
      grey.convertTo(image, CV_32F);
      cv::Scharr(image, gx, CV_32F, 1, 0, 1.0 / 32);
      cv::Scharr(image, gy, CV_32F, 0, 1, 1.0 / 32);
    }
    if (sift) {
      descriptors.keypoints.clear();
      sift->detectAndCompute(grey, cv::noArray(), descriptors.keypoints, descriptors.descriptors);
    }
    if (frame > 0 && !live.empty()) {
      std::vector<cv::Point2f> from, motion;
      if (sift) GuideMatches(previous_descriptors, descriptors, options, &from, &motion);
      s.descriptor_matches += static_cast<std::int64_t>(from.size());
      // A large in-plane rotation or zoom (a camera turned upside down, as
      // in parts of Middlebury's templeRing) defeats LK's translation-only
      // window even from a good prediction: LK then runs against the frame
      // warped back by the similarity the matches fit, and its results are
      // mapped forward again.
      cv::Mat similarity;
      const std::vector<cv::Mat>* target = &pyramid;
      if (from.size() >= 10) {
        std::vector<cv::Point2f> to(from.size());
        for (std::size_t i = 0; i < from.size(); ++i) to[i] = from[i] + motion[i];
        const cv::Mat S = cv::estimateAffinePartial2D(from, to, cv::noArray(), cv::RANSAC, 3.0);
        if (!S.empty()) {
          const double scale = std::hypot(S.at<double>(0, 0), S.at<double>(1, 0));
          const double angle = std::atan2(S.at<double>(1, 0), S.at<double>(0, 0));
          if (std::abs(angle) > options.max_unaligned_rotation_deg * CV_PI / 180.0 || scale > 1.25 ||
              scale < 0.8) {
            similarity = S;
            cv::Mat aligned;
            cv::warpAffine(grey, aligned, S, grey.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
            cv::buildOpticalFlowPyramid(aligned, aligned_pyramid, window, options.pyramid_levels);
            target = &aligned_pyramid;
            ++s.frames_aligned;
          }
        }
      }
      cv::Mat inverse_similarity;
      if (!similarity.empty()) cv::invertAffineTransform(similarity, inverse_similarity);
      auto apply = [](const cv::Mat& A, const cv::Point2f& p) {
        return cv::Point2f(static_cast<float>(A.at<double>(0, 0) * p.x + A.at<double>(0, 1) * p.y + A.at<double>(0, 2)),
                           static_cast<float>(A.at<double>(1, 0) * p.x + A.at<double>(1, 1) * p.y + A.at<double>(1, 2)));
      };
      std::vector<cv::Point2f> p0, p1, predicted_motion, back;
      std::vector<char> guided;
      for (const LiveFeature& f : live) {
        cv::Point2f predicted = f.at;
        const bool g = !from.empty() && PredictMotion(f.at, from, motion, options.guide_radius_px, &predicted);
        if (!similarity.empty()) predicted = apply(inverse_similarity, predicted);
        p0.push_back(f.at);
        p1.push_back(predicted);
        predicted_motion.push_back(predicted - f.at);
        guided.push_back(g);
      }
      std::vector<unsigned char> status, status_back;
      std::vector<float> error;
      cv::calcOpticalFlowPyrLK(previous_pyramid, *target, p0, p1, status, error, window,
                               options.pyramid_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
      // Backward from where LK landed, started by the prediction reversed
      // (not at p0: starting at the answer would make the check lenient).
      for (std::size_t i = 0; i < p0.size(); ++i) back.push_back(p1[i] - predicted_motion[i]);
      cv::calcOpticalFlowPyrLK(*target, previous_pyramid, p1, back, status_back, error, window,
                               options.pyramid_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
      if (!similarity.empty()) {
        for (cv::Point2f& p : p1) p = apply(similarity, p);
      }
      std::vector<std::size_t> kept;
      for (std::size_t i = 0; i < p0.size(); ++i) {
        if (!status[i] || !Inside(p1[i], grey.size(), options.border_px)) {
          ++s.lost_by_lk;
        } else if (!status_back[i] || cv::norm(back[i] - p0[i]) > options.forward_backward_px) {
          ++s.lost_forward_backward;
        } else {
          kept.push_back(i);
        }
      }
      // RANSAC on the fundamental matrix of the kept steps (too few to fit
      // one: all kept, there is nothing to test them against).
      std::vector<unsigned char> inlier(kept.size(), 1);
      if (kept.size() >= 15) {
        std::vector<cv::Point2f> a, b;
        for (std::size_t i : kept) {
          a.push_back(p0[i]);
          b.push_back(p1[i]);
        }
        const cv::Mat F = cv::findFundamentalMat(a, b, cv::FM_RANSAC, options.ransac_threshold_px,
                                                 options.ransac_confidence, inlier);
        if (F.empty()) inlier.assign(kept.size(), 1);
      }
      std::vector<LiveFeature> next;
      for (std::size_t k = 0; k < kept.size(); ++k) {
        const std::size_t i = kept[k];
        if (!inlier[k]) {
          ++s.lost_ransac;
          continue;
        }
        const LiveFeature& f = live[i];
        const cv::Point2f at = refine ? refined(f.track, p1[i]) : p1[i];
        tracks[f.track].push_back({frame, at.x, at.y});
        next.push_back({f.track, at});
        ++s.steps_tracked;
        if (guided[i]) ++s.steps_guided;
      }
      if (refine) {
        // The patches of the features lost here go: `next` keeps `live`'s order.
        std::size_t n = 0;
        for (const LiveFeature& f : live) {
          if (n < next.size() && next[n].track == f.track) {
            ++n;
          } else if (f.track < patches.size()) {
            patches[f.track] = PatchTemplate();
          }
        }
      }
      live = std::move(next);
      // Seeds: where the matches show a point no live feature follows, a
      // track starts in the previous frame. Across a wide gap (templeRing
      // skips 46° of its ring twice) these are the only tracks that connect
      // the two sides; LK follows them from here on.
      for (std::size_t i = 0; i < from.size(); ++i) {
        if (static_cast<int>(live.size()) >= options.max_features) break;
        const cv::Point2f q = from[i] + motion[i];
        if (!Inside(q, grey.size(), options.border_px)) continue;
        bool near = false;
        const float d2 = static_cast<float>(options.min_distance_px * options.min_distance_px);
        for (const LiveFeature& f : live) {
          const cv::Point2f d = f.at - q;
          if (d.dot(d) < d2) {
            near = true;
            break;
          }
        }
        if (near) continue;
        // The match's keypoint is coarser than LK: aligned to the patch of
        // the previous frame where it starts.
        cv::Point2f at = q;
        if (refine) {
          take_patch(previous_image, tracks.size(), from[i]);
          at = refined(tracks.size(), q);
        }
        live.push_back({tracks.size(), at});
        tracks.push_back({{frame - 1, from[i].x, from[i].y}, {frame, at.x, at.y}});
        ++s.tracks_seeded;
      }
    }
    detect(grey, frame);
    std::swap(previous_pyramid, pyramid);
    std::swap(previous_descriptors, descriptors);
    ++frame;
    if (options.progress && !options.progress(frame, static_cast<int>(live.size()))) {
      s.stopped = true;
      break;
    }
  }
  if (!sequence->status().ok()) return sequence->status();
  s.frames = frame;
  if (!frames.empty()) {
    s.width = frames[0].width;
    s.height = frames[0].height;
  }
  if (frame < 2) {
    return Status::InvalidInput(sequence->path() + ": " + std::to_string(frame) +
                                " frame(s); tracking needs at least 2");
  }

  // §5.4's filter, its two numbers scaled to the sequence (TrackerOptions::kAuto).
  {
    std::vector<std::size_t> lengths;
    for (const std::vector<TrackPoint>& t : tracks) {
      if (t.size() >= 2) lengths.push_back(t.size());
    }
    std::size_t median = 0;
    if (!lengths.empty()) {
      std::nth_element(lengths.begin(), lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2),
                       lengths.end());
      median = lengths[lengths.size() / 2];
    }
    const int L = static_cast<int>(median);
    s.median_raw_track_length = static_cast<double>(median);
    s.min_track_length =
        options.min_track_length == TrackerOptions::kAuto ? std::clamp(L / 2, 3, 10) : options.min_track_length;
    s.drop_last = options.drop_last == TrackerOptions::kAuto ? std::clamp(L / 8, 0, 5) : options.drop_last;
    s.filter_chosen = options.min_track_length == TrackerOptions::kAuto ||
                      options.drop_last == TrackerOptions::kAuto;
  }
  std::vector<Observation> observations;
  TrackIndex kept_tracks = 0;
  // A track alive in the last frame was not lost: its end has not drifted.
  std::vector<char> alive_at_end(tracks.size(), 0);
  for (const LiveFeature& f : live) alive_at_end[f.track] = 1;
  for (std::size_t j = 0; j < tracks.size(); ++j) {
    std::vector<TrackPoint>& t = tracks[j];
    const std::size_t drop =
        alive_at_end[j] ? 0 : std::min(t.size(), static_cast<std::size_t>(s.drop_last));
    s.observations_dropped_at_end += static_cast<std::int64_t>(drop);
    t.resize(t.size() - drop);
    if (static_cast<int>(t.size()) < s.min_track_length) {
      ++s.tracks_too_short;
      continue;
    }
    for (const TrackPoint& p : t) observations.push_back({p.x, p.y, p.frame, kept_tracks});
    s.longest_track = std::max(s.longest_track, static_cast<int>(t.size()));
    ++kept_tracks;
  }
  std::sort(observations.begin(), observations.end(), [](const Observation& a, const Observation& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.track < b.track;
  });
  s.tracks_kept = kept_tracks;
  s.observations_kept = static_cast<std::int64_t>(observations.size());
  s.mean_track_length = kept_tracks > 0 ? static_cast<double>(observations.size()) / kept_tracks : 0.0;
  Tracks result(frame, kept_tracks, std::move(observations));
  result.set_frame_infos(std::move(frames));
  s.time_s = SecondsSince(start);
  return result;
}

}  // namespace psfm::tracking
