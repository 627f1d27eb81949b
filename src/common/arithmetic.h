// The arithmetic of this build: what decides the bits its floating-point
// results have, and a fingerprint that detects it.
//
// Two builds give bit-identical results exactly when they compute the same
// bits for the same operations. What varies between builds and machines:
//   - the instruction set the code was compiled for (PATHFOLLOW_ISA): Eigen
//     chooses its kernels, and so the order of each sum, at compile time
//     from the vector width, and the compiler fuses a * b + c into one FMA
//     only where the ISA has it;
//   - the compiler and Eigen versions (inlining, kernels);
//   - the C library's maths functions, which pick a variant at run time from
//     the CPU's features (glibc: FMA/AVX2 variants where the CPU has them).
// The fingerprint hashes the bits of a fixed set of computations that cover
// each of these (Eigen's matrix products of the networks' shapes in float
// and double, its element-wise functions, the maths library, fused
// multiply-adds), together with the compiler and Eigen versions. Results
// files record it (results.json's "arithmetic"); a build whose fingerprint
// equals the one recorded reproduces the file's numbers to the last bit
// (docs/arithmetic.md).
#pragma once

#include <optional>
#include <string>

namespace pf {

struct BuildArithmetic {
  std::string isa;          // the instruction set compiled for: "x86-64-v3", "native", ... (PATHFOLLOW_ISA)
  std::string compiler;     // e.g. "GCC 12.2.0"
  std::string eigen;        // e.g. "3.4.0"
  std::string simd;         // Eigen's vector instruction sets in use, e.g. "AVX SSE, SSE2, ..., FMA"
  std::string fingerprint;  // 16 hexadecimal digits
  // This build's widest vector extensions, e.g. "AVX2, FMA" (for ArithmeticLine;
  // empty for an arithmetic read from a file, which records only the above).
  std::string extensions;
};

// This build on this machine (computed once, on first use; about a
// millisecond).
const BuildArithmetic& ThisBuildArithmetic();

// One line: "x86-64-v3 (AVX2, FMA), GCC 12.2.0, Eigen 3.4.0, fingerprint 0123456789abcdef"
// (the extensions in parentheses where known).
std::string ArithmeticLine(const BuildArithmetic& a);

// The "arithmetic" object of results files: {"isa", "compiler", "eigen",
// "simd", "fingerprint"} as a JSON object text.
std::string ArithmeticJson(const BuildArithmetic& a);

// The arithmetic a results file (results.json, robustness.json) records,
// from its text; nullopt if it records none or is not JSON.
std::optional<BuildArithmetic> RecordedArithmetic(const std::string& results_json);

// Empty if this CPU has every instruction-set extension this build was
// compiled for; otherwise one line naming the missing ones and the build
// option that fits this CPU. The front ends check it before any work.
std::string CpuSupportError();

}  // namespace pf
