// parallel_for — see thread_pool.hpp for the contract.
#include "quadsim/montecarlo/thread_pool.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace quadsim::montecarlo {

unsigned default_thread_count() noexcept {
  const unsigned h = std::thread::hardware_concurrency();
  return h == 0 ? 1u : h;
}

std::size_t parallel_for(std::size_t n, unsigned threads,
                         const std::function<void(std::size_t, unsigned)>& body,
                         const std::atomic<bool>* stop,
                         const std::function<void(const BatchProgress&)>& progress,
                         double progress_interval_s, std::vector<char>* completed) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  if (!body) throw std::invalid_argument("parallel_for: body is empty");
  if (progress && !(progress_interval_s > 0.0)) {
    throw std::invalid_argument("parallel_for: progress_interval_s must be > 0");
  }
  if (completed) completed->assign(n, 0);
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  if (n == 0) {
    if (progress) progress(BatchProgress{0, 0, elapsed()});
    return 0;
  }

  const unsigned workers =
      static_cast<unsigned>(std::min<std::size_t>(threads == 0 ? default_thread_count() : threads, n));

  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> abort{false};
  std::mutex mutex;  // guards running and first_error (off the hot path)
  std::condition_variable all_done;
  unsigned running = workers;
  std::exception_ptr first_error;

  const auto record_error = [&](std::exception_ptr e) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!first_error) first_error = std::move(e);
    abort.store(true, std::memory_order_relaxed);
  };
  const auto finished_one = [&](unsigned count) {
    const std::lock_guard<std::mutex> lock(mutex);
    running -= count;
    if (running == 0) all_done.notify_all();
  };

  const auto work = [&](unsigned worker) {
    while (!abort.load(std::memory_order_relaxed) &&
           !(stop && stop->load(std::memory_order_acquire))) {
      const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= n) break;
      try {
        body(i, worker);
      } catch (...) {
        record_error(std::current_exception());
        break;
      }
      if (completed) (*completed)[i] = 1;  // distinct elements: no race; published by join()
      done.fetch_add(1, std::memory_order_relaxed);
    }
    finished_one(1);
  };

  std::vector<std::thread> pool;
  pool.reserve(workers);
  try {
    for (unsigned w = 0; w < workers; ++w) pool.emplace_back(work, w);
  } catch (...) {
    record_error(std::current_exception());
    finished_one(workers - static_cast<unsigned>(pool.size()));
  }

  {
    std::unique_lock<std::mutex> lock(mutex);
    const auto all_joinable = [&] { return running == 0; };
    if (progress) {
      const auto interval = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(std::clamp(progress_interval_s, 1e-3, 1e6)));
      bool reporting = true;
      while (reporting && !all_done.wait_until(lock, Clock::now() + interval, all_joinable)) {
        lock.unlock();  // never hold the lock while running user code
        try {
          progress(BatchProgress{done.load(std::memory_order_relaxed), n, elapsed()});
        } catch (...) {
          record_error(std::current_exception());
          reporting = false;
        }
        lock.lock();
      }
    }
    all_done.wait(lock, all_joinable);
  }
  for (std::thread& t : pool) t.join();

  const std::size_t count = done.load(std::memory_order_relaxed);
  if (first_error) std::rethrow_exception(first_error);
  if (progress) progress(BatchProgress{count, n, elapsed()});
  return count;
}

}  // namespace quadsim::montecarlo
