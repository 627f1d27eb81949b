// A small, strict command-line parser for the subcommands: every option is
// declared with its help, unknown options and missing values are errors.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace pf {

class Args {
 public:
  struct Option {
    std::string name;  // without the leading "--"
    std::string value_name;  // empty: a flag without a value
    std::string help;
    bool repeatable = false;
  };

  Args(std::string usage, std::vector<Option> options);

  // Parses argv[first..]; throws pf::Error on unknown options or missing values.
  void Parse(int argc, char** argv, int first);

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  const std::vector<std::string>& GetAll(const std::string& name) const;
  long GetInt(const std::string& name, long fallback, long lo, long hi) const;
  unsigned long long GetU64(const std::string& name, unsigned long long fallback) const;
  const std::vector<std::string>& positional() const { return positional_; }
  bool help() const { return help_; }
  std::string HelpText() const;

 private:
  std::string usage_;
  std::vector<Option> options_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positional_;
  bool help_ = false;
};

}  // namespace pf
