// Bounded reading of a binary blob held in memory (checkpoint sections):
// every read is checked against the bytes that remain, so a damaged length
// field gives a clear pf::Error instead of a huge allocation or a read past
// the end. Values are in native (little-endian) byte order.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

#include "common/error.h"

namespace pf {

class ByteReader {
 public:
  // `where` prefixes every error ("RUN/checkpoint.bin: section 'run'").
  ByteReader(std::string_view bytes, std::string where) : bytes_(bytes), where_(std::move(where)) {}

  std::size_t remaining() const { return bytes_.size() - pos_; }
  bool at_end() const { return pos_ == bytes_.size(); }
  const std::string& where() const { return where_; }

  // Throws "<where>: <what>".
  [[noreturn]] void Fail(const std::string& what) const { throw Error(where_ + ": " + what); }

  template <typename T>
  T Get(const char* field) {
    static_assert(std::is_trivially_copyable_v<T>, "plain values only");
    if (remaining() < sizeof(T)) Fail(std::string("truncated at ") + field);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }

  // n raw bytes; n is checked against what remains before anything is taken.
  std::string_view Bytes(std::uint64_t n, const char* field) {
    if (n > remaining())
      Fail(std::string(field) + " has length " + std::to_string(n) + " but only " + std::to_string(remaining()) +
           " bytes remain");
    const std::string_view out = bytes_.substr(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return out;
  }

  // A u64 length followed by that many bytes.
  std::string String(const char* field) { return std::string(Bytes(Get<std::uint64_t>(field), field)); }

  void ExpectEnd() const {
    if (!at_end()) Fail(std::to_string(remaining()) + " unexpected bytes at the end");
  }

 private:
  std::string_view bytes_;
  std::string where_;
  std::size_t pos_ = 0;
};

}  // namespace pf
