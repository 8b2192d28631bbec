# An experiment: the target-position action (action-target) and the warm start from the best
# fixed deployment (warm-start) together. Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode: {}
probing: {}
belief: {}
reward: {}
sac:
  action: target
  warm_start: fixed
tuned: {}
eval: {}
studies: {}
theory: {}
perfect_information: {}
planning: {}
belief_value: {}
experiment:
  seeds: [0, 1, 2]                # a screen: three seeds; five confirm the ones that carry a verdict
  versus: action-target           # paired with it in experiments-summary: the experiment this one changes
twin_parity: {}
