# An experiment: the residual controller of experiment residual (an offset from the city's
# best fixed deployment, the warm start, the entropy coefficient starting at 0.01) with no
# vertical reach: each UAV flies at its fixed-deployment altitude and the policy moves it
# horizontally only. Where that altitude is the top of the UAVs' range, any vertical output
# can only lower a UAV, so a vertical reach costs coverage one way only. Over
# pipeline/params.yaml.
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
  residual_reach_m: [250.0, 250.0, 0.0]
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
