// report.json: what users script against (schema: docs/report.md). Fields are
// only ever added, never renamed or removed. Non-finite numbers become null.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/io/json.h"
#include "psfm/pipeline/reconstruct.h"

namespace psfm {

inline constexpr int kReportSchemaVersion = 1;

// The `input` object: what was read and what validation did to it.
io::Json MakeInputReport(const Tracks& tracks, const ValidationSummary& validation,
                         const std::string& source, const std::string& format);

// Warnings validation raises (frames too weak to resect, data dropped).
std::vector<Warning> ValidationWarnings(const ValidationSummary& validation);

io::Json ErrorStatsJson(const ErrorStats& stats);

// A matrix (or vector) as a flat array of its entries, row by row.
io::Json RowMajorJson(const MatX& M);

// The whole report: input, stages with their histories, final errors,
// the metric upgrade when one ran (with K, R, t per frame when `reconstruction`
// is given and metric), warnings (validation's first), total time.
io::Json MakeReport(const io::Json& input, const ValidationSummary& validation,
                    const ReconstructionSummary& summary,
                    const Reconstruction* reconstruction = nullptr);

}  // namespace psfm
