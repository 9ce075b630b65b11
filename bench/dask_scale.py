#!/usr/bin/python3
"""Dask LocalCluster throughput, 2 workers against 1, on the default study (the goal: >= 1.8x on this 2-core
host). Interleaved A/B pairs; each timed from submit to merged report, the cluster already up.

  PYTHONPATH=build/python bench/dask_scale.py [N] [PAIRS]      (default 4000 runs, 3 pairs)
"""
import sys
import time

import distributed

import quadsim
import quadsim.cluster


def timed(workers, n):
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=50) as lc, distributed.Client(lc) as c:
        c.submit(lambda: None).result()  # warm
        t0 = time.monotonic()
        rep = quadsim.cluster.montecarlo(c, None, n=n, shards=8 * workers)
        return time.monotonic() - t0, rep["config_hash"]


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    pairs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    one, two = [], []
    for _ in range(pairs):
        a, ha = timed(1, n)
        b, hb = timed(2, n)
        assert ha == hb
        one.append(a)
        two.append(b)
        print(f"1 worker {a:.2f} s, 2 workers {b:.2f} s, ratio {a / b:.3f}", flush=True)
    one.sort()
    two.sort()
    print(f"median: 1 worker {one[len(one) // 2]:.2f} s ({n / one[len(one) // 2]:.0f} flights/s), 2 workers "
          f"{two[len(two) // 2]:.2f} s ({n / two[len(two) // 2]:.0f} flights/s): speed-up "
          f"{one[len(one) // 2] / two[len(two) // 2]:.3f}")


if __name__ == "__main__":
    main()
