#include <cstring>
#include <iostream>

#include <glog/logging.h>

#include "cli.h"

int main(int argc, char** argv) {
  // Ceres logs each rejected linear solve as a warning; the command line
  // reports what matters in its own words, so only errors get through, and
  // with --quiet not even Ceres' errors (a failed evaluation inside a solve
  // that psfm handles and reports is not the user's error).
  google::InitGoogleLogging(argv[0]);
  FLAGS_minloglevel = google::GLOG_ERROR;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quiet") == 0) FLAGS_minloglevel = google::GLOG_FATAL;
  }
  return psfm::cli::Main(argc, argv, std::cout, std::cerr);
}
