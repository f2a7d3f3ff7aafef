"""Text as a show: letters placed on a baseline in the writing plane (§7.2 of the seed)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from planner._checks import finite, float_array
from planner.compose.items import Item, Placement, Transition
from planner.errors import InputError
from planner.primitives import Primitive
from planner.primitives.primitive import FRAME_WRITING


def _extent(p: Primitive) -> np.ndarray:
    return np.vstack([p.points, p.entry[None], p.exit[None]])


def expand_text(text: str, letters: Mapping[str, Primitive], *, height: float | None = None,
                spacing: float = 0.0, space: float | None = None, origin=(0.0, 0.0, 0.0),
                rotation=None, transition: Transition | None = None) -> list[Item]:
    """Items that write ``text`` with the letter primitives ``letters`` (char → Primitive).

    Letters are in the writing plane (x along the baseline, y up, z out of the sheet;
    the origin on the baseline at the letter's left). Each letter's anchor is put on the
    baseline at the pen position, which then advances by the letter's width (its extent
    in x right of the anchor, via points, entry and exit included) plus ``spacing``; the
    transitions join each letter's exit to the next one's entry. A space advances the pen
    by ``space`` and makes the transition across it a lift (not in contact). Every
    transition carries the library's pen lift (its highest raised via point above the
    sheet, scaled) as `Transition.lift`, unless ``transition`` sets one.

    Args:
        text: the characters to write (at least one letter).
        letters: the letter library, one `Primitive` per character.
        height: the height (m) of the tallest letter of ``letters`` above its baseline,
            or ``None`` to keep the library's size; every letter is scaled alike.
        spacing: extra advance after each letter, metres (scaled letters, unscaled gap).
        space: the advance of a space, metres; default half the (scaled) letter height.
        origin: p_WO, the baseline start in the workspace frame, metres.
        rotation: R_WS, the writing plane's orientation in W (default identity).
        transition: the `Transition` between letters (default: follow the method).

    Raises:
        InputError: a character without a glyph (named with its index), empty text, bad
            height, spacing or origin.
    """
    if not isinstance(text, str) or not text.strip():
        raise InputError("nothing to write", name="text", value=text,
                         valid="a string with at least one letter")
    if not isinstance(letters, Mapping) or not letters:
        raise InputError("need a non-empty mapping of characters to primitives",
                         name="letters", value=type(letters).__name__)
    for key, prim in letters.items():
        if not isinstance(prim, Primitive):
            raise InputError("must be a Primitive", name="letters", index=key,
                             value=type(prim).__name__)
        if prim.frame != FRAME_WRITING:
            raise InputError("a letter must be drawn in the writing plane", name="letters",
                             index=key, value=prim.frame, valid=repr(FRAME_WRITING))
    origin = float_array(origin, "origin")
    if origin.shape != (3,):
        raise InputError("must be a 3-D point", name="origin", value=origin.shape,
                         valid="shape (3,)")
    finite(origin, "origin")
    rot = np.eye(3) if rotation is None else rotation
    # Validate the rotation once through Placement.
    rot = Placement(rotation=rot).rotation
    tops = [float(np.max(_extent(p)[:, 1] - p.anchor[1])) for p in letters.values()]
    reference = max(tops)
    if height is None:
        scale = 1.0
    else:
        try:
            height = float(height)
        except (TypeError, ValueError):
            raise InputError("not a number", name="height", value=height) from None
        if not np.isfinite(height) or height <= 0:
            raise InputError("must be positive", name="height", value=height, valid="> 0 m")
        if reference <= 0:
            raise InputError("the letters have no height above their baseline to scale",
                             name="letters", value=reference)
        scale = height / reference
    try:
        spacing = float(spacing)
    except (TypeError, ValueError):
        raise InputError("not a number", name="spacing", value=spacing) from None
    if not np.isfinite(spacing) or spacing < 0:
        raise InputError("must be >= 0", name="spacing", value=spacing, valid=">= 0 m")
    if space is None:
        space = 0.5 * reference * scale
    space = float(space)
    if not np.isfinite(space) or space < 0:
        raise InputError("must be >= 0", name="space", value=space, valid=">= 0 m")
    missing = [(i, ch) for i, ch in enumerate(text) if not ch.isspace() and ch not in letters]
    if missing:
        i, ch = missing[0]
        raise InputError(f"no glyph for {ch!r} in the letter library", name="text",
                         index=i, value=ch,
                         valid="characters " + "".join(sorted(map(str, letters))))
    # The library's pen lift: its highest raised via point above the sheet (scaled).
    lift = max(float(np.max(p.points[:, 2] - p.anchor[2])) for p in letters.values()) * scale
    items: list[Item] = []
    pen = 0.0
    lifted = False
    for ch in text:
        if ch.isspace():
            pen += space
            lifted = True
            continue
        prim = letters[ch]
        tr = transition
        if lift > 0 and (tr is None or tr.lift is None):
            base = tr or Transition()
            tr = Transition(mode=base.mode, duration=base.duration, alpha=base.alpha,
                            contact=base.contact, lift=lift)
        if lifted and items:
            base = tr or Transition()
            tr = Transition(mode=base.mode, duration=base.duration, alpha=base.alpha,
                            contact=False, lift=base.lift)
        items.append(Item(primitive=prim, placement=Placement(
            translation=origin + rot @ np.array([pen, 0.0, 0.0]), rotation=rot,
            scale=scale), transition=tr, label=ch))
        width = float(np.max(_extent(prim)[:, 0] - prim.anchor[0])) * scale
        pen += width + spacing
        lifted = False
    return items
