"""Benchmarks that print figures and ratios (never timed tests), run from the repository root:
``python -m bench.sampler``, ``python -m bench.kernel``, ``python -m bench.export``,
``python -m bench.calibrate``, ``python -m bench.standard`` (the Makefile's bench targets)."""

import time


def elapsed_log(start: float):
    """A log(message) that prints the message after the seconds since ``start``
    (a time.perf_counter() value)."""

    def log(message) -> None:
        print(f"[{time.perf_counter() - start:7.1f} s] {message}", flush=True)

    return log


def material_subset(parser, text, known) -> list[str]:
    """The names of a comma-separated ``--materials`` value, each one of ``known``; an unknown
    name ends the program through ``parser.error`` with the known names."""
    names = [n.strip() for n in text.split(",")]
    unknown = [n for n in names if n not in known]
    if unknown:
        parser.error(f"unknown materials {unknown}; known: {', '.join(known)}")
    return names
