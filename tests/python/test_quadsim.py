"""The quadsim Python module against the command line it shares its library with: the same flight, the same
study, the same certificate; errors naming the field; the GIL released while flying; Ctrl-C.

Run by ctest ("python: ..."), with PYTHONPATH=build/python and QUADSIM_BINARY the command line."""
import _thread
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import quadsim

BINARY = os.environ["QUADSIM_BINARY"]


def cli(tmp_path, *args):
    """Runs the command line in tmp_path; its exit code."""
    return subprocess.run([BINARY, *args], cwd=tmp_path, capture_output=True, text=True).returncode


def test_run_is_the_command_lines_flight(tmp_path):
    r = quadsim.run("tilt30_recovery")
    assert cli(tmp_path, "run", "tilt30_recovery", "-o", "out") == 0
    summary = json.load(open(tmp_path / "out" / "summary.json"))
    for key in ("status", "claims", "final_errors"):
        if key in summary:
            assert r["summary"][key] == summary[key], key
    header = open(tmp_path / "out" / "trajectory.csv").readline().strip().split(",")
    assert list(r["trajectory"]) == header
    last = open(tmp_path / "out" / "trajectory.csv").read().strip().split("\n")[-1].split(",")
    for name, text in zip(header, last):
        col = r["trajectory"][name]
        assert isinstance(col, np.ndarray) and col.dtype == np.float64
        if text != "nan":  # the CSV keeps 10 significant digits
            assert col[-1] == pytest.approx(float(text), rel=1e-9, abs=1e-300), name
    assert r["units"]["t"] == "s"


def study(n, **changes):
    """The default study with n runs and some sections changed."""
    cfg = quadsim.default_config()
    cfg["montecarlo"]["n"] = n
    for section, values in changes.items():
        cfg[section].update(values)
    return cfg


def test_montecarlo_is_the_command_lines_study(tmp_path):
    rep = quadsim.montecarlo(study(30), threads=2)
    assert cli(tmp_path, "montecarlo", "-n", "30", "-q", "-o", "mc.json") == 0
    mc = json.load(open(tmp_path / "mc.json"))
    for key in ("config_hash", "claims", "verdict", "failures", "inside_assumptions", "generic_claims", "n", "seed"):
        assert rep[key] == mc[key], key
    runs = rep["runs"]
    for name, values in mc["runs"].items():
        ours = np.asarray(runs[name])
        theirs = np.array([np.nan if v is None else v for v in values], dtype=ours.dtype)
        if ours.dtype == float:
            np.testing.assert_array_equal(ours, theirs, err_msg=name)
        else:
            assert list(ours) == list(theirs), name
    again = quadsim.montecarlo(study(30), threads=1)
    assert again["claims"] == rep["claims"] and np.array_equal(np.asarray(again["runs"]["min_ud_norm"]),
                                                              np.asarray(runs["min_ud_norm"]))


def comparable(report):
    """A report (dict or JSON text) without timing and provenance, its replay commands' file name dropped."""
    r = json.loads(report) if isinstance(report, str) else dict(report)
    r.pop("timing", None)
    r.pop("provenance", None)
    r.pop("worst_runs", None)  # its replay commands name the report file (the Python report has none yet)
    return r


def test_shards_merge_to_the_command_lines_study_with_its_rate_refinement(tmp_path):
    # At 26 Hz the default study fails inside its assumptions: the study refines those runs in rate.
    cfg = study(120, controller={"rate_hz": 26})
    shards = [quadsim.montecarlo(cfg, shard=(k, 3), threads=1) for k in range(3)]
    assert [s["shard"]["index"] for s in shards] == [1, 2, 3]
    merged = quadsim.merge(reversed(shards))  # any order
    json.dump(cfg, open(tmp_path / "cfg.json", "w"))
    assert cli(tmp_path, "montecarlo", "-c", "cfg.json", "-q", "-o", "mc.json") == 3
    mc = json.load(open(tmp_path / "mc.json"))
    assert mc["rate_refinement"]["refined"] > 0
    assert comparable(merged.text) == comparable(mc)
    assert comparable(quadsim.montecarlo(cfg, threads=2).text) == comparable(mc)
    cli(tmp_path, "montecarlo", "-c", "cfg.json", "-q", "--shard", "2/3", "-o", "s2.json")
    assert comparable(quadsim.merge([shards[0], tmp_path / "s2.json", shards[2]]).text) == comparable(mc)
    part = quadsim.merge(shards[:2])
    assert part["complete"] is False and part["missing_shards"]["indices"] == [3]
    with pytest.raises(quadsim.ConfigError, match="different"):
        quadsim.merge([shards[0], quadsim.montecarlo(study(120), shard=(1, 3))])
    with pytest.raises(ValueError, match="shard must be"):
        quadsim.montecarlo(cfg, shard=(3, 3))


def without_replay(value):
    """A report without timing and provenance, and without its replay commands (they name the report file)."""
    if isinstance(value, dict):
        return {k: without_replay(v) for k, v in value.items() if k not in ("timing", "provenance", "replay")}
    if isinstance(value, list):
        return [without_replay(v) for v in value]
    return value


def same_report(ours, path):
    """A report returned by the module equals the command line's file (without_replay)."""
    return without_replay(ours) == without_replay(json.load(open(path)))


def test_sweep_falsify_and_margin_are_the_command_lines(tmp_path):
    sw = quadsim.sweep(None, vary="controller.rate_hz=[50,400]", n=20, threads=2)
    assert sw["schema"] == "quadsim.sweep/1" and len(sw["points"]) == 2
    assert cli(tmp_path, "sweep", "--vary", "controller.rate_hz=[50,400]", "-n", "20", "-q", "-o", "s.json") == 0
    assert same_report(sw, tmp_path / "s.json")
    fa = quadsim.falsify(None, claim="ud", budget=20)
    assert cli(tmp_path, "falsify", "--claim", "ud", "--budget", "20", "-q", "-o", "f.json") in (0, 3)
    assert same_report(fa, tmp_path / "f.json")
    assert fa["flights_flown"] == 20 or fa["violation_found"]
    cfg = study(40)
    json.dump(cfg, open(tmp_path / "cfg.json", "w"))
    cfg_path = str(tmp_path / "cfg.json")
    ma = quadsim.margin(cfg_path, vary="controller.rate_hz=20:400", claim="status", log=True, max_runs=200)
    cli(tmp_path, "margin", "-c", cfg_path, "--vary", "controller.rate_hz=20:400", "--claim", "status", "--log",
        "--max-runs", "200", "-q", "-o", "m.json")
    assert same_report(ma, tmp_path / "m.json")
    # A dict config with output=: the report stays, its config beside it, and its replay commands work.
    kept = quadsim.margin(cfg, vary="controller.rate_hz=20:400", claim="status", log=True, max_runs=200,
                          output=str(tmp_path / "kept.json"))
    assert os.path.isfile(tmp_path / "kept.json") and os.path.isfile(tmp_path / "kept.json.config.json")
    assert same_report({**kept, "source": ma["source"]}, tmp_path / "m.json")
    replay = kept["points"][0]["replay"].split()
    assert replay[:3] == ["quadsim", "montecarlo", "-c"] and os.path.isfile(replay[3])
    # Errors name the option or field, as the command line's do.
    with pytest.raises(quadsim.ConfigError, match="controler: unknown key; did you mean"):
        quadsim.sweep(None, vary="controler.rate_hz=[1,400]", n=5)
    with pytest.raises(quadsim.ConfigError, match="bad option"):
        quadsim.sweep(None, vary="controller.rate_hz=[50,400]", no_such_option=3)
    # --set given once does not leak into the next command (the command line's state is per call).
    a = quadsim.sweep(None, vary="controller.k_q=[2]", n=5, set=["controller.rate_hz=200"])
    b = quadsim.sweep(None, vary="controller.k_q=[2]", n=5)
    assert a["points"][0]["config_hash"] != b["points"][0]["config_hash"]


def test_ctrl_c_interrupts_a_command():
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        quadsim.sweep(None, vary="controller.rate_hz=[100,200,400]", n=4000, threads=1)
    assert time.monotonic() - t0 < 10


def test_certify_is_the_command_lines_certificate(tmp_path):
    c = quadsim.certify("tilt30_recovery")
    assert cli(tmp_path, "certify", "tilt30_recovery", "-o", "c.json") == 0
    theirs = json.load(open(tmp_path / "c.json"))
    for key in ("c", "eta", "gain_condition", "gamma", "omega_tilde_bound_qtilde0", "P"):
        assert c[key] == theirs[key], key


def test_a_bad_config_raises_config_error_naming_the_field():
    with pytest.raises(quadsim.ConfigError, match="controller.rate_hz"):
        quadsim.montecarlo(study(2, controller={"rate_hz": -1}))
    with pytest.raises(quadsim.ConfigError, match="montecarlo.velocity_radius"):
        quadsim.montecarlo(study(2, montecarlo={"velocity_radius": -1}))
    bad = quadsim.default_config()
    bad["controler"] = bad.pop("controller")
    with pytest.raises(quadsim.ConfigError, match="did you mean"):
        quadsim.run(bad)
    assert issubclass(quadsim.ConfigError, ValueError)
    with pytest.raises(ValueError, match="n must be"):
        quadsim.montecarlo(n=0)


def test_the_gil_is_released_while_flying():
    ticks = []
    result = {}
    t = threading.Thread(target=lambda: result.update(quadsim.montecarlo(study(400), threads=1)))
    t.start()
    while t.is_alive():
        ticks.append(time.monotonic())
        time.sleep(0.005)
    t.join()
    assert result["n"] == 400
    assert len(ticks) > 20  # the main thread ran while the study flew


def test_ctrl_c_interrupts_a_study():
    threading.Timer(0.3, _thread.interrupt_main).start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        quadsim.montecarlo(study(1000000), threads=2)
    assert time.monotonic() - t0 < 10
