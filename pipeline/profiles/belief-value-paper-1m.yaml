# Belief-value study (issue 15): the twin at a higher fidelity, paper maps at 1M samples
# (more cells reached, so more users measurable). Over pipeline/params.yaml.
radio:
  samples_per_tx: 1000000
