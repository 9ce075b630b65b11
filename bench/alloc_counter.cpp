// Counting replacements of the global allocation functions (see alloc_counter.hpp).
#include "alloc_counter.hpp"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#if defined(__GLIBC__)
#include <execinfo.h>
#include <unistd.h>
#define QUADSIM_BENCH_INTERPOSE_MALLOC 1
#else
#define QUADSIM_BENCH_INTERPOSE_MALLOC 0
#endif

namespace {

std::atomic<std::int64_t> g_new{0};
std::atomic<std::int64_t> g_malloc{0};
std::atomic<int> g_traces_left{0};

#if QUADSIM_BENCH_INTERPOSE_MALLOC
// backtrace() may allocate on its first call (it loads libgcc_s): do not trace the tracer.
thread_local bool t_in_trace = false;

void maybe_trace(const char* what, std::size_t size) {
  if (g_traces_left.load(std::memory_order_relaxed) <= 0 || t_in_trace) return;
  if (g_traces_left.fetch_sub(1, std::memory_order_relaxed) <= 0) return;
  t_in_trace = true;
  char head[96];
  const int n = std::snprintf(head, sizeof head, "quadsim_bench: %s(%zu) inside a measured window:\n", what, size);
  if (n > 0) (void)!write(2, head, static_cast<std::size_t>(n));
  void* frames[48];
  const int depth = backtrace(frames, 48);
  backtrace_symbols_fd(frames, depth, 2);
  t_in_trace = false;
}
#else
void maybe_trace(const char*, std::size_t) {}
#endif

void* counted_new(std::size_t size) {
  g_new.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(size ? size : 1);
  if (!p) throw std::bad_alloc();
  return p;
}

void* counted_new_aligned(std::size_t size, std::align_val_t al) {
  g_new.fetch_add(1, std::memory_order_relaxed);
  maybe_trace("operator new(aligned)", size);
  const std::size_t a = static_cast<std::size_t>(al);
  void* p = std::aligned_alloc(a, (size + a - 1) / a * a);  // size must be a multiple of the alignment
  if (!p) throw std::bad_alloc();
  return p;
}

}  // namespace

namespace quadsim::bench {
AllocCounts alloc_counts() {
  return {g_new.load(std::memory_order_relaxed), g_malloc.load(std::memory_order_relaxed)};
}
bool malloc_counted() { return QUADSIM_BENCH_INTERPOSE_MALLOC != 0; }
void set_alloc_trace(bool enabled, int max_traces) {
  g_traces_left.store(enabled ? max_traces : 0, std::memory_order_relaxed);
}
}  // namespace quadsim::bench

// ---- C++ allocation functions (replaceable, [new.delete]) ----
void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_new(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_new(n); } catch (...) { return nullptr; }
}
void* operator new(std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try { return counted_new_aligned(n, a); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try { return counted_new_aligned(n, a); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

#if QUADSIM_BENCH_INTERPOSE_MALLOC
// ---- C allocation functions: glibc's own entry points do the work, we only count. The executable
// exports these (ENABLE_EXPORTS), so libsundials' calls bind here too. ----
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  maybe_trace("malloc", n);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  maybe_trace("calloc", n * s);
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  maybe_trace("realloc", n);
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
}
#endif
