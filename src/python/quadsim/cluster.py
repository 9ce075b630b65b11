"""Studies on a Dask cluster: a study split into shard tasks, flown by the workers through this module (no
subprocess), merged into the report one `quadsim montecarlo` would write (docs/scale_out.md, "Dask").

    from distributed import Client, LocalCluster
    import quadsim.cluster
    with LocalCluster(n_workers=2, threads_per_worker=1) as lc, Client(lc) as client:
        rep = quadsim.cluster.montecarlo(client, "configs/montecarlo_default.json", n=100000,
                                         shard_dir="shards", output="all.json")

Shard k of m flies runs [k n/m, (k+1) n/m) of the same study (`--shard k+1/m`), so the merged report is
the unsharded one, whatever the cluster, the order tasks finish in, or which worker flew what.

Failure behaviour (Dask's): a task whose worker dies (killed, out of memory, the machine lost) is given
to another worker; a task whose workers die `distributed.scheduler.allowed-failures` times (default 3)
fails with KilledWorker. An exception inside a task (not expected: a bad config is refused here, before
anything is submitted) is retried `retries` times. Shards are written to `shard_dir` as they finish, so a
study that fails or is stopped loses nothing: called again with the same arguments it takes the finished
shards from there and flies only the others. Without every shard, the report written is marked
complete=False with "missing_shards" (as `quadsim merge`) and QuadsimClusterError is raised.
"""
import hashlib
import json
import os
import sys
import time

import tempfile

from . import _check_study_options, _config, _options, _quadsim, _report, command, default_config


class QuadsimClusterError(RuntimeError):
    """A study on the cluster did not finish: some shard tasks failed (the partial report is written)."""


def fly_shard(doc_text, source, n, seed, k, m, threads, refine_rate, refine_max):
    """A Dask task: shard k (0-based) of m of the study whose config document is `doc_text` (JSON), its
    report's JSON text. Runs on a worker; imports quadsim there."""
    from quadsim import _quadsim as q
    text, complete = q.montecarlo(doc_text, False, source, n, seed, threads, k, m, refine_rate, refine_max)
    if not complete:
        raise RuntimeError(f"shard {k + 1}/{m} was interrupted")
    return text


def shard_path(shard_dir, k, m):
    """Where shard k (0-based) of m is kept: shard_dir/shard-<k+1>-of-<m>.json (zero-padded)."""
    width = len(str(m))
    return os.path.join(shard_dir, f"shard-{k + 1:0{width}d}-of-{m}.json")


def _kept_shard(path, k, m, study):
    """The report text at `path` when it is shard k of m of `study` (config_hash, n, seed), else None."""
    if not os.path.isfile(path):
        return None
    try:
        with open(path) as f:
            text = f.read()
        r = json.loads(text)
    except (OSError, ValueError):
        return None
    shard = r.get("shard") if isinstance(r.get("shard"), dict) else {}
    same = (shard.get("index") == k + 1 and shard.get("count") == m and r.get("complete") is True
            and all(r.get(key) == value for key, value in study.items()))
    return text if same else None


def _default_shards(client, n):
    """Four shards per worker thread (so a lost or slow worker costs a quarter of its share), at most n."""
    threads = sum(client.nthreads().values()) or 1
    return max(1, min(n, 4 * threads))


def _study_identity(doc_text, source, n, seed):
    """config_hash, n and seed of the study, as its reports will state them (a zero-run probe: no flight)."""
    probe = json.loads(_quadsim.study_identity(doc_text, source, n, seed))
    return probe


def montecarlo(client, config=None, n=None, seed=None, shards=None, threads=1, refine_rate=3, refine_max=20,
               shard_dir=None, output=None, retries=1, progress=None):
    """Fly a study on the Dask cluster of `client` and merge it: the report dict (as quadsim.montecarlo).

    shards: number of shard tasks (default four per worker thread, at most n). threads: threads per task
    (1 fits a worker thread each; the report does not depend on it). shard_dir: keep each finished shard
    there and take finished ones from there (resume). output: write the merged report there as `quadsim
    merge` would (replay commands filled in for it). progress: a line per finished shard on stderr
    (default: when stderr is a terminal). The config is read here, so workers need quadsim, not the files.
    """
    _check_study_options(n, seed, None, refine_rate, refine_max)
    text, is_path, source = _config(default_config() if config is None else config)
    doc_text = _quadsim.document_text(text, is_path)
    study = _study_identity(doc_text, source, -1 if n is None else n, -1 if seed is None else seed)
    n_runs, seed_used = study["n"], study["seed"]
    m = _default_shards(client, n_runs) if shards is None else shards
    if not isinstance(m, int) or isinstance(m, bool) or not 1 <= m <= n_runs:
        raise ValueError(f"shards must be an integer in [1, n = {n_runs}] (got {m!r})")
    if shard_dir is not None:
        os.makedirs(shard_dir, exist_ok=True)
    progress = sys.stderr.isatty() if progress is None else progress
    texts = {}
    for k in range(m):
        kept = _kept_shard(shard_path(shard_dir, k, m), k, m, study) if shard_dir is not None else None
        if kept is not None:
            texts[k] = kept
    tag = hashlib.sha256(f"{doc_text}|{n_runs}|{seed_used}|{m}|{refine_rate}|{refine_max}".encode()).hexdigest()[:16]
    futures = {client.submit(fly_shard, doc_text, source, n_runs, seed_used, k, m, threads, refine_rate, refine_max,
                             key=f"quadsim-shard-{tag}-{k + 1}-of-{m}", retries=retries, pure=False): k
               for k in range(m) if k not in texts}
    try:
        failures = _collect(futures, texts, shard_dir, m, progress)
    except KeyboardInterrupt:  # the finished shards are kept (shard_dir) and merged; the others cancelled
        client.cancel(list(futures))
        if texts and output is not None:
            _quadsim.write_report(_quadsim.merge([texts[k] for k in sorted(texts)]), os.fspath(output),
                                  _provenance(client, m, len(futures)))
        raise
    merged = _quadsim.merge([texts[k] for k in sorted(texts)]) if texts else None
    if merged is None:
        raise QuadsimClusterError(f"every one of the {m} shard tasks failed ({failures[0]})")
    if output is not None:
        _quadsim.write_report(merged, os.fspath(output), _provenance(client, m, len(futures)))
    if failures:
        raise QuadsimClusterError(f"{len(failures)} of {m} shard task(s) failed ({failures[0]}); the finished shards "
                                  f"are merged{' into ' + os.fspath(output) if output else ''} (complete: false)"
                                  f"{'; call again to fly only the missing ones' if shard_dir else ''}")
    return _report(merged)


def _collect(futures, texts, shard_dir, m, progress):
    """Gathers shard reports as they finish into `texts` (kept in shard_dir at once); the failures' texts."""
    from distributed import as_completed
    failures = []
    t0 = time.monotonic()
    for future in as_completed(list(futures)):
        k = futures[future]
        try:
            texts[k] = future.result()
        except Exception as e:  # noqa: BLE001 -- a lost shard is reported, the others are kept
            failures.append(f"shard {k + 1}: {type(e).__name__}: {e}")
            continue
        if shard_dir is not None:
            _quadsim.write_report(texts[k], shard_path(shard_dir, k, m))
        if progress:
            print(f"[cluster] shard {k + 1}/{m} done ({len(texts)}/{m}, {time.monotonic() - t0:.1f} s)",
                  file=sys.stderr, flush=True)
    return failures


def _provenance(client, shards, flown):
    """What the merged report records of how it was made (left out of comparisons, like timing)."""
    import distributed
    return json.dumps({"driver": "quadsim.cluster (Dask)", "distributed_version": distributed.__version__,
                       "scheduler": client.scheduler.address, "workers": len(client.nthreads()),
                       "shards": shards, "shards_flown": flown})


def fly_sweep_shard(words, k, m):
    """A Dask task: `quadsim sweep WORDS... --shard k+1/m` run in the worker's process, the shard report's
    JSON text. Runs on a worker; imports quadsim there. The config named in WORDS must be readable there."""
    import quadsim as q
    with tempfile.TemporaryDirectory(prefix="quadsim_sweep_") as folder:
        out = os.path.join(folder, "shard.json")
        code = q.command("sweep", *words, "--shard", f"{k + 1}/{m}", "-q", "-o", out)
        if code != 0:
            raise RuntimeError(f"sweep shard {k + 1}/{m} exited {code}")
        with open(out) as f:
            return f.read()


def sweep(client, config=None, vary=(), shards=None, shard_dir=None, output=None, retries=1, progress=None,
          **options):
    """Fly `quadsim sweep` on the Dask cluster of `client` as shard tasks over the grid's points (`--shard`)
    and merge them (`quadsim merge`): the sweep report dict, equal to one `quadsim sweep`'s.

    config: a path readable by every worker (on many machines, a shared filesystem), a shipped name, or a
    dict, which is written to shard_dir/config.json (so shard_dir must then be shared too). vary and the
    options as quadsim.sweep (n=, seed=, set=[...]). shards: default four per worker thread, at most the
    number of points (a shard with no point is not submitted). Shards are kept in shard_dir (default: a
    temporary folder) and merged from there; they are not taken again by a later call (a sweep resumes
    with `quadsim sweep --resume`)."""
    if isinstance(vary, dict):
        vary = [f"{k}={v}" for k, v in vary.items()]
    elif isinstance(vary, str):
        vary = [vary]
    progress = sys.stderr.isatty() if progress is None else progress
    with tempfile.TemporaryDirectory(prefix="quadsim_sweep_") as scratch:
        folder = shard_dir if shard_dir is not None else scratch
        os.makedirs(folder, exist_ok=True)
        if isinstance(config, dict):
            path = os.path.abspath(os.path.join(folder, "config.json"))
            with open(path, "w") as f:
                json.dump(config, f)
            words = ["-c", path]
        elif config is not None:
            words = ["-c", os.path.abspath(_config(config)[0])]
        else:
            words = []
        words += _options({"vary": list(vary), **options})
        points = _sweep_points(vary)
        m = min(points, _default_shards(client, points)) if shards is None else shards
        if not isinstance(m, int) or isinstance(m, bool) or not 1 <= m <= points:
            raise ValueError(f"shards must be an integer in [1, the sweep's {points} points] (got {m!r})")
        tag = hashlib.sha256("|".join(words + [str(m)]).encode()).hexdigest()[:16]
        futures = {client.submit(fly_sweep_shard, words, k, m, key=f"quadsim-sweep-shard-{tag}-{k + 1}-of-{m}",
                                 retries=retries, pure=False): k for k in range(m)}
        texts = {}
        failures = _collect(futures, texts, folder, m, progress)
        files = [shard_path(folder, k, m) for k in sorted(texts)]
        merged = output if output is not None else os.path.join(scratch, "sweep.json")
        code = command("merge", *files, "-o", os.fspath(merged)) if files else 1
        if failures or code != 0:
            raise QuadsimClusterError(f"{len(failures)} of {m} sweep shard task(s) failed"
                                      f"{' (' + failures[0] + ')' if failures else ''}; merge exited {code}")
        with open(merged) as f:
            return json.load(f)


def _sweep_points(vary):
    """The number of points of the grid the --vary specs span (KEY=lin:a:b:k, KEY=log:a:b:k or KEY=[...];
    the command line checks each spec fully); ValueError naming --vary for one it cannot count."""
    points = 1
    for v in vary:
        key, sep, spec = v.partition("=")
        try:
            if not sep:
                raise ValueError
            if spec.startswith(("lin:", "log:")):
                k = int(spec.split(":")[3])
            else:
                values = json.loads(spec)
                if not isinstance(values, list):
                    raise ValueError
                k = len(values)
        except (ValueError, IndexError):
            raise ValueError(f"--vary: must be KEY=SPEC, SPEC lin:a:b:k, log:a:b:k or a JSON list (got {v!r})") from None
        points *= max(k, 1)
    return points
