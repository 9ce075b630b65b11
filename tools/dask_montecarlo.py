#!/usr/bin/python3
"""A quadsim Monte-Carlo study on a Dask cluster (docs/scale_out.md, "Dask"): split into shard tasks flown by
the workers through the quadsim module, merged into the report one `quadsim montecarlo` would write.

  PYTHONPATH=build/python tools/dask_montecarlo.py --local 2 -n 100000 --shard-dir shards -o all.json
  PYTHONPATH=build/python tools/dask_montecarlo.py --scheduler tcp://HOST:8786 -c CONFIG -n 10000000 \\
      --shards 1000 --shard-dir shards -o all.json

--local W starts a LocalCluster of W worker processes (one thread each) here; --scheduler joins a running
cluster (`dask scheduler` on one machine, `dask worker tcp://HOST:8786 --nthreads 1 --nworkers K` on each
of the others, each with PYTHONPATH pointing at a build/python of the same quadsim). Finished shards are kept
in --shard-dir; run the same command again after a failure or Ctrl-C and only the missing shards are flown.
Exit 0 when merged and the verdict is not "fails", 3 when it is (as `quadsim montecarlo`), 1 when a shard
task failed (the partial report is written, complete: false), 2 for bad arguments.
"""
import argparse
import os
import sys


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--local", type=int, metavar="W", help="a LocalCluster of W worker processes here")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("-c", "--config", help="configuration file or shipped name (default: the default study)")
    p.add_argument("-n", type=int, help="runs of the whole study (default: montecarlo.n of the config)")
    p.add_argument("-s", "--seed", type=int, help="seed (default: montecarlo.seed of the config)")
    p.add_argument("--shards", type=int, help="shard tasks (default: four per worker thread, at most n)")
    p.add_argument("--shard-dir", help="keep finished shards here and take them again (resume)")
    p.add_argument("-o", "--output", default="montecarlo.json", help="the merged report (default montecarlo.json)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    a = p.parse_args(argv)
    if a.local is not None and not 1 <= a.local <= 1024:
        p.error(f"--local: must be a number of workers in [1, 1024] (got {a.local})")
    return a


def main(argv=None):
    a = parse(argv)
    try:
        import distributed
    except ImportError:
        print("dask_montecarlo: error: Dask is not installed (apt-get install python3-distributed)", file=sys.stderr)
        return 2
    import quadsim
    import quadsim.cluster
    if a.local is not None:
        cluster = distributed.LocalCluster(n_workers=a.local, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
        client = distributed.Client(cluster)
    else:
        cluster, client = None, distributed.Client(a.scheduler)
    try:
        rep = quadsim.cluster.montecarlo(client, a.config, n=a.n, seed=a.seed, shards=a.shards,
                                         shard_dir=a.shard_dir, output=a.output, progress=not a.quiet)
    except (quadsim.ConfigError, ValueError) as e:
        print(f"dask_montecarlo: error: {e}", file=sys.stderr)
        return 2
    except quadsim.cluster.QuadsimClusterError as e:
        print(f"dask_montecarlo: error: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"{a.output}: {rep['n']} runs merged; verdict {rep['verdict']['status']}", file=sys.stderr)
    return 3 if rep["verdict"]["status"] == "fails" else 0


if __name__ == "__main__":
    sys.exit(main())
