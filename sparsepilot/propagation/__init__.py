"""Radio propagation: the radio-map solvers, their result type, and the map cache."""
