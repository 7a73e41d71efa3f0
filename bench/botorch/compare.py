#!/usr/bin/env python3
"""Fit BoTorch's SingleTaskGP on the synthetic 16-d data of clarify-bal's criterion bench and
print fit times and test RMSE next to clarify-bal's own numbers (examples/gp_compare.rs).

The data generator is a port of crates/clarify-bal/src/synthetic.rs (SplitMix64, uniform
inputs on [-2, 2]^16, Box-Muller noise), checked against the Rust side by a checksum.

Usage: bench/botorch/run.sh  (makes a throw-away venv and calls this script)
"""
import json
import math
import os
import statistics
import subprocess
import sys
import time

MASK = (1 << 64) - 1


class SplitMix64:
    def __init__(self, seed):
        self.state = seed & MASK

    def next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return (self.next_u64() >> 11) * (1.0 / (1 << 53))

    def normal(self):
        u1 = 1.0 - self.uniform()
        u2 = self.uniform()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def test_function(x):
    return (math.sin(2.0 * x[0]) + 0.5 * math.cos(1.5 * x[1]) + 0.3 * x[2] * x[3]
            + 0.2 * x[4] * x[4] - 0.4 * x[5] + 0.25 * math.sin(x[6] + x[7]))


def dataset(n, dim, seed, noise_sd):
    rng = SplitMix64(seed)
    xs, ys = [], []
    for _ in range(n):
        p = [4.0 * rng.uniform() - 2.0 for _ in range(dim)]
        eps = rng.normal()
        ys.append(test_function(p) + noise_sd * eps)
        xs.append(p)
    return xs, ys


def train_seed(n):
    return 1000 + n


TEST_SEED = 7
DIM = 16
NOISE = 0.05
SIZES = [10, 50, 100, 200]


def botorch_rows(repeats):
    import torch
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from botorch.models.transforms import Normalize, Standardize
    from gpytorch.kernels import MaternKernel, RBFKernel
    from gpytorch.mlls import ExactMarginalLogLikelihood
    from gpytorch.priors import LogNormalPrior

    torch.set_num_threads(int(os.environ.get("TORCH_THREADS", "2")))
    tx, ty = dataset(500, DIM, TEST_SEED, 0.0)
    test_x = torch.tensor(tx, dtype=torch.float64)
    test_y = torch.tensor(ty, dtype=torch.float64)
    rows = []
    # One untimed fit first: torch's first call pays for lazy initialisation (and JIT scripting).
    wx, wy = dataset(10, DIM, train_seed(10), NOISE)
    warm = SingleTaskGP(torch.tensor(wx, dtype=torch.float64),
                        torch.tensor(wy, dtype=torch.float64).unsqueeze(-1),
                        input_transform=Normalize(d=DIM), outcome_transform=Standardize(m=1))
    fit_gpytorch_mll(ExactMarginalLogLikelihood(warm.likelihood, warm))
    for kernel in ["Rbf", "Matern52"]:
        for n in SIZES:
            x, y = dataset(n, DIM, train_seed(n), NOISE)
            train_x = torch.tensor(x, dtype=torch.float64)
            train_y = torch.tensor(y, dtype=torch.float64).unsqueeze(-1)
            times = []
            cpu_times = []
            model = None
            for _ in range(repeats):
                t = time.perf_counter()
                c = time.process_time()
                if kernel == "Rbf":
                    # BoTorch 0.18's default: RBF, ARD, dimension-scaled LogNormal lengthscale prior.
                    covar = None
                else:
                    covar = MaternKernel(
                        nu=2.5, ard_num_dims=DIM,
                        lengthscale_prior=LogNormalPrior(math.sqrt(2) + 0.5 * math.log(DIM), math.sqrt(3)))
                model = SingleTaskGP(train_x, train_y, covar_module=covar,
                                     input_transform=Normalize(d=DIM),
                                     outcome_transform=Standardize(m=1))
                mll = ExactMarginalLogLikelihood(model.likelihood, model)
                fit_gpytorch_mll(mll)
                times.append((time.perf_counter() - t) * 1e3)
                cpu_times.append((time.process_time() - c) * 1e3)
            model.eval()
            t = time.perf_counter()
            with torch.no_grad():
                post = model.posterior(test_x)
                mean = post.mean.squeeze(-1)
            predict_ms = (time.perf_counter() - t) * 1e3
            rmse = float(torch.sqrt(torch.mean((mean - test_y) ** 2)))
            noise_sd = float(model.likelihood.noise.detach().mean().sqrt()) * float(train_y.std())
            times.sort()
            row = {"impl": "botorch", "kernel": kernel, "n": n,
                   "fit_ms_median": statistics.median(times), "fit_ms_min": times[0],
                   "fit_cpu_ms_median": statistics.median(cpu_times),
                   "predict_500_ms": predict_ms, "rmse": rmse, "noise_sd": noise_sd}
            print(json.dumps(row), flush=True)
            rows.append(row)
    return rows


def clarify_rows(repeats, root):
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "clarify-bal", "--example", "gp_compare",
           "--", str(repeats)]
    out = subprocess.run(cmd, cwd=root, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
    x, y = dataset(3, DIM, train_seed(3), NOISE)
    print(f"data check: y[0..3] = {y}", flush=True)
    ours = {(r["kernel"], r["n"]): r for r in clarify_rows(repeats, root)}
    theirs = {(r["kernel"], r["n"]): r for r in botorch_rows(repeats)}
    # Wall time counts waiting for a core on a shared machine; CPU time (all threads) does not.
    header = (f"{'kernel':9} {'n':>4} | {'botorch ms':>10} {'clarify ms':>10} {'speed-up':>8} | "
              f"{'botorch cpu':>11} {'clarify cpu':>11} | "
              f"{'botorch rmse':>12} {'clarify rmse':>12} | {'botorch σn':>10} {'clarify σn':>10}")
    print(header)
    print("-" * len(header))
    for key in sorted(theirs, key=lambda k: (k[0], k[1])):
        b, c = theirs[key], ours.get(key)
        if c is None:
            continue
        print(f"{key[0]:9} {key[1]:>4} | {b['fit_ms_median']:>10.1f} {c['fit_ms_median']:>10.2f} "
              f"{b['fit_ms_median'] / c['fit_ms_median']:>7.0f}x | "
              f"{b['fit_cpu_ms_median']:>11.1f} {c['fit_cpu_ms_median']:>11.2f} | "
              f"{b['rmse']:>12.4f} {c['rmse']:>12.4f} | "
              f"{b['noise_sd']:>10.4f} {c['noise_sd']:>10.4f}")
    print(json.dumps({"botorch": list(theirs.values()), "clarify": list(ours.values())}))


if __name__ == "__main__":
    main()
