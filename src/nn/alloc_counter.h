// Test support: the number of heap allocations made so far by this process.
// Defined only in the test binary (src/nn/alloc_counter_test.cc), which
// interposes malloc / calloc / realloc / the aligned allocators (operator
// new and Eigen both end up there) and counts every call.
#pragma once

namespace pf::testing {

long long HeapAllocations();

}  // namespace pf::testing
