# Belief-value study (issue 15): users uniform over the region, where a good fixed spread
# should do as well as any belief. Over pipeline/params.yaml.
episode:
  hotspot_share: 0.0
