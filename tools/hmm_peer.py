#!/usr/bin/env python3
"""Peer check of `mmm keypoints --report R.json` against PyPI hmmlearn.

Builds hmmlearn's GaussianHMM(covariance_type="diag") from the report's initial parameters (the
left-right mask is the zeros of the initial start and transition probabilities, which hmmlearn's
M-step keeps at zero), trains it with Baum-Welch for the report's number of iterations on the
report's observations (one sequence per demonstration), and compares, per demonstration, the
log-likelihood (relative tolerance, default 1e-6) and the Viterbi path (identical).

Usage: hmm_peer.py REPORT.json [--rtol 1e-6]
Prints one line per demonstration and `ok`; exits 1 on a mismatch, 2 on bad usage.
"""

import argparse
import json
import sys

import numpy as np
from hmmlearn import hmm


def peer_model(report):
    initial = report["initial"]
    model = hmm.GaussianHMM(
        n_components=report["states"],
        covariance_type="diag",
        n_iter=report["iterations"],
        # Never stop on the tolerance: run exactly the report's iterations.
        tol=-np.inf,
        init_params="",
        params="stmc",
        implementation="log",
    )
    model.startprob_ = np.array(initial["start_prob"], dtype=float)
    model.transmat_ = np.array(initial["transitions"], dtype=float)
    model.means_ = np.array(initial["means"], dtype=float)
    model.covars_ = np.array(initial["covariances"], dtype=float)
    return model


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("--rtol", type=float, default=1e-6)
    args = parser.parse_args()
    with open(args.report, encoding="utf-8") as f:
        report = json.load(f)
    sequences = [np.array(d["observations"], dtype=float) for d in report["demonstrations"]]
    model = peer_model(report)
    model.fit(np.concatenate(sequences), lengths=[len(s) for s in sequences])
    mask = np.array(report["initial"]["transitions"]) == 0
    failures = 0
    if not np.all(model.transmat_[mask] == 0):
        print("hmmlearn moved a masked transition off zero")
        failures += 1
    for k, (seq, demo) in enumerate(zip(sequences, report["demonstrations"])):
        ours = demo["log_likelihood"]
        theirs = model.score(seq)
        relative = abs(ours - theirs) / max(abs(theirs), 1e-300)
        _, path = model.decode(seq, algorithm="viterbi")
        same_path = list(map(int, path)) == demo["viterbi"]
        print(f"demo {k}: log-likelihood ours {ours!r} hmmlearn {theirs!r} "
              f"(relative {relative:.2e}); viterbi {'identical' if same_path else 'DIFFERENT'}")
        if not (relative <= args.rtol and same_path):
            failures += 1
    if failures:
        print(f"{failures} mismatch(es)")
        return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
