# A belief-value configuration: the twin at a higher fidelity, paper maps at 1M samples
# (more cells reached, so more users measurable). Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio:
  samples_per_tx: 1000000
coverage: {}
episode: {}
probing: {}
belief: {}
reward: {}
sac: {}
tuned: {}
eval: {}
studies: {}
theory: {}
perfect_information: {}
planning: {}
belief_value: {}
experiment: {}
twin_parity: {}
