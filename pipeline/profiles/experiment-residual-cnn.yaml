# An experiment: residual's controller (the residual action, the warm start, the entropy
# coefficient from 0.01) with the belief map read by a small CNN before the policy's MLP
# (sac.features: cnn) instead of an MLP on the flat vector. Over pipeline/params.yaml.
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
  action: residual
  warm_start: fixed
  ent_coef: auto_0.01
  features: cnn
tuned: {}
eval: {}
studies: {}
theory: {}
perfect_information: {}
planning: {}
belief_value: {}
experiment:
  seeds: [0, 1, 2]                # a screen: three seeds; five confirm the ones that carry a verdict
  versus: residual                # paired with it in experiments-summary: the experiment this one changes
twin_parity: {}
