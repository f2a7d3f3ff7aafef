"""Letter primitives from a stroke font (Hershey fonts; §7.1 and Fig. 7.1–7.3 of the seed).

    >>> from planner.letters import load_font, build_letters
    >>> library = build_letters(load_font("scripts"), "hey", height=0.04)   # name → Primitive

Public API: `load_font`, `font_names`, `letter_primitive`, `build_letters`, `glyph_name`,
`glyph_char`, `dequantize`, `thin_stroke`, `via_points`; the power-law check in
`planner.letters.power_law` and the handwriting recordings it is checked against
(`read_svc`, `pen_strokes`, `read_character_trajectories`) in `planner.letters.reference`.
"""

from planner.letters.build import (
    DEFAULT_LIFT,
    DEFAULT_SMOOTHING,
    DEFAULT_SPEED,
    build_letters,
    dequantize,
    glyph_char,
    glyph_name,
    letter_primitive,
    thin_stroke,
    via_points,
)
from planner.letters.hershey import Font, Glyph, font_names, load_font

__all__ = ["DEFAULT_LIFT", "DEFAULT_SMOOTHING", "DEFAULT_SPEED", "Font", "Glyph",
           "build_letters", "dequantize", "font_names", "glyph_char", "glyph_name",
           "letter_primitive", "load_font", "thin_stroke", "via_points"]
