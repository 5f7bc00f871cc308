// Replaces the global allocation functions to count calls. Linked into a test binary as soon as the
// test refers to allocationCount().
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#include "softshape_testing.hpp"

namespace {
std::atomic<std::uint64_t> g_allocations{0};
thread_local std::uint64_t t_allocations = 0;  // constant-initialised: safe inside operator new

void* countedAllocNoThrow(std::size_t size, std::size_t alignment) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
  if (size == 0) size = 1;
  if (alignment <= alignof(std::max_align_t))
    return std::malloc(size);  // NOLINT(cppcoreguidelines-no-malloc)
  // aligned_alloc wants a size that is a multiple of the alignment.
  return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
}

void* countedAlloc(std::size_t size, std::size_t alignment = alignof(std::max_align_t)) {
  void* p = countedAllocNoThrow(size, alignment);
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
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return countedAllocNoThrow(size, alignof(std::max_align_t));
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return countedAllocNoThrow(size, alignof(std::max_align_t));
}
void* operator new(std::size_t size, std::align_val_t a) {
  return countedAlloc(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return countedAlloc(size, static_cast<std::size_t>(a));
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
