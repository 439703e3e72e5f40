// Zero heap allocation in every step and switch, proven twice: (1) a program including this header
// replaces global operator new/delete and interposes malloc/calloc/realloc (glibc's __libc_*
// underneath) and counts every call; (2) it is compiled with EIGEN_RUNTIME_NO_MALLOC and runs the
// steps under Eigen::internal::set_is_malloc_allowed(false), with eigen_assert made active even in
// Release (it also checks every block size on the way). Include it in exactly one translation
// unit of a test program (alloc_test.cpp, alloc_banks_test.cpp), before any Eigen header.
#pragma once
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

namespace proprio_test {
inline std::atomic<long> eigen_assert_failures{0};
inline void eigen_assert_failed(const char* what, const char* file, int line) {
  ++eigen_assert_failures;
  std::fprintf(stderr, "eigen_assert failed: %s (%s:%d)\n", what, file, line);
}
}  // namespace proprio_test
#define eigen_assert(x) \
  do { if (!(x)) ::proprio_test::eigen_assert_failed(#x, __FILE__, __LINE__); } while (false)

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "proprio/proprio.hpp"

namespace {
std::atomic<long> g_allocs{0};
}

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) { ++g_allocs; return __libc_malloc(n); }
void* calloc(std::size_t a, std::size_t b) { ++g_allocs; return __libc_calloc(a, b); }
void* realloc(void* p, std::size_t n) { ++g_allocs; return __libc_realloc(p, n); }
void free(void* p) { __libc_free(p); }
}
void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { ++g_allocs; return __libc_malloc(n ? n : 1); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { ++g_allocs; return __libc_malloc(n ? n : 1); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

using namespace proprio;
using namespace proprio_test;

namespace {

/// Runs `body` with both guards on and returns the number of allocations it made.
template <class F>
long allocations_in(F&& body) {
  const long before = g_allocs.load();
  Eigen::internal::set_is_malloc_allowed(false);
  body();
  Eigen::internal::set_is_malloc_allowed(true);
  return g_allocs.load() - before;
}

/// Feeds every kind of sample: normal, masked, all masked, NaN, an outlier.
template <class Est, class Y, class P>
void exercise(Est& est, const Y& y, const Y& y_bad, const Y& y_nan, const P& p, int steps) {
  for (int k = 0; k < steps; ++k) {
    if constexpr (std::is_same_v<P, std::nullptr_t>) {
      est.step(y);
      est.step(y, ImuMask::only_missing(1));
      est.step(y, ImuMask{3u});
      est.step(y_nan);
      est.step(y_bad);
    } else {
      est.step(y, p);
      est.step(y, p, ImuMask::only_missing(1));
      est.step(y, p, ImuMask{3u});
      est.step(y_nan, p);
      est.step(y_bad, p);
    }
    est.node_displacements();
  }
}

/// The counters must be able to fail: an allocation inside the guarded region is seen.
inline void expect_counters_work() {
  const long n = allocations_in([] {
    Eigen::internal::set_is_malloc_allowed(true);
    // a call of the replaceable operator, which unlike a new-expression may not be elided
    void* volatile p = ::operator new(sizeof(int));
    ::operator delete(p);
  });
  EXPECT_EQ(n, 1);
}

}  // namespace
