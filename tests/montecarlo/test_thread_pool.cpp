// Tests for montecarlo/thread_pool.hpp: exactly-once dispatch, determinism across thread counts,
// stop semantics, worker-id exclusivity, exception propagation and progress reporting.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "quadsim/montecarlo/sampler.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"

using namespace quadsim::montecarlo;

namespace {
void pause_us(int us) { std::this_thread::sleep_for(std::chrono::microseconds(us)); }
}  // namespace

SCENARIO("Every index is processed exactly once", "[montecarlo][pool]") {
  for (const unsigned threads : {1u, 2u, 3u, 4u, 7u}) {
    for (const std::size_t n : {std::size_t{1}, std::size_t{5}, std::size_t{1001}}) {
      GIVEN(threads << " threads and n = " << n) {
        std::vector<std::atomic<int>> hits(n);
        std::vector<char> completed;
        const std::size_t count = parallel_for(
            n, threads, [&](std::size_t i, unsigned) { hits[i].fetch_add(1); }, nullptr, {}, 1.0,
            &completed);
        THEN("each index ran once and is reported completed") {
          CHECK(count == n);
          REQUIRE(completed.size() == n);
          for (std::size_t i = 0; i < n; ++i) {
            REQUIRE(hits[i].load() == 1);
            REQUIRE(completed[i] == 1);
          }
        }
      }
    }
  }
  GIVEN("n = 0") {
    bool called = false;
    THEN("nothing runs and 0 is returned") {
      CHECK(parallel_for(0, 4, [&](std::size_t, unsigned) { called = true; }, nullptr) == 0);
      CHECK_FALSE(called);
    }
  }
}

SCENARIO("Results written by index do not depend on the thread count", "[montecarlo][pool]") {
  SamplerParams p;
  p.position_min = Eigen::Vector3d(-1, -1, 0);
  p.position_max = Eigen::Vector3d(1, 1, 2);
  p.velocity_radius = 2.0;
  p.body_rate_radius = 3.0;
  constexpr std::size_t n = 997;  // prime: not divisible by any thread count used
  const auto run = [&](unsigned threads) {
    std::vector<double> out(n * 4);
    parallel_for(n, threads, [&](std::size_t i, unsigned) {
      const InitialCondition ic = sample_initial_condition(p, 99, i);
      out[4 * i + 0] = ic.attitude_WB.w();
      out[4 * i + 1] = ic.position_W.x();
      out[4 * i + 2] = ic.velocity_W.y();
      out[4 * i + 3] = ic.body_rate_B.z();
    });
    return out;
  };
  GIVEN("the same batch on 1, 2 and 4 threads") {
    const auto r1 = run(1), r2 = run(2), r4 = run(4);
    THEN("the outputs are bit-identical and equal a plain sequential loop") {
      CHECK(std::memcmp(r1.data(), r2.data(), r1.size() * sizeof(double)) == 0);
      CHECK(std::memcmp(r1.data(), r4.data(), r1.size() * sizeof(double)) == 0);
      for (std::size_t i = 0; i < n; ++i) {
        REQUIRE(r1[4 * i + 1] == sample_initial_condition(p, 99, i).position_W.x());
      }
    }
  }
}

SCENARIO("A stop flag stops handing out work and completed reports exactly what finished",
         "[montecarlo][pool]") {
  constexpr std::size_t n = 5000;
  GIVEN("one thread and stop raised inside index 41") {
    std::atomic<bool> stop{false};
    std::vector<char> completed;
    const std::size_t count = parallel_for(
        n, 1, [&](std::size_t i, unsigned) { if (i == 41) stop = true; }, &stop, {}, 1.0, &completed);
    THEN("indices 0..41 completed (the in-flight one finishes) and nothing else") {
      CHECK(count == 42);
      for (std::size_t i = 0; i < n; ++i) REQUIRE(completed[i] == (i <= 41 ? 1 : 0));
    }
  }
  GIVEN("four threads and stop raised inside index 100") {
    const unsigned threads = 4;
    std::atomic<bool> stop{false};
    std::atomic<std::size_t> started{0}, started_when_stopped{0};
    std::vector<std::atomic<char>> finished(n);
    std::vector<char> completed;
    const std::size_t count = parallel_for(
        n, threads,
        [&](std::size_t i, unsigned) {
          started.fetch_add(1);
          pause_us(200);
          if (i == 100) {
            stop = true;  // raise first: every start counted later saw stop == false before this
            started_when_stopped = started.load();
          }
          pause_us(200);
          finished[i] = 1;  // last statement: the body has run to completion
        },
        &stop, {}, 1.0, &completed);
    THEN("the completed set is exactly the set of finished bodies") {
      std::size_t finished_count = 0;
      for (std::size_t i = 0; i < n; ++i) {
        REQUIRE(completed[i] == finished[i].load());
        finished_count += static_cast<std::size_t>(finished[i].load());
      }
      CHECK(count == finished_count);
      CHECK(completed[100] == 1);
    }
    THEN("at most one more body per other worker started after the stop") {
      CHECK(started.load() <= started_when_stopped.load() + (threads - 1));
      CHECK(count < n);
    }
  }
  GIVEN("stop already raised") {
    std::atomic<bool> stop{true};
    int calls = 0;
    THEN("no body runs") {
      CHECK(parallel_for(100, 2, [&](std::size_t, unsigned) { ++calls; }, &stop) == 0);
      CHECK(calls == 0);
    }
  }
}

SCENARIO("Worker ids are stable and in range and never shared concurrently", "[montecarlo][pool]") {
  for (const unsigned threads : {1u, 3u, 4u}) {
    GIVEN(threads << " threads") {
      std::vector<std::atomic<int>> busy(threads);
      std::mutex m;
      std::vector<std::thread::id> owner(threads);
      std::atomic<int> violations{0};
      parallel_for(400, threads, [&](std::size_t, unsigned w) {
        if (w >= threads) {
          ++violations;
          return;
        }
        if (busy[w].fetch_add(1) != 0) ++violations;  // another thread inside with the same id
        {
          const std::lock_guard<std::mutex> lock(m);
          if (owner[w] == std::thread::id{}) owner[w] = std::this_thread::get_id();
          if (owner[w] != std::this_thread::get_id()) ++violations;  // id moved between threads
        }
        pause_us(50);
        busy[w].fetch_sub(1);
      });
      THEN("no violation occurred") { CHECK(violations.load() == 0); }
    }
  }
  GIVEN("threads = 0") {
    std::atomic<unsigned> max_id{0};
    parallel_for(1000, 0, [&](std::size_t, unsigned w) {
      unsigned cur = max_id.load();
      while (w > cur && !max_id.compare_exchange_weak(cur, w)) {
      }
    });
    THEN("the default thread count bounds the ids") {
      CHECK(default_thread_count() >= 1u);
      CHECK(max_id.load() < default_thread_count());
    }
  }
}

SCENARIO("An exception thrown by body propagates after all workers stop", "[montecarlo][pool]") {
  GIVEN("one thread and bodies that throw at indices 5 and 10") {
    std::vector<char> completed;
    std::atomic<int> calls{0};
    const auto body = [&](std::size_t i, unsigned) {
      ++calls;
      if (i == 5 || i == 10) throw std::runtime_error("failed at " + std::to_string(i));
    };
    THEN("the first exception is rethrown and no later index is started") {
      CHECK_THROWS_WITH(parallel_for(100, 1, body, nullptr, {}, 1.0, &completed), "failed at 5");
      CHECK(calls.load() == 6);
      for (std::size_t i = 0; i < 100; ++i) REQUIRE(completed[i] == (i < 5 ? 1 : 0));
    }
  }
  GIVEN("four threads and a throwing index") {
    std::atomic<int> running{0};
    std::atomic<int> running_at_return{-1};
    const auto body = [&](std::size_t i, unsigned) {
      ++running;
      pause_us(100);
      --running;
      if (i == 77) throw std::logic_error("boom");
    };
    THEN("it propagates, and no body is still running when parallel_for returns") {
      try {
        parallel_for(2000, 4, body);
        FAIL("no exception propagated");
      } catch (const std::logic_error& e) {
        running_at_return = running.load();
        CHECK(std::string(e.what()) == "boom");
      }
      CHECK(running_at_return.load() == 0);
    }
  }
}

SCENARIO("Progress is reported from the calling thread", "[montecarlo][pool]") {
  GIVEN("a batch lasting ~100 ms and a 10 ms interval") {
    std::vector<BatchProgress> reports;
    bool wrong_thread = false;
    const auto caller = std::this_thread::get_id();
    const std::size_t n = 200;
    parallel_for(
        n, 2, [](std::size_t, unsigned) { pause_us(1000); }, nullptr,
        [&](const BatchProgress& p) {
          if (std::this_thread::get_id() != caller) wrong_thread = true;
          reports.push_back(p);
        },
        0.01);
    THEN("several monotone reports arrive, the last one complete") {
      CHECK_FALSE(wrong_thread);
      REQUIRE(reports.size() >= 3);
      for (std::size_t k = 1; k < reports.size(); ++k) {
        CHECK(reports[k].done >= reports[k - 1].done);
        CHECK(reports[k].elapsed_s >= reports[k - 1].elapsed_s);
        CHECK(reports[k].total == n);
      }
      CHECK(reports.back().done == n);
      CHECK(reports.back().elapsed_s > 0.05);
    }
  }
  GIVEN("a progress callback that throws") {
    std::atomic<std::size_t> ran{0};
    THEN("the batch is stopped and the exception propagates") {
      CHECK_THROWS_WITH(parallel_for(
                            100000, 2, [&](std::size_t, unsigned) { ++ran; pause_us(100); }, nullptr,
                            [](const BatchProgress&) { throw std::runtime_error("progress"); }, 0.005),
                        "progress");
      CHECK(ran.load() < 100000);
    }
  }
  GIVEN("invalid arguments") {
    THEN("they are rejected") {
      CHECK_THROWS_AS(parallel_for(10, 1, {}), std::invalid_argument);
      CHECK_THROWS_AS(parallel_for(10, 1, [](std::size_t, unsigned) {}, nullptr,
                                   [](const BatchProgress&) {}, 0.0),
                      std::invalid_argument);
    }
  }
}
