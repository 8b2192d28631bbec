# An experiment: training episodes draw their user layout and start from the evaluation
# episodes' own (seeds eval.seed + e, e < eval.episodes: 1000-1019), so that every layout
# evaluated was trained on. Over pipeline/params.yaml.
# Every section is listed (empty where the profile keeps the values under it), as in
# quick.yaml, so that the profile also serves alone as DVC's profile.
scene: {}
radio: {}
coverage: {}
episode:
  layout_seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019]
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
  seeds: [0, 1, 2]                # a screen: three seeds; five confirm the ones that carry a verdict
twin_parity: {}
