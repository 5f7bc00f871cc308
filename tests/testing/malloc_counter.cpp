// Replaces the global allocation functions to count calls. Linked into a test binary as soon as the
// test refers to allocationCount().
#include <atomic>
#include <cstdlib>
#include <new>

#include "softshape_testing.hpp"

namespace {
std::atomic<std::uint64_t> g_allocations{0};

void* countedAlloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  void* p = std::malloc(size);  // NOLINT(cppcoreguidelines-no-malloc)
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

namespace softshape::testing {
std::uint64_t allocationCount() noexcept {
  return g_allocations.load(std::memory_order_relaxed);
}
}  // namespace softshape::testing

void* operator new(std::size_t size) {
  return countedAlloc(size);
}
void* operator new[](std::size_t size) {
  return countedAlloc(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}  // NOLINT
void operator delete[](void* p) noexcept {
  std::free(p);
}  // NOLINT
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}  // NOLINT
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}  // NOLINT
