"""Compare clarify's exact STL robustness with RTAMT's discrete-time offline monitor.

Signal: the mstlo RV'26 synthetic benchmark, a linear chirp sampled at 1 Hz for 20,000 samples
from 0.01 Hz to 0.0001 Hz (scipy `chirp(t, f0=0.01, t1=t[-1], f1=0.0001)`, written out here
without scipy). Both tools use RTAMT's conventions for the comparison: strict until and
truncated windows at the end of the trace; the robustness traces are cross-checked.

clarify is timed by its own `--timing` (best of 5, file reading excluded, robustness *and* the
Boolean verdict, so it is if anything slower than the robustness alone); RTAMT by the wall time
of `spec.evaluate` (best of --repeats). RTAMT's bounded until is O(n*w^2), so it is timed on a
prefix of --until-samples samples and reported per sample.
"""

import argparse
import json
import math
import subprocess
import sys
import time

import rtamt

SAMPLES = 20_000
FORMULAS = [
    ("(x<0.5) & (x>-0.5)", "(x<0.5) and (x>-0.5)", False),
    ("G[0,1000]((x>0.5) -> F[0,100](x<0))", "always[0,1000]((x>0.5) implies eventually[0,100](x<0))", False),
    ("(x<0.5) U[0,1000] (x<0)", "(x<0.5) until[0,1000] (x<0)", True),
    ("G[0,1000](x>0)", "always[0,1000](x>0)", False),
]


def chirp(n):
    f0, f1, t1 = 0.01, 0.0001, float(n - 1)
    times = [float(k) for k in range(n)]
    xs = [math.cos(2 * math.pi * (f0 * t + (f1 - f0) * t * t / (2 * t1))) for t in times]
    return times, xs


def write_csv(path, times, xs):
    with open(path, "w") as f:
        f.write("time,x\n")
        for t, x in zip(times, xs):
            f.write(f"{t!r},{x!r}\n")


def ours(binary, formula, csv, extra):
    cmd = [binary, "stl", "robustness", "--formula", formula, "--signal", csv,
           "--until", "strict", "--json"] + extra
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def as_float(v):
    return {"inf": math.inf, "-inf": -math.inf}.get(v, v) if isinstance(v, str) else float(v)


def rtamt_eval(formula, times, xs, repeats):
    best, rob = math.inf, None
    for _ in range(repeats):
        spec = rtamt.StlDiscreteTimeSpecification()
        spec.declare_var("x", "float")
        spec.spec = formula
        spec.parse()
        start = time.perf_counter()
        rob = spec.evaluate({"time": times, "x": xs})
        best = min(best, time.perf_counter() - start)
    return best, [r for _, r in rob]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--clarify", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--until-samples", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()

    times, xs = chirp(SAMPLES)
    full = f"{a.work}/chirp.csv"
    write_csv(full, times, xs)
    print(f"rtamt {getattr(rtamt, '__version__', '0.4.x')}, python {sys.version.split()[0]}, "
          f"{SAMPLES} samples", file=sys.stderr)
    rows = []
    for ours_f, rtamt_f, is_until in FORMULAS:
        ms = ours(a.clarify, ours_f, full, ["--timing"])["eval_ms"]
        ours_rate = SAMPLES / (ms / 1e3)
        n = min(a.until_samples, SAMPLES) if is_until else SAMPLES
        reps = 1 if is_until else a.repeats
        secs, rob = rtamt_eval(rtamt_f, times[:n], xs[:n], reps)
        rtamt_rate = n / secs
        # Cross-check the robustness traces on the samples RTAMT evaluated.
        csv_n = full
        if n < SAMPLES:
            csv_n = f"{a.work}/chirp_{n}.csv"
            write_csv(csv_n, times[:n], xs[:n])
        mine = [as_float(r) for _, r in ours(a.clarify, ours_f, csv_n, ["--trace"])["trace"]]
        diff = max((abs(p - q) for p, q in zip(mine, rob) if math.isfinite(p) or math.isfinite(q)),
                   default=0.0)
        same = sum(1 for p, q in zip(mine, rob) if p == q or abs(p - q) <= 1e-9)
        rows.append((ours_f, ours_rate, rtamt_rate, n, diff, same, len(rob)))

    print(f"| formula | clarify samples/s | RTAMT samples/s (n) | ratio | traces agree |")
    print(f"|---|---|---|---|---|")
    for f, mine, theirs, n, diff, same, total in rows:
        agree = f"{same}/{total}" + ("" if same == total else f" (max diff {diff:.3g})")
        print(f"| `{f}` | {mine:,.0f} | {theirs:,.0f} ({n}) | {mine / theirs:,.0f}x | {agree} |")


if __name__ == "__main__":
    main()
