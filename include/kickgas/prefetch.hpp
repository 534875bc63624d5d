#pragma once
// A prefetch the compiler keeps. GCC drops a loop whose body has nothing but
// __builtin_prefetch in it (the builtin has no side effect to it, and side-effect-free loops may
// be removed), which is what a read-ahead over a list is; an asm statement marked volatile is
// never dropped. A hint only: it reads nothing into the program and cannot fault.
namespace kickgas {

inline void prefetch(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p);
  asm volatile("" : : "r"(p));
#endif
}

// The same for a line about to be written (prefetchw: fetched for ownership).
inline void prefetch_for_write(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetchw %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p, 1);
  asm volatile("" : : "r"(p));
#endif
}

}  // namespace kickgas
