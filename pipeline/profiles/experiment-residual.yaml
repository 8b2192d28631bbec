# An experiment: the residual action (an offset from the city's best fixed deployment, at most
# sac.residual_reach_m from it), the warm start and the entropy coefficient starting at 0.01 of
# warm-target-alpha; and its twin without reports (sparsepilot-noinfo) trained alike, so that
# the belief's value is measured with this controller. Over pipeline/params.yaml.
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
tuned: {}
eval: {}
studies: {}
theory: {}
perfect_information: {}
planning: {}
belief_value: {}
experiment:
  seeds: [0, 1, 2, 3, 4]          # carries two verdicts (against fixed; the belief's value): five seeds
  trained: [sparsepilot, sparsepilot-noinfo]
  methods: [static, fixed, ring, sparsepilot, sparsepilot-noinfo]
  versus: warm-target-alpha       # paired with it in experiments-summary: the experiment this one changes
twin_parity: {}
