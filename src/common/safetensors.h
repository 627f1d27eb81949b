// The safetensors layout (https://github.com/huggingface/safetensors), shared
// by the policy file (agent/policy_file.h) and the training checkpoint
// (train/checkpoint.h):
//
//   bytes 0..7   N, the JSON header's length (unsigned 64-bit little-endian)
//   bytes 8..8+N the JSON header: for every tensor
//                  "name": {"dtype": "F32", "shape": [...], "data_offsets": [b, e]}
//                and optionally "__metadata__": {string: string}
//   the rest     the tensors' raw little-endian bytes, row-major, at [b, e)
//                relative to the end of the header
//
// Parsing checks the structure (lengths, offsets inside the data, byte
// counts against dtype and shape, no key twice in any JSON object, no two
// tensors sharing bytes) and returns views into the caller's bytes; what a
// tensor must hold is for the caller to check.
#pragma once

#include <cstdint>
#include <cstring>
#include <deque>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "common/error.h"

namespace pf {

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the safetensors files are written from memory: a little-endian machine is required"
#endif

enum class Dtype { kF64, kF32, kI64, kU64, kU32, kU8 };

const char* DtypeName(Dtype d);  // "F64", "F32", ...
int DtypeBytes(Dtype d);

// The dtype that holds values of type V.
template <typename V>
constexpr Dtype DtypeOf() {
  if constexpr (std::is_same_v<V, double>) return Dtype::kF64;
  else if constexpr (std::is_same_v<V, float>) return Dtype::kF32;
  else if constexpr (std::is_same_v<V, std::int64_t>) return Dtype::kI64;
  else if constexpr (std::is_same_v<V, std::uint64_t>) return Dtype::kU64;
  else if constexpr (std::is_same_v<V, std::uint32_t>) return Dtype::kU32;
  else {
    static_assert(std::is_same_v<V, std::uint8_t>, "no safetensors dtype holds this type");
    return Dtype::kU8;
  }
}

// The header length of the first 8 bytes of `bytes` (little-endian), or -1
// if `bytes` is shorter than 8 or the length exceeds what follows them.
std::int64_t SafetensorsHeaderLength(std::string_view bytes);

// One tensor: `bytes` are its values in memory order (row-major).
struct RawTensor {
  std::string name;
  Dtype dtype = Dtype::kF32;
  std::vector<std::int64_t> shape;
  std::string_view bytes;

  std::uint64_t count() const;  // product of the shape
};

struct RawTensorFile {
  std::vector<RawTensor> tensors;  // written in this order; parsed ones come sorted by name
  std::map<std::string, std::string> metadata;

  const RawTensor* Find(const std::string& name) const;
};

// Collects the tensors of a file to write: arrays are viewed (they must
// outlive Encode), small values are copied and owned here.
class SafetensorsBuilder {
 public:
  template <typename V>
  void View(std::string name, std::vector<std::int64_t> shape, const V* data) {
    RawTensor t{std::move(name), DtypeOf<V>(), std::move(shape), {}};
    t.bytes = std::string_view(reinterpret_cast<const char*>(data), t.count() * sizeof(V));
    file_.tensors.push_back(std::move(t));
  }
  void Bytes(std::string name, std::string_view bytes);  // a U8 tensor of shape [bytes.size()], copied
  template <typename V>
  void Values(std::string name, const std::vector<V>& values) {
    owned_.emplace_back(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(V));
    file_.tensors.push_back(
        {std::move(name), DtypeOf<V>(), {static_cast<std::int64_t>(values.size())}, owned_.back()});
  }
  std::map<std::string, std::string>& metadata() { return file_.metadata; }
  std::string Encode() const;

 private:
  RawTensorFile file_;
  std::deque<std::string> owned_;  // a deque: growing it moves no string the views point into
};

// Options of the parser.
struct SafetensorsRules {
  // Every byte of the data must belong to exactly one tensor (the
  // safetensors format requires this; the policy reader has always accepted
  // gaps, so it leaves this off).
  bool require_dense = false;
};

// Serialises `f` (tensors in the given order, the header padded with spaces
// to a multiple of 8 bytes). Throws pf::Error if a tensor's byte count does
// not match its dtype and shape.
std::string EncodeRawSafetensors(const RawTensorFile& f);

// Parses `bytes`; the returned views point into `bytes`. Throws pf::Error
// "<fail_prefix>: <why>" naming the tensor or key.
RawTensorFile ParseRawSafetensors(std::string_view bytes, const std::string& fail_prefix,
                                  const SafetensorsRules& rules = {});

}  // namespace pf

namespace pf {

// The tensor `name` of `f` with `dtype` and `count` elements, or pf::Error
// "<where>: ..." saying what is missing or different.
const RawTensor& ExpectTensor(const RawTensorFile& f, const std::string& name, Dtype dtype, std::uint64_t count,
                              const std::string& where);

// The values of tensor `name` (ExpectTensor with V's dtype), copied out.
template <typename V>
std::vector<V> ExpectValues(const RawTensorFile& f, const std::string& name, std::uint64_t count,
                            const std::string& where) {
  const RawTensor& t = ExpectTensor(f, name, DtypeOf<V>(), count, where);
  std::vector<V> out(static_cast<std::size_t>(count));
  if (!out.empty()) std::memcpy(out.data(), t.bytes.data(), out.size() * sizeof(V));
  return out;
}

}  // namespace pf
