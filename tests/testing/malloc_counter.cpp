// Replaces the global allocation functions to count calls. Linked into a test binary as soon as the
// test refers to allocationCount().
#include <atomic>
#include <cstdlib>
#include <new>

#include "softshape_testing.hpp"

namespace {
std::atomic<std::uint64_t> g_allocations{0};
thread_local std::uint64_t t_allocations = 0;

void* countedAlloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
  if (size == 0) size = 1;
  void* p = std::malloc(size);  // NOLINT(cppcoreguidelines-no-malloc)
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void* countedAlignedAlloc(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
  const auto a = static_cast<std::size_t>(align);
  const std::size_t rounded = ((size == 0 ? 1 : size) + a - 1) / a * a;
  void* p = std::aligned_alloc(a, rounded);  // NOLINT(cppcoreguidelines-no-malloc)
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

namespace softshape::testing {
std::uint64_t allocationCount() noexcept {
  return g_allocations.load(std::memory_order_relaxed);
}
std::uint64_t threadAllocationCount() noexcept {
  return t_allocations;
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
void* operator new(std::size_t size, std::align_val_t align) {
  return countedAlignedAlloc(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return countedAlignedAlloc(size, align);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}  // NOLINT
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}  // NOLINT
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}  // NOLINT
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}  // NOLINT
