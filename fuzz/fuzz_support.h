// What every fuzz target shares: the input as text, split into the files of a
// multi-file format, and the check that whatever a reader accepts also goes
// through validation without trouble (validation is what a reader's output
// meets next in psfm reconstruct).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/validation.h"

namespace psfm::fuzz {

inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

// The files of a multi-file input, separated by a line "@@@" (seeds are written
// that way, so the mutations keep the structure most of the time).
inline std::vector<std::string_view> SplitFiles(std::string_view text) {
  static constexpr std::string_view kSeparator = "\n@@@\n";
  std::vector<std::string_view> files;
  for (;;) {
    const std::size_t at = text.find(kSeparator);
    if (at == std::string_view::npos) break;
    files.push_back(text.substr(0, at));
    text.remove_prefix(at + kSeparator.size());
  }
  files.push_back(text);
  return files;
}

// Validation under both policies: rejecting must fail cleanly, dropping must
// keep the counts consistent with what it was given.
inline void ValidateBothWays(const Result<RawTracks>& raw) {
  if (!raw.ok()) return;
  for (const auto policy : {ValidationOptions::Policy::kReject, ValidationOptions::Policy::kDrop}) {
    ValidationOptions options;
    options.nonfinite = policy;
    options.duplicates = policy;
    options.drop_weak_frames = policy == ValidationOptions::Policy::kDrop;
    ValidationSummary summary;
    const Result<Tracks> tracks = ValidateTracks(*raw, options, &summary);
    if (tracks.ok() && tracks->num_observations() + summary.dropped_observations !=
                           static_cast<std::int64_t>(raw->observations.size())) {
      __builtin_trap();  // an observation lost without being counted
    }
  }
}

}  // namespace psfm::fuzz
