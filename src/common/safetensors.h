// The safetensors layout (https://github.com/huggingface/safetensors), shared
// by the policy file (agent/policy_file.h) and the training checkpoint
// (agent/checkpoint.h):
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
  void View(std::string name, Dtype dtype, std::vector<std::int64_t> shape, const void* data);
  void Bytes(std::string name, std::string_view bytes);  // a U8 tensor of shape [bytes.size()], copied
  template <typename V>
  void Values(std::string name, Dtype dtype, const std::vector<V>& values) {
    static_assert(std::is_trivially_copyable_v<V>);
    if (sizeof(V) != static_cast<std::size_t>(DtypeBytes(dtype)))
      throw Error("safetensors: tensor " + name + ": the value type does not match its dtype");
    owned_.emplace_back(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(V));
    file_.tensors.push_back({std::move(name), dtype, {static_cast<std::int64_t>(values.size())}, owned_.back()});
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

// Its values, copied out (`count` of them, checked by ExpectTensor).
template <typename V>
std::vector<V> TensorValues(const RawTensor& t) {
  std::vector<V> out(t.bytes.size() / sizeof(V));
  if (!out.empty()) std::memcpy(out.data(), t.bytes.data(), out.size() * sizeof(V));
  return out;
}

}  // namespace pf
