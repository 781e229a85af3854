"""Render a glyph set and sample words to a PNG, to check by eye that the letters read.

    python tools/glyph_sheet.py /work/notes/glyphs.png [--set single_stroke]

Development only (not in the zip, not imported by the extension): it needs
Pillow, which the extension never uses; run it from a scratch environment
that has numpy and Pillow. Top: every glyph in its cell (grey: baseline,
x-height and cap height; each stroke's start marked with a dot, strokes
numbered by colour). Bottom: words laid out by `text_layout.layout_text`,
drawn as a viewer behind the character reads the board (u to the right).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from PIL import Image, ImageDraw

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from armature_rl.writing.glyphs import glyph_set, glyph_strokes  # noqa: E402
from armature_rl.writing.text_layout import layout_text  # noqa: E402

CELL = 110  # pixels per cap height in the glyph table
STROKE_COLOURS = ("#ffffff", "#ffd54a", "#6fd3ff", "#ff8a80")
BOARD = "#23362b"
WORDS = ("HELLO WORLD", "Hello world", "The quick brown fox\njumps over the lazy dog.",
         "0123456789 - it's 42, ok? yes!")


def glyph_table(glyphs, columns: int = 12) -> Image.Image:
    chars = glyphs.chars()
    rows = -(-len(chars) // columns)
    pitch_x, pitch_y, top = int(CELL * 1.25), int(CELL * 1.7), int(CELL * 1.2)
    image = Image.new("RGB", (columns * pitch_x + 40, rows * pitch_y + 40), BOARD)
    draw = ImageDraw.Draw(image)
    for k, char in enumerate(chars):
        glyph = glyphs[char]
        x0, base = 20 + (k % columns) * pitch_x, 20 + (k // columns) * pitch_y + top

        def pixel(point):
            return (x0 + point[0] * CELL, base - point[1] * CELL)

        for level in (0.0, glyphs.x_height, glyphs.cap_height):
            draw.line([pixel((0, level)), pixel((glyph.advance, level))], fill="#4d6b58")
        draw.line([pixel((glyph.advance, -0.3)), pixel((glyph.advance, 1.0))], fill="#4d6b58")
        draw.text((x0, base + 0.35 * CELL), repr(char), fill="#9fb8a8")
        for s, stroke in enumerate(glyph_strokes(glyph, 0.01)):
            colour = STROKE_COLOURS[s % len(STROKE_COLOURS)]
            draw.line([pixel(p) for p in stroke], fill=colour, width=4, joint="curve")
            sx, sy = pixel(stroke[0])
            draw.ellipse([sx - 5, sy - 5, sx + 5, sy + 5], outline="#ff5252", width=2)
    return image


def words(glyphs, scale: float = 2.2) -> Image.Image:
    layouts = [layout_text(text, glyphs, 30.0, align="left", spacing=0.5) for text in WORDS]
    sizes = [layout.size() for layout in layouts]
    width = int(max(w for w, _ in sizes) * scale) + 80
    heights = [int(h * scale) + 60 for _, h in sizes]
    image = Image.new("RGB", (width, sum(heights) + 20), BOARD)
    draw = ImageDraw.Draw(image)
    top = 10
    for layout, block in zip(layouts, heights):
        u0, _, _, v1 = layout.bounds()
        for letter in layout.letters:
            for stroke in letter.strokes_uv:
                draw.line([(40 + (u - u0) * scale, top + 30 + (v1 - v) * scale) for u, v in stroke],
                          fill="#f4f4ee", width=5, joint="curve")
        top += block
    return image


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--set", default="single_stroke")
    args = parser.parse_args(argv)
    glyphs = glyph_set(args.set)
    table, sample = glyph_table(glyphs), words(glyphs)
    sheet = Image.new("RGB", (max(table.width, sample.width), table.height + sample.height), BOARD)
    sheet.paste(table, (0, 0))
    sheet.paste(sample, (0, table.height))
    sheet.save(args.out)
    print(f"{args.out}: {len(glyphs.glyphs)} glyphs, {sheet.width} x {sheet.height} pixels")


if __name__ == "__main__":
    main()
