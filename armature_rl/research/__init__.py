"""Research tools outside what Blender loads: the Gymnasium environments, the sweep and its report,
forked worker processes. Gymnasium and Ray are imported only by the modules that use them.

May import: every other room (`common`, `core`, `drawing`, `files`, `writing`, `limbs`, `motion`).
"""
