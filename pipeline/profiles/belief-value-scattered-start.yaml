# A belief-value configuration: the start at a random bearing and distance. Each UAV starts
# at its own uniform random point within 1 km of the centre (low, as by default), not
# clustered at a depot on the region's edge, so the first steps no longer decide where the
# fleet can reach. Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode:
  initial_depot_radius_m: 0.0
  initial_spread_m: 1000.0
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
