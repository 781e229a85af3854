"""Motion: the timing of a learned path (human timing) and the keys that reproduce it; and the motion
stage (`stage.play_motion`): the learned poses cleaned up into the smooth, keyed motion Blender plays.

May import: `common`, `core`, `drawing`, `files`, `writing`.
"""
