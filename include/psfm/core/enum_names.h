// Every option enum's names, written once: the library's ToString and Parse
// functions, the command line (its parsing and its error messages) and the
// Python module all read the same table, so a name cannot drift between them.
//
//   PSFM_ENUM_NAMES(Gauge, {Gauge::kOrtho, "ortho"}, {Gauge::kFree, "free"});
//
// at namespace psfm scope, next to the enum, declares the table (the order is
// the order in which help texts and errors list the names); then
// EnumToName(g), ParseEnumName("free", &g) and EnumNames<Gauge>() work.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace psfm {

template <typename E>
struct EnumName {
  E value;
  const char* name;
};

// Specialized by PSFM_ENUM_NAMES; kNames lists every value once.
template <typename E>
struct EnumTraits;

#define PSFM_ENUM_NAMES(Enum, ...)                                 \
  template <>                                                      \
  struct EnumTraits<Enum> {                                        \
    static constexpr ::psfm::EnumName<Enum> kNames[] = {__VA_ARGS__}; \
  }

// The value's name; "unknown" for a value outside the table (a cast).
template <typename E>
constexpr const char* EnumToName(E value) {
  for (const EnumName<E>& n : EnumTraits<E>::kNames) {
    if (n.value == value) return n.name;
  }
  return "unknown";
}

// Exact match of a name of the table; *value untouched when there is none.
template <typename E>
bool ParseEnumName(std::string_view name, E* value) {
  for (const EnumName<E>& n : EnumTraits<E>::kNames) {
    if (name == n.name) {
      *value = n.value;
      return true;
    }
  }
  return false;
}

template <typename E>
std::vector<std::string> EnumNames() {
  std::vector<std::string> names;
  for (const EnumName<E>& n : EnumTraits<E>::kNames) names.emplace_back(n.name);
  return names;
}

// "a, b or c" ("a" alone, "a or b"); with last = ", ": "a, b, c".
inline std::string JoinAlternatives(const std::vector<std::string>& names,
                                    const char* last = " or ") {
  std::string out;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) out += k + 1 == names.size() ? last : ", ";
    out += names[k];
  }
  return out;
}

}  // namespace psfm
