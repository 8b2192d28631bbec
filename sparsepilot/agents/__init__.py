"""Policies: the paper's baselines, and SAC training for the learned methods."""
