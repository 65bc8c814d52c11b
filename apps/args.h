// A small declarative argument parser for the subcommands: `--name value`,
// `--name=value`, flags, positionals, and a generated usage text.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "psfm/core/enum_names.h"

namespace psfm::cli {

class ArgParser {
 public:
  ArgParser(std::string command, std::string synopsis)
      : command_(std::move(command)), synopsis_(std::move(synopsis)) {}

  void AddFlag(const std::string& name, bool* value, const std::string& help);
  void AddString(const std::string& name, std::string* value, const std::string& metavar,
                 const std::string& help);
  void AddInt(const std::string& name, int* value, const std::string& metavar,
              const std::string& help);
  // Finite numbers only.
  void AddDouble(const std::string& name, double* value, const std::string& metavar,
                 const std::string& help);

  // False with `error` set on unknown options, missing or malformed values.
  // `help_requested` is set for -h/--help.
  bool Parse(const std::vector<std::string>& args, std::vector<std::string>* positional,
             bool* help_requested, std::string* error) const;
  std::string Usage() const;

 private:
  struct Option {
    std::string name;  // without the leading dashes
    std::string metavar;  // empty for flags
    std::string help;
    std::function<bool(const std::string&)> set;  // false: malformed value
  };
  const Option* Find(const std::string& name) const;

  std::string command_;
  std::string synopsis_;
  std::vector<Option> options_;
};

// An option enum's value, by the enum's table (core/enum_names.h); otherwise
// "psfm COMMAND: --FLAG must be a, b or c, not 'VALUE'" on err and false.
template <typename E>
bool ParseEnumOption(const std::string& command, const std::string& flag, const std::string& value,
                     E* out, std::ostream& err) {
  if (ParseEnumName(value, out)) return true;
  err << "psfm " << command << ": --" << flag << " must be " << JoinAlternatives(EnumNames<E>())
      << ", not '" << value << "'\n";
  return false;
}

}  // namespace psfm::cli
