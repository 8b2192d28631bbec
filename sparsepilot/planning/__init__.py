"""Non-learned planners over the twin's UAV maps: blind deployments fitted on training
episodes (:mod:`.fitted`), and a belief-guided planner (:mod:`.planner`) that places the
UAVs for the expected coverage under a posterior over where the users are
(:mod:`.posterior`)."""
