// The tracking front end on ray-cast sequences with known cameras
// (support/rendered_sequence.h): tracked positions against the true
// projections of the surface point each track started on, the wide-baseline
// guide, Mahamud's filter, and bad input.
#include "psfm/tracking/klt_tracker.h"

#include <algorithm>
#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "support/test_support.h"
#include "tracking/support/rendered_sequence.h"

namespace psfm::tracking {
namespace {

namespace fs = std::filesystem;

std::string WriteFrames(const testing::RenderedSequence& sequence, const std::string& name) {
  const std::string dir = testing::TempDir(name);
  for (std::size_t f = 0; f < sequence.images.size(); ++f) {
    char file[32];
    std::snprintf(file, sizeof file, "/frame%03zu.png", f);
    EXPECT_TRUE(cv::imwrite(dir + file, sequence.images[f]));
  }
  return dir;
}

struct Accuracy {
  std::vector<double> errors;  // per observation after the first, px
  std::vector<double> first_step;  // the observations one frame after the first
  int tracks_checked = 0;
  double Percentile(double p) const {
    std::vector<double> e = errors;
    std::sort(e.begin(), e.end());
    return e.empty() ? 0 : e[static_cast<std::size_t>(p * (e.size() - 1))];
  }
  double FractionAbove(double px) const {
    return errors.empty() ? 0
                          : static_cast<double>(std::count_if(errors.begin(), errors.end(),
                                                              [&](double e) { return e > px; })) /
                                errors.size();
  }
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// Each track's first observation back-projected onto the scene (tracks that
// start on an edge are skipped: their window sees two surfaces), and its
// later observations against that point's true projections.
Accuracy Measure(const Tracks& tracks, const testing::RenderedSequence& truth) {
  Accuracy a;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const auto obs = tracks.track_observations(t);
    const Observation& first = tracks.observation(obs[0]);
    Vec3 X;
    if (!truth.OnOneSurface(first.frame, first.x, first.y, 10) ||
        !truth.BackProject(first.frame, first.x, first.y, &X)) {
      continue;
    }
    ++a.tracks_checked;
    for (std::size_t k = 1; k < obs.size(); ++k) {
      const Observation& o = tracks.observation(obs[k]);
      const Vec3 q = truth.cameras[o.frame] * X.homogeneous();
      a.errors.push_back(std::hypot(q.x() / q.z() - o.x, q.y() / q.z() - o.y));
      if (k == 1) a.first_step.push_back(a.errors.back());
    }
  }
  return a;
}

TEST(KltTracker, StepsLandWithinATenthOfAPixelAndTracksDriftLittle) {
  testing::RenderedSequenceOptions render;
  render.num_frames = 10;
  const testing::RenderedSequence truth = testing::RenderSequence(render, 1);
  Result<ImageSequence> sequence = ImageSequence::Open(WriteFrames(truth, "klt_small"));
  ASSERT_TRUE(sequence.ok()) << sequence.status().ToString();
  TrackerOptions options;
  options.min_track_length = 3;
  options.drop_last = 0;
  TrackerSummary summary;
  const Result<Tracks> tracks = TrackSequence(&*sequence, options, &summary);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  std::cout << summary.Report() << "\n";
  EXPECT_EQ(tracks->num_frames(), 10);
  EXPECT_EQ(tracks->frame_info(3).name, "frame003.png");
  EXPECT_EQ(tracks->frame_info(0).width, 640);
  EXPECT_GE(tracks->num_tracks(), 500);
  const Accuracy a = Measure(*tracks, truth);
  std::cout << a.tracks_checked << " tracks checked, " << a.errors.size()
            << " observations: median " << a.Percentile(0.5) << " px, 95 % " << a.Percentile(0.95)
            << " px, above 1 px " << a.FractionAbove(1.0) << "; one frame on: median "
            << Median(a.first_step) << " px\n";
  // One step of LK lands within a few hundredths of a pixel; along a track
  // the steps' errors add up (measured with the 11 px window: median 0.055 px
  // one frame on, 0.17 px over the 10 frames, 95 % within 0.93 px; 21 px gave
  // 0.06, 0.21 and 1.3; AffineRefinementRemovesTheDrift below measures the
  // refinement).
  EXPECT_GE(a.tracks_checked, 300);
  EXPECT_LT(Median(a.first_step), 0.1);
  EXPECT_LT(a.Percentile(0.5), 0.3);
  EXPECT_LT(a.Percentile(0.95), 2.0);
  EXPECT_LT(a.FractionAbove(2.0), 0.03);
  // The summary adds up: every observation kept is a detection or a step.
  EXPECT_EQ(summary.observations_kept, tracks->num_observations());
  EXPECT_EQ(summary.tracks_kept, tracks->num_tracks());
}

// The affine refinement (--refine affine) against frame-to-frame LK alone, on the
// same sequence: aligning every step to the track's first patch removes most
// of the drift (measured, 11 px window: median 0.035 against 0.17 px over the
// track, 95 % within 0.12 against 0.93 px).
TEST(KltTracker, AffineRefinementRemovesTheDrift) {
  testing::RenderedSequenceOptions render;
  render.num_frames = 10;
  const testing::RenderedSequence truth = testing::RenderSequence(render, 1);
  const std::string dir = WriteFrames(truth, "klt_refine");
  Accuracy accuracy[2];
  for (int refine = 0; refine < 2; ++refine) {
    Result<ImageSequence> sequence = ImageSequence::Open(dir);
    ASSERT_TRUE(sequence.ok()) << sequence.status().ToString();
    TrackerOptions options;
    options.min_track_length = 3;
    options.drop_last = 0;
    options.refine = refine ? Refinement::kAffine : Refinement::kNone;
    TrackerSummary summary;
    const Result<Tracks> tracks = TrackSequence(&*sequence, options, &summary);
    ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
    accuracy[refine] = Measure(*tracks, truth);
    std::cout << ToString(options.refine) << ": " << summary.steps_refined << " steps refined, "
              << summary.steps_reanchored << " re-anchored; median "
              << accuracy[refine].Percentile(0.5) << " px, 95 % " << accuracy[refine].Percentile(0.95)
              << " px\n";
    if (refine) {
      EXPECT_GT(summary.steps_refined, summary.steps_reanchored);
    } else {
      EXPECT_EQ(summary.steps_refined + summary.steps_reanchored, 0);
    }
  }
  EXPECT_GE(accuracy[1].tracks_checked, accuracy[0].tracks_checked * 9 / 10);
  EXPECT_LT(accuracy[1].Percentile(0.5), 0.5 * accuracy[0].Percentile(0.5));
  EXPECT_LT(accuracy[1].Percentile(0.95), 0.5 * accuracy[0].Percentile(0.95));
  EXPECT_LT(accuracy[1].Percentile(0.95), 0.6);
}

// 6° a frame moves the near box by tens of pixels: the SIFT guide keeps more
// of the features, and more accurately.
TEST(KltTracker, SiftGuideCarriesWideBaselines) {
  testing::RenderedSequenceOptions render;
  render.num_frames = 6;
  render.degrees_per_frame = 6.0;
  const testing::RenderedSequence truth = testing::RenderSequence(render, 2);
  const std::string dir = WriteFrames(truth, "klt_wide");
  std::int64_t steps[2] = {0, 0};
  double median[2] = {0, 0};
  for (MotionGuide guide : {MotionGuide::kNone, MotionGuide::kSift}) {
    Result<ImageSequence> sequence = ImageSequence::Open(dir);
    ASSERT_TRUE(sequence.ok());
    TrackerOptions options;
    options.guide = guide;
    options.min_track_length = 2;
    options.drop_last = 0;
    TrackerSummary summary;
    const Result<Tracks> tracks = TrackSequence(&*sequence, options, &summary);
    ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
    const Accuracy a = Measure(*tracks, truth);
    std::cout << ToString(guide) << ": " << summary.Report() << "\n  median " << a.Percentile(0.5)
              << " px, 95 % " << a.Percentile(0.95) << "\n";
    steps[guide == MotionGuide::kSift] = summary.steps_tracked;
    median[guide == MotionGuide::kSift] = a.Percentile(0.5);
    if (guide == MotionGuide::kSift) {
      // Measured (11 px window): median 0.26 px (without the guide 0.34 px,
      // on 36 % fewer steps).
      EXPECT_LT(a.Percentile(0.5), 0.4);
      EXPECT_LT(a.FractionAbove(2.0), 0.05);
    }
  }
  EXPECT_GT(steps[1], steps[0] * 6 / 5);
  EXPECT_LE(median[1], median[0]);
}

TEST(KltTracker, FilterDropsLostTracksEndsThenShortTracks) {
  testing::RenderedSequenceOptions render;
  render.num_frames = 8;
  render.width = 320;
  render.height = 240;
  render.focal_px = 300;
  const testing::RenderedSequence truth = testing::RenderSequence(render, 3);
  const std::string dir = WriteFrames(truth, "klt_filter");
  auto run = [&](int drop_last, int min_length, TrackerSummary* summary) {
    Result<ImageSequence> sequence = ImageSequence::Open(dir);
    TrackerOptions options;
    options.drop_last = drop_last;
    options.min_track_length = min_length;
    Result<Tracks> tracks = TrackSequence(&*sequence, options, summary);
    EXPECT_TRUE(tracks.ok());
    return *tracks;
  };
  TrackerSummary all, filtered;
  const Tracks unfiltered = run(0, 1, &all);
  const Tracks kept = run(2, 4, &filtered);
  EXPECT_EQ(all.tracks_too_short, 0);
  for (TrackIndex t = 0; t < kept.num_tracks(); ++t) EXPECT_GE(kept.track_length(t), 4);
  // A lost track (not seen in the last frame) of length L keeps L - 2
  // observations, one still followed at the end all of them; then those
  // shorter than 4 go.
  std::int64_t expected_tracks = 0, expected_observations = 0, expected_dropped = 0;
  const FrameIndex last = unfiltered.num_frames() - 1;
  for (TrackIndex t = 0; t < unfiltered.num_tracks(); ++t) {
    const auto obs = unfiltered.track_observations(t);
    const bool followed_to_the_end = unfiltered.observation(obs[obs.size() - 1]).frame == last;
    const int L = unfiltered.track_length(t);
    const int dropped = followed_to_the_end ? 0 : std::min(L, 2);
    expected_dropped += dropped;
    if (L - dropped >= 4) {
      ++expected_tracks;
      expected_observations += L - dropped;
    }
  }
  EXPECT_GT(expected_dropped, 0);
  EXPECT_EQ(filtered.tracks_kept, expected_tracks);
  EXPECT_EQ(filtered.observations_kept, expected_observations);
  EXPECT_EQ(filtered.observations_dropped_at_end, expected_dropped);
  EXPECT_EQ(filtered.tracks_kept + filtered.tracks_too_short, all.tracks_kept);
}

// kAuto scales §5.4's filter to how long features live: a video's small
// steps keep features for tens of frames and get the paper's 10 and 5 (its
// drifting track ends dropped); a turntable's 10° steps lose most features
// within a few frames and get 3 and 0, which keep them.
TEST(KltTracker, TheDefaultFilterAdaptsToHowLongFeaturesLive) {
  struct Case {
    const char* name;
    int frames;
    double degrees_per_frame;
  };
  for (const Case& c : {Case{"video", 40, 0.25}, Case{"wide", 8, 10.0}}) {
    SCOPED_TRACE(c.name);
    testing::RenderedSequenceOptions render;
    render.num_frames = c.frames;
    render.width = 320;
    render.height = 240;
    render.focal_px = 300;
    render.degrees_per_frame = c.degrees_per_frame;
    render.supersampling = 2;
    const testing::RenderedSequence truth = testing::RenderSequence(render, 5);
    Result<ImageSequence> sequence = ImageSequence::Open(WriteFrames(truth, std::string("klt_auto_") + c.name));
    ASSERT_TRUE(sequence.ok()) << sequence.status().ToString();
    TrackerSummary summary;
    const Result<Tracks> tracks = TrackSequence(&*sequence, TrackerOptions(), &summary);
    ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
    std::cout << c.name << ": " << summary.Report() << "\n";
    EXPECT_TRUE(summary.filter_chosen);
    const int L = static_cast<int>(summary.median_raw_track_length);
    EXPECT_EQ(summary.min_track_length, std::clamp(L / 2, 3, 10));
    EXPECT_EQ(summary.drop_last, std::clamp(L / 8, 0, 5));
    if (c.frames == 40) {
      EXPECT_GE(L, 40);  // features live the whole sequence or most of it
      EXPECT_EQ(summary.drop_last, 5);
      EXPECT_GT(summary.observations_dropped_at_end, 0);
    } else {
      EXPECT_LT(L, 8);
      EXPECT_EQ(summary.drop_last, 0);
      EXPECT_EQ(summary.min_track_length, 3);
    }
    EXPECT_GT(summary.tracks_kept, 50);
  }
}

// The flagship images: the default keeps the dinosaur's tracks (the paper's
// 10 and 5 kept 25 of them).
TEST(KltTracker, TheDefaultKeepsTheDinosaursTracks) {
  PSFM_REQUIRE_SHARED_DATA("oxford_dinosaur_images");
  const std::string dir = ::psfm::testing::SharedDataPath("oxford_dinosaur_images");
  Result<ImageSequence> sequence = ImageSequence::Open(dir);
  ASSERT_TRUE(sequence.ok()) << sequence.status().ToString();
  TrackerSummary summary;
  const Result<Tracks> tracks = TrackSequence(&*sequence, TrackerOptions(), &summary);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  EXPECT_EQ(summary.min_track_length, 3);
  EXPECT_EQ(summary.drop_last, 0);
  EXPECT_GE(summary.tracks_kept, 2000);
}

TEST(KltTracker, FrameListGivesTheOrder) {
  const std::string dir = testing::TempDir("klt_list");
  ASSERT_TRUE(cv::imwrite(dir + "/a.png", cv::Mat(40, 50, CV_8UC1, cv::Scalar(10))));
  ASSERT_TRUE(cv::imwrite(dir + "/b.png", cv::Mat(40, 50, CV_8UC1, cv::Scalar(20))));
  ASSERT_TRUE(cv::imwrite(dir + "/c.png", cv::Mat(40, 50, CV_8UC1, cv::Scalar(30))));
  { std::FILE* f = std::fopen((dir + "/order.txt").c_str(), "w"); std::fputs("# ring order\nc.png\n\n a.png \nb.png\n", f); std::fclose(f); }
  Result<ImageSequence> s = ImageSequence::OpenWithList(dir, dir + "/order.txt");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  cv::Mat grey;
  std::vector<int> values;
  while (s->Next(&grey)) values.push_back(grey.at<unsigned char>(0, 0));
  EXPECT_EQ(values, (std::vector<int>{30, 10, 20}));
  EXPECT_EQ(s->frame_name(0), "c.png");
  { std::FILE* f = std::fopen((dir + "/bad.txt").c_str(), "w"); std::fputs("a.png\nd.png\n", f); std::fclose(f); }
  Result<ImageSequence> bad = ImageSequence::OpenWithList(dir, dir + "/bad.txt");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("bad.txt:2: no image"));
}

TEST(KltTracker, BadInputNamesTheFile) {
  const std::string empty = testing::TempDir("klt_empty");
  Result<ImageSequence> none = ImageSequence::Open(empty);
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.status().message(), ::testing::HasSubstr("no image files"));
  EXPECT_FALSE(ImageSequence::Open(empty + "/absent").ok());

  const std::string mixed = testing::TempDir("klt_sizes");
  ASSERT_TRUE(cv::imwrite(mixed + "/a.png", cv::Mat(40, 50, CV_8UC1, cv::Scalar(10))));
  ASSERT_TRUE(cv::imwrite(mixed + "/b.png", cv::Mat(41, 50, CV_8UC1, cv::Scalar(10))));
  Result<ImageSequence> sizes = ImageSequence::Open(mixed);
  ASSERT_TRUE(sizes.ok());
  TrackerSummary summary;
  const Result<Tracks> t = TrackSequence(&*sizes, TrackerOptions(), &summary);
  ASSERT_FALSE(t.ok());
  EXPECT_THAT(t.status().message(), ::testing::HasSubstr("b.png: the frame is 50x41, the first was 50x40"));

  const std::string broken = testing::TempDir("klt_broken");
  ASSERT_TRUE(cv::imwrite(broken + "/a.png", cv::Mat(40, 50, CV_8UC1, cv::Scalar(10))));
  { std::FILE* f = std::fopen((broken + "/b.png").c_str(), "w"); std::fputs("not a png", f); std::fclose(f); }
  Result<ImageSequence> unreadable = ImageSequence::Open(broken);
  ASSERT_TRUE(unreadable.ok());
  const Result<Tracks> u = TrackSequence(&*unreadable, TrackerOptions(), &summary);
  ASSERT_FALSE(u.ok());
  EXPECT_THAT(u.status().message(), ::testing::HasSubstr("b.png: cannot read the image"));

  const std::string single = testing::TempDir("klt_single");
  ASSERT_TRUE(cv::imwrite(single + "/a.png", cv::Mat(40, 50, CV_8UC1, cv::Scalar(10))));
  Result<ImageSequence> one = ImageSequence::Open(single);
  const Result<Tracks> o = TrackSequence(&*one, TrackerOptions(), &summary);
  ASSERT_FALSE(o.ok());
  EXPECT_THAT(o.status().message(), ::testing::HasSubstr("tracking needs at least 2"));

  TrackerOptions bad;
  bad.window_px = 20;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("window_px"));
}

}  // namespace
}  // namespace psfm::tracking
