# A belief-value configuration: nine users in ten in one tight hotspot placed at random,
# where knowing where the users are should pay most. Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode:
  hotspot_share: 0.9
  n_hotspots: 1
  hotspot_std_m: 60.0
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
