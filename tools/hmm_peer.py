#!/usr/bin/env python3
"""Peer check of `mmm keypoints --report R.json` against PyPI hmmlearn.

Builds hmmlearn's GaussianHMM(covariance_type="diag") from the report's initial parameters (the
left-right mask is the zeros of the initial start and transition probabilities, which hmmlearn's
M-step keeps at zero), trains it with Baum-Welch for the report's number of iterations on the
report's observations (one sequence per demonstration), and compares, per demonstration, the
log-likelihood (relative tolerance, default 1e-6) and the Viterbi path (identical).

One difference is bridged: where no expected transition leaves a state (a state only the last
observations reach), hmmlearn's M-step leaves its row of transition probabilities all zero (and
warns; the model can then no longer score), while ours keeps the row of the previous iteration.
So EM runs here one iteration at a time and such a row gets its previous values back, which is
our rule; every other update is hmmlearn's own.

Usage: hmm_peer.py REPORT.json [--rtol 1e-6]
Prints one line per demonstration and `ok`; exits 1 on a mismatch, 2 on bad usage.
"""

import argparse
import json
import logging
import sys

import numpy as np
from hmmlearn import hmm


def peer_model(report):
    initial = report["initial"]
    model = hmm.GaussianHMM(
        n_components=report["states"],
        covariance_type="diag",
        # One EM iteration per fit() call (see fit_like_ours); never stop on the tolerance.
        n_iter=1,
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


def fit_like_ours(model, observations, lengths, iterations):
    """`iterations` EM steps of hmmlearn; a row of start or transition probabilities that the
    M-step left all zero gets its previous values back."""
    for _ in range(iterations):
        transitions, start = model.transmat_.copy(), model.startprob_.copy()
        model.fit(observations, lengths=lengths)
        empty = model.transmat_.sum(axis=1) == 0
        if empty.any():
            model.transmat_[empty] = transitions[empty]
        if model.startprob_.sum() == 0:
            model.startprob_ = start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("--rtol", type=float, default=1e-6)
    args = parser.parse_args()
    # hmmlearn warns of the empty rows fit_like_ours restores, and of small data sets.
    logging.getLogger("hmmlearn").setLevel(logging.ERROR)
    with open(args.report, encoding="utf-8") as f:
        report = json.load(f)
    sequences = [np.array(d["observations"], dtype=float) for d in report["demonstrations"]]
    model = peer_model(report)
    fit_like_ours(model, np.concatenate(sequences), [len(s) for s in sequences],
                  report["iterations"])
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
