#include "psfm/io/json.h"

#include <cctype>
#include <cmath>
#include <cstdio>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {

bool Json::as_bool() const {
  PSFM_CHECK_MSG(is_bool(), "JSON value is not a boolean");
  return std::get<bool>(value_);
}
double Json::as_number() const {
  PSFM_CHECK_MSG(is_number(), "JSON value is not a number");
  return std::get<double>(value_);
}
const std::string& Json::as_string() const {
  PSFM_CHECK_MSG(is_string(), "JSON value is not a string");
  return std::get<std::string>(value_);
}
const Json::Array& Json::as_array() const {
  PSFM_CHECK_MSG(is_array(), "JSON value is not an array");
  return std::get<Array>(value_);
}
Json::Array& Json::as_array() {
  PSFM_CHECK_MSG(is_array(), "JSON value is not an array");
  return std::get<Array>(value_);
}
const Json::Object& Json::as_object() const {
  PSFM_CHECK_MSG(is_object(), "JSON value is not an object");
  return std::get<Object>(value_);
}
Json::Object& Json::as_object() {
  PSFM_CHECK_MSG(is_object(), "JSON value is not an object");
  return std::get<Object>(value_);
}

Json& Json::operator[](const std::string& key) {
  if (is_null()) value_ = Object{};
  Object& object = as_object();
  for (auto& [k, v] : object) {
    if (k == key) return v;
  }
  object.emplace_back(key, Json());
  return object.back().second;
}

const Json* Json::find(const std::string& key) const {
  if (!is_object()) return nullptr;
  for (const auto& [k, v] : as_object()) {
    if (k == key) return &v;
  }
  return nullptr;
}

const Json& Json::at(const std::string& key) const {
  const Json* v = find(key);
  PSFM_CHECK_MSG(v != nullptr, "JSON object has no key '" << key << "'");
  return *v;
}

void Json::push_back(Json v) {
  if (is_null()) value_ = Array{};
  as_array().push_back(std::move(v));
}

std::size_t Json::size() const {
  if (is_array()) return as_array().size();
  if (is_object()) return as_object().size();
  return 0;
}

namespace {

void AppendEscaped(std::string* out, const std::string& s) {
  *out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': *out += "\\\""; break;
      case '\\': *out += "\\\\"; break;
      case '\n': *out += "\\n"; break;
      case '\r': *out += "\\r"; break;
      case '\t': *out += "\\t"; break;
      case '\b': *out += "\\b"; break;
      case '\f': *out += "\\f"; break;
      default:
        if (c < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
          *out += buffer;
        } else {
          *out += static_cast<char>(c);
        }
    }
  }
  *out += '"';
}

void NewLine(std::string* out, int indent, int depth) {
  if (indent < 0) return;
  *out += '\n';
  out->append(static_cast<std::size_t>(indent * depth), ' ');
}

}  // namespace

void Json::DumpTo(std::string* out, int indent, int depth) const {
  switch (value_.index()) {
    case 0: *out += "null"; break;
    case 1: *out += std::get<bool>(value_) ? "true" : "false"; break;
    case 2: {
      const double v = std::get<double>(value_);
      if (!std::isfinite(v)) {
        *out += "null";
      } else if (v == std::floor(v) && std::abs(v) < 9.007199254740992e15) {
        *out += std::to_string(static_cast<long long>(v));
      } else {
        AppendDouble(out, v);
      }
      break;
    }
    case 3: AppendEscaped(out, std::get<std::string>(value_)); break;
    case 4: {
      const Array& a = std::get<Array>(value_);
      *out += '[';
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (i) *out += ',';
        NewLine(out, indent, depth + 1);
        a[i].DumpTo(out, indent, depth + 1);
      }
      if (!a.empty()) NewLine(out, indent, depth);
      *out += ']';
      break;
    }
    case 5: {
      const Object& o = std::get<Object>(value_);
      *out += '{';
      for (std::size_t i = 0; i < o.size(); ++i) {
        if (i) *out += ',';
        NewLine(out, indent, depth + 1);
        AppendEscaped(out, o[i].first);
        *out += indent < 0 ? ":" : ": ";
        o[i].second.DumpTo(out, indent, depth + 1);
      }
      if (!o.empty()) NewLine(out, indent, depth);
      *out += '}';
      break;
    }
  }
}

std::string Json::Dump(int indent) const {
  std::string out;
  DumpTo(&out, indent, 0);
  return out;
}

namespace {

// Recursive descent over the text with a depth cap, so hostile input cannot
// exhaust the stack.
class Parser {
 public:
  Parser(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  Result<Json> ParseDocument() {
    Json value;
    if (Status s = ParseValue(&value, 0); !s.ok()) return s;
    SkipBlanks();
    if (pos_ != text_.size()) return Error("unexpected content after the JSON value");
    return value;
  }

 private:
  Status Error(const std::string& what) const {
    long long line = 1;
    for (std::size_t i = 0; i < pos_ && i < text_.size(); ++i) line += text_[i] == '\n';
    return Status::InvalidInput(LocatedMessage(source_, line, what));
  }
  void SkipBlanks() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\n' || text_[pos_] == '\r' || text_[pos_] == '\t')) {
      ++pos_;
    }
  }
  bool Consume(std::string_view word) {
    if (text_.substr(pos_, word.size()) == word) {
      pos_ += word.size();
      return true;
    }
    return false;
  }
  Status ParseValue(Json* out, int depth) {
    if (depth > 256) return Error("JSON nested too deeply");
    SkipBlanks();
    if (pos_ >= text_.size()) return Error("unexpected end of JSON");
    const char c = text_[pos_];
    if (c == '{') return ParseObject(out, depth);
    if (c == '[') return ParseArray(out, depth);
    if (c == '"') {
      std::string s;
      if (Status st = ParseString(&s); !st.ok()) return st;
      *out = Json(std::move(s));
      return Status::Ok();
    }
    if (Consume("true")) { *out = Json(true); return Status::Ok(); }
    if (Consume("false")) { *out = Json(false); return Status::Ok(); }
    if (Consume("null")) { *out = Json(); return Status::Ok(); }
    std::size_t end = pos_;
    while (end < text_.size() && (std::isdigit(static_cast<unsigned char>(text_[end])) ||
                                  text_[end] == '-' || text_[end] == '+' || text_[end] == '.' ||
                                  text_[end] == 'e' || text_[end] == 'E')) {
      ++end;
    }
    double v = 0;
    const std::string_view token = text_.substr(pos_, end - pos_);
    if (token.empty() || !ParseDouble(token, &v) || !std::isfinite(v)) {
      return Error("invalid JSON value " + Quote(text_.substr(pos_, 12)));
    }
    pos_ = end;
    *out = Json(v);
    return Status::Ok();
  }
  Status ParseString(std::string* out) {
    ++pos_;  // opening quote
    while (pos_ < text_.size()) {
      const char c = text_[pos_++];
      if (c == '"') return Status::Ok();
      if (static_cast<unsigned char>(c) < 0x20) return Error("control character in a JSON string");
      if (c != '\\') {
        *out += c;
        continue;
      }
      if (pos_ >= text_.size()) break;
      const char e = text_[pos_++];
      switch (e) {
        case '"': *out += '"'; break;
        case '\\': *out += '\\'; break;
        case '/': *out += '/'; break;
        case 'n': *out += '\n'; break;
        case 'r': *out += '\r'; break;
        case 't': *out += '\t'; break;
        case 'b': *out += '\b'; break;
        case 'f': *out += '\f'; break;
        case 'u': {
          if (pos_ + 4 > text_.size()) return Error("truncated \\u escape");
          unsigned code = 0;
          for (int i = 0; i < 4; ++i) {
            const char h = text_[pos_++];
            code <<= 4;
            if (h >= '0' && h <= '9') code |= static_cast<unsigned>(h - '0');
            else if (h >= 'a' && h <= 'f') code |= static_cast<unsigned>(h - 'a' + 10);
            else if (h >= 'A' && h <= 'F') code |= static_cast<unsigned>(h - 'A' + 10);
            else return Error("invalid \\u escape");
          }
          // Basic multilingual plane as UTF-8; surrogate pairs are kept as two code units.
          if (code < 0x80) {
            *out += static_cast<char>(code);
          } else if (code < 0x800) {
            *out += static_cast<char>(0xC0 | (code >> 6));
            *out += static_cast<char>(0x80 | (code & 0x3F));
          } else {
            *out += static_cast<char>(0xE0 | (code >> 12));
            *out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
            *out += static_cast<char>(0x80 | (code & 0x3F));
          }
          break;
        }
        default: return Error("invalid escape in a JSON string");
      }
    }
    return Error("unterminated JSON string");
  }
  Status ParseArray(Json* out, int depth) {
    ++pos_;
    Json::Array items;
    SkipBlanks();
    if (pos_ < text_.size() && text_[pos_] == ']') {
      ++pos_;
      *out = Json(std::move(items));
      return Status::Ok();
    }
    for (;;) {
      Json item;
      if (Status s = ParseValue(&item, depth + 1); !s.ok()) return s;
      items.push_back(std::move(item));
      SkipBlanks();
      if (pos_ < text_.size() && text_[pos_] == ',') { ++pos_; continue; }
      if (pos_ < text_.size() && text_[pos_] == ']') { ++pos_; break; }
      return Error("expected ',' or ']' in a JSON array");
    }
    *out = Json(std::move(items));
    return Status::Ok();
  }
  Status ParseObject(Json* out, int depth) {
    ++pos_;
    Json::Object members;
    SkipBlanks();
    if (pos_ < text_.size() && text_[pos_] == '}') {
      ++pos_;
      *out = Json(std::move(members));
      return Status::Ok();
    }
    for (;;) {
      SkipBlanks();
      if (pos_ >= text_.size() || text_[pos_] != '"') return Error("expected a key in a JSON object");
      std::string key;
      if (Status s = ParseString(&key); !s.ok()) return s;
      SkipBlanks();
      if (pos_ >= text_.size() || text_[pos_] != ':') return Error("expected ':' in a JSON object");
      ++pos_;
      Json value;
      if (Status s = ParseValue(&value, depth + 1); !s.ok()) return s;
      members.emplace_back(std::move(key), std::move(value));
      SkipBlanks();
      if (pos_ < text_.size() && text_[pos_] == ',') { ++pos_; continue; }
      if (pos_ < text_.size() && text_[pos_] == '}') { ++pos_; break; }
      return Error("expected ',' or '}' in a JSON object");
    }
    *out = Json(std::move(members));
    return Status::Ok();
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

}  // namespace

Result<Json> Json::Parse(std::string_view text, const std::string& source) {
  return Parser(text, source).ParseDocument();
}

}  // namespace psfm::io
