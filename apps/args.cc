#include "args.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cli.h"
#include "psfm/core/check.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::cli {

void ArgParser::AddFlag(const std::string& name, bool* value, const std::string& help) {
  options_.push_back({name, "", help, [value](const std::string&) {
                        *value = true;
                        return true;
                      }});
}

void ArgParser::AddString(const std::string& name, std::string* value, const std::string& metavar,
                          const std::string& help) {
  options_.push_back({name, metavar, help, [value](const std::string& v) {
                        *value = v;
                        return true;
                      }});
}

void ArgParser::AddInt(const std::string& name, int* value, const std::string& metavar,
                       const std::string& help, Default shown) {
  const std::string stated =
      shown == Default::kShown ? help + " (default " + std::to_string(*value) + ")" : help;
  options_.push_back({name, metavar, stated,
                      [value](const std::string& v) { return io::ParseInt(v, value); }});
}

void ArgParser::AddDouble(const std::string& name, double* value, const std::string& metavar,
                          const std::string& help, Default shown) {
  const std::string stated =
      shown == Default::kShown ? help + " (default " + io::FormatDouble(*value) + ")" : help;
  options_.push_back({name, metavar, stated, [value](const std::string& v) {
                        double parsed = 0.0;
                        if (!io::ParseDouble(v, &parsed) || !std::isfinite(parsed)) return false;
                        *value = parsed;
                        return true;
                      }});
}

const ArgParser::Option* ArgParser::Find(const std::string& name) const {
  for (const Option& o : options_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

bool ArgParser::Parse(const std::vector<std::string>& args, std::vector<std::string>* positional,
                      bool* help_requested, std::string* error) const {
  *help_requested = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      *help_requested = true;
      return true;
    }
    if (arg == "--") {
      positional->insert(positional->end(), args.begin() + static_cast<long>(i) + 1, args.end());
      return true;
    }
    if (arg.size() < 3 || arg.compare(0, 2, "--") != 0) {
      if (arg.size() > 1 && arg[0] == '-') {
        *error = "unknown option '" + arg + "'";
        return false;
      }
      positional->push_back(arg);
      continue;
    }
    std::string name = arg.substr(2), value;
    bool has_value = false;
    if (const std::size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    const Option* option = Find(name);
    if (!option) {
      *error = "unknown option '--" + name + "'";
      return false;
    }
    if (option->metavar.empty()) {
      if (has_value) {
        *error = "option '--" + name + "' takes no value";
        return false;
      }
    } else if (!has_value) {
      if (i + 1 >= args.size()) {
        *error = "option '--" + name + "' needs a value " + option->metavar;
        return false;
      }
      value = args[++i];
    }
    if (!option->set(value)) {
      *error = "option '--" + name + "': invalid value '" + value + "'";
      return false;
    }
  }
  return true;
}

std::optional<int> ArgParser::ParseCommand(const std::vector<std::string>& args,
                                           std::vector<std::string>* positional,
                                           std::ostream& out, std::ostream& err) const {
  bool help = false;
  std::string error;
  if (!Parse(args, positional, &help, &error)) {
    err << "psfm " << command_ << ": " << error << "\n" << Usage();
    return kExitUsage;
  }
  if (help) {
    out << Usage();
    return kExitOk;
  }
  return std::nullopt;
}

std::string ArgParser::Usage() const {
  std::ostringstream out;
  out << "usage: psfm " << command_ << " " << synopsis_ << "\n\noptions:\n";
  for (const Option& o : options_) {
    std::string left = "  --" + o.name + (o.metavar.empty() ? "" : " " + o.metavar);
    if (left.size() < 26) left.resize(26, ' ');
    else left += "\n" + std::string(26, ' ');
    out << left << o.help << "\n";
  }
  out << "  -h, --help              this text\n";
  return out.str();
}

std::string ChoicesHelp(const std::vector<std::string>& names, const std::string& default_name,
                        const std::vector<ChoiceNote>& notes) {
  auto note_of = [&](const std::string& name) -> const ChoiceNote* {
    for (const ChoiceNote& n : notes) {
      if (n.name == name) return &n;
    }
    return nullptr;
  };
  for (const ChoiceNote& n : notes) {
    PSFM_CHECK_MSG(std::find(names.begin(), names.end(), n.name) != names.end(),
                   "a help note for '" << n.name << "', which is not a choice");
  }
  PSFM_CHECK_MSG(std::find(names.begin(), names.end(), default_name) != names.end(),
                 "the default '" << default_name << "' is not a choice");
  std::vector<std::string> items;
  const ChoiceNote* note = note_of(default_name);
  items.push_back(default_name + " (default" + (note ? note->joiner + note->note : "") + ")");
  for (const std::string& name : names) {
    if (name == default_name) continue;
    note = note_of(name);
    items.push_back(note ? name + " (" + note->note + ")" : name);
  }
  return JoinAlternatives(items);
}

}  // namespace psfm::cli
