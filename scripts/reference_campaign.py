#!/usr/bin/env python3
"""Independent reference values for clearance campaigns (MODEL.md section 8).

Writes tests/data/reference_campaign.json (or checks that file with --check):
  - draws: the SplitMix64 generator of section 8 in Python integers (mod 2^64 by masking),
    U = (z >> 11) * 2^-53 and lo + (hi - lo) * U in Python floats (IEEE doubles, each
    operation rounded once), for samples 0, 1, 65535 and 10^6, draws k = 0..3, two seeds;
  - bounds: the one-sided Clopper-Pearson bound BetaInv(1 - beta; k + 1, N - k) from
    scipy.stats.beta.ppf ("scipy"), and the same bound found a second way: for 0 < k < N by
    bisection on the binomial tail P(Bin(N, p) <= k) = beta summed term by term in pure Python
    (math.comb, math.log1p, math.fsum; "bisection"), for k = 0 and k = N from the closed forms ("closed").
    The two must agree to 1e-9 relative before the file is written. scipy is handed 1 - beta
    rounded to a double (for beta = 1e-6 an error of about 5e-11 relative in beta), so the
    second route is the closer one;
  - sample counts: ceil(ln(beta) / log1p(-p));
  - chi2_999: the 0.999 quantile of chi-square with 99 degrees of freedom (the uniformity test).
"""
import argparse
import json
import math
import sys
from pathlib import Path

from scipy import stats

MASK = (1 << 64) - 1
SEEDS = [0, 20261219, 18446744073709551615]
SAMPLES = [0, 1, 65535, 10**6]
RANGES = [(0.0, 1.0), (-0.3, 0.25), (2.88, 3.52)]


def bits(seed, i, k):
    c = i * 65536 + k + 1
    z = (seed + c * 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def uniform(seed, i, k):
    return (bits(seed, i, k) >> 11) * 2.0**-53


def binomial_cdf(k, n, p):
    """P(Bin(n, p) <= k) by direct summation in log space."""
    terms = []
    for j in range(k + 1):
        # math.comb is exact and math.log of an integer is correctly rounded: no lgamma of 1e4.
        log_term = math.log(math.comb(n, j)) + j * math.log(p) + (n - j) * math.log1p(-p)
        terms.append(math.exp(log_term))
    return math.fsum(terms)


def bound_by_bisection(k, n, beta):
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if binomial_cdf(k, n, mid) > beta:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def scipy_bound(k, n, beta):
    """BetaInv(1 - beta; k + 1, N - k) from scipy (handed 1 - beta, rounded to a double)."""
    if k == n:
        return 1.0
    return float(stats.beta.ppf(1.0 - beta, k + 1, n - k))


def closed_bound(k, n, beta):
    """The closed forms of MODEL.md section 8: 1 - beta^(1/N) at k = 0, 1 at k = N."""
    if k == n:
        return 1.0
    if k == 0:
        return -math.expm1(math.log(beta) / n)
    return None


def reference():
    draws = []
    for seed in SEEDS:
        for i in SAMPLES:
            for k in range(4):
                u = uniform(seed, i, k)
                values = [lo + (hi - lo) * u for lo, hi in RANGES]
                draws.append({"seed": str(seed), "sample": i, "k": k, "z": str(bits(seed, i, k)), "U": u,
                              "values": values})
    bounds = []
    for beta in (0.05, 1e-6):
        for n in (10, 1000, 13809):
            for k in (0, 1, 5, n):
                value = scipy_bound(k, n, beta)
                second = bound_by_bisection(k, n, beta) if 0 < k < n else closed_bound(k, n, beta)
                if abs(second - value) > 1e-9 * value:
                    sys.exit(f"scipy and the second route disagree at k={k} N={n} beta={beta}: {value} {second}")
                bounds.append({"k": k, "N": n, "beta": beta, "scipy": value,
                               "bisection": second if 0 < k < n else None, "closed": closed_bound(k, n, beta)})
    counts = []
    for p, beta in ((1e-3, 1e-6), (1e-2, 0.05), (0.1, 0.01), (1e-4, 1e-3)):
        counts.append({"p": p, "beta": beta, "N": math.ceil(math.log(beta) / math.log1p(-p))})
    return {"ranges": [list(r) for r in RANGES], "draws": draws, "bounds": bounds, "sample_counts": counts,
            "chi2_999_dof99": float(stats.chi2.ppf(0.999, 99))}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = Path(__file__).resolve().parent.parent / "tests" / "data" / "reference_campaign.json"
    parser.add_argument("-o", "--output", default=str(default))
    parser.add_argument("--check", action="store_true", help="compare with the file instead of writing it")
    args = parser.parse_args()
    text = json.dumps(reference(), indent=1) + "\n"
    if args.check:
        if Path(args.output).read_text() != text:
            sys.exit(f"{args.output} differs from what {Path(__file__).name} computes now")
        print(f"{args.output}: the same as {Path(__file__).name} computes")
        return
    Path(args.output).write_text(text)


if __name__ == "__main__":
    main()
