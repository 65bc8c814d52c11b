// Line-oriented parsing shared by the text readers: whole-file reads with a size
// cap, a cursor over lines with 1-based numbers, and locale-independent number
// parsing that never throws. Every reader builds its error messages with
// LocatedMessage(path, line, what) so that they all look alike.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "psfm/core/status.h"

namespace psfm::io {

// Files larger than this are refused rather than read (16 GiB).
inline constexpr std::uint64_t kMaxInputBytes = std::uint64_t{16} << 30;

Result<std::string> ReadFileToString(const std::string& path);
// The file read whole and handed to `parse(text, path)`, a ParseX(text,
// source) of the readers: how every ReadX reads its format.
template <typename Parse>
auto ReadAndParse(const std::string& path, Parse parse)
    -> decltype(parse(std::string_view(), path)) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return parse(*text, path);
}

// The first `bytes` bytes (fewer when the file is shorter).
Result<std::string> ReadFilePrefix(const std::string& path, std::size_t bytes);
Status WriteStringToFile(const std::string& path, const std::string& contents);
bool FileExists(const std::string& path);

// Splits a buffer into lines ('\n', '\r\n' or '\r'), numbering them from 1.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  // The next line, or false at the end.
  bool Next(std::string_view* line);
  // Like Next, but skips lines that are blank or start (after blanks) with '#'.
  bool NextContent(std::string_view* line);
  // Number of the line last returned.
  long long line_number() const { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  long long line_ = 0;
};

std::string_view Trim(std::string_view s);
bool IsBlankOrComment(std::string_view line);
// Splits on blanks (spaces, tabs) and, if `commas`, on commas.
std::vector<std::string_view> SplitFields(std::string_view line, bool commas = false);

// Whole-token parses: false on trailing garbage, overflow or an empty token.
// ParseDouble accepts "nan", "inf" (any case, optional sign).
bool ParseDouble(std::string_view token, double* value);
bool ParseInt64(std::string_view token, std::int64_t* value);
bool ParseInt(std::string_view token, int* value);

// fields[1 .. count] as finite numbers into values[0 .. count-1]; else
// InvalidInput at source:line, "value K is not a finite number: 'x'", K the
// value's number counting from first_number.
Status ParseFiniteValues(const std::vector<std::string_view>& fields, int count, int first_number,
                         const std::string& source, long long line, double* values);

// Each line of `comment` behind "# ", as the writers put a header comment.
void AppendCommentLines(std::string* out, std::string_view comment);

// A short quotation of a token for messages ("'abc'", cut at 20 characters).
std::string Quote(std::string_view token);

}  // namespace psfm::io
