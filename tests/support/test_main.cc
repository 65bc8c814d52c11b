// The one main of every test executable: reseeds psfm::testing::Rng() before
// each test so that a test's random draws do not depend on which tests ran before.
#include <gtest/gtest.h>

#include "support/test_support.h"

namespace {
class ReseedListener : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override {
    psfm::testing::Rng().seed(psfm::testing::TestSeed());
  }
};
}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new ReseedListener);
  return RUN_ALL_TESTS();
}
