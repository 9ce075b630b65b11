// A minimal parallel-for for the Monte-Carlo batch: dynamic scheduling over indices [0, n).
//
// Why no persistent pool: a batch is thousands of flights of milliseconds or more each, so spawning
// the workers once per batch costs nothing measurable and leaves no global state behind.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <vector>

namespace quadsim::montecarlo {

/// Snapshot passed to the progress callback.
struct BatchProgress {
  std::size_t done = 0;   ///< indices whose body has returned normally so far
  std::size_t total = 0;  ///< n
  double elapsed_s = 0;   ///< wall time since parallel_for was entered [s] (steady clock)
};

/// std::thread::hardware_concurrency(), or 1 if it is unknown.
unsigned default_thread_count() noexcept;

/// Calls body(index, worker) once for every index in [0, n) on worker threads and returns the
/// number of indices whose body returned normally.
///
/// - threads: requested worker count, 0 = default_thread_count(). min(threads, n) worker threads are
///   spawned; worker ids are in [0, min(threads, n)), one fixed id per thread for the whole call, so
///   the caller may keep one mutable object (e.g. a simulator) per worker id without locking.
/// - Scheduling: each worker takes the next index from a shared atomic counter (no locks in the hot
///   path). Indices are therefore started in increasing order, but finish in any order; results must
///   be written by index (body is called concurrently and must be safe for distinct indices/workers).
/// - stop (may be null): checked before each index is taken. Once *stop is true no new index is
///   handed out; bodies already running finish normally and count as completed.
/// - completed (may be null): resized to n and zero-filled on entry; after return completed[i] == 1
///   exactly for the indices whose body returned normally (the set `stop` leaves done, so an
///   interrupted batch can be resumed with precisely the remaining indices).
/// - progress (may be empty): called on the calling thread about every progress_interval_s
///   (clamped to [1 ms, 1e6 s]) while workers run, and once more after they have all joined, with the
///   final count (skipped when an exception is rethrown). The calling thread does no body work; it
///   only waits and reports, so progress needs no synchronisation of its own.
/// - Exceptions: the first exception thrown by body (or by progress) is captured, no further index
///   is handed out, in-flight bodies finish, all workers are joined, and then that exception is
///   rethrown. Later exceptions are discarded. A body that wants per-run failure records instead of
///   aborting the batch must catch its own exceptions. completed is valid in that case too.
/// Throws std::invalid_argument if body is empty, or if progress is set and progress_interval_s is
/// not > 0. Thread creation failure (std::system_error) is handled like a body exception.
std::size_t parallel_for(std::size_t n, unsigned threads,
                         const std::function<void(std::size_t index, unsigned worker)>& body,
                         const std::atomic<bool>* stop = nullptr,
                         const std::function<void(const BatchProgress&)>& progress = {},
                         double progress_interval_s = 1.0,
                         std::vector<char>* completed = nullptr);

}  // namespace quadsim::montecarlo
