# An experiment: a reward of coverage alone (w_c dC + w_C C), every other objective's weight
# zero; the invalid-placement penalty w_I kept (a constraint, not an objective). Over
# pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode: {}
probing: {}
belief: {}
reward:
  w_percentile_gain: 0.0
  w_mean_gain: 0.0
  w_percentile: 0.0
  w_load: 0.0
  w_movement: 0.0
sac: {}
tuned: {}
eval: {}
studies: {}
theory: {}
perfect_information: {}
planning: {}
belief_value: {}
experiment:
  seeds: [0, 1, 2]                # a screen: three seeds; five confirm the ones that carry a verdict
twin_parity: {}
