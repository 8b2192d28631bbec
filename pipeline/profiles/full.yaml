# The paper's full settings: nothing over pipeline/params.yaml. Every section is listed,
# empty where the profile keeps params.yaml's values, because DVC reads each stage's
# sections from the profile too (dvc.yaml), so that `dvc params diff` and
# `dvc exp run -S pipeline/profiles/full.yaml:sac.total_steps=...` see a profile's values.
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
experiment: {}
twin_parity: {}
