// A small declarative argument parser for the subcommands: `--name value`,
// `--name=value`, flags, positionals, and a generated usage text.
#pragma once

#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "psfm/core/enum_names.h"

namespace psfm::cli {

class ArgParser {
 public:
  ArgParser(std::string command, std::string synopsis)
      : command_(std::move(command)), synopsis_(std::move(synopsis)) {}

  // kShown: the help ends in " (default V)", V the value *value holds when
  // the option is added, so that the help cannot drift from the default.
  enum class Default { kUnstated, kShown };

  void AddFlag(const std::string& name, bool* value, const std::string& help);
  void AddString(const std::string& name, std::string* value, const std::string& metavar,
                 const std::string& help);
  void AddInt(const std::string& name, int* value, const std::string& metavar,
              const std::string& help, Default shown = Default::kUnstated);
  // Finite numbers only.
  void AddDouble(const std::string& name, double* value, const std::string& metavar,
                 const std::string& help, Default shown = Default::kUnstated);

  // False with `error` set on unknown options, missing or malformed values.
  // `help_requested` is set for -h/--help.
  bool Parse(const std::vector<std::string>& args, std::vector<std::string>* positional,
             bool* help_requested, std::string* error) const;
  std::string Usage() const;

  // Parse for a subcommand's Run function: the exit code when there is
  // nothing to run (--help: the usage on out and kExitOk; a usage error:
  // "psfm COMMAND: error" and the usage on err, kExitUsage), else nullopt.
  std::optional<int> ParseCommand(const std::vector<std::string>& args,
                                  std::vector<std::string>* positional, std::ostream& out,
                                  std::ostream& err) const;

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

// A choice's note in a help text: "NAME (note)", or for the default
// "NAME (default)" and "NAME (default<joiner>note)".
struct ChoiceNote {
  std::string name;
  std::string note;
  std::string joiner = "; ";
};

// An option's choices for its help text, marked from the option's default
// value so that the help cannot drift from it: the default first, then the
// others in the order of `names`, "a (default), b or c". A note naming no
// choice is a programming error (PSFM_CHECK), caught by any run.
std::string ChoicesHelp(const std::vector<std::string>& names, const std::string& default_name,
                        const std::vector<ChoiceNote>& notes = {});

// The same for an option enum, by its table (core/enum_names.h).
template <typename E>
std::string EnumChoicesHelp(E default_value, const std::vector<ChoiceNote>& notes = {}) {
  return ChoicesHelp(EnumNames<E>(), EnumToName(default_value), notes);
}

}  // namespace psfm::cli
