"""The Dask driver (quadsim.cluster) on a real LocalCluster of worker processes: the merged report equals one
`quadsim montecarlo`'s, timing and provenance aside, also when a worker is killed mid-study and its tasks
are flown again elsewhere; finished shards are kept and taken again; a lost shard is a partial report.

Run by ctest ("python: ..."), with PYTHONPATH=build/python and QUADSIM_BINARY the command line. Needs
Debian's python3-distributed (tools/setup.sh test installs it)."""
import json
import os
import signal
import subprocess
import time

import distributed
import pytest

import quadsim
import quadsim.cluster

BINARY = os.environ["QUADSIM_BINARY"]
N = 480      # runs of the study (the default config): ~1 s of flying per shard of 60 on this host
SHARDS = 8


def comparable(path):
    """A report file without what may differ between equal studies: timing and provenance."""
    with open(path) as f:
        r = json.load(f)
    r.pop("timing", None)
    r.pop("provenance", None)
    return r


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    """The command line's report of the study, at one/report.json."""
    d = tmp_path_factory.mktemp("one")
    subprocess.run([BINARY, "montecarlo", "-q", "-n", str(N), "-o", "report.json"], cwd=d, check=True)
    return comparable(d / "report.json")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=50)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_the_merged_report_is_a_single_studys(client, single, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the report is written as report.json, as the single study's
    rep = quadsim.cluster.montecarlo(client, None, n=N, shards=SHARDS, shard_dir="shards", output="report.json")
    assert comparable(tmp_path / "report.json") == single
    assert rep["complete"] and rep["n"] == N
    assert sorted(os.listdir("shards")) == [f"shard-{k}-of-{SHARDS}.json" for k in range(1, SHARDS + 1)]


def worker_pids(client):
    return client.run(os.getpid)  # {worker address: pid}


def test_a_worker_killed_mid_study_loses_nothing(client, single, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    pids = worker_pids(client)
    fut = client.submit(lambda: None)  # the cluster is warm: both workers answer
    fut.result()
    killed = {}

    def kill_one_busy_worker():
        """Once a shard task is running, SIGKILL the worker process that runs it (the nanny starts another)."""
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            busy = {w: keys for w, keys in client.processing().items() if any("quadsim-shard" in str(k) for k in keys)}
            if busy:
                address = sorted(busy)[0]
                killed["address"], killed["pid"] = address, pids[address]
                killed["keys"] = [str(k) for k in busy[address]]
                os.kill(pids[address], signal.SIGKILL)
                return
            time.sleep(0.05)

    import threading
    killer = threading.Thread(target=kill_one_busy_worker)
    killer.start()
    rep = quadsim.cluster.montecarlo(client, None, n=N, shards=SHARDS, output="report.json")
    killer.join()
    assert killed, "no shard task was ever seen running: the kill did not happen"
    with pytest.raises(ProcessLookupError):
        os.kill(killed["pid"], 0)  # that worker process is gone
    # The scheduler's story of a task the dead worker held: sent to a worker twice (flown again elsewhere).
    stories = client.run_on_scheduler(
        lambda dask_scheduler, keys: {k: [t[2] for t in dask_scheduler.story(k)] for k in keys}, keys=killed["keys"])
    assert any(finishes.count("processing") >= 2 for finishes in stories.values()), stories
    assert rep["complete"]
    assert comparable(tmp_path / "report.json") == single


def test_kept_shards_are_taken_again_and_a_missing_one_is_flown(client, single, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    quadsim.cluster.montecarlo(client, None, n=N, shards=SHARDS, shard_dir="shards")
    os.remove(quadsim.cluster.shard_path("shards", 2, SHARDS))
    kept = {p: os.stat(os.path.join("shards", p)).st_mtime_ns for p in os.listdir("shards")}
    quadsim.cluster.montecarlo(client, None, n=N, shards=SHARDS, shard_dir="shards", output="report.json")
    assert comparable(tmp_path / "report.json") == single
    for p, t in kept.items():  # not flown again
        assert os.stat(os.path.join("shards", p)).st_mtime_ns == t
    assert os.path.isfile(quadsim.cluster.shard_path("shards", 2, SHARDS))
    # A kept shard of another study (another seed) is not taken: the study's own is flown.
    other = quadsim.cluster.montecarlo(client, None, n=N, seed=99, shards=SHARDS, shard_dir="shards")
    assert other["seed"] == 99 and other["config_hash"] != single["config_hash"]
    assert list(other["runs"]["tilt0_deg"]) != single["runs"]["tilt0_deg"]


def test_a_failed_shard_leaves_a_partial_report_and_the_error_names_it(client, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    real = quadsim.cluster.fly_shard

    def fly_or_fail(doc_text, source, n, seed, k, m, *rest):
        if k == 1:
            raise RuntimeError("injected failure")
        return real(doc_text, source, n, seed, k, m, *rest)

    monkeypatch.setattr(quadsim.cluster, "fly_shard", fly_or_fail)
    with pytest.raises(quadsim.cluster.QuadsimClusterError, match="shard 2: RuntimeError: injected failure"):
        quadsim.cluster.montecarlo(client, None, n=80, shards=4, shard_dir="shards", output="report.json",
                                   retries=0)
    partial = comparable(tmp_path / "report.json")
    assert partial["complete"] is False and partial["missing_shards"]["indices"] == [2]
    assert len(os.listdir("shards")) == 3


def test_bad_arguments_are_refused_before_anything_is_submitted(client):
    with pytest.raises(ValueError, match="shards must be an integer in \\[1, n = 10\\]"):
        quadsim.cluster.montecarlo(client, None, n=10, shards=11)
    with pytest.raises(quadsim.ConfigError, match="controller.rate_hz"):
        cfg = quadsim.default_config()
        cfg["controller"]["rate_hz"] = -1
        quadsim.cluster.montecarlo(client, cfg, n=10)


def test_the_command_line_recipe(single, tmp_path):
    """tools/dask_montecarlo.py as docs/scale_out.md gives it: --local 2, the report equal to the CLI's."""
    tool = os.path.join(os.path.dirname(__file__), "..", "..", "tools", "dask_montecarlo.py")
    p = subprocess.run(["/usr/bin/python3", tool, "--local", "2", "-n", str(N), "--shards", "4", "--shard-dir", "shards",
                        "-o", "report.json", "-q"], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert comparable(tmp_path / "report.json") == single
    p = subprocess.run(["/usr/bin/python3", tool, "--local", "2", "-n", "10", "--shards", "11"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 2 and "shards must be an integer in [1, n = 10]" in p.stderr


def test_a_sweep_on_the_cluster_is_the_command_lines(client, tmp_path):
    vary = ["controller.rate_hz=[50,100,200,400]", "controller.k_q=lin:1:3:2"]
    args = [a for v in vary for a in ("--vary", v)]
    subprocess.run([BINARY, "sweep", *args, "-n", "15", "-q", "-o", "one.json"], cwd=tmp_path, check=True)
    rep = quadsim.cluster.sweep(client, None, vary=vary, n=15, shards=3, shard_dir=str(tmp_path / "shards"),
                                output=str(tmp_path / "sweep.json"))
    assert len(rep["points"]) == 8 and rep["complete"]
    assert len(os.listdir(tmp_path / "shards")) == 3
    one, ours = comparable(tmp_path / "one.json"), comparable(tmp_path / "sweep.json")
    for r in (one, ours):
        for p in r["points"]:
            p.pop("replay", None)  # names the report file
    assert ours == one
    # A dict config goes to shard_dir/config.json, which the workers read.
    cfg = quadsim.default_config()
    cfg["montecarlo"]["n"] = 15
    rep2 = quadsim.cluster.sweep(client, cfg, vary=vary, shards=2, shard_dir=str(tmp_path / "s2"))
    assert [p["report"]["claims"] for p in rep2["points"]] == [p["report"]["claims"] for p in one["points"]]
    with pytest.raises(ValueError, match="--vary"):
        quadsim.cluster.sweep(client, None, vary=["controller.rate_hz"])
