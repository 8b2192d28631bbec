# An experiment: every episode, in training and evaluation, has one user layout and start
# (those of seed 0). Does a layout shared by training and test make the training-city gap?
# Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode:
  layout_seeds: [0]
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
