# An experiment without training: the planner experiment's methods (the blind deployments,
# the belief planner and its prior-only twin, the reachable oracle) where the users gather in
# one tight hotspot placed at random (the belief-value configuration one-hotspot: 90 % of the
# users within a 60 m spread), where finding the users is the whole task and the reports
# should be worth most. Over pipeline/params.yaml.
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
experiment:
  trained: []
  methods: [static, fixed, ring, belief-planner-blind, belief-planner, oracle-reach]
twin_parity: {}
