"""From a fitted reward to a costmap: the radius (eq. 4 and the robust rule) with its interval, body parts, the learned profile, corpus runs and figures."""
