"""The file formats: figure records and the alphabet file, the markdown and SVG reports, the SVG of
the chalk.

May import: `common`, `core`, `drawing`.
"""
