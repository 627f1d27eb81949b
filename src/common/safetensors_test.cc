#include "common/safetensors.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"

namespace pf {
namespace {

void ExpectRefused(const std::string& bytes, const std::string& needle, const SafetensorsRules& rules = {}) {
  try {
    ParseRawSafetensors(bytes, "file", rules);
    ADD_FAILURE() << "parsed: " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("file: ", 0), 0u) << e.what();
  }
}

// `bytes` with its header replaced by `header` (the data kept).
std::string WithHeader(const std::string& bytes, const std::string& header) {
  const auto n = static_cast<std::size_t>(SafetensorsHeaderLength(bytes));
  const std::uint64_t m = header.size();
  return std::string(reinterpret_cast<const char*>(&m), 8) + header + bytes.substr(8 + n);
}

TEST(Safetensors, EveryDtypeRoundTripsWithItsShapeAndMetadata) {
  const std::vector<double> f64 = {1.5, -2.25};
  const std::vector<float> f32 = {1, 2, 3, 4, 5, 6};
  SafetensorsBuilder b;
  b.View("a/f64", {2}, f64.data());
  b.View("a/f32", {2, 3}, f32.data());
  b.Values("i64", std::vector<std::int64_t>{-7});
  b.Values("u64", std::vector<std::uint64_t>{~std::uint64_t{0}, 3});
  b.Values("u32", std::vector<std::uint32_t>{0xdeadbeef});
  b.Bytes("text", "row 1\nrow 2\n");
  b.Bytes("empty", "");
  b.metadata()["format"] = "test";
  const std::string bytes = b.Encode();
  EXPECT_EQ((8 + SafetensorsHeaderLength(bytes)) % 8, 0) << "the data starts 8-byte aligned";
  const RawTensorFile f = ParseRawSafetensors(bytes, "file", {true});
  ASSERT_EQ(f.tensors.size(), 7u);
  EXPECT_EQ(f.Find("a/f32")->shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(f.Find("a/f32")->bytes.data() - f.Find("a/f64")->bytes.data(), 16) << "in the order they were added";
  EXPECT_EQ(ExpectValues<double>(f, "a/f64", 2, "file"), f64);
  EXPECT_EQ(ExpectValues<float>(f, "a/f32", 6, "file"), f32);
  EXPECT_EQ(ExpectValues<std::int64_t>(f, "i64", 1, "file")[0], -7);
  EXPECT_EQ(ExpectValues<std::uint64_t>(f, "u64", 2, "file")[0], ~std::uint64_t{0});
  EXPECT_EQ(ExpectValues<std::uint32_t>(f, "u32", 1, "file")[0], 0xdeadbeefu);
  for (const auto& [name, dtype] : std::vector<std::pair<std::string, Dtype>>{
           {"a/f64", Dtype::kF64}, {"a/f32", Dtype::kF32}, {"i64", Dtype::kI64}, {"u64", Dtype::kU64},
           {"u32", Dtype::kU32}, {"text", Dtype::kU8}})
    EXPECT_EQ(f.Find(name)->dtype, dtype) << name << ": the dtype follows the value type";
  EXPECT_EQ(std::string(f.Find("text")->bytes), "row 1\nrow 2\n");
  EXPECT_TRUE(f.Find("empty")->bytes.empty());
  EXPECT_EQ(f.metadata.at("format"), "test");
}

TEST(Safetensors, ExpectTensorNamesWhatIsMissingOrDifferent) {
  SafetensorsBuilder b;
  b.Values("x", std::vector<std::int64_t>{1, 2});
  const std::string bytes = b.Encode();
  const RawTensorFile f = ParseRawSafetensors(bytes, "file");
  EXPECT_THROW(ExpectTensor(f, "y", Dtype::kI64, 2, "file"), Error);
  try {
    ExpectTensor(f, "x", Dtype::kF64, 2, "file");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "file: tensor 'x' has dtype I64, expected F64");
  }
  try {
    ExpectTensor(f, "x", Dtype::kI64, 3, "file");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "file: tensor 'x' has 2 values, expected 3");
  }
}

TEST(Safetensors, MalformedFilesAreRefusedNamingTheProblem) {
  SafetensorsBuilder b;
  b.Values("x", std::vector<float>{1, 2});
  b.Values("y", std::vector<float>{3});
  const std::string good = b.Encode();
  ExpectRefused("1234", "shorter than its 8-byte header length");
  ExpectRefused(good.substr(0, 20), "exceeds the file size");
  ExpectRefused(WithHeader(good, "[1, 2]"), "header is not a JSON object");
  ExpectRefused(WithHeader(good, R"({"x":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}})"), "unsupported dtype \"F16\"");
  ExpectRefused(WithHeader(good, R"({"x":{"dtype":"F32","shape":[-1],"data_offsets":[0,8]}})"), "bad shape");
  ExpectRefused(WithHeader(good, R"({"x":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})"), "has 8 bytes for shape [3]");
  ExpectRefused(WithHeader(good, R"({"x":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})"), "lie outside");
  ExpectRefused(WithHeader(good, R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                 R"("y":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})"),
                "overlap");
  ExpectRefused(WithHeader(good, R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"x":{}})"), "duplicate key 'x'");
  ExpectRefused(WithHeader(good, R"({"__metadata__":{"k":1}})"), "metadata value 'k' is not a string");
  // A gap, and bytes after the last tensor: refused only where every byte
  // must belong to a tensor.
  const std::string gap = WithHeader(good, R"({"y":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})");
  EXPECT_NO_THROW(ParseRawSafetensors(gap, "file"));
  ExpectRefused(gap, "the data bytes [0, 8) belong to no tensor", {true});
  ExpectRefused(good + "xxxx", "belong to no tensor (unexpected bytes at the end)", {true});
}

}  // namespace
}  // namespace pf
