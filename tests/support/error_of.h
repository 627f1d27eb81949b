// The message of the pf::Error that `f` throws, or "(no error)": for tests
// that compare a whole one-line message.
#pragma once

#include <functional>
#include <string>

#include "common/error.h"

namespace pf::test {

inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace pf::test
