#include "psfm/io/json.h"

#include <cmath>

#include "support/test_support.h"

namespace psfm::io {
namespace {

TEST(Json, DumpAndParseRoundTrip) {
  Json j = Json::MakeObject();
  j["name"] = "house \"10\"\n";
  j["count"] = 672;
  j["fraction"] = 0.5767857142857142;
  j["tiny"] = 1e-300;
  j["flag"] = true;
  j["none"] = nullptr;
  j["list"].push_back(1);
  j["list"].push_back("two");
  j["nested"]["a"] = -3.25;
  for (int indent : {-1, 0, 2}) {
    Result<Json> back = Json::Parse(j.Dump(indent));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(*back, j) << j.Dump(indent);
  }
  EXPECT_EQ(j.as_object().front().first, "name");  // insertion order
}

TEST(Json, NonFiniteBecomesNull) {
  Json j = Json::MakeObject();
  j["nan"] = std::nan("");
  j["inf"] = HUGE_VAL;
  EXPECT_EQ(j.Dump(-1), "{\"nan\":null,\"inf\":null}");
}

TEST(Json, ParseErrorsNameTheLine) {
  Result<Json> r = Json::Parse("{\n\"a\": 1,\n\"b\": tru\n}", "r.json");
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), ::testing::HasSubstr("r.json:3:"));
  EXPECT_FALSE(Json::Parse("[1, 2").ok());
  EXPECT_FALSE(Json::Parse("\"abc").ok());
  EXPECT_FALSE(Json::Parse("{} x").ok());
  EXPECT_FALSE(Json::Parse(std::string(100000, '[')).ok());  // depth cap, no stack overflow
}

TEST(Json, AccessorsCheckTypes) {
  Json j = Json::MakeObject();
  j["a"] = 1;
  EXPECT_THROW(j.at("b"), UsageError);
  EXPECT_THROW(j.at("a").as_string(), UsageError);
  EXPECT_EQ(j.at("a").as_number(), 1.0);
  EXPECT_EQ(j.find("b"), nullptr);
}

}  // namespace
}  // namespace psfm::io
