// The command line as a function for tests that link psfm_cli (tests/apps,
// tests/tracking): exit code and what it printed.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "cli.h"

namespace psfm::testing {

struct CliOutput {
  int code;
  std::string out, err;
};

inline CliOutput RunCli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = cli::Run(args, out, err);
  return {code, out.str(), err.str()};
}

}  // namespace psfm::testing
