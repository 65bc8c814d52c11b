#include "cli.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <sstream>
#include <thread>

#include "args.h"
#include "psfm/core/check.h"
#include "psfm/core/robust_loss.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/lens_format.h"
#include "psfm/io/colmap_format.h"
#include "psfm/io/json.h"
#include "psfm/io/psfm_format.h"
#include "psfm/io/text_input.h"
#include "psfm/synthetic/scenes.h"
#include "support/run_cli.h"
#include "support/test_support.h"

namespace psfm::cli {
namespace {

using ::testing::HasSubstr;

using Output = testing::CliOutput;
using testing::RunCli;

io::Json ReadJson(const std::string& path) {
  Result<std::string> text = io::ReadFileToString(path);
  EXPECT_TRUE(text.ok()) << text.status().ToString();
  Result<io::Json> json = io::Json::Parse(*text, path);
  EXPECT_TRUE(json.ok()) << json.status().ToString();
  return *json;
}

TEST(Cli, ReconstructsTheBundledSampleWithoutInput) {
  const std::string dir = testing::TempDir("out");
  const Output r = RunCli({"reconstruct", "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 frames"));
  const io::Json report = ReadJson(dir + "/report.json");
  // The fields docs/report.md promises.
  const io::Json& input = report.at("input");
  EXPECT_EQ(input.at("frames").as_number(), 3);
  EXPECT_EQ(input.at("tracks").as_number(), 717);
  EXPECT_EQ(input.at("observations").as_number(), 1675);
  EXPECT_NEAR(input.at("missing_fraction").as_number(), 1 - 1675.0 / (3 * 717), 1e-12);
  EXPECT_EQ(input.at("dropped_tracks").as_number(), 0);
  EXPECT_EQ(input.at("dropped_observations").as_number(), 0);
  // The default (auto) route on missing data: the incremental initialization,
  // then BA; the bilinear method is skipped, and the route says why.
  EXPECT_THAT(report.at("route").as_string(), HasSubstr("missing data"));
  EXPECT_THAT(report.at("route").as_string(), HasSubstr("the bilinear method is skipped"));
  ASSERT_EQ(report.at("stages").size(), 2u);
  const std::vector<std::string> names = {"initialization", "bundle_adjustment"};
  for (std::size_t k = 0; k < 2; ++k) {
    const io::Json& stage = report.at("stages")[k];
    for (const char* key : {"name", "method", "iterations", "termination", "time_s",
                            "normalized_cost_px", "mean_error_px", "max_error_px", "history"}) {
      EXPECT_TRUE(stage.contains(key)) << key;
    }
    EXPECT_EQ(stage.at("name").as_string(), names[k]);
    ASSERT_GE(stage.at("history").size(), 1u);
    for (const char* key : {"iteration", "cost", "normalized_cost_px", "mean_error_px",
                            "max_error_px", "time_s"}) {
      EXPECT_TRUE(stage.at("history")[0].contains(key)) << key;
    }
  }
  EXPECT_EQ(report.at("stages")[1].at("method").as_string(), "ortho");
  for (const char* key : {"normalized_cost_px", "mean_error_px", "max_error_px"}) {
    ASSERT_TRUE(report.at("final").at(key).is_number()) << key;
  }
  // Oxford's own reconstruction of Merton I has normalized cost 0.1185 px.
  EXPECT_LE(report.at("final").at("normalized_cost_px").as_number(), 0.1185);
  EXPECT_TRUE(report.at("warnings").is_array());
  EXPECT_TRUE(report.at("total_time_s").is_number());

  Result<Cameras> cameras = io::ReadCameras(dir + "/cameras.txt");
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  EXPECT_EQ(cameras->size(), 3u);
  EXPECT_TRUE(testing::PathExists(dir + "/points.ply"));
  // The pictures: a convergence curve per stage (solid cost, dashed mean),
  // the visibility matrix, the residual histogram.
  for (const char* picture : {"convergence.svg", "visibility.svg", "residuals.svg"}) {
    Result<std::string> svg = io::ReadFileToString(dir + "/" + picture);
    ASSERT_TRUE(svg.ok()) << picture;
    EXPECT_THAT(*svg, HasSubstr("</svg>")) << picture;
    EXPECT_THAT(r.out, HasSubstr(picture));
  }
  const std::string convergence = *io::ReadFileToString(dir + "/convergence.svg");
  for (const char* stage : {"initialization (incremental)", "bundle_adjustment (ortho)"}) {
    EXPECT_THAT(convergence, HasSubstr(stage));
  }
  EXPECT_THAT(*io::ReadFileToString(dir + "/visibility.svg"), HasSubstr("3 frames x 717 tracks"));
  EXPECT_THAT(*io::ReadFileToString(dir + "/residuals.svg"), HasSubstr("1675 observations"));
  // Not a terminal: no live line (no carriage returns) in the output.
  EXPECT_EQ(r.out.find('\r'), std::string::npos);
}

TEST(Cli, AffineMethodSaysWhatItDidWithMissingData) {
  const std::string dir = testing::TempDir("out");
  const Output r = RunCli({"reconstruct", "--quiet", "--method", "affine", "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const io::Json report = ReadJson(dir + "/report.json");
  ASSERT_EQ(report.at("stages").size(), 1u);
  EXPECT_EQ(report.at("stages")[0].at("method").as_string(), "affine");
  // Merton I has 22 % missing data: the affine method says what it did.
  bool warned = false;
  for (const io::Json& w : report.at("warnings").as_array()) warned |= w.at("code").as_string() == "missing_data";
  EXPECT_TRUE(warned);
}

TEST(Cli, BundleAdjustmentOptionsAreCheckedByName) {
  const std::string dir = testing::TempDir("out");
  Output r = RunCli({"reconstruct", "--quiet", "--gauge", "sideways", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--gauge must be ortho, free, normalized or parfree"));
  r = RunCli({"reconstruct", "--quiet", "--loss", "l1", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--loss"));
  r = RunCli({"reconstruct", "--quiet", "--loss-scale", "nan", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  r = RunCli({"reconstruct", "--quiet", "--linear-solver", "magic", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--linear-solver"));
  r = RunCli({"reconstruct", "--quiet", "--preconditioner", "ilu", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--preconditioner must be gauge_coarse, jacobi or schur_jacobi"));
  // The report names the solver that ran, psfm's loop or Ceres'.
  for (const char* preconditioner : {"gauge_coarse", "jacobi"}) {
    r = RunCli({"reconstruct", "--quiet", "--method", "ba", "--linear-solver", "iterative_schur",
                "--preconditioner", preconditioner, "--out", dir});
    ASSERT_EQ(r.code, kExitOk) << preconditioner << ": " << r.err;
    const io::Json report = ReadJson(dir + "/report.json");
    ASSERT_EQ(report.at("stages").size(), 2u);
    EXPECT_EQ(report.at("stages")[1].at("solver").as_string(),
              std::string("iterative_schur, ") + preconditioner);
  }
  for (const char* gauge : {"free", "normalized", "parfree"}) {
    r = RunCli({"reconstruct", "--quiet", "--method", "ba", "--gauge", gauge, "--loss", "huber",
                "--loss-scale", "2", "--out", dir});
    ASSERT_EQ(r.code, kExitOk) << gauge << ": " << r.err;
    const io::Json report = ReadJson(dir + "/report.json");
    ASSERT_EQ(report.at("stages").size(), 2u);
    EXPECT_EQ(report.at("stages")[1].at("method").as_string(), gauge);
  }
}

TEST(Cli, ReportOptionMovesTheReport) {
  const std::string dir = testing::TempDir("out");
  const Output r = RunCli({"reconstruct", "--quiet", "--out", dir, "--report", dir + "/r.json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_TRUE(testing::PathExists(dir + "/r.json"));
  EXPECT_FALSE(testing::PathExists(dir + "/report.json"));
}

TEST(Cli, VerbosePrintsIterations) {
  const std::string dir = testing::TempDir("out");
  const Output r = RunCli({"reconstruct", "--verbose", "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("iter"));
}

// Ctrl-C: SIGINT while a long stage runs stops it at its next iteration;
// every output is written, the report warns, and the exit code is 0. The
// signal is sent once psfm's handler is in place (before it, this test's own
// handler swallows it, and the run would not stop: a failure, not a crash).
TEST(Cli, InterruptStopsTheRunningStageAndWritesEverything) {
  const std::string dir = testing::TempDir("interrupt");
  RingSceneOptions ring;
  ring.num_frames = 60;
  ring.num_tracks = 600;
  const SyntheticScene scene = MakeRingScene(ring, 3);
  const std::string input = dir + "/ring.psfm";
  ASSERT_TRUE(io::WritePsfm(input, scene.tracks).ok());
  struct sigaction ignore {}, before {};
  ignore.sa_handler = [](int) {};
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGINT, &ignore, &before);
  std::atomic<bool> done{false};
  std::thread interrupter([&] {
    for (;;) {
      struct sigaction current {};
      sigaction(SIGINT, nullptr, &current);
      if (current.sa_handler != ignore.sa_handler || done.load()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (!done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      std::raise(SIGINT);
    }
  });
  // Without the interrupt: a million bilinear iterations, far beyond this
  // test's time.
  const Output r = RunCli({"reconstruct", input, "--method", "bilinear", "--iterations",
                           "1000000", "--out", dir});
  done.store(true);
  interrupter.join();
  sigaction(SIGINT, &before, nullptr);
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const io::Json report = ReadJson(dir + "/report.json");
  const io::Json& stages = report.at("stages");
  ASSERT_GE(stages.size(), 1u);
  EXPECT_EQ(stages[stages.size() - 1].at("termination").as_string(), "user_stopped");
  EXPECT_LT(stages[stages.size() - 1].at("iterations").as_number(), 1000000);
  bool warned = false;
  for (const io::Json& w : report.at("warnings").as_array()) {
    warned = warned || w.at("code").as_string() == "interrupted";
  }
  EXPECT_TRUE(warned);
  for (const char* file : {"cameras.txt", "points.ply", "convergence.svg"}) {
    EXPECT_TRUE(testing::PathExists(dir + "/" + file)) << file;
  }
}

// --remove-outliers: report.json's outliers and outliers.txt name what went,
// by the input's labels, and the residuals picture counts only what stayed.
TEST(Cli, RemoveOutliersReportsAndListsWhatItRemoved) {
  const std::string dir = testing::TempDir("remove_outliers");
  RingSceneOptions ring;
  ring.num_frames = 20;
  ring.num_tracks = 300;
  ring.visible_fraction = 0.3;
  ring.outlier_fraction = 0.1;
  ring.outlier_px = 40;
  const SyntheticScene scene = MakeRingScene(ring, 4);
  const std::string input = dir + "/ring.psfm";
  ASSERT_TRUE(io::WritePsfm(input, scene.tracks).ok());
  const Output r = RunCli({"reconstruct", input, "--remove-outliers", "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("outlier observations removed"));
  EXPECT_THAT(r.out, HasSubstr(dir + "/outliers.txt"));
  const io::Json report = ReadJson(dir + "/report.json");
  const io::Json& outliers = report.at("outliers");
  const double removed = outliers.at("observations_removed").as_number() +
                         outliers.at("observations_orphaned").as_number();
  const double truth = static_cast<double>(scene.outliers.size());
  EXPECT_GE(removed, truth);
  EXPECT_LE(removed, truth + 0.01 * static_cast<double>(scene.tracks.num_observations()));
  EXPECT_GT(outliers.at("threshold_px").as_number(), 0.0);
  EXPECT_EQ(report.at("final").at("observations").as_number(),
            static_cast<double>(scene.tracks.num_observations()) - removed);
  EXPECT_EQ(report.at("stages")[report.at("stages").size() - 1].at("name").as_string(),
            "inlier_refinement");
  // One line per removed observation: FRAME_LABEL TRACK_LABEL X Y, all of them
  // observations of the input.
  const std::string listed = *io::ReadFileToString(dir + "/outliers.txt");
  std::istringstream lines(listed);
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    long long frame = -1, track = -1;
    double x = 0, y = 0;
    ASSERT_TRUE(fields >> frame >> track >> x >> y) << line;
    const Observation* o = scene.tracks.Find(static_cast<FrameIndex>(frame), static_cast<TrackIndex>(track));
    ASSERT_NE(o, nullptr) << line;
    EXPECT_EQ(o->x, x);
    ++count;
  }
  EXPECT_EQ(count, removed);
  EXPECT_THAT(*io::ReadFileToString(dir + "/residuals.svg"),
              HasSubstr(std::to_string(static_cast<long long>(report.at("final").at("observations").as_number())) +
                        " observations"));
}

// A frame that sees almost nothing does not stop the rest: reconstruct drops
// it, names it in a warning, and writes no NaN anywhere.
TEST(Cli, DistortionFitsLensesAndWritesThem) {
  // The bundled sample (Merton I) with one lens for its three frames: a lower
  // cost, distortion.txt, report.json's distortion, distortion.svg.
  const std::string dir = testing::TempDir("distortion");
  const Output r = RunCli({"reconstruct", "--distortion", "shared", "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr(dir + "/distortion.txt"));
  EXPECT_THAT(r.out, HasSubstr(dir + "/distortion.svg"));
  const io::Json report = ReadJson(dir + "/report.json");
  // Measured: 0.112701 px against 0.118450 without a lens.
  EXPECT_LT(report.at("final").at("normalized_cost_px").as_number(), 0.1135);
  const io::Json& d = report.at("distortion");
  EXPECT_EQ(d.at("model").as_string(), "shared");
  EXPECT_FALSE(d.at("from_input").as_bool());
  ASSERT_EQ(d.at("frames").size(), 3u);
  const double k1 = d.at("frames")[0].at("k1").as_number();
  EXPECT_LT(k1, 0.0);
  EXPECT_EQ(d.at("frames")[2].at("k1").as_number(), k1);
  EXPECT_EQ(d.at("frames")[0].at("k1_start").as_number(), 0.0);
  Result<std::vector<io::LensEntry>> lenses = io::ReadLenses(dir + "/distortion.txt");
  ASSERT_TRUE(lenses.ok()) << lenses.status().ToString();
  ASSERT_EQ(lenses->size(), 3u);
  EXPECT_EQ((*lenses)[1].lens.k1, k1);
  EXPECT_THAT(report.at("route").as_string(), HasSubstr("radial distortion shared by every frame"));
  EXPECT_THAT(*io::ReadFileToString(dir + "/distortion.svg"), HasSubstr("with the lenses"));

  // Without --distortion the sample has no lens: no distortion output.
  const std::string plain = testing::TempDir("no_distortion");
  ASSERT_EQ(RunCli({"reconstruct", "--out", plain}).code, kExitOk);
  EXPECT_FALSE(testing::PathExists(plain + "/distortion.txt"));
  EXPECT_FALSE(ReadJson(plain + "/report.json").contains("distortion"));

  const Output bad = RunCli({"reconstruct", "--distortion", "fisheye", "--out", dir});
  EXPECT_EQ(bad.code, kExitUsage);
  EXPECT_THAT(bad.err, HasSubstr("unknown distortion 'fisheye'"));
}

TEST(Cli, AFrameThatSeesAlmostNothingIsDroppedWithAWarning) {
  const std::string dir = testing::TempDir("weak_frame");
  const SyntheticScene scene = MakeMahamudScene({}, 6);
  std::vector<Observation> observations;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.frame == 4 && o.track >= 3) continue;  // frame 4 sees 3 tracks
    observations.push_back(o);
  }
  const Tracks tracks(scene.tracks.num_frames(), scene.tracks.num_tracks(), observations);
  const std::string input = dir + "/weak.psfm";
  ASSERT_TRUE(io::WritePsfm(input, tracks).ok());
  const Output r = RunCli({"reconstruct", input, "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const io::Json report = ReadJson(dir + "/report.json");
  bool warned = false;
  for (const io::Json& w : report.at("warnings").as_array()) {
    if (w.at("code").as_string() == "dropped_frames") {
      warned = true;
      EXPECT_THAT(w.at("message").as_string(), HasSubstr("frame(s) 4 saw too few tracks"));
    }
  }
  EXPECT_TRUE(warned);
  EXPECT_EQ(report.at("input").at("dropped_frames").as_number(), 1);
  const Result<Cameras> cameras = io::ReadCameras(dir + "/cameras.txt");
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();  // refuses non-finite values
  EXPECT_EQ(cameras->size(), static_cast<std::size_t>(scene.tracks.num_frames() - 1));
  for (const char* file : {"report.json", "points.ply", "cameras.txt"}) {
    const std::string text = *io::ReadFileToString(dir + "/" + file);
    EXPECT_EQ(text.find("nan"), std::string::npos) << file;
  }
}

// The end-to-end route a user takes: metric upgrade, evaluation against the
// bundled Oxford cameras, and a COLMAP model that psfm's own reader opens.
TEST(Cli, MetricGroundTruthAndColmapExport) {
  const std::string dir = testing::TempDir("out");
  const std::string cameras = testing::BundledDataPath("oxford_merton1/merton1_cameras.txt");
  const Output r = RunCli({"reconstruct", "--metric", "--image-size", "1024x768", "--ground-truth",
                           cameras, "--colmap", dir + "/colmap", "--out", dir});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const io::Json report = ReadJson(dir + "/report.json");
  const io::Json& metric = report.at("metric");
  ASSERT_TRUE(metric.at("success").as_bool()) << metric.at("message").as_string();
  ASSERT_EQ(metric.at("frames").size(), 3u);
  EXPECT_EQ(metric.at("frames")[0].at("K").size(), 9u);
  EXPECT_EQ(metric.at("frames")[0].at("R").size(), 9u);
  EXPECT_EQ(metric.at("frames")[0].at("t").size(), 3u);
  const io::Json& stages = report.at("stages");
  EXPECT_EQ(stages[stages.size() - 1].at("name").as_string(), "metric_upgrade");
  const io::Json& truth = report.at("ground_truth");
  EXPECT_EQ(truth.at("alignment").as_string(), "similarity");
  EXPECT_EQ(truth.at("cameras_compared").as_number(), 3);
  // Merton I's metric centres land within a few % of the scene's size (the
  // goal, 3 %, is measured with the true points in tests/metric).
  EXPECT_LT(truth.at("camera_centre_error_rel").as_number(), 0.03);
  EXPECT_THAT(r.out, HasSubstr("ground truth (similarity alignment"));
  EXPECT_THAT(*io::ReadFileToString(dir + "/points.ply"), HasSubstr("comment metric reconstruction"));
  Result<RawTracks> colmap = io::ReadColmap(dir + "/colmap");
  ASSERT_TRUE(colmap.ok()) << colmap.status().ToString();
  EXPECT_EQ(colmap->frames.size(), 3u);
  EXPECT_EQ(colmap->observations.size(), 1675u);
  EXPECT_TRUE(colmap->ground_truth.has_cameras());

  // Without --metric: a projective alignment, far tighter.
  const Output p = RunCli({"reconstruct", "--ground-truth", cameras, "--out", dir + "/p"});
  ASSERT_EQ(p.code, kExitOk) << p.err;
  const io::Json projective = ReadJson(dir + "/p/report.json").at("ground_truth");
  EXPECT_EQ(projective.at("alignment").as_string(), "projective");
  EXPECT_LT(projective.at("camera_centre_error_rel").as_number(), 0.005);
}

// Issue 7's goals on the house, as a user gets them: centres within 5 % and
// points within 3 % of the scene's size after the similarity alignment. The
// house's truth is left-handed; without its points the tracks triangulated
// with the true cameras tell, so the centre error is the same either way.
TEST(Cli, HouseMetricUpgradeMeetsTheGoals) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  PSFM_REQUIRE_SHARED_DATA("oxford_house/raw/3D/house.p3d");
  const std::string dir = testing::TempDir("house_metric");
  const std::string input = testing::SharedDataPath("oxford_house/house.measurements.txt");
  const std::string cameras = testing::SharedDataPath("oxford_house/house_cameras.txt");
  const Output r = RunCli({"reconstruct", input, "--metric", "--image-size", "768x576",
                           "--ground-truth", cameras, "--ground-truth-points",
                           testing::SharedDataPath("oxford_house/raw/3D/house.p3d"), "--out",
                           dir + "/with", "--quiet"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const io::Json report = ReadJson(dir + "/with/report.json");
  EXPECT_EQ(report.at("metric").at("loss").as_string(), "huber");
  EXPECT_GT(report.at("metric").at("loss_scale_px").as_number(), 0.3);
  const io::Json& truth = report.at("ground_truth");
  EXPECT_TRUE(truth.at("truth_mirrored").as_bool());
  EXPECT_LE(truth.at("camera_centre_error_rel").as_number(), 0.05);  // measured 0.0463
  EXPECT_LE(truth.at("point_error_rel").as_number(), 0.03);          // measured 0.0256

  const Output q = RunCli({"reconstruct", input, "--metric", "--image-size", "768x576",
                           "--ground-truth", cameras, "--out", dir + "/without", "--quiet"});
  ASSERT_EQ(q.code, kExitOk) << q.err;
  const io::Json without = ReadJson(dir + "/without/report.json");
  const io::Json& alone = without.at("ground_truth");
  EXPECT_TRUE(alone.at("truth_mirrored").as_bool());
  EXPECT_EQ(alone.at("camera_centre_error_rel").as_number(), truth.at("camera_centre_error_rel").as_number());
}

TEST(Cli, GroundTruthFilesAreCheckedBeforeAnythingRuns) {
  const std::string dir = testing::TempDir("out");
  ASSERT_TRUE(io::WriteStringToFile(dir + "/two.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n"
                                                       "1 0 0 1\n0 1 0 0\n0 0 1 0\n").ok());
  Output r = RunCli({"reconstruct", "--ground-truth", dir + "/two.txt", "--out", dir});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr("two.txt: 2 cameras for an input of 3 frames"));
  EXPECT_FALSE(testing::PathExists(dir + "/report.json"));
  r = RunCli({"reconstruct", "--ground-truth-points", dir + "/two.txt", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  r = RunCli({"reconstruct", "--image-size", "1024by768", "--out", dir});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--image-size must be WxH"));
}

TEST(Cli, InfoPrintsCountsAndJson) {
  const std::string sample = DefaultSamplePath();
  Output r = RunCli({"info", sample});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("frames        3"));
  EXPECT_THAT(r.out, HasSubstr("observations  1675"));
  EXPECT_THAT(r.out, HasSubstr("track lengths"));
  r = RunCli({"info", sample, "--json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  Result<io::Json> json = io::Json::Parse(r.out);
  ASSERT_TRUE(json.ok()) << json.status().ToString();
  EXPECT_EQ(json->at("tracks").as_number(), 717);
  EXPECT_EQ(json->at("format").as_string(), "matrix");
}

TEST(Cli, BadInputExitsOneNamingFileAndLine) {
  const std::string dir = testing::TempDir("bad");
  const std::string path = dir + "/bad.txt";
  ASSERT_TRUE(io::WriteStringToFile(path, "2 3\n1 2 3\n4 5 6\n7 8 x\n9 10 11\n").ok());
  Output r = RunCli({"info", path, "--format", "matrix"});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr(path + ":4:"));
  r = RunCli({"reconstruct", path, "--format", "matrix", "--out", dir});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr(path + ":4:"));
  r = RunCli({"info", dir + "/absent.txt"});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr("absent.txt"));
}

TEST(Cli, MissingDataBeyondTheAffineMethodFailsWithAPointer) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  const std::string dir = testing::TempDir("house");
  const Output r = RunCli({"reconstruct", testing::SharedDataPath("oxford_house/house.measurements.txt"),
                           "--method", "affine", "--out", dir});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr("--method auto or bilinear"));
  // The report still says what happened.
  const io::Json report = ReadJson(dir + "/report.json");
  EXPECT_FALSE(report.at("success").as_bool());
  EXPECT_EQ(report.at("stages")[0].at("termination").as_string(), "failed");
}

TEST(Cli, FactorizationMethodsOnCompleteTracks) {
  PSFM_REQUIRE_SHARED_DATA("hopkins155/cars1_g1.measurements.txt");
  const std::string input = testing::SharedDataPath("hopkins155/cars1_g1.measurements.txt");
  for (const char* method : {"sturm-triggs", "factorization"}) {
    for (const char* depths : {"unit", "epipolar"}) {
      const std::string dir = testing::TempDir(std::string(method) + depths);
      const Output r = RunCli({"reconstruct", input, "--method", method, "--initial-depths", depths,
                               "--iterations", "40", "--out", dir});
      ASSERT_EQ(r.code, kExitOk) << r.err;
      const io::Json report = ReadJson(dir + "/report.json");
      const io::Json& stage = report.at("stages")[0];
      EXPECT_EQ(stage.at("name").as_string(), "factorization");
      EXPECT_EQ(stage.at("method").as_string(), method);
      EXPECT_EQ(stage.at("iterations").as_number(), 40);
      EXPECT_EQ(stage.at("history").size(), 41u);
      EXPECT_TRUE(stage.at("history")[40].at("mean_error_px").is_number());
      // Measured after 40 iterations: 1.12 (sturm-triggs) and 1.11 px (factorization) from
      // unit depths; from epipolar depths 5.47 and 1.12 px (the epipolar start is poor on
      // this video sequence: docs/factorization.md).
      EXPECT_LT(report.at("final").at("mean_error_px").as_number(),
                std::string(depths) == "unit" ? 1.2 : 6.0);
    }
  }
}

TEST(Cli, FactorizationMethodsRefuseMissingData) {
  const std::string dir = testing::TempDir("out");
  const Output r = RunCli({"reconstruct", "--method", "factorization", "--out", dir});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr("need every track in every frame"));
  EXPECT_THAT(r.err, HasSubstr("--method bilinear"));
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCli({"reconstruct", "--initial-depths", "given"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--initial-depths", "random"}).code, kExitUsage);
  EXPECT_EQ(RunCli({}).code, kExitUsage);
  EXPECT_EQ(RunCli({"frobnicate"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--bogus"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--method", "magic"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--threads", "two"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--quiet", "--verbose"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--metric", "--metric-loss", "l1"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"reconstruct", "--metric", "--metric-loss-scale", "-1"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"info"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"info", "x", "--format", "nope"}).code, kExitUsage);
  const Output help = RunCli({"reconstruct", "--help"});
  EXPECT_EQ(help.code, kExitOk);
  EXPECT_THAT(help.out, HasSubstr("--method"));
}

TEST(Cli, HelpTextsMarkTheDefaultTheOptionsHave) {
  EXPECT_EQ(ChoicesHelp({"a", "b", "c"}, "b", {{"a", "first"}, {"b", "why", ": "}}),
            "b (default: why), a (first) or c");
  EXPECT_EQ(EnumChoicesHelp(RobustLoss::kHuber), "huber (default), none or cauchy");
  EXPECT_THROW(ChoicesHelp({"a"}, "a", {{"z", "not a choice"}}), UsageError);
  EXPECT_THROW(ChoicesHelp({"a"}, "z"), UsageError);
  // The same text as when the defaults were typed into it.
  const Output help = RunCli({"reconstruct", "--help"});
  EXPECT_THAT(help.out, HasSubstr("ortho (default, Bartoli's minimal parameters), free, "
                                  "normalized or parfree"));
  EXPECT_THAT(help.out, HasSubstr("scale of the robust loss, pixels of reprojection error "
                                  "(default 1)"));
  EXPECT_THAT(help.out, HasSubstr("(default 0: 4 times the noise level estimated from the "
                                  "errors, at least 1 px)"));
  EXPECT_THAT(help.out, HasSubstr("frames per segment of --init sequential (default 0: the "
                                  "tracks' median length, 8 to 20)"));
  EXPECT_THAT(help.out, HasSubstr("output folder (default ./psfm-out)"));
}

}  // namespace
}  // namespace psfm::cli
