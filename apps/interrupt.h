// Ctrl-C for `psfm reconstruct`: the first SIGINT asks the running stage to
// stop at its next iteration (it keeps its best iterate, every output is
// written, the report warns); a second one ends the process at once, as
// usual.
#pragma once

namespace psfm::cli {

// Installs the handler for its lifetime and restores the previous one after.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  // Whether SIGINT arrived since construction.
  bool requested() const;
};

}  // namespace psfm::cli
