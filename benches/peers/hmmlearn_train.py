#!/usr/bin/env python3
"""Time PyPI hmmlearn's Baum-Welch on a data set written by `cargo bench -p mmm-primitives --bench
hmm` (the same observations, initial parameters and iteration count as our training).

Usage: hmmlearn_train.py DATA.json [REPEATS]
Prints `seconds_median <s>` and `log_likelihood <total after training>`.
"""

import json
import logging
import sys
import time

import numpy as np
from hmmlearn import hmm


def model(data):
    initial = data["initial"]
    m = hmm.GaussianHMM(n_components=data["states"], covariance_type="diag",
                        n_iter=data["iterations"], tol=-np.inf, init_params="",
                        params="stmc", implementation="log")
    m.startprob_ = np.array(initial["start_prob"], dtype=float)
    m.transmat_ = np.array(initial["transitions"], dtype=float)
    m.means_ = np.array(initial["means"], dtype=float)
    m.covars_ = np.array(initial["covariances"], dtype=float)
    return m


def main():
    logging.getLogger("hmmlearn").setLevel(logging.ERROR)
    with open(sys.argv[1], encoding="utf-8") as f:
        data = json.load(f)
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    sequences = [np.array(s, dtype=float) for s in data["observations"]]
    x = np.concatenate(sequences)
    lengths = [len(s) for s in sequences]
    times = []
    for _ in range(repeats):
        m = model(data)
        start = time.perf_counter()
        m.fit(x, lengths=lengths)
        times.append(time.perf_counter() - start)
    print(f"seconds_median {float(np.median(times))!r}")
    print(f"log_likelihood {float(sum(m.score(s) for s in sequences))!r}")


if __name__ == "__main__":
    main()
