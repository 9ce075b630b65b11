// Heap-allocation counters of the benchmark binary (issue 7: "zero heap allocations per sample").
//
// alloc_counter.cpp replaces the global operator new/delete (all C++17 forms) and, on glibc, also
// interposes malloc/calloc/realloc, so allocations made inside the SUNDIALS shared libraries (C code,
// malloc) are counted too. Counters are process-wide atomics (relaxed: we only read them between
// phases on the measuring thread).
#pragma once

#include <cstdint>

namespace quadsim::bench {

struct AllocCounts {
  std::int64_t operator_new = 0;  ///< calls of any operator new / new[]
  std::int64_t malloc = 0;        ///< calls of malloc/calloc/realloc (includes those made by operator new)
};

/// Current totals since program start.
AllocCounts alloc_counts();

/// True when malloc itself is interposed (glibc); false means only operator new is counted.
bool malloc_counted();

/// While enabled, the first `max_traces` allocations print a backtrace to stderr (for finding one).
void set_alloc_trace(bool enabled, int max_traces = 5);

}  // namespace quadsim::bench
