// Test support: the number of heap allocations made so far by this process.
// Defined only in the test binary (src/nn/alloc_counter_test.cc), which
// counts every malloc / calloc / realloc / aligned allocation (operator new
// and Eigen both end up there): by interposing the C allocator in normal
// builds, through the sanitizer runtime's malloc hook in the sanitizer build
// (docs/reliability.md).
#pragma once

namespace pf::testing {

long long HeapAllocations();

}  // namespace pf::testing
