"""Ray's worker priority: the same CPU-bound work in a Ray worker and in the driver.

Ray starts its workers at nice 15 (its ``worker_niceness`` setting, env ``RAY_worker_niceness``),
so on a machine that other jobs keep busy they get the CPU last. This starts a local instance (2
CPUs), times a pure-Python loop and ``import torch`` in a worker, and the loop in the driver,
and prints the worker's niceness. Run it twice to compare, beside another job to see the effect:

    .venv/bin/python bench/bench_ray_niceness.py
    RAY_worker_niceness=0 .venv/bin/python bench/bench_ray_niceness.py
"""

from __future__ import annotations

import os
import time

#: Ray's environment variable for its workers' niceness (its own spelling).
NICENESS = "RAY_worker_niceness"


def loop() -> float:
    t = time.perf_counter()
    sum(i * i for i in range(3_000_000))
    return time.perf_counter() - t


def import_torch() -> float:
    t = time.perf_counter()
    import torch  # noqa: F401

    return time.perf_counter() - t


def main() -> None:
    import ray

    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    nice = ray.get(ray.remote(lambda: os.nice(0)).remote())
    worker_import = ray.get(ray.remote(import_torch).remote())
    worker_loop = ray.get(ray.remote(loop).remote())
    driver_loop = loop()
    ray.shutdown()
    setting = os.environ.get(NICENESS, "(unset)")
    print(f"{NICENESS}={setting}: worker nice {nice}; loop {worker_loop:.2f} s in the worker, "
          f"{driver_loop:.2f} s in the driver (x{worker_loop / driver_loop:.1f}); import torch "
          f"in the worker {worker_import:.1f} s; "
          f"load average {os.getloadavg()[0]:.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
