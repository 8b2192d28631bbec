# An experiment: the residual controller (experiment residual: an offset from the city's best
# fixed deployment, the warm start, the entropy coefficient starting at 0.01) trained under a
# reward of coverage alone (experiment reward-coverage: w_c dC + w_C C, the invalid-placement
# penalty w_I kept), so that the policy is paid for the coverage it is judged by. Over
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
sac:
  action: residual
  warm_start: fixed
  ent_coef: auto_0.01
tuned: {}
eval: {}
studies: {}
theory: {}
perfect_information: {}
planning: {}
belief_value: {}
experiment:
  seeds: [0, 1, 2, 3, 4]          # carries the verdict against the fixed deployment: five seeds
  methods: [static, fixed, ring, sparsepilot]
  versus: residual                # paired with it in experiments-summary: the experiment this one changes
twin_parity: {}
