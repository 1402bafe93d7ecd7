"""Learning agents: Bayesian optimisation of linear laws (`bo`) and DDPG (`ddpg`, needs torch)."""
