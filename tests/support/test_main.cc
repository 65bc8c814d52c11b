// The one main of every test executable: reseeds psfm::testing::Rng() before
// each test so that a test's random draws do not depend on which tests ran
// before, and tells ctest about skips (exit code kSkipped, registered as the
// tests' SKIP_RETURN_CODE): a file whose tests all passed but some skipped is
// reported as skipped, not as passed.
#include <gtest/gtest.h>

#include <iostream>

#include "support/test_support.h"

namespace {
constexpr int kSkipped = 77;

class ReseedListener : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override {
    psfm::testing::Rng().seed(psfm::testing::TestSeed());
  }
};
}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new ReseedListener);
  const int result = RUN_ALL_TESTS();
  const int skipped = ::testing::UnitTest::GetInstance()->skipped_test_count();
  if (result == 0 && skipped > 0) {
    std::cout << "[psfm] " << skipped << " test(s) skipped: exit " << kSkipped
              << " so that ctest reports this file as skipped\n";
    return kSkipped;
  }
  return result;
}
