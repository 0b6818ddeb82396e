"""Shared timing helper of the benchmark scripts (run as ``python bench/<script>.py``): the
package's own, so the benchmarks and ``effcomm report --time`` time the same way."""

from effcomm.experiments.timing import best_time

__all__ = ["best_time"]
