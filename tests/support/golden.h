// Golden results and the arithmetic they were written with.
//
// A committed results.json records the arithmetic of the build that wrote it
// ("arithmetic": ISA, compiler, Eigen, fingerprint; common/arithmetic.h). A
// build with the same fingerprint computes the same bits, and a golden test
// compares its numbers exactly; any other build (another ISA level, a
// sanitizer build, another compiler, a CPU whose maths library differs)
// orders or rounds floating-point operations differently, the closed loop
// amplifies the last-bit differences, and the test checks, with stated
// tolerances, what matters instead, saying so in its output.
#pragma once

#include <iostream>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "common/arithmetic.h"
#include "common/io.h"

namespace pf::test {

struct GoldenArithmetic {
  bool exact = false;  // this build computes the bits the golden was written with
  std::string note;    // why not, for the test output
};

// Compares this build's arithmetic with the one recorded in `results_json`
// (the text of a results.json read from `file`).
inline GoldenArithmetic CompareArithmetic(const std::string& results_json, const std::string& file) {
  GoldenArithmetic g;
  const BuildArithmetic& here = ThisBuildArithmetic();
  const std::optional<BuildArithmetic> recorded = RecordedArithmetic(results_json);
  if (!recorded) {
    g.note = file + " records no arithmetic";
  } else {
    g.exact = recorded->fingerprint == here.fingerprint;
    if (!g.exact)
      g.note = file + " was written with " + ArithmeticLine(*recorded);
  }
  if (!g.exact) {
    g.note += "; this build: " + ArithmeticLine(here) +
              ". Other arithmetic: compared with the stated tolerances, not to the last digit (docs/arithmetic.md)";
    std::cout << "[ note     ] " << g.note << "\n";
    ::testing::Test::RecordProperty("arithmetic", "tolerances");
  }
  return g;
}

inline GoldenArithmetic CompareArithmeticOfFile(const std::string& results_json_file) {
  return CompareArithmetic(ReadFile(results_json_file), results_json_file);
}

// The arithmetic of the shipped results (models/default/eval/results.json).
inline const GoldenArithmetic& ShippedArithmetic() {
  static const GoldenArithmetic g =
      CompareArithmeticOfFile(std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/eval/results.json");
  return g;
}

}  // namespace pf::test
