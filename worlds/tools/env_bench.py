#!/usr/bin/env python3
"""What raven.Env and raven.VecEnv cost from Python (worlds/PERFORMANCE.md, "Your own controller").

Prints figures, never a verdict. The world is worlds/hover.yaml with its sensor and controller at 1 kHz
(one physics step per Env step), flown at rotor_thrusts by an altitude hold computed with numpy for
all copies at once:

  - VecEnv of 64 copies, actions from Python: vehicle-steps per second, on 1 thread and on all cores;
  - one Env.step from Python (raven.Env.step, and the compiled _raven.Env.step under it) against the same
    steps taken in C++ (_raven.Env.hold): the microseconds Python adds to a step.

    PYTHONPATH=build/worlds/python /usr/bin/python3 worlds/tools/env_bench.py [--steps 5000] [--reps 3]
"""

import argparse
import os
import statistics
import time

import numpy as np

import raven

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AT_1KHZ = {"rates.controller": 1000, "rates.sensor": 1000, "duration": 3600}


def hold(obs):
    """Rotor thrusts holding 1 m (the same law for every copy): obs (..., 18) -> (..., 4)."""
    t = 0.5 * 9.81 / 4 + 0.5 * (2.0 * (1.0 - obs[..., 2]) - obs[..., 5]) / 4
    return np.repeat(t[..., None], 4, axis=-1)


def median_of(reps, once):
    once()  # warm-up
    return statistics.median(once() for _ in range(reps))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    path = os.path.join(ROOT, "worlds", "hover.yaml")
    print(f"raven {raven.build_hash()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; "
          f"median of {args.reps} after a warm-up")
    for threads in (1, 0):
        vec = raven.VecEnv(path, 64, level="rotor_thrusts", set=AT_1KHZ, seed=1, threads=threads)
        obs, _ = vec.reset()

        def once():
            nonlocal obs
            t0 = time.perf_counter()
            for _ in range(args.steps):
                obs = vec.step(hold(obs))[0]
            return 64 * args.steps / (time.perf_counter() - t0)

        print(f"VecEnv, 64 x hover at 1 kHz, rotor_thrusts from Python, {vec.threads} thread(s): "
              f"{median_of(args.reps, once):,.0f} vehicle-steps/s")
    env = raven.Env(path, level="rotor_thrusts", set=AT_1KHZ)
    obs, _ = env.reset()
    action = hold(obs)

    def per_step(f):
        def once():
            t0 = time.perf_counter()
            f()
            return (time.perf_counter() - t0) / args.steps * 1e6
        return median_of(args.reps, once)

    native = per_step(lambda: env._env.hold(action, args.steps))
    compiled = per_step(lambda: [env._env.step(action) for _ in range(args.steps)])
    wrapped = per_step(lambda: [env.step(action) for _ in range(args.steps)])
    print(f"Env.step, 1 vehicle: {native:.2f} us in C++ (_raven.Env.hold); from Python "
          f"_raven.Env.step {compiled:.2f} us (+{compiled - native:.2f}), raven.Env.step with its info "
          f"{wrapped:.2f} us (+{wrapped - native:.2f})")


if __name__ == "__main__":
    main()
