#include "cli.h"

namespace psfm::cli {

int Main(int argc, char** argv, std::ostream& out, std::ostream& err) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return Run(args, out, err);
}

int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  (void)args;
  (void)out;
  err << "usage: psfm <info|reconstruct> ...\n";
  return kExitUsage;
}

}  // namespace psfm::cli
