"""Policies: the baselines of SPEC section 6 (and, later, the learned agents)."""
