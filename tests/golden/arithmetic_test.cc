// The build's arithmetic record (common/arithmetic.h).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/arithmetic.h"

namespace pf {
namespace {

TEST(Arithmetic, ThisCpuHasEveryExtensionTheBuildUses) { EXPECT_EQ(CpuSupportError(), ""); }

TEST(Arithmetic, RecordNamesTheIsaCompilerEigenAndFingerprint) {
  const BuildArithmetic& a = ThisBuildArithmetic();
  const nlohmann::json j = nlohmann::json::parse(ArithmeticJson(a));
  EXPECT_EQ(j.at("isa"), a.isa);
  EXPECT_EQ(j.at("compiler"), a.compiler);
  EXPECT_EQ(j.at("eigen"), a.eigen);
  EXPECT_EQ(j.at("simd"), a.simd);
  EXPECT_EQ(j.at("fingerprint"), a.fingerprint);
  EXPECT_EQ(a.fingerprint.size(), 16u);
  EXPECT_EQ(a.fingerprint.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a.isa, "unknown");
  EXPECT_NE(ArithmeticLine(a).find(a.fingerprint), std::string::npos);
}

}  // namespace
}  // namespace pf
