# Belief-value study (issue 15): nine users in ten in one tight hotspot placed at random,
# where knowing where the users are should pay most. Over pipeline/params.yaml.
episode:
  hotspot_share: 0.9
  n_hotspots: 1
  hotspot_std_m: 60.0
