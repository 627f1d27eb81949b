// Error types of pathfollow. Every failure the user can cause (bad input
// files, bad config keys, invalid actions) is reported by throwing pf::Error
// with a message that names what and where; front ends print the message on
// one line and exit non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace pf {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace pf
