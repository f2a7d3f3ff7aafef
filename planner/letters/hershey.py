"""The Hershey stroke fonts of the PyPI package ``hershey-fonts`` as plain arrays.

A Hershey glyph is a list of strokes (polylines of integer vertices) in font units with
**y pointing down**; each glyph has a left and a right side (its advance box). In the
script fonts (``scripts``, ``cursive``) the cap line is at y = −12, the x-height top at
y = 0, the baseline at y = +9 and the descender ("bottom") line at y = +21.

`load_font` turns a font into a `Font` of `Glyph` objects (strokes as float arrays, still in
font units); `planner.letters.build` scales them into the writing plane. The package is
imported only here, and only when a font is loaded.

The Hershey fonts were originally created by Dr. A. V. Hershey while working at the U. S.
National Bureau of Standards; the format of the font data was originally created by James
Hurt, Cognition, Inc.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError


@dataclass(frozen=True, eq=False)
class Glyph:
    """One glyph of a Hershey font, in font units (y down).

    Attributes:
        char: the character.
        strokes: tuple of arrays of shape (k, 2): the pen-down polylines, in drawing order.
        left, right: the sides of the glyph's advance box (x, font units).
    """

    char: str
    strokes: tuple
    left: float
    right: float

    @property
    def width(self) -> float:
        """Advance width, font units."""
        return self.right - self.left


@dataclass(frozen=True, eq=False)
class Font:
    """A loaded Hershey font.

    Attributes:
        name: the font's name in the package (e.g. ``"scripts"``).
        glyphs: dict character → `Glyph`.
        cap_line, base_line, bottom_line: y of the cap line, baseline and descender line,
            font units (y down: cap_line < base_line < bottom_line).
    """

    name: str
    glyphs: dict
    cap_line: float
    base_line: float
    bottom_line: float

    @property
    def cap_height(self) -> float:
        """Baseline to cap line, font units (> 0)."""
        return self.base_line - self.cap_line

    def glyph(self, char: str) -> Glyph:
        """The glyph of ``char``, or an `InputError` listing the characters the font has."""
        try:
            return self.glyphs[char]
        except (KeyError, TypeError):
            raise InputError("the font has no such glyph", name="char", value=char,
                             valid=f"one of {''.join(sorted(self.glyphs))!r} "
                                   f"(font {self.name})") from None


def font_names() -> list[str]:
    """The names of the fonts the ``hershey-fonts`` package ships."""
    from HersheyFonts import HersheyFonts

    return list(HersheyFonts().default_font_names)


def load_font(name: str = "scripts") -> Font:
    """Loads the built-in Hershey font ``name`` (see `font_names`).

    Raises:
        InputError: unknown font name (the message lists the available ones).
    """
    from HersheyFonts import HersheyFonts

    fonts = HersheyFonts()
    names = fonts.default_font_names
    if name not in names:
        raise InputError("unknown font", name="font", value=name, valid=", ".join(names))
    fonts.load_default_font(name)
    glyphs = {}
    for char, g in fonts.all_glyphs.items():
        strokes = tuple(np.array(s, dtype=float).reshape(-1, 2) for s in g.strokes if len(s))
        for s in strokes:
            s.setflags(write=False)
        glyphs[char] = Glyph(char=char, strokes=strokes, left=float(g.left_offset),
                             right=float(g.left_offset + g.char_width))
    opts = fonts.render_options
    return Font(name=name, glyphs=glyphs, cap_line=float(opts["cap_line"]),
                base_line=float(opts["base_line"]), bottom_line=float(opts["bottom_line"]))
