"""Micro-benchmark of BatchChecker.path_violation / paths_valid (prints figures; not a test)."""
import time
import timeit
import numpy as np
from impso_ompl.geometry import BatchChecker, Obstacles
from impso_ompl.world import load_world

def T(f, n=300):
    return min(timeit.repeat(f, number=n, repeat=7, timer=time.process_time)) / n * 1e6  # CPU time

rng = np.random.default_rng(0)
print("synthetic 10x10 world, r=0.2, rectangles 0.4-2.0 wide, random rotations")
for m in (10, 20, 30):
    obs = Obstacles(rng.uniform(0, 10, (m, 2)), rng.uniform(0.2, 1.0, (m, 2)), rng.uniform(-np.pi, np.pi, m))
    bc = BatchChecker(obs, 0.2, (0, 0, 10, 10))
    for n, l in ((40, 8), (160, 12)):
        line = np.linspace([0.5, 0.5], [9.5, 9.5], l)
        swarm = line + rng.normal(0.0, 1.0, (n, l, 2))      # waypoints scattered about the line
        uniform = rng.uniform(0, 10, (n, l, 2))              # worst case: long random segments
        for name, p in (("swarm-like", swarm), ("uniform", uniform)):
            print(f"M={m:2d} N={n:3d} L={l:2d} {name:10s} path_violation {T(lambda: bc.path_violation(p)):6.0f} us"
                  f"  paths_valid {T(lambda: bc.paths_valid(p)):6.0f} us")
print("terrains (N=40, L=8 and N=160, L=12, waypoints scattered about start-goal line)")
for t in range(1, 5):
    w = load_world(f"worlds/terrain{t}.toml")
    bc = BatchChecker.from_world(w)
    span = max(w.bounds[2] - w.bounds[0], w.bounds[3] - w.bounds[1])
    for n, l in ((40, 8), (160, 12)):
        line = np.linspace(w.start, w.goal, l)
        p = line + rng.normal(0.0, 0.1 * span, (n, l, 2))
        p[:, 0], p[:, -1] = w.start, w.goal
        print(f"terrain{t} M={len(w.rectangles)} N={n} L={l}: path_violation {T(lambda: bc.path_violation(p)):.0f} us")
