"""Drawing the thesis's figures (chapter 6): the figures, their placement on a board, the chalk's
metrics, the coarse-to-fine corridor method and the learning job that chains segments over a figure.

May import: `common`, `core`.
"""
