"""Armature RL's engine: the thesis's arms, Q-learning and the Alphabet of Movement.

Pure numpy: it never imports bpy, so it runs and is tested in plain Python,
in Blender's Python and inside the extension alike.

Its rooms, each importing only the ones listed before it (`tests/engine/test_layout.py` checks):
`common` (errors, presets, the safe writer), `core` (the thesis's rigs, grid world, Q-learning,
planner, segments), `drawing` (figures, placement, the chalk's metrics, the corridor method, the
job), `files` (records, reports, SVG), `writing` (glyphs, layout, pen up, the text's record),
`limbs` (two arms), `motion` (timing, keys) and `research` (Gymnasium, the sweep, worker
processes). The command line (`cli`, ``python -m armature_rl``) stands above them all.
"""

__version__ = "0.1.0"
