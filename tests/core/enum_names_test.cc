// Every option enum's table (core/enum_names.h): names unique and non-empty,
// each value once, and the library's ToString / Parse functions agree with it.
#include "psfm/core/enum_names.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/core/iteration.h"
#include "psfm/core/lens.h"
#include "psfm/core/robust_loss.h"
#include "psfm/core/status.h"
#include "psfm/eval/ground_truth.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/io/colmap_database.h"
#include "psfm/io/track_io.h"
#include "psfm/metric/self_calibration.h"
#include "psfm/motion/turntable.h"

namespace psfm {
namespace {

template <typename E>
void ExpectAConsistentTable() {
  std::set<std::string> names;
  std::set<int> values;
  for (const EnumName<E>& n : EnumTraits<E>::kNames) {
    EXPECT_FALSE(std::string(n.name).empty());
    EXPECT_TRUE(names.insert(n.name).second) << "repeated name " << n.name;
    EXPECT_TRUE(values.insert(static_cast<int>(n.value)).second) << "repeated value of " << n.name;
    E parsed{};
    ASSERT_TRUE(ParseEnumName(n.name, &parsed)) << n.name;
    EXPECT_EQ(parsed, n.value);
    EXPECT_STREQ(EnumToName(n.value), n.name);
  }
  E untouched = EnumTraits<E>::kNames[0].value;
  EXPECT_FALSE(ParseEnumName("no such name", &untouched));
  EXPECT_EQ(untouched, EnumTraits<E>::kNames[0].value);
}

TEST(EnumNames, EveryTableIsConsistent) {
  ExpectAConsistentTable<Gauge>();
  ExpectAConsistentTable<BundleLinearSolver>();
  ExpectAConsistentTable<IterativePreconditioner>();
  ExpectAConsistentTable<OrthoChart>();
  ExpectAConsistentTable<InitialDepths>();
  ExpectAConsistentTable<FocalLengthModel>();
  ExpectAConsistentTable<GroundTruthAlignment>();
  ExpectAConsistentTable<MotionModel>();
  ExpectAConsistentTable<DistortionModel>();
  ExpectAConsistentTable<Termination>();
  ExpectAConsistentTable<RobustLoss>();
  ExpectAConsistentTable<Status::Code>();
  ExpectAConsistentTable<io::TrackFormat>();
  ExpectAConsistentTable<io::ColmapDatabaseOptions::Matches>();
  ExpectAConsistentTable<io::ColmapDatabaseOptions::Conflicts>();
}

// The library's own functions are the table's.
TEST(EnumNames, ToStringAndParseAreTheTables) {
  for (const auto& n : EnumTraits<Gauge>::kNames) {
    EXPECT_STREQ(ToString(n.value), n.name);
    Gauge g{};
    EXPECT_TRUE(ParseGauge(n.name, &g));
    EXPECT_EQ(g, n.value);
  }
  for (const auto& n : EnumTraits<io::TrackFormat>::kNames) {
    io::TrackFormat f{};
    EXPECT_TRUE(io::ParseTrackFormat(n.name, &f));
    EXPECT_STREQ(io::ToString(f), n.name);
  }
  EXPECT_STREQ(ToString(static_cast<Gauge>(99)), "unknown");
}

TEST(EnumNames, JoinAlternatives) {
  EXPECT_EQ(JoinAlternatives({}), "");
  EXPECT_EQ(JoinAlternatives({"a"}), "a");
  EXPECT_EQ(JoinAlternatives({"a", "b"}), "a or b");
  EXPECT_EQ(JoinAlternatives({"a", "b", "c"}), "a, b or c");
  EXPECT_EQ(JoinAlternatives({"a", "b", "c"}, ", "), "a, b, c");
  EXPECT_EQ(JoinAlternatives(EnumNames<RobustLoss>()), "none, huber or cauchy");
}

}  // namespace
}  // namespace psfm
