"""The thesis's core: rigs and their forward kinematics (DH and bone chains), numerical IK, the grid
world, actions and action strings, tabular Q-learning, the exact planner, corridors, one segment.

May import: `common`.
"""
