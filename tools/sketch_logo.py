"""Write make demo's sketch: an SVG of our own (a house with its door and roof, and a heart), made here
so the demo downloads nothing; `draw --svg-in` then learns and draws it.

    python tools/sketch_logo.py out/logo.svg
"""

from __future__ import annotations

import sys
from pathlib import Path

LOGO = """<svg xmlns="http://www.w3.org/2000/svg" width="64mm" height="44mm" viewBox="0 0 64 44">
<path d="M 10 40 L 10 22 L 30 22 L 30 40 Z" fill="none" stroke="black"/>
<path d="M 6 24 L 20 9 L 34 24" fill="none" stroke="black"/>
<path d="M 17 40 L 17 31 L 23 31 L 23 40" fill="none" stroke="black"/>
<path d="M 50 18 C 50 11 41 11 41 19 C 41 26 50 30 50 35 C 50 30 59 26 59 19 C 59 11 50 11 50 18 Z"
      fill="none" stroke="black"/>
</svg>
"""


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python tools/sketch_logo.py OUT.svg", file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(LOGO, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
