// The psfm command line as functions: each subcommand takes its arguments and
// the streams to write to and returns the exit code, so tests drive it directly.
//   0 done; 1 bad input or failed reconstruction (stderr says why); 2 usage.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace psfm::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

int Main(int argc, char** argv, std::ostream& out, std::ostream& err);
int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

int RunInfo(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int RunReconstruct(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
// Image sequence -> tracks (track_command.cc; needs the OpenCV front end).
int RunTrack(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

// The bundled sample `psfm reconstruct` runs on without INPUT.
std::string DefaultSamplePath();

}  // namespace psfm::cli
