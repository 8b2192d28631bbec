# An experiment without training: the planners (sparsepilot/planning) in every city, the
# blind deployments, the belief planner and its prior-only twin, and the reachable oracle.
# Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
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
experiment:
  trained: []
  methods: [static, fixed, ring, belief-planner-blind, belief-planner, oracle-reach]
twin_parity: {}
