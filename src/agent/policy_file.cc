#include "agent/policy_file.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "common/error.h"
#include "common/io.h"
#include "common/safetensors.h"

namespace pf {

static_assert(sizeof(float) == 4, "float32 required");

const nn::Tensor* TensorFile::Find(const std::string& name) const {
  for (const nn::Tensor& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

std::string EncodeSafetensors(const TensorFile& f) {
  RawTensorFile raw;
  raw.metadata = f.metadata;
  for (const nn::Tensor& t : f.tensors) {
    std::int64_t n = 1;
    for (auto d : t.shape) n *= d;
    if (static_cast<std::size_t>(n) != t.data.size())
      throw Error("policy file: tensor " + t.name + " has " + std::to_string(t.data.size()) +
                  " values for shape " + nn::ShapeString(t.shape));
    raw.tensors.push_back({t.name, Dtype::kF32, t.shape,
                           std::string_view(reinterpret_cast<const char*>(t.data.data()), t.data.size() * 4)});
  }
  return EncodeRawSafetensors(raw);
}

TensorFile DecodeSafetensors(const std::string& bytes, const std::string& where) {
  const std::string fail_prefix = where + ": not a valid policy file";
  const RawTensorFile raw = ParseRawSafetensors(bytes, fail_prefix);
  TensorFile f;
  f.metadata = raw.metadata;
  for (const RawTensor& r : raw.tensors) {
    if (r.dtype != Dtype::kF32)
      throw Error(fail_prefix + ": tensor '" + r.name + "' has dtype \"" + DtypeName(r.dtype) +
                  "\", expected \"F32\"");
    nn::Tensor t;
    t.name = r.name;
    t.shape = r.shape;
    t.data.resize(r.count());
    std::memcpy(t.data.data(), r.bytes.data(), r.bytes.size());
    for (std::size_t k = 0; k < t.data.size(); ++k)
      if (!std::isfinite(t.data[k]))
        throw Error(fail_prefix + ": tensor '" + r.name + "' holds a non-finite value (NaN or infinity) at index " +
                    std::to_string(k));
    f.tensors.push_back(std::move(t));
  }
  return f;
}

void SaveTensorFile(const TensorFile& f, const std::string& path) { WriteFileAtomic(path, EncodeSafetensors(f)); }

TensorFile LoadTensorFile(const std::string& path) { return DecodeSafetensors(ReadFile(path, kPolicyFileLimit), path); }

}  // namespace pf
