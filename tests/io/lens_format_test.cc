// distortion.txt: round trip to the last bit, comments, and malformed files
// named by file and line.
#include "psfm/io/lens_format.h"

#include <cmath>

#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::testing::HasSubstr;

TEST(LensFormat, RoundTripsBitForBit) {
  std::vector<LensEntry> lenses(3);
  for (int f = 0; f < 3; ++f) {
    lenses[f].frame = 100 + f;
    lenses[f].lens.centre = Vec2(319.5 + f / 3.0, 239.5 - 1e-7 * f);
    lenses[f].lens.unit = 400.0 + f;
    lenses[f].lens.k1 = -0.1 / (f + 3);
    lenses[f].lens.k2 = 1e-20 * f;
  }
  const std::string text = FormatLenses(lenses, "two\nlines");
  EXPECT_EQ(text.rfind("# two\n# lines\n", 0), 0u);
  Result<std::vector<LensEntry>> back = ParseLenses(text, "d.txt");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->size(), 3u);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ((*back)[f].frame, lenses[f].frame);
    EXPECT_EQ((*back)[f].lens.centre, lenses[f].lens.centre);
    EXPECT_EQ((*back)[f].lens.unit, lenses[f].lens.unit);
    EXPECT_EQ((*back)[f].lens.k1, lenses[f].lens.k1);
    EXPECT_EQ((*back)[f].lens.k2, lenses[f].lens.k2);
  }
}

TEST(LensFormat, MalformedFilesNameFileAndLine) {
  auto fails = [](const std::string& text, const std::string& what, int line) {
    const Result<std::vector<LensEntry>> r = ParseLenses(text, "d.txt");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().code(), Status::Code::kInvalidInput);
    EXPECT_THAT(r.status().message(),
                HasSubstr(line > 0 ? "d.txt:" + std::to_string(line) + ":" : "d.txt: "));
    EXPECT_THAT(r.status().message(), HasSubstr(what));
  };
  fails("", "no lens", 0);
  fails("# only a comment\n", "no lens", 1);
  fails("0 1 2 3 4\n", "found 5 fields", 1);
  fails("0 1 2 3 4 5\nx 1 2 3 4 5\n", "not an integer", 2);
  fails("0 1 2 3 nan 5\n", "value 5 is not a finite number", 1);
  fails("0 1 2 0 4 5\n", "unit must be > 0", 1);
  fails("0 1 2 -3 4 5  # a comment\n", "unit must be > 0", 1);
}

}  // namespace
}  // namespace psfm::io
