"""Motion: the timing of a learned path (human timing) and the keys that reproduce it.

May import: `common`, `core`, `drawing`, `files`, `writing`.
"""
