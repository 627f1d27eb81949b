// CRC-32 (the zlib / PNG / gzip polynomial) of a byte range; used by the
// checkpoint format (docs/reliability.md) to detect damaged files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace pf {

// CRC-32 of `bytes`, continuing from `crc` (0 to start).
std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc = 0);

}  // namespace pf
