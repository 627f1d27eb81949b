#include "agent/policy_file.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "common/json_strict.h"

namespace pf {

static_assert(sizeof(float) == 4, "float32 required");

const nn::Tensor* TensorFile::Find(const std::string& name) const {
  for (const nn::Tensor& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

std::string EncodeSafetensors(const TensorFile& f) {
  nlohmann::ordered_json header;
  std::uint64_t offset = 0;
  for (const nn::Tensor& t : f.tensors) {
    std::int64_t n = 1;
    for (auto d : t.shape) n *= d;
    if (static_cast<std::size_t>(n) != t.data.size())
      throw Error("policy file: tensor " + t.name + " has " + std::to_string(t.data.size()) +
                  " values for shape " + nn::ShapeString(t.shape));
    const std::uint64_t bytes = t.data.size() * 4;
    header[t.name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  header["__metadata__"] = f.metadata;
  std::string h = header.dump();
  while ((8 + h.size()) % 8 != 0) h += ' ';  // align the data (the format allows trailing spaces)
  std::string out(8, '\0');
  const std::uint64_t n = h.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  out += h;
  out.reserve(out.size() + offset);
  for (const nn::Tensor& t : f.tensors) {
    for (float v : t.data) {
      std::uint32_t u;
      std::memcpy(&u, &v, 4);
      for (int i = 0; i < 4; ++i) out += static_cast<char>((u >> (8 * i)) & 0xff);
    }
  }
  return out;
}

TensorFile DecodeSafetensors(const std::string& bytes, const std::string& where) {
  auto fail = [&](const std::string& why) -> void { throw Error(where + ": not a valid policy file: " + why); };
  if (bytes.size() < 8) fail("shorter than its 8-byte header length");
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  if (n > bytes.size() - 8) fail("header length " + std::to_string(n) + " exceeds the file size");
  nlohmann::json header;
  try {
    header = ParseJsonStrict(std::string_view(bytes).substr(8, static_cast<std::size_t>(n)), "header");
  } catch (const Error& e) {
    fail(e.what());  // "header: not JSON (...)" or "header: duplicate key 'NAME'"
  }
  if (!header.is_object()) fail("header is not a JSON object");
  const std::uint64_t data_size = bytes.size() - 8 - n;
  const char* data = bytes.data() + 8 + n;
  TensorFile f;
  struct Extent {
    std::uint64_t begin, end;
    const std::string* name;
  };
  std::vector<Extent> extents;
  for (auto it = header.begin(); it != header.end(); ++it) {
    if (it.key() == "__metadata__") {
      if (!it->is_object()) fail("__metadata__ is not an object");
      for (auto m = it->begin(); m != it->end(); ++m) {
        if (!m->is_string()) fail("metadata value '" + m.key() + "' is not a string");
        f.metadata[m.key()] = m->get<std::string>();
      }
      continue;
    }
    const nlohmann::json& e = *it;
    const std::string& name = it.key();
    if (!e.is_object() || !e.contains("dtype") || !e.contains("shape") || !e.contains("data_offsets"))
      fail("tensor '" + name + "' lacks dtype, shape or data_offsets");
    if (e["dtype"] != "F32") fail("tensor '" + name + "' has dtype " + e["dtype"].dump() + ", expected \"F32\"");
    nn::Tensor t;
    t.name = name;
    std::uint64_t count = 1;
    if (!e["shape"].is_array()) fail("tensor '" + name + "' has a bad shape");
    for (const auto& d : e["shape"]) {
      if (!d.is_number_integer() || (!d.is_number_unsigned() && d.get<std::int64_t>() < 0) ||
          (d.is_number_unsigned() && d.get<std::uint64_t>() > (1u << 28)) ||
          (!d.is_number_unsigned() && d.get<std::int64_t>() > (1 << 28)))
        fail("tensor '" + name + "' has a bad shape " + e["shape"].dump());
      t.shape.push_back(d.get<std::int64_t>());
      count *= static_cast<std::uint64_t>(t.shape.back());
      if (count > (1ULL << 32)) fail("tensor '" + name + "' is too large");
    }
    const auto& off = e["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      fail("tensor '" + name + "' has bad data_offsets " + off.dump());
    const std::uint64_t b = off[0].get<std::uint64_t>(), end = off[1].get<std::uint64_t>();
    if (b > end || end > data_size)
      fail("tensor '" + name + "' data_offsets " + off.dump() + " lie outside the file's " +
           std::to_string(data_size) + " data bytes (truncated?)");
    if (end - b != count * 4) fail("tensor '" + name + "' has " + std::to_string(end - b) + " bytes for shape " +
                                   nn::ShapeString(t.shape));
    t.data.resize(count);
    for (std::uint64_t k = 0; k < count; ++k) {
      std::uint32_t u = 0;
      for (int i = 0; i < 4; ++i)
        u |= static_cast<std::uint32_t>(static_cast<unsigned char>(data[b + 4 * k + i])) << (8 * i);
      std::memcpy(&t.data[k], &u, 4);
      if (!std::isfinite(t.data[k]))
        fail("tensor '" + name + "' holds a non-finite value (NaN or infinity) at index " + std::to_string(k));
    }
    extents.push_back({b, end, &it.key()});
    f.tensors.push_back(std::move(t));
  }
  // No two tensors may share bytes (an empty tensor occupies none).
  std::sort(extents.begin(), extents.end(), [](const Extent& x, const Extent& y) {
    return x.begin != y.begin ? x.begin < y.begin : x.end < y.end;
  });
  const Extent* prev = nullptr;
  for (const Extent& x : extents) {
    if (x.begin == x.end) continue;
    if (prev && x.begin < prev->end)
      fail("tensors '" + *prev->name + "' and '" + *x.name + "' overlap in the data (data_offsets)");
    prev = &x;
  }
  return f;
}

void SaveTensorFile(const TensorFile& f, const std::string& path) { WriteFileAtomic(path, EncodeSafetensors(f)); }

TensorFile LoadTensorFile(const std::string& path) { return DecodeSafetensors(ReadFile(path), path); }

}  // namespace pf
