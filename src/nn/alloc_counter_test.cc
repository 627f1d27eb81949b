// Counts heap allocations for the "allocates nothing" tests (see
// support/alloc_counter.h). Two ways, one per build:
//   - normal builds interpose the C allocator for the whole test binary: each
//     function forwards to glibc's own implementation (__libc_*), so
//     behaviour is unchanged; only a counter is incremented;
//   - the sanitizer build (PATHFOLLOW_SANITIZE, docs/reliability.md) must not
//     replace malloc (AddressSanitizer owns it; replacing it crashes the
//     binary before main), so it registers a malloc hook with the sanitizer
//     runtime, which calls it for every user allocation (malloc, calloc,
//     realloc, the aligned allocators and operator new).
#include "support/alloc_counter.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <vector>

namespace {
std::atomic<long long> g_allocations{0};
void Count() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

#if defined(PATHFOLLOW_SANITIZE)

// GCC does not ship <sanitizer/allocator_interface.h>; the declaration is
// the runtime's stable C interface.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void OnMalloc(const volatile void*, std::size_t) { Count(); }
void OnFree(const volatile void*) {}
// Installed during static initialisation, before any test runs.
const int g_hook_installed = __sanitizer_install_malloc_and_free_hooks(OnMalloc, OnFree);
}  // namespace

#else

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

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

#endif

namespace pf::testing {
long long HeapAllocations() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace pf::testing

// The counter must see what it is meant to see, or the no-allocation tests
// would pass vacuously.
void* volatile g_sink;
TEST(AllocCounter, CountsNewMallocAndEigen) {
#if defined(PATHFOLLOW_SANITIZE)
  ASSERT_NE(g_hook_installed, 0) << "the sanitizer runtime refused the malloc hook";
#endif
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
