"""Writing words (the thesis's future work, sec. 7.2.2): glyphs, text layout, pen-up geometry, the
writing job and the text's record.

May import: `common`, `core`, `drawing`, `files`.
"""
