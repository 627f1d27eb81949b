#include "common/checksum.h"

#include <zlib.h>

#include <algorithm>
#include <climits>

namespace pf {

std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc) {
  uLong c = crc;
  const auto* p = reinterpret_cast<const Bytef*>(bytes.data());
  std::size_t n = bytes.size();
  while (n > 0) {  // zlib takes a uInt length: feed at most 1 GiB at a time
    const std::size_t chunk = std::min<std::size_t>(n, 1u << 30);
    c = crc32(c, p, static_cast<uInt>(chunk));
    p += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

}  // namespace pf
