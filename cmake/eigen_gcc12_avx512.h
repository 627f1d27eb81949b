// Included first in every translation unit of this project by GCC older than
// 13 (CMakeLists.txt). GCC 12's AVX-512 intrinsics start from
// _mm512_undefined_ps() (a deliberately uninitialised register), and once
// Eigen's packet code is inlined into ours GCC reports it as
// -Wmaybe-uninitialized at our call site: hundreds of false positives that
// GCC 13 no longer emits. The pragma covers only the text of Eigen's headers
// and the intrinsics headers they pull in, so a warning whose location is in
// project code is still reported.
#pragma once
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#pragma GCC diagnostic pop
