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

#include "cli/command_line.hpp"
#include "cli/common.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/io/run_summary.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/io/replay.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/study_refinement.hpp"
#include "quadsim/sim/trajectory_log.hpp"
#include "quadsim/verify/certificate.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace py = pybind11;
using nlohmann::json;

namespace {

/// Runs `work` on its own thread with the GIL released, polling for Ctrl-C, which sets the flag `work` is
/// given (and `also`, when given); true if interrupted.
bool fly_interruptibly(const std::function<void(const std::atomic<bool>&)>& work, std::atomic<bool>* also = nullptr) {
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
        if (also) *also = true;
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

/// montecarlo(config, n, seed, threads, shard K of M, refinement) -> (report JSON, complete), the report
/// `quadsim montecarlo [--shard K+1/M]` writes (its notes, rate refinement and replay placeholders;
/// without provenance, timing aside); n or seed < 0: the config's.
py::tuple montecarlo(const std::string& text, bool is_path, const std::string& source, long long n, long long seed,
                     unsigned threads, std::uint64_t shard_index, std::uint64_t shard_count, int refine_levels,
                     std::size_t refine_max) {
  if (shard_count < 1 || shard_index >= shard_count) throw py::value_error("shard must be (k, m) with 0 <= k < m");
  json doc = document(text, is_path);
  if (doc.is_object() && (!doc.contains("montecarlo") || doc["montecarlo"].is_object())) {
    if (n >= 0) doc["montecarlo"]["n"] = n;
    if (seed >= 0) doc["montecarlo"]["seed"] = static_cast<std::uint64_t>(seed);
  }
  quadsim::io::StudyDocument s = quadsim::io::parse_study(doc, source);
  const auto model = model_of(s.config);
  quadsim::montecarlo::BatchResult b;
  json rep;
  const bool interrupted = fly_interruptibly([&](const std::atomic<bool>& stop) {
    quadsim::montecarlo::BatchOptions opt;
    opt.threads = threads;
    opt.stop = &stop;
    opt.shard_index = shard_index;
    opt.shard_count = shard_count;
    b = quadsim::montecarlo::run_batch(model, s.mc, opt);
    rep = quadsim::montecarlo::build_report(*model, s.resolved, s.mc, b.records, b.complete, shard_index, shard_count,
                                            {{"wall_s", b.wall_s}, {"cpu_s", b.cpu_s}, {"threads", b.threads}});
    if (b.complete && !stop)
      quadsim::montecarlo::add_rate_refinement(rep, *model, s.config, s.config.checks, s.mc, b.records, refine_levels,
                                               refine_max, threads, &stop);
  });
  if (interrupted) {  // the GIL is held again here
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  if (!s.notes.empty()) rep["notes"] = s.notes;
  return py::make_tuple(rep.dump(), b.complete);
}

/// study_identity(config JSON, source, n, seed) -> {"config_hash", "n", "seed"} as the study's reports
/// will state them (nothing flown): how a driver recognises a kept shard of the same study.
std::string study_identity(const std::string& text, const std::string& source, long long n, long long seed) {
  json doc = quadsim::io::parse_json_text(text);
  if (doc.is_object() && (!doc.contains("montecarlo") || doc["montecarlo"].is_object())) {
    if (n >= 0) doc["montecarlo"]["n"] = n;
    if (seed >= 0) doc["montecarlo"]["seed"] = static_cast<std::uint64_t>(seed);
  }
  const quadsim::io::StudyDocument s = quadsim::io::parse_study(doc, source);
  return json{{"config_hash", quadsim::montecarlo::config_hash(s.resolved)}, {"n", s.mc.n}, {"seed", s.mc.seed}}.dump();
}

/// merge(report JSON texts) -> the merged report JSON, as `quadsim merge` writes it (without provenance):
/// the unsharded study's counts, table and rate refinement, replay placeholders left for finish_report.
std::string merge(const std::vector<std::string>& texts) {
  std::vector<json> shards;
  for (const std::string& t : texts) shards.push_back(quadsim::io::parse_json_text(t));
  json merged;
  {
    py::gil_scoped_release release;
    try {
      merged = quadsim::io::merge_reports(shards);
    } catch (const quadsim::io::ConfigError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw quadsim::io::ConfigError("", e.what());
    }
    quadsim::montecarlo::merge_rate_refinements(merged, shards);
  }
  return merged.dump();
}

/// write_report(report JSON, path, provenance JSON): the replay commands filled in for `path`, the
/// provenance added, written as the command line writes a report (io::write_json_atomic: never replacing
/// what is not a regular file, nothing half-written).
void write_report(const std::string& text, const std::string& path, const std::string& provenance) {
  json rep = quadsim::io::parse_json_text(text);
  quadsim::io::fill_replay_commands(rep, path);
  if (!provenance.empty()) rep["provenance"] = quadsim::io::parse_json_text(provenance);
  quadsim::io::write_json_atomic(path, rep);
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

/// command(args) -> exit code: `quadsim ARGS...` run in this process (the command line's own code), the
/// GIL released; Ctrl-C sets its stop flag (a study writes its partial report) and raises
/// KeyboardInterrupt once the command returned; a ConfigError escapes as quadsim.ConfigError naming the
/// option or field.
int command(const std::vector<std::string>& args) {
  std::vector<std::string> words{"quadsim"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  int code = 0;
  const bool interrupted = fly_interruptibly(
      [&](const std::atomic<bool>&) {
        code = quadsim::cli::run_command_line(static_cast<int>(words.size()), argv.data(), true);
      },
      &quadsim::cli::stop_flag());
  if (interrupted) {  // after the command wrote its partial report
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  return code;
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
    } catch (const quadsim::io::OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
  m.def("run", &run, py::arg("text"), py::arg("is_path"), py::arg("source"));
  m.def("montecarlo", &montecarlo, py::arg("text"), py::arg("is_path"), py::arg("source"), py::arg("n"),
        py::arg("seed"), py::arg("threads"), py::arg("shard_index") = 0, py::arg("shard_count") = 1,
        py::arg("refine_levels") = quadsim::montecarlo::kStudyRefinementLevels,
        py::arg("refine_max") = quadsim::montecarlo::kStudyRefinementMaxRuns);
  m.def("merge", &merge, py::arg("texts"));
  m.def("command", &command, py::arg("args"));
  m.def("study_identity", &study_identity, py::arg("text"), py::arg("source"), py::arg("n"), py::arg("seed"));
  m.def("write_report", &write_report, py::arg("text"), py::arg("path"), py::arg("provenance") = "");
  m.def("document_text", [](const std::string& text, bool is_path) { return document(text, is_path).dump(); },
        py::arg("text"), py::arg("is_path"));
  m.def("certify", &certify, py::arg("text"), py::arg("is_path"), py::arg("source"));
  m.def("default_config_text", [] { return std::string(quadsim::io::default_config_text()); });
}
