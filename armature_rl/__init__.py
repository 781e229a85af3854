"""Armature RL's engine: the thesis's arms, Q-learning and the Alphabet of Movement.

Pure numpy: it never imports bpy, so it runs and is tested in plain Python,
in Blender's Python and inside the extension alike.
"""

__version__ = "0.1.0"
