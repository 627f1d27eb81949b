#include "common/safetensors.h"

#include <algorithm>
#include <cstring>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/json_strict.h"

namespace pf {

namespace {

struct DtypeInfo {
  Dtype dtype;
  const char* name;
  int bytes;
};
constexpr DtypeInfo kDtypes[] = {{Dtype::kF64, "F64", 8}, {Dtype::kF32, "F32", 4}, {Dtype::kI64, "I64", 8},
                                 {Dtype::kU64, "U64", 8}, {Dtype::kU32, "U32", 4}, {Dtype::kU8, "U8", 1}};

const DtypeInfo& Info(Dtype d) {
  for (const DtypeInfo& i : kDtypes)
    if (i.dtype == d) return i;
  throw Error("safetensors: unknown dtype");
}

// A dimension above this, or a tensor of more elements than kMaxCount, is
// refused before anything is sized from it.
constexpr std::int64_t kMaxDim = std::int64_t{1} << 28;
constexpr std::uint64_t kMaxCount = std::uint64_t{1} << 32;

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace

const char* DtypeName(Dtype d) { return Info(d).name; }

std::int64_t SafetensorsHeaderLength(std::string_view bytes) {
  if (bytes.size() < 8) return -1;
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  return n > bytes.size() - 8 ? -1 : static_cast<std::int64_t>(n);
}
int DtypeBytes(Dtype d) { return Info(d).bytes; }

std::uint64_t RawTensor::count() const {
  std::uint64_t n = 1;
  for (auto d : shape) n *= static_cast<std::uint64_t>(d);
  return n;
}

const RawTensor* RawTensorFile::Find(const std::string& name) const {
  for (const RawTensor& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

std::string EncodeRawSafetensors(const RawTensorFile& f) {
  nlohmann::ordered_json header;
  std::uint64_t offset = 0;
  for (const RawTensor& t : f.tensors) {
    const std::uint64_t bytes = t.count() * static_cast<std::uint64_t>(DtypeBytes(t.dtype));
    if (bytes != t.bytes.size())
      throw Error("safetensors: tensor " + t.name + " has " + std::to_string(t.bytes.size()) + " bytes for its shape");
    header[t.name] = {{"dtype", DtypeName(t.dtype)}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  header["__metadata__"] = f.metadata;
  std::string h = DumpJson(header);
  while ((8 + h.size()) % 8 != 0) h += ' ';  // align the data (the format allows trailing spaces)
  std::string out(8, '\0');
  const std::uint64_t n = h.size();
  for (int i = 0; i < 8; ++i) out[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  out.reserve(out.size() + h.size() + offset);
  out += h;
  for (const RawTensor& t : f.tensors) out.append(t.bytes.data(), t.bytes.size());
  return out;
}

void SafetensorsBuilder::Bytes(std::string name, std::string_view bytes) {
  owned_.emplace_back(bytes);
  file_.tensors.push_back({std::move(name), Dtype::kU8, {static_cast<std::int64_t>(bytes.size())}, owned_.back()});
}

std::string SafetensorsBuilder::Encode() const { return EncodeRawSafetensors(file_); }

const RawTensor& ExpectTensor(const RawTensorFile& f, const std::string& name, Dtype dtype, std::uint64_t count,
                              const std::string& where) {
  const RawTensor* t = f.Find(name);
  if (t == nullptr) throw Error(where + ": tensor '" + name + "' is missing");
  if (t->dtype != dtype)
    throw Error(where + ": tensor '" + name + "' has dtype " + DtypeName(t->dtype) + ", expected " + DtypeName(dtype));
  if (t->count() != count)
    throw Error(where + ": tensor '" + name + "' has " + std::to_string(t->count()) + " values, expected " +
                std::to_string(count));
  return *t;
}

RawTensorFile ParseRawSafetensors(std::string_view bytes, const std::string& fail_prefix,
                                  const SafetensorsRules& rules) {
  auto fail = [&](const std::string& why) -> void { throw Error(fail_prefix + ": " + why); };
  if (bytes.size() < 8) fail("shorter than its 8-byte header length");
  const std::int64_t header_length = SafetensorsHeaderLength(bytes);
  if (header_length < 0) {
    std::uint64_t n = 0;
    std::memcpy(&n, bytes.data(), 8);
    fail("header length " + std::to_string(n) + " exceeds the file size");
  }
  const auto n = static_cast<std::uint64_t>(header_length);
  nlohmann::json header;
  try {
    header = ParseJsonStrict(bytes.substr(8, static_cast<std::size_t>(n)), "header");
  } catch (const Error& e) {
    fail(e.what());  // "header: not JSON (...)" or "header: duplicate key 'NAME'"
  }
  if (!header.is_object()) fail("header is not a JSON object");
  const std::uint64_t data_size = bytes.size() - 8 - n;
  const std::string_view data = bytes.substr(8 + static_cast<std::size_t>(n));
  RawTensorFile f;
  struct Extent {
    std::uint64_t begin, end;
    std::string name;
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
    RawTensor t;
    t.name = name;
    const DtypeInfo* info = nullptr;
    for (const DtypeInfo& i : kDtypes)
      if (e["dtype"] == i.name) info = &i;
    if (info == nullptr) fail("tensor '" + name + "' has an unsupported dtype " + e["dtype"].dump());
    t.dtype = info->dtype;
    std::uint64_t count = 1;
    if (!e["shape"].is_array()) fail("tensor '" + name + "' has a bad shape");
    for (const auto& d : e["shape"]) {
      if (!d.is_number_integer() || (!d.is_number_unsigned() && d.get<std::int64_t>() < 0) ||
          (d.is_number_unsigned() && d.get<std::uint64_t>() > static_cast<std::uint64_t>(kMaxDim)) ||
          (!d.is_number_unsigned() && d.get<std::int64_t>() > kMaxDim))
        fail("tensor '" + name + "' has a bad shape " + e["shape"].dump());
      t.shape.push_back(d.get<std::int64_t>());
      count *= static_cast<std::uint64_t>(t.shape.back());
      if (count > kMaxCount) fail("tensor '" + name + "' is too large");
    }
    const auto& off = e["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      fail("tensor '" + name + "' has bad data_offsets " + off.dump());
    const std::uint64_t b = off[0].get<std::uint64_t>(), end = off[1].get<std::uint64_t>();
    if (b > end || end > data_size)
      fail("tensor '" + name + "' data_offsets " + off.dump() + " lie outside the file's " +
           std::to_string(data_size) + " data bytes (truncated?)");
    if (end - b != count * static_cast<std::uint64_t>(info->bytes))
      fail("tensor '" + name + "' has " + std::to_string(end - b) + " bytes for shape " + ShapeText(t.shape));
    t.bytes = data.substr(static_cast<std::size_t>(b), static_cast<std::size_t>(end - b));
    extents.push_back({b, end, name});
    f.tensors.push_back(std::move(t));
  }
  // No two tensors may share bytes (an empty tensor occupies none).
  std::sort(extents.begin(), extents.end(), [](const Extent& x, const Extent& y) {
    return x.begin != y.begin ? x.begin < y.begin : x.end < y.end;
  });
  const Extent* prev = nullptr;
  std::uint64_t covered = 0;
  for (const Extent& x : extents) {
    if (x.begin == x.end) continue;
    if (prev && x.begin < prev->end)
      fail("tensors '" + prev->name + "' and '" + x.name + "' overlap in the data (data_offsets)");
    if (rules.require_dense && x.begin != covered)
      fail("the data bytes [" + std::to_string(covered) + ", " + std::to_string(x.begin) +
           ") belong to no tensor (data_offsets)");
    covered = x.end;
    prev = &x;
  }
  if (rules.require_dense && covered != data_size)
    fail("the data bytes [" + std::to_string(covered) + ", " + std::to_string(data_size) +
         ") belong to no tensor (unexpected bytes at the end)");
  return f;
}

}  // namespace pf
