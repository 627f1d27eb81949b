// One colour per controller in every figure of a report: the reference
// path grey, each registered controller its own (pure pursuit red, Stanley
// blue, the MPC green), and the learned policies purple first. A figure
// asks the page's ControllerColours for each line's colour, so one name has
// one colour on the whole page.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace pf {

inline constexpr const char* kReferenceColour = "#555555";

class ControllerColours {
 public:
  // The colour of `name`. Registered controllers with a colour of their own
  // in the table (colours.cc) always get it; their variants ("stanley+dc")
  // and registered controllers without one get the next of the other
  // colours; any other name (a learned policy: "ddpg", "td3", "sac",
  // "policy:NAME", a shielded one) gets the next of the policy colours, the
  // first always purple. A name keeps its colour once given.
  const std::string& Of(const std::string& name);

  // The fixed colour of a registered controller, or "" for a name the
  // table does not list.
  static std::string Fixed(const std::string& name);

 private:
  std::map<std::string, std::string> given_;
  std::size_t next_policy_ = 0, next_other_ = 0;
};

// The policy's first colour (what ControllerColours gives the first
// learned policy on a page).
inline constexpr const char* kPolicyColour = "#9467bd";

}  // namespace pf
