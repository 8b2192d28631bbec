# An experiment: the residual controller of experiment residual and its twin without reports
# (sparsepilot-noinfo), trained alike, where 90 % of the users gather in one hotspot of 60 m
# spread placed at random (the belief-value configuration one-hotspot), where the belief
# planner finds the reports worth far more than in the default configuration (experiment
# planner-one-hotspot), so that the belief's value to the strongest learned controller is
# measured where there is something to find. Over pipeline/params.yaml.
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
  seeds: [0, 1, 2]                # a screen: three seeds; five confirm the ones that carry a verdict
  trained: [sparsepilot, sparsepilot-noinfo]
  methods: [static, fixed, ring, sparsepilot, sparsepilot-noinfo]
  versus: null                    # another layout family than residual's: its episodes pair with no other experiment's
twin_parity: {}
