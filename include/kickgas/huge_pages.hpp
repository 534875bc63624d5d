#pragma once
// An allocator that asks the kernel for transparent huge pages (2 MiB) for large arrays.
//
// In a large system every event touches a few dozen cache lines at random places of arrays much
// larger than the caches, and with 4 KiB pages nearly each of them also misses the TLB, whose
// page walk misses the caches again. With 2 MiB pages the engine's arrays at N = 10^6 take about
// a hundred TLB entries. Arrays below 4 MiB, and systems where the kernel does not offer huge
// pages, get ordinary memory (the advice is a hint: nothing changes but the speed).
//
// The large arrays are mapped from the kernel and unmapped when freed, never taken from the
// malloc heap, so that a freed array goes back at once. From the heap, the arrays that grow or
// come and go (the queue's chunk pool, the renumbering's sort keys) left free holes that the
// process kept: 99 MB at N = 10^6 in 3D, a third of its peak (docs/performance.md).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace kickgas {

template <class T>
class HugePageAllocator {
 public:
  using value_type = T;
  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (!huge(bytes)) return static_cast<T*>(::operator new(bytes, std::align_val_t{alignof(T)}));
    const std::size_t size = rounded(bytes);
#if defined(__linux__)
    // A mapping one huge page longer, trimmed at both ends to a 2 MiB boundary.
    void* const map = mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (map == MAP_FAILED) throw std::bad_alloc();
    const auto start = reinterpret_cast<std::uintptr_t>(map);
    const std::uintptr_t aligned = (start + kHugePage - 1) / kHugePage * kHugePage;
    if (aligned > start) munmap(map, aligned - start);
    munmap(reinterpret_cast<void*>(aligned + size), start + kHugePage - aligned);
#if defined(MADV_HUGEPAGE)
    madvise(reinterpret_cast<void*>(aligned), size, MADV_HUGEPAGE);
#endif
    return reinterpret_cast<T*>(aligned);
#else
    void* p = std::aligned_alloc(kHugePage, size);
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
#endif
  }
  void deallocate(T* p, std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (!huge(bytes)) ::operator delete(p, std::align_val_t{alignof(T)});
#if defined(__linux__)
    else munmap(p, rounded(bytes));
#else
    else std::free(p);
#endif
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }

 private:
  static constexpr std::size_t kHugePage = std::size_t{1} << 21;
  static bool huge(std::size_t bytes) { return bytes >= 2 * kHugePage; }
  static std::size_t rounded(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }
};

// A vector in huge pages once it is large (the engine's per-particle arrays).
template <class T>
using BigVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace kickgas
