// CRC-32 (the zlib / PNG / gzip polynomial) of a byte range; used by the
// checkpoint format (docs/reliability.md) to detect damaged files. SHA-256
// (FIPS 180-4) names the inputs of an evaluation in its results.json, so a
// reader can check them with `sha256sum`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace pf {

// CRC-32 of `bytes`, continuing from `crc` (0 to start).
std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc = 0);

// SHA-256 of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

}  // namespace pf
