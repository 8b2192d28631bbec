# An experiment: warm-target with SAC's entropy coefficient starting at 0.01 (SB3's auto default
# starts it at 1 and tunes it down over about 20,000 steps). Over pipeline/params.yaml.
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
  action: target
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
  seeds: [0, 1, 2, 3, 4]          # the best learned variant: five seeds confirm its screen
  versus: warm-target             # paired with it in experiments-summary: the experiment this one changes
twin_parity: {}
