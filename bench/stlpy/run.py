#!/usr/bin/env python3
"""Time stlpy + Gurobi on stlpy's reach-avoid benchmark, the anchor for clarify's MILP planner.

The problem is exactly `clarify_plan::milp::benchmark::stlpy_reach_avoid(T)`:
ReachAvoid(goal=(7,8,8,9), obstacle=(3,5,4,6), T), DoubleIntegrator(2), x0 = (1, 2, 0, 0),
|u| <= 0.5, |v| <= 1, positions in [0, 10]^2. Two modes per T:
  * maximise rho (stlpy's robustness_cost=True), the anchor 0.028 / 0.096 / 0.23 / 0.25 s at
    T = 10 / 15 / 20 / 25;
  * feasibility with rho >= 0.1 (robustness_cost=False, rho fixed by a lower bound), which is
    what clarify's planner solves.
Only the solver time is reported (Gurobi's Runtime); stlpy's Python model set-up is excluded.

Usage (throw-away venv, gurobipy's bundled licence is size-limited):
    python3 -m venv /tmp/stlpy-venv && /tmp/stlpy-venv/bin/pip install stlpy gurobipy
    /tmp/stlpy-venv/bin/python bench/stlpy/run.py [--repeats 5]
Then compare with: cargo bench -p clarify-plan --bench milp
"""

import argparse
import statistics
import time

import numpy as np
from stlpy.benchmarks import ReachAvoid
from stlpy.solvers import GurobiMICPSolver


def solve(T, maximise):
    scenario = ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)
    spec = scenario.GetSpecification()
    sys = scenario.GetSystem()
    x0 = np.array([1.0, 2.0, 0.0, 0.0])
    solver = GurobiMICPSolver(spec, sys, x0, T, robustness_cost=maximise, verbose=False)
    solver.AddControlBounds(np.array([-0.5, -0.5]), np.array([0.5, 0.5]))
    solver.AddStateBounds(np.array([0.0, 0.0, -1.0, -1.0]), np.array([10.0, 10.0, 1.0, 1.0]))
    # No quadratic running cost: with it, gurobipy's size-limited pip licence refuses even
    # the T = 10 model ("Model too large"), and the anchor times were taken without it.
    if not maximise:
        solver.AddRobustnessConstraint(rho_min=0.1)
    solver.model.setParam("Threads", 2)
    start = time.perf_counter()
    x, u, rho, _ = solver.Solve()
    wall = time.perf_counter() - start
    return solver.model.Runtime, wall, rho, x is not None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--horizons", type=int, nargs="*", default=[10, 15, 20, 25])
    args = ap.parse_args()
    print("mode        T   gurobi_s(median)  wall_s(median)  rho     solved")
    for maximise in (True, False):
        mode = "max_rho" if maximise else "rho>=0.1"
        for T in args.horizons:
            runs = [solve(T, maximise) for _ in range(args.repeats)]
            g = statistics.median(r[0] for r in runs)
            w = statistics.median(r[1] for r in runs)
            rho = runs[-1][2]
            ok = all(r[3] for r in runs)
            print(f"{mode:10s} {T:3d}   {g:14.4f}  {w:14.4f}  {float(rho):6.3f}  {ok}")


if __name__ == "__main__":
    main()
