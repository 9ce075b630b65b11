// quadsim from Python: the `_quadsim` extension behind the `quadsim` package (src/python/quadsim/__init__.py).
// Built from the same library as the command line (quadsim_core); docs/python.md.
//
// The boundary is JSON text both ways (a config document in, a summary or report out), so that a config
// given as a dict is validated by the same reader with the same errors as a file (io::ConfigError becomes
// quadsim.ConfigError naming the field), and the Python side turns the per-run table and the trajectory
// into NumPy arrays. Flying releases the GIL; the calling thread wakes every 50 ms to look for Ctrl-C
// (PyErr_CheckSignals), which stops the batch between flights and raises KeyboardInterrupt.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <optional>
#include <thread>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/io/run_summary.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/sim/trajectory_log.hpp"
#include "quadsim/verify/certificate.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace py = pybind11;
using nlohmann::json;

namespace {

/// Runs `work` on its own thread with the GIL released, polling for Ctrl-C; true if interrupted.
bool fly_interruptibly(const std::function<void(const std::atomic<bool>&)>& work) {
  std::atomic<bool> stop{false}, done{false};
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work(stop);
      } catch (...) {
        error = std::current_exception();
      }
      done = true;
    });
    while (!done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        stop = true;
        PyErr_Clear();
      }
    }
    worker.join();
  }
  if (error) std::rethrow_exception(error);
  return interrupted;
}

/// The document of a config: a path (its vehicle include resolved) or JSON text.
json document(const std::string& text, bool is_path) {
  return is_path ? quadsim::io::load_config_document(text) : quadsim::io::parse_json_text(text);
}

std::shared_ptr<const quadsim::verify::CheckedModel> model_of(const quadsim::io::Config& c) {
  return std::make_shared<const quadsim::verify::CheckedModel>(c, c.checks);
}

/// run(config) -> (summary JSON, column names, units, row-major trajectory bytes of doubles, rows).
py::tuple run(const std::string& text, bool is_path, const std::string& source) {
  const quadsim::io::Config config = quadsim::io::parse_config(document(text, is_path), source);
  const auto model = model_of(config);
  quadsim::sim::TrajectoryLog log;
  std::optional<quadsim::verify::CheckedFlight> flight;
  quadsim::verify::CheckedSimulator sim(model);
  {
    py::gil_scoped_release release;
    flight.emplace(sim.fly(config.initial_state, &log));
  }
  const json summary = quadsim::io::flight_summary(*flight, *model, config);
  std::vector<std::string> names, units;
  for (const char* n : log.column_names()) names.emplace_back(n);
  for (const char* u : log.column_units()) units.emplace_back(u);
  std::string bytes;
  for (const auto& row : log.rows())  // the first names.size() entries of a row are its columns (write_csv's)
    bytes.append(reinterpret_cast<const char*>(row.data()), names.size() * sizeof(double));
  return py::make_tuple(summary.dump(), names, units, py::bytes(bytes), log.rows().size());
}

/// montecarlo(config, n, seed, threads) -> (report JSON, complete); n or seed < 0: the config's.
py::tuple montecarlo(const std::string& text, bool is_path, const std::string& source, long long n, long long seed,
                     unsigned threads) {
  json doc = document(text, is_path);
  if (n >= 0) doc["montecarlo"]["n"] = n;
  if (seed >= 0) doc["montecarlo"]["seed"] = seed;
  const quadsim::io::Config config = quadsim::io::parse_config(doc, source);
  quadsim::montecarlo::MonteCarloConfig mc = quadsim::io::parse_montecarlo(doc, config.simulation.divergence);
  if (seed >= 0) mc.seed = static_cast<std::uint64_t>(seed);
  json resolved = quadsim::io::to_json(config);
  resolved.erase("initial_state");
  resolved["montecarlo"] = quadsim::montecarlo::to_json(mc);
  const auto model = model_of(config);
  quadsim::montecarlo::BatchResult b;
  const bool interrupted = fly_interruptibly([&](const std::atomic<bool>& stop) {
    quadsim::montecarlo::BatchOptions opt;
    opt.threads = threads;
    opt.stop = &stop;
    b = quadsim::montecarlo::run_batch(model, mc, opt);
  });
  if (interrupted) {  // the GIL is held again here
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  const json rep = quadsim::montecarlo::build_report(*model, resolved, mc, b.records, b.complete, 0, 1,
                                                     {{"wall_s", b.wall_s}, {"cpu_s", b.cpu_s}, {"threads", b.threads}});
  return py::make_tuple(rep.dump(), b.complete);
}

/// certify(config) -> the certificate JSON (Kang only, as the command line).
std::string certify(const std::string& text, bool is_path, const std::string& source) {
  const quadsim::io::Config config = quadsim::io::parse_config(document(text, is_path), source);
  if (config.controller.type != quadsim::io::ControllerConfig::Type::Kang)
    throw quadsim::io::ConfigError("controller.type", "certify needs the \"kang\" controller");
  const auto model = model_of(config);
  json j = quadsim::verify::to_json(model->monitor_setup()->certificate);
  j["schema"] = "quadsim.certificate/1";
  return j.dump();
}

}  // namespace

PYBIND11_MODULE(_quadsim, m) {
  m.doc() = "quadsim's library from Python (use the quadsim package, not this module)";
  static py::exception<quadsim::io::ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const quadsim::io::ConfigError& e) {
      config_error(e.what());
    }
  });
  m.def("run", &run, py::arg("text"), py::arg("is_path"), py::arg("source"));
  m.def("montecarlo", &montecarlo, py::arg("text"), py::arg("is_path"), py::arg("source"), py::arg("n"),
        py::arg("seed"), py::arg("threads"));
  m.def("certify", &certify, py::arg("text"), py::arg("is_path"), py::arg("source"));
  m.def("default_config_text", [] { return std::string(quadsim::io::default_config_text()); });
}
