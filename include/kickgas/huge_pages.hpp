#pragma once
// An allocator that asks the kernel for transparent huge pages (2 MiB) for large arrays.
//
// In a large system every event touches a few dozen cache lines at random places of arrays much
// larger than the caches, and with 4 KiB pages nearly each of them also misses the TLB, whose
// page walk misses the caches again. With 2 MiB pages the engine's arrays at N = 10^6 take about
// a hundred TLB entries. Arrays below 4 MiB, and systems where the kernel does not offer huge
// pages, get ordinary memory (the advice is a hint: nothing changes but the speed).
#include <cstddef>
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
    void* p = std::aligned_alloc(kHugePage, rounded(bytes));
    if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(p, rounded(bytes), MADV_HUGEPAGE);
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (!huge(bytes)) ::operator delete(p, std::align_val_t{alignof(T)});
    else std::free(p);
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
