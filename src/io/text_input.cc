#include "psfm/io/text_input.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sys/stat.h>

namespace psfm::io {

Result<std::string> ReadFileToString(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    return Status::IoError(LocatedMessage(path, 0, std::string("cannot open: ") + std::strerror(errno)));
  }
  if (S_ISDIR(st.st_mode)) return Status::IoError(LocatedMessage(path, 0, "is a folder, not a file"));
  if (static_cast<std::uint64_t>(st.st_size) > kMaxInputBytes) {
    return Status::IoError(LocatedMessage(path, 0, "file too large to read"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(LocatedMessage(path, 0, std::string("cannot open: ") + std::strerror(errno)));
  std::string data;
  data.resize(static_cast<std::size_t>(st.st_size));
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  data.resize(static_cast<std::size_t>(in.gcount()));
  // Files that grow while being read (pipes, /proc) are read to their end.
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    data.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (data.size() > kMaxInputBytes) return Status::IoError(LocatedMessage(path, 0, "file too large to read"));
  }
  return data;
}

Result<std::string> ReadFilePrefix(const std::string& path, std::size_t bytes) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    return Status::IoError(LocatedMessage(path, 0, std::string("cannot open: ") + std::strerror(errno)));
  }
  if (S_ISDIR(st.st_mode)) return Status::IoError(LocatedMessage(path, 0, "is a folder, not a file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(LocatedMessage(path, 0, std::string("cannot open: ") + std::strerror(errno)));
  std::string data(bytes, '\0');
  in.read(data.data(), static_cast<std::streamsize>(bytes));
  data.resize(static_cast<std::size_t>(in.gcount()));
  return data;
}

Status WriteStringToFile(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::IoError(LocatedMessage(path, 0, std::string("cannot write: ") + std::strerror(errno)));
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.close();
  if (!out) return Status::IoError(LocatedMessage(path, 0, "write failed"));
  return Status::Ok();
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool LineCursor::Next(std::string_view* line) {
  if (pos_ >= text_.size()) return false;
  std::size_t end = pos_;
  while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
  *line = text_.substr(pos_, end - pos_);
  if (end < text_.size() && text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') {
    ++end;
  }
  pos_ = end + 1;
  ++line_;
  return true;
}

bool LineCursor::NextContent(std::string_view* line) {
  while (Next(line)) {
    if (!IsBlankOrComment(*line)) return true;
  }
  return false;
}

std::string_view Trim(std::string_view s) {
  const char* blanks = " \t\v\f\r\n";
  const std::size_t b = s.find_first_not_of(blanks);
  if (b == std::string_view::npos) return {};
  const std::size_t e = s.find_last_not_of(blanks);
  return s.substr(b, e - b + 1);
}

bool IsBlankOrComment(std::string_view line) {
  const std::string_view t = Trim(line);
  return t.empty() || t.front() == '#';
}

std::vector<std::string_view> SplitFields(std::string_view line, bool commas) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  auto is_sep = [&](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f' || (commas && c == ',');
  };
  while (i < line.size()) {
    while (i < line.size() && is_sep(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !is_sep(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

namespace {
bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return (x | 0x20) == (y | 0x20);
         });
}

// Whether a decimal token digits[.digits][(e|E)[sign]digits] is at least 1 in
// magnitude, from its first non-zero digit and its exponent alone.
bool MagnitudeAtLeastOne(std::string_view token) {
  const std::size_t e = token.find_first_of("eE");
  const std::string_view mantissa = token.substr(0, e);
  const std::size_t point = std::min(mantissa.find('.'), mantissa.size());
  std::size_t i = 0;
  while (i < mantissa.size() && (mantissa[i] == '0' || mantissa[i] == '.')) ++i;
  if (i == mantissa.size()) return false;  // zero
  // The decimal exponent of the first non-zero digit.
  const std::int64_t order = i < point ? static_cast<std::int64_t>(point - i) - 1
                                       : -static_cast<std::int64_t>(i - point);
  std::int64_t exponent = 0;
  if (e != std::string_view::npos) {
    const std::string_view digits = token.substr(e + 1);
    // An exponent too long for int64 is decided by its sign.
    if (!ParseInt64(digits, &exponent)) return digits.empty() || digits.front() != '-';
  }
  return exponent >= -order;
}

}  // namespace

bool ParseDouble(std::string_view token, double* value) {
  if (token.empty()) return false;
  std::string_view body = token;
  bool negative = false;
  if (body.front() == '+' || body.front() == '-') {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (EqualsIgnoreCase(body, "nan")) {
    *value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (EqualsIgnoreCase(body, "inf") || EqualsIgnoreCase(body, "infinity")) {
    *value = negative ? -std::numeric_limits<double>::infinity()
                      : std::numeric_limits<double>::infinity();
    return true;
  }
  if (body.empty() || body.front() == '+' || body.front() == '-') return false;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(body.data(), body.data() + body.size(), v);
  if (end != body.data() + body.size()) return false;
  if (ec == std::errc::result_out_of_range) {
    // Underflow to zero is fine; overflow is not a coordinate. from_chars
    // leaves v untouched (0) either way, so the token itself must tell.
    if (MagnitudeAtLeastOne(body)) return false;
  } else if (ec != std::errc()) {
    return false;
  }
  *value = negative ? -v : v;
  return true;
}

bool ParseInt64(std::string_view token, std::int64_t* value) {
  if (token.empty()) return false;
  if (token.front() == '+') token.remove_prefix(1);
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec != std::errc() || end != token.data() + token.size()) return false;
  *value = v;
  return true;
}

bool ParseInt(std::string_view token, int* value) {
  std::int64_t v = 0;
  if (!ParseInt64(token, &v) || v < std::numeric_limits<int>::min() ||
      v > std::numeric_limits<int>::max()) {
    return false;
  }
  *value = static_cast<int>(v);
  return true;
}

std::string Quote(std::string_view token) {
  std::string out = "'";
  for (char c : token.substr(0, 20)) out += (c >= 32 && c < 127) ? c : '?';
  if (token.size() > 20) out += "...";
  return out + "'";
}

void AppendCommentLines(std::string* out, std::string_view comment) {
  LineCursor cursor(comment);
  std::string_view line;
  while (cursor.Next(&line)) {
    *out += "# ";
    *out += line;
    *out += '\n';
  }
}

Status ParseFiniteValues(const std::vector<std::string_view>& fields, int count, int first_number,
                         const std::string& source, long long line, double* values) {
  for (int c = 0; c < count; ++c) {
    const std::string_view field = fields[static_cast<std::size_t>(c + 1)];
    if (!ParseDouble(field, &values[c]) || !std::isfinite(values[c])) {
      return Status::InvalidInput(LocatedMessage(
          source, line,
          "value " + std::to_string(c + first_number) + " is not a finite number: " + Quote(field)));
    }
  }
  return Status::Ok();
}

}  // namespace psfm::io
