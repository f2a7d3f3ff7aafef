"""Text as a show: letters on a baseline in the writing plane (synthetic letters)."""

from __future__ import annotations

import numpy as np
import pytest
from compose_shapes import make_primitive

from planner.compose import Item, Transition, compose, expand_text
from planner.errors import InputError


def letter(name, width, top, n=7):
    """A hump from (0, 0) to (width, 0) reaching ``top``: entry and exit on the baseline."""
    s = np.linspace(0, 1, n)
    pts = np.c_[width * s, top * np.sin(np.pi * s), 0 * s]
    return make_primitive(name, pts, 0.5, frame="writing_plane",
                          contact=np.ones(n - 1, bool))


LETTERS = {"h": letter("h", 0.010, 0.020), "e": letter("e", 0.008, 0.010),
           "y": letter("y", 0.009, 0.012)}


def test_letters_advance_along_the_baseline():
    origin = np.array([0.4, -0.1, 0.2])
    items = expand_text("hey", LETTERS, spacing=0.002, origin=origin)
    assert [it.label for it in items] == ["h", "e", "y"]
    x = [it.placement.translation[0] - origin[0] for it in items]
    np.testing.assert_allclose(x, [0.0, 0.012, 0.022], atol=1e-15)
    for it in items:
        np.testing.assert_array_equal(it.placement.translation[1:], origin[1:])
        assert it.placement.scale == 1.0
    c = compose(items, method="optimized")
    # 2 mm apart: no stroke joins the letters, the pen lifts across each gap (up,
    # across, down), from one letter's exit to the next one's entry on the baseline.
    assert [t.shape for t in c.transitions] == ["lift", "lift"]
    for s in np.flatnonzero(c.segment_kind == "transition")[::3]:
        assert c.via_points[s, 1] == pytest.approx(origin[1])
        assert c.via_points[s + 3, 1] == pytest.approx(origin[1])
        assert not c.contact[s:s + 3].any()
    # Touching (spacing 0): exit and entry join, the word is written pen down.
    c = compose(expand_text("hey", LETTERS, origin=origin), method="optimized")
    assert [t.shape for t in c.transitions] == ["join", "join"]
    assert np.all(c.contact) and not np.any(c.segment_kind == "transition")


def test_height_scales_every_letter_alike():
    items = expand_text("he", LETTERS, height=0.05)
    scale = 0.05 / 0.020  # the tallest letter of the library is 'h'
    assert all(it.placement.scale == pytest.approx(scale) for it in items)
    assert items[1].placement.translation[0] == pytest.approx(0.010 * scale)
    c = compose(items, method="approximated")
    assert np.max(c.via_points[:, 1]) == pytest.approx(0.05)


def test_space_advances_and_lifts():
    items = expand_text("h e", LETTERS, space=0.03,
                        transition=Transition(mode="fixed", duration=0.2))
    assert items[1].placement.translation[0] == pytest.approx(0.010 + 0.03)
    assert items[1].transition.contact is False
    assert items[1].transition.duration == 0.2
    c = compose(items, method="approximated")
    assert not c.contact[c.segment_kind == "transition"].any()


def test_writing_plane_rotation():
    rot = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # sheet standing up: y_S = z_W
    items = expand_text("he", LETTERS, rotation=rot, origin=[0.5, 0, 0.3])
    c = compose(items, method="approximated")
    assert np.max(c.via_points[:, 2]) == pytest.approx(0.3 + 0.020)
    np.testing.assert_allclose(c.via_points[:, 1], 0.0, atol=1e-15)


def test_missing_glyph_is_named():
    with pytest.raises(InputError) as err:
        expand_text("hex", LETTERS)
    assert err.value.name == "text" and err.value.index == 2 and err.value.value == "x"
    assert "'x'" in str(err.value)


@pytest.mark.parametrize("kwargs, name", [
    ({"text": ""}, "text"), ({"text": "   "}, "text"), ({"height": -1.0}, "height"),
    ({"spacing": -0.001}, "spacing"), ({"origin": [0, 0]}, "origin"),
    ({"letters": {}}, "letters"), ({"rotation": np.diag([1.0, 1, -1])}, "placement.rotation"),
], ids=["empty", "blank", "height", "spacing", "origin", "letters", "mirror"])
def test_bad_text_inputs(kwargs, name):
    args = {"text": "he", "letters": LETTERS, **kwargs}
    with pytest.raises(InputError) as err:
        expand_text(args.pop("text"), args.pop("letters"), **args)
    assert err.value.name == name


def test_letters_must_be_writing_plane_primitives():
    mocap = LETTERS["h"].replace(frame="recording")
    with pytest.raises(InputError) as err:
        expand_text("he", {**LETTERS, "h": mocap})
    assert err.value.name == "letters" and err.value.index == "h"
    with pytest.raises(InputError) as err:
        expand_text("he", {**LETTERS, "e": "e"})
    assert err.value.index == "e"


def test_flat_letters_cannot_be_scaled_to_a_height():
    flat = make_primitive("flat", np.c_[np.linspace(0, 0.01, 4), np.zeros(4), np.zeros(4)],
                          0.3, frame="writing_plane")
    with pytest.raises(InputError, match="no height") as err:
        expand_text("f", {"f": flat}, height=0.02)
    assert err.value.name == "letters"
    assert len(expand_text("f", {"f": flat})) == 1  # without a height it is fine


def test_negative_space():
    with pytest.raises(InputError) as err:
        expand_text("h e", LETTERS, space=-0.01)
    assert err.value.name == "space"


def test_items_are_items():
    assert all(isinstance(it, Item) for it in expand_text("hey", LETTERS))
