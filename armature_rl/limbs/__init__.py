"""More than one limb (the thesis's future work): two arms' reaches learned in corridors, one record
per limb.

May import: `common`, `core`, `drawing`, `files`.
"""
