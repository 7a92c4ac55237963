//! Continuous left-right hidden Markov models and common key points.
