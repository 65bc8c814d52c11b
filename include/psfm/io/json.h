// A small JSON value with an order-preserving object, a writer and a strict
// parser: enough for report.json and for reading it back in tests, without a
// dependency. Non-finite numbers are written as null (JSON has no NaN), which
// the report schema documents.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "psfm/core/status.h"

namespace psfm::io {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;  // insertion order kept

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : value_(b) {}
  Json(int v) : value_(static_cast<double>(v)) {}
  Json(long v) : value_(static_cast<double>(v)) {}
  Json(long long v) : value_(static_cast<double>(v)) {}
  Json(unsigned v) : value_(static_cast<double>(v)) {}
  Json(unsigned long v) : value_(static_cast<double>(v)) {}
  Json(unsigned long long v) : value_(static_cast<double>(v)) {}
  // JSON has no NaN or infinity: they become null here, not only when written,
  // so a report compares equal to what parsing its text gives back.
  Json(double v) {
    if (v - v == 0.0) value_ = v;
  }
  Json(const char* s) : value_(std::string(s)) {}
  Json(std::string s) : value_(std::move(s)) {}
  Json(Array a) : value_(std::move(a)) {}
  Json(Object o) : value_(std::move(o)) {}

  static Json MakeArray() { return Json(Array{}); }
  static Json MakeObject() { return Json(Object{}); }

  bool is_null() const { return value_.index() == 0; }
  bool is_bool() const { return value_.index() == 1; }
  bool is_number() const { return value_.index() == 2; }
  bool is_string() const { return value_.index() == 3; }
  bool is_array() const { return value_.index() == 4; }
  bool is_object() const { return value_.index() == 5; }

  bool as_bool() const;
  double as_number() const;
  const std::string& as_string() const;
  const Array& as_array() const;
  Array& as_array();
  const Object& as_object() const;
  Object& as_object();

  // Object access: operator[] inserts (making a null value an object);
  // at() and find() do not.
  Json& operator[](const std::string& key);
  const Json& at(const std::string& key) const;  // UsageError if absent
  const Json* find(const std::string& key) const;
  bool contains(const std::string& key) const { return find(key) != nullptr; }
  // Array access.
  void push_back(Json v);
  const Json& operator[](std::size_t i) const { return as_array().at(i); }
  std::size_t size() const;

  // indent < 0: one line; otherwise pretty with that many spaces per level.
  std::string Dump(int indent = 2) const;
  static Result<Json> Parse(std::string_view text, const std::string& source = "json");

  bool operator==(const Json& other) const { return value_ == other.value_; }
  bool operator!=(const Json& other) const { return !(*this == other); }

 private:
  void DumpTo(std::string* out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> value_;
};

}  // namespace psfm::io
