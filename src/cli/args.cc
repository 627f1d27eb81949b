#include "cli/args.h"

#include <cerrno>
#include <cstdlib>

#include "common/error.h"

namespace pf {

Args::Args(std::string usage, std::vector<Option> options) : usage_(std::move(usage)), options_(std::move(options)) {}

void Args::Parse(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    bool inline_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const Option* opt = nullptr;
    for (const Option& o : options_)
      if (o.name == name) opt = &o;
    if (!opt) throw Error("unknown option --" + name + " (see --help)");
    if (opt->value_name.empty()) {
      if (inline_value) throw Error("option --" + name + " takes no value");
      value = "true";
    } else if (!inline_value) {
      if (i + 1 >= argc) throw Error("option --" + name + " needs a value " + opt->value_name);
      value = argv[++i];
    }
    if (!opt->repeatable && values_.count(name)) throw Error("option --" + name + " given twice");
    values_[name].push_back(value);
  }
}

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second.back();
}

const std::vector<std::string>& Args::GetAll(const std::string& name) const {
  static const std::vector<std::string> empty;
  auto it = values_.find(name);
  return it == values_.end() ? empty : it->second;
}

long Args::GetInt(const std::string& name, long fallback, long lo, long hi) const {
  if (!Has(name)) return fallback;
  const std::string s = Get(name);
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE)
    throw Error("--" + name + " expects an integer, got '" + s + "'");
  if (v < lo || v > hi)
    throw Error("--" + name + " = " + s + ": must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

unsigned long long Args::GetU64(const std::string& name, unsigned long long fallback) const {
  if (!Has(name)) return fallback;
  const std::string s = Get(name);
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (s.empty() || s[0] == '-' || end != s.c_str() + s.size() || errno == ERANGE)
    throw Error("--" + name + " expects a non-negative integer, got '" + s + "'");
  return v;
}

std::string Args::HelpText() const {
  std::string out = "usage: " + usage_ + "\n\noptions:\n";
  for (const Option& o : options_) {
    std::string left = "  --" + o.name + (o.value_name.empty() ? "" : " " + o.value_name);
    if (left.size() < 28) left += std::string(28 - left.size(), ' ');
    else left += "\n" + std::string(28, ' ');
    out += left + o.help + (o.repeatable ? " (repeatable)" : "") + "\n";
  }
  out += "  --help                    this text\n";
  return out;
}

}  // namespace pf
