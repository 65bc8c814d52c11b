#include <iostream>

#include <glog/logging.h>

#include "cli.h"

int main(int argc, char** argv) {
  // Ceres logs each rejected linear solve as a warning; the command line
  // reports what matters in its own words, so only errors get through.
  google::InitGoogleLogging(argv[0]);
  FLAGS_minloglevel = google::GLOG_ERROR;
  return psfm::cli::Main(argc, argv, std::cout, std::cerr);
}
