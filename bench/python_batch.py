"""Overhead of the Python batch call against the Rust core, and its 2-thread speed-up.

    python bench/python_batch.py                 # 10,000 trajectories of 0.1 s, RK45
    python bench/python_batch.py --n 2000 --repeats 5

Measures (medians of `--repeats` runs, interleaved so machine load hits both alike):

- `python`: wall time of `ankle.simulate_batch(...)` from Python (validation and copies with
  the GIL, the batch without it, the result handed to NumPy);
- `core`: the same trajectories run by the Rust core alone (`ankle_core::batch::simulate_batch`,
  timed in Rust by `ankle._ankle._core_batch_seconds`, no Python conversion inside the timing);
- overhead = python / core - 1 (target <= 5 %), and per trajectory in microseconds;
- speed-up = python(threads=1) / python(threads=2) (target >= 1.8 on two free cores).

Not a test: numbers depend on the machine and its load (see bench/README.md).
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import ankle


def inputs(model: ankle.Model, n: int, t: np.ndarray, seed: int = 0):
    """Per-trajectory excitations (small, random) and a random constant moment."""
    rng = np.random.default_rng(seed)
    nm = len(model.muscle_names)
    exc = rng.uniform(0.0, 0.2, size=(n, len(t), nm))
    mom = np.zeros((n, len(t), 3))
    mom[:, :, :] = rng.uniform(-3.0, 3.0, size=(n, 1, 3))
    return exc, mom


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=10_000, help="trajectories (default 10000)")
    p.add_argument("--duration", type=float, default=0.1, help="simulated seconds each (0.1)")
    p.add_argument("--samples", type=int, default=11, help="output times per trajectory (11)")
    p.add_argument("--method", default="rk45")
    p.add_argument("--repeats", type=int, default=3, help="runs per measurement (>= 3)")
    a = p.parse_args()

    model = ankle.Model.default()
    t = np.linspace(0.0, a.duration, a.samples)
    exc, mom = inputs(model, a.n, t)
    kw = dict(method=a.method, rtol=1e-6, atol=1e-8)

    def py(threads=None):
        r = ankle.simulate_batch(model, t, exc, mom, threads=threads, **kw)
        assert r.ok.all(), r.errors
        return r

    def core(threads=None):
        return ankle._ankle._core_batch_seconds(model, t, exc, mom, threads=threads, **kw)

    # Warm up (page in the code, spin up rayon's pool) and check the two agree in size.
    py()
    core()
    small = ankle.simulate_batch(model, t, exc[:1], mom[:1], **kw)

    t_py, t_core, t_one, t1, t2, t_small = [], [], [], [], [], []
    for _ in range(a.repeats):
        t_py.append(timed(py))
        t_core.append(core())
        t1.append(timed(lambda: py(1)))
        t2.append(timed(lambda: py(2)))
        t_one.append(core(1))
        t_small.append(timed(lambda: ankle.simulate_batch(model, t, exc[:1], mom[:1], **kw)))
    med = statistics.median
    py_s, core_s, one_s = med(t_py), med(t_core), med(t_one)
    s1, s2 = med(t1), med(t2)
    overhead = py_s / core_s - 1.0
    overhead_1 = s1 / one_s - 1.0
    per_traj_us = (py_s - core_s) / a.n * 1e6
    speedup = s1 / s2

    print(f"# ankle.simulate_batch vs Rust core: {a.n} trajectories × {a.duration} s, "
          f"{a.samples} samples, {a.method}; {len(small.columns)} columns; "
          f"{os.cpu_count()} CPUs ({ankle.simd_build()} kernels); load average {os.getloadavg()[0]:.2f}; "
          f"medians of {a.repeats}")
    print()
    print("| measurement | seconds (median) | runs |")
    print("|---|---|---|")
    print(f"| Python `simulate_batch`, all cores | {py_s:.3f} | {', '.join(f'{x:.3f}' for x in t_py)} |")
    print(f"| Rust core batch, all cores | {core_s:.3f} | {', '.join(f'{x:.3f}' for x in t_core)} |")
    print(f"| Python `simulate_batch`, threads=1 | {s1:.3f} | {', '.join(f'{x:.3f}' for x in t1)} |")
    print(f"| Rust core batch, threads=1 | {one_s:.3f} | {', '.join(f'{x:.3f}' for x in t_one)} |")
    print(f"| Python `simulate_batch`, threads=2 | {s2:.3f} | {', '.join(f'{x:.3f}' for x in t2)} |")
    print(f"| Python `simulate_batch`, N = 1 | {med(t_small):.5f} | {', '.join(f'{x:.5f}' for x in t_small)} |")
    print()
    print("| derived | value | target |")
    print("|---|---|---|")
    print(f"| overhead, all cores (python / core − 1) | {overhead * 100:+.2f} % | ≤ 5 % |")
    print(f"| overhead, one thread | {overhead_1 * 100:+.2f} % | ≤ 5 % |")
    print(f"| overhead per trajectory | {per_traj_us:+.1f} µs | |")
    print(f"| core time per trajectory, one thread | {one_s / a.n * 1e6:.0f} µs | |")
    print(f"| speed-up threads=1 → threads=2 | {speedup:.2f}× | ≥ 1.8× |")


if __name__ == "__main__":
    main()
