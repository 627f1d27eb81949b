// Counts heap allocations for the "allocates nothing" tests by interposing
// the C allocator for the whole test binary (see nn/alloc_counter.h). Each
// function forwards to glibc's own implementation (__libc_*), so behaviour is
// unchanged; only a counter is incremented.
#include "nn/alloc_counter.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <vector>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
std::atomic<long long> g_allocations{0};
void Count() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

extern "C" {
void* malloc(std::size_t n) noexcept {
  Count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  Count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  Count();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  Count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  Count();
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}

namespace pf::testing {
long long HeapAllocations() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace pf::testing

// The counter must see what it is meant to see, or the no-allocation tests
// would pass vacuously.
void* volatile g_sink;
TEST(AllocCounter, CountsNewMallocAndEigen) {
  long long before = pf::testing::HeapAllocations();
  auto* v = new std::vector<int>(100);  // two: the vector and its storage
  g_sink = v;
  delete v;
  EXPECT_EQ(pf::testing::HeapAllocations() - before, 2);
  before = pf::testing::HeapAllocations();
  g_sink = std::malloc(10);
  std::free(g_sink);
  EXPECT_EQ(pf::testing::HeapAllocations() - before, 1);
  before = pf::testing::HeapAllocations();
  {
    Eigen::MatrixXf m(100, 100);
    g_sink = m.data();
  }
  EXPECT_EQ(pf::testing::HeapAllocations() - before, 1);
}
