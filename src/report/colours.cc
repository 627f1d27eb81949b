#include "report/colours.h"

#include <iterator>

#include "config/controller_factory.h"

namespace pf {

namespace {

// The registered controllers' colours (matplotlib's tab10).
struct NamedColour {
  const char* name;
  const char* colour;
};
constexpr NamedColour kControllerColours[] = {
    {"pure_pursuit", "#d62728"},  // red
    {"stanley", "#1f77b4"},       // blue
    {"mpc", "#2ca02c"},           // green
};

// Learned policies, in the order a page names them: purple first.
constexpr const char* kPolicyColours[] = {kPolicyColour, "#e377c2", "#8c564b", "#17becf", "#bcbd22"};
// Registered controllers the table above does not list.
constexpr const char* kOtherColours[] = {"#ff7f0e", "#7f7f7f", "#393b79", "#637939"};

}  // namespace

std::string ControllerColours::Fixed(const std::string& name) {
  for (const NamedColour& c : kControllerColours)
    if (name == c.name) return c.colour;
  return "";
}

const std::string& ControllerColours::Of(const std::string& name) {
  const auto it = given_.find(name);
  if (it != given_.end()) return it->second;
  // A variant of a registered controller ("stanley+dc", "mpc+model") is
  // another controller: a colour of its own, never a policy's.
  const std::string base = name.substr(0, name.find('+'));
  std::string colour = Fixed(name);
  if (colour.empty() && (IsControllerName(name) || IsControllerName(base)))
    colour = kOtherColours[next_other_++ % std::size(kOtherColours)];
  else if (colour.empty())
    colour = kPolicyColours[next_policy_++ % std::size(kPolicyColours)];
  return given_.emplace(name, colour).first->second;
}

}  // namespace pf
