"""Learning agents: Bayesian optimisation of linear laws (`bo`)."""
