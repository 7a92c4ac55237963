"""Reference Interaction ProMP in plain numpy, for `handover/tests/promp_numpy.rs`.

Usage: python ipromp_reference.py IN.json OUT.json

IN holds the parameters, the demonstrations and one test passer (rows frame-major). Unlike the
Rust implementation (a Kalman update per frame with precomputed gains), this conditions on all
passer frames seen so far at once (batch Gaussian conditioning, numpy.linalg.solve) and computes
the marginal likelihood from the full joint covariance, so agreement checks the algebra.
OUT holds, per test frame, the log posterior of every candidate duration (None if ruled out) and
the receiver predicted under the most probable duration and under the posterior mixture.
"""

import json
import sys

import numpy as np


def bases(z, k, width):
    centres = np.linspace(0.0, 1.0, k)
    h = width / (k - 1)
    b = np.exp(-0.5 * ((np.asarray(z)[:, None] - centres[None, :]) / h) ** 2)
    return b / b.sum(axis=1, keepdims=True)


def phases(frames):
    return np.minimum(np.arange(frames) / (frames - 1), 1.0)


def fit(demos, dp, dr, p):
    k = p["bases"]
    weights = []
    for d in demos:
        passer = np.asarray(d["passer"]).reshape(-1, dp)
        receiver = np.asarray(d["receiver"]).reshape(-1, dr)
        phi = bases(phases(len(passer)), k, p["width"])
        y = np.hstack([passer, receiver])
        w = np.linalg.solve(phi.T @ phi + p["ridge"] * np.eye(k), phi.T @ y)
        weights.append(w.T.reshape(-1))  # channel-major
    weights = np.asarray(weights)
    return weights.mean(axis=0), np.cov(weights.T, ddof=1), [len(np.asarray(d["passer"])) // dp for d in demos]


def log_prior(durations, frames):
    d = np.asarray(durations, dtype=float)
    h = max(1.06 * d.std(ddof=1) * len(d) ** -0.2, 1.0)
    density = np.array([np.exp(-0.5 * ((t - d) / h) ** 2).sum() for t in frames])
    return np.log(density / density.sum())


def condition(mu, cov, phi, observed, dp, k):
    """Posterior mean and log-likelihood given passer rows `observed` at bases `phi` (one row each)."""
    rows = []
    for f in range(len(observed)):
        for a in range(dp):
            h = np.zeros(len(mu))
            h[a * k:(a + 1) * k] = phi[f]
            rows.append(h)
    h = np.asarray(rows)
    y = np.asarray(observed).reshape(-1)
    s = h @ cov @ h.T + NOISE ** 2 * np.eye(len(y))
    e = y - h @ mu
    sign, log_det = np.linalg.slogdet(s)
    log_lik = -0.5 * (len(y) * np.log(2 * np.pi) + log_det + e @ np.linalg.solve(s, e))
    return mu + cov @ h.T @ np.linalg.solve(s, e), log_lik


def main():
    global NOISE
    with open(sys.argv[1]) as f:
        inp = json.load(f)
    p, dp, dr = inp["params"], inp["passer_dim"], inp["receiver_dim"]
    k, NOISE = p["bases"], p["obs_noise_m"]
    mu, cov, durations = fit(inp["demos"], dp, dr, p)
    frames = list(range(max(min(durations), 2), max(durations) + 1))
    prior = log_prior(durations, frames)
    test = np.asarray(inp["test_passer"]).reshape(-1, dp)
    out = {"log_posterior": [], "map": [], "mixture": []}
    for t in range(len(test)):
        post, preds = [], []
        for c, n in enumerate(frames):
            if n < t + 1:
                post.append(None)
                preds.append(None)
                continue
            phi = bases(phases(n), k, p["width"])
            mean, log_lik = condition(mu, cov, phi[: t + 1], test[: t + 1], dp, k)
            post.append(prior[c] + log_lik)
            preds.append(np.array([phi[t] @ mean[(dp + r) * k:(dp + r + 1) * k] for r in range(dr)]))
        alive = [c for c in range(len(frames)) if post[c] is not None]
        best = max(alive, key=lambda c: post[c])
        w = np.array([np.exp(post[c] - post[best]) for c in alive])
        w /= w.sum()
        out["log_posterior"].append(post)
        out["map"].append(preds[best].tolist())
        out["mixture"].append(sum(wi * preds[c] for wi, c in zip(w, alive)).tolist())
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
