# ---- swarm: simulator figures (paper Fig. 1)
