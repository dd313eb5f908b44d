"""The feature MDP and maximum-entropy IRL: grid, successor-table MDP, the log-space passes and their minimisers."""
