// The one message format of a setting out of range, shared by the training
// and the learner parameters: "section.key = value: must be in [lo, hi]".
#pragma once

#include <cstdint>
#include <string>

#include "common/io.h"

namespace pf {

// Integers as integers, doubles in their shortest exact form (1e-300, not 0.000000).
inline std::string RangeText(int v) { return std::to_string(v); }
inline std::string RangeText(std::uint64_t v) { return std::to_string(v); }
inline std::string RangeText(double v) { return FormatExact(v); }

// "" if lo <= v <= hi (lo < v with `open_low`), else the message.
template <typename T>
std::string CheckRange(const char* key, T v, T lo, T hi, bool open_low = false) {
  if ((open_low ? v > lo : v >= lo) && v <= hi) return {};
  return std::string(key) + " = " + RangeText(v) + ": must be in " + (open_low ? "(" : "[") + RangeText(lo) +
         ", " + RangeText(hi) + "]";
}

}  // namespace pf
