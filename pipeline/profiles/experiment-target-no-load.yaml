# An experiment: two changes together, the action a target position (action-target) and
# the reward without its load term (reward-no-load). Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode: {}
probing: {}
belief: {}
reward:
  w_load: 0.0
sac:
  action: target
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
