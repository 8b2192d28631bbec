"""Evaluation: methods, episode rollouts, metrics, the cross-city report and the studies."""
