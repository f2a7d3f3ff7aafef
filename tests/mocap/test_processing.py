"""Gap filling, zero-phase filtering, reference subtraction and segmentation."""

import numpy as np
import pytest
from _mocap_data import real
from numpy.testing import assert_allclose
from scipy.signal import butter, sosfilt
from scipy.special import erf

from planner.errors import InputError
from planner.mocap import (
    check_channel,
    despike,
    fill_gaps,
    find_gaps,
    lowpass,
    read_recording,
    relative_to,
    segment_at_speed_minima,
    segments_from_ranges,
    speed,
)

RATE = 100.0


def smooth(t):
    """A smooth 3-D test motion (m)."""
    return np.column_stack([0.3 * np.sin(2 * np.pi * 0.7 * t), 0.2 * np.cos(2 * np.pi * t),
                            0.1 * t + 0.05 * np.sin(2 * np.pi * 1.3 * t)])


def test_short_gap_is_filled_close_to_the_true_signal():
    t = np.arange(300) / RATE
    truth = smooth(t)
    x = truth.copy()
    x[100:106] = np.nan       # 0.06 s
    x[200:210] = np.nan       # exactly 0.1 s: still filled
    result = fill_gaps(t, x)
    assert [(g.start, g.stop, g.filled) for g in result.gaps] == [(100, 106, True),
                                                                   (200, 210, True)]
    assert result.pieces == ((0, 300),) and not result.split
    assert_allclose(result.samples, truth, atol=3e-4)   # 0.1 % of the motion
    assert np.max(np.abs(result.samples[100:106] - truth[100:106])) > 0  # it was filled
    assert_allclose(result.samples[:100], x[:100])                      # untouched


def test_long_gap_splits_and_edge_gaps_trim():
    t = np.arange(300) / RATE
    x = smooth(t)
    x[:3] = np.nan
    x[150:161] = np.nan       # 0.11 s: too long at the default 0.1 s
    x[-2:] = np.nan
    result = fill_gaps(t, x)
    assert result.split
    assert result.pieces == ((3, 150), (161, 298))
    assert [g.edge for g in result.unfilled] == [True, False, True]
    assert np.isnan(result.samples[150:161]).all()
    # a larger limit fills it
    assert fill_gaps(t, x, max_gap=0.2).pieces == ((3, 298),)
    assert find_gaps(x) == [(0, 3), (150, 161), (298, 300)]


def test_real_short_gaps_of_glove_marker_are_filled():
    rec = read_recording(real("c3d/ktk__kinematics_racing_propulsion.c3d"), up="y")
    x = rec.channels["GloveR1"]
    assert np.isnan(x).any()
    result = fill_gaps(rec.times, x)
    assert result.pieces == ((0, rec.num_frames),)
    assert len(result.filled) == len(result.gaps) > 5
    # held-out truth: 2-frame gaps (0.029 s) punched into the complete GloveR2 (the hand
    # moves up to 90 mm per frame here) are refilled better than by linear interpolation
    truth = rec.channels["GloveR2"]
    holed = truth.copy()
    for a in range(20, rec.num_frames - 20, 37):
        holed[a:a + 2] = np.nan
    hole = np.isnan(holed[:, 0])
    spline_error = np.linalg.norm(fill_gaps(rec.times, holed).samples - truth, axis=1)[hole]
    linear = np.column_stack([np.interp(rec.times, rec.times[~hole], truth[~hole, k])
                              for k in range(3)])
    linear_error = np.linalg.norm(linear - truth, axis=1)[hole]
    assert np.median(spline_error) < 0.6 * np.median(linear_error)
    assert np.max(spline_error) < 0.6 * np.max(linear_error) and np.max(spline_error) < 0.03


@pytest.mark.parametrize("values, message", [
    (np.full((10, 3), np.nan), "hand: the channel has no valid sample"),
    (np.zeros((10, 3)), "hand: the channel is all zeros"),
    (np.where(np.arange(10)[:, None] < 5, np.nan, 0.0) * np.ones((10, 3)),
     "hand: the channel is all zeros"),
])
def test_empty_channels_are_errors_naming_them(values, message):
    with pytest.raises(InputError, match=message):
        check_channel(values, "hand")
    with pytest.raises(InputError, match=message):
        fill_gaps(np.arange(10) / RATE, values, name="hand")


def test_fill_gaps_rejects_bad_arguments():
    t = np.arange(10) / RATE
    x = smooth(t)
    with pytest.raises(InputError, match="max_gap"):
        fill_gaps(t, x, max_gap=-1)
    with pytest.raises(InputError, match="times"):
        fill_gaps(t[::-1], x)
    with pytest.raises(InputError, match="shape"):
        fill_gaps(t, x[:, :2])


def test_filter_has_zero_phase_and_half_gain_at_the_cutoff():
    t = np.arange(2000) / RATE
    slow = np.sin(2 * np.pi * 1.0 * t)
    at_cutoff = np.sin(2 * np.pi * 6.0 * t)
    out, spec = lowpass(np.column_stack([slow, at_cutoff]), RATE, 6.0)
    assert spec.cutoff == 6.0 and spec.order == 4 and spec.rate == RATE
    assert "zero-phase" in spec.description and "6 Hz" in spec.description
    mid = slice(500, 1500)
    # no lag: the slow sine comes through unchanged (gain |H(1 Hz)|² ≈ 1)
    assert_allclose(out[mid, 0], slow[mid], atol=2e-4)
    # the cut-off is where the forward-backward gain is exactly 1/2, still in phase
    gain = np.dot(out[mid, 1], at_cutoff[mid]) / np.dot(at_cutoff[mid], at_cutoff[mid])
    assert gain == pytest.approx(0.5, abs=2e-3)
    assert_allclose(out[mid, 1], gain * at_cutoff[mid], atol=3e-3)
    # phase of a sine fit: zero for the two-pass filter, a lag for the one-pass (causal) one
    def phase(y, f):
        basis = np.column_stack([np.sin(2 * np.pi * f * t[mid]), np.cos(2 * np.pi * f * t[mid])])
        a, b = np.linalg.lstsq(basis, y[mid], rcond=None)[0]
        return np.arctan2(b, a)

    assert abs(phase(out[:, 0], 1.0)) < 1e-4
    assert abs(phase(out[:, 1], 6.0)) < 1e-3
    causal = sosfilt(butter(4, 6.0, output="sos", fs=RATE), slow)
    assert phase(causal, 1.0) < -0.3


def test_filter_keeps_gaps_and_checks_the_cutoff():
    t = np.arange(400) / RATE
    x = smooth(t)
    x[200:250] = np.nan
    out, _ = lowpass(x, RATE, 5.0)
    assert np.isnan(out[200:250]).all() and np.isfinite(out[:200]).all()
    assert np.isfinite(out[250:]).all()
    assert_allclose(out[20:180], x[20:180], atol=2e-3)
    for cutoff in (0.0, 50.0, 80.0, np.nan):
        with pytest.raises(InputError, match="cutoff"):
            lowpass(x, RATE, cutoff)


def test_reference_subtraction():
    t = np.arange(50) / RATE
    hand, thorax = smooth(t), np.column_stack([t, 0 * t, 0 * t + 1.2])
    thorax[7] = np.nan
    rel = relative_to(hand, thorax)
    assert_allclose(rel[8:], hand[8:] - thorax[8:])
    assert np.isnan(rel[7]).all()
    with pytest.raises(InputError, match="shape"):
        relative_to(hand, thorax[:10])


def minimum_jerk(t, t0, t1, x0, x1):
    s = np.clip((t - t0) / (t1 - t0), 0, 1)
    return x0 + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, np.subtract(x1, x0))


def two_strokes(pause=0.5):
    """Out 0.3 m along x in 1 s, a pause, back along a slanted line in 0.8 s (m)."""
    t = np.arange(int((1.8 + pause + 0.4) * RATE)) / RATE
    a = minimum_jerk(t, 0.2, 1.2, [0, 0, 0], [0.3, 0, 0])
    b = minimum_jerk(t, 1.2 + pause, 2.0 + pause, [0, 0, 0], [-0.2, 0.1, 0.05])
    return t, a + b


def test_two_strokes_are_cut_in_the_pause():
    t, x = two_strokes(pause=0.5)
    segments = segment_at_speed_minima(t, x)
    assert len(segments) == 2
    cut = segments[0].stop - 1
    assert segments[1].start == cut
    assert 1.2 <= t[cut] <= 1.7
    assert segments[0].start == 0 and segments[1].stop == t.size
    # without a pause the cut falls on the reversal, where the speed is 0
    t, x = two_strokes(pause=0.0)
    segments = segment_at_speed_minima(t, x)
    assert len(segments) == 2
    assert t[segments[0].stop - 1] == pytest.approx(1.2, abs=1.5 / RATE)


def test_segmentation_minimum_duration_and_threshold():
    t, x = two_strokes(pause=0.5)
    assert len(segment_at_speed_minima(t, x, min_duration=1.5)) == 1
    # a dip that stays above the threshold is not a pause
    t = np.arange(300) / RATE
    v = 1.0 - 0.6 * np.exp(-((t - 1.5) / 0.1) ** 2)          # speed dips to 0.4
    path = t - 0.6 * 0.1 * np.sqrt(np.pi) / 2 * erf((t - 1.5) / 0.1)   # ∫ v dt
    x = np.column_stack([path, 0 * t, 0 * t])
    assert len(segment_at_speed_minima(t, x, threshold=0.3)) == 1
    assert len(segment_at_speed_minima(t, x, threshold=0.5)) == 2
    assert_allclose(speed(t, x)[1:-1], v[1:-1], atol=3e-3)  # O(h²) differences
    with pytest.raises(InputError, match="threshold"):
        segment_at_speed_minima(t, x, threshold=1.5)
    with pytest.raises(InputError, match="do not move"):
        segment_at_speed_minima(t, np.zeros((300, 3)))
    x[5] = np.nan
    with pytest.raises(InputError, match="fill or split"):
        segment_at_speed_minima(t, x)


def test_segments_from_ranges_and_gaps():
    t = np.arange(300) / RATE
    seg, = segments_from_ranges(t, [(0.5, 1.25)])
    assert (seg.start, seg.stop, seg.t0, seg.t1) == (50, 126, 0.5, 1.25)
    pieces = ((0, 150), (161, 300))
    with pytest.raises(InputError, match="crosses a gap from 1.5 s to 1.6 s"):
        segments_from_ranges(t, [(1.0, 2.0)], pieces=pieces)
    assert segments_from_ranges(t, [(1.7, 2.0)], pieces=pieces)[0].start == 170
    with pytest.raises(InputError, match="outside the recording"):
        segments_from_ranges(t, [(2.0, 5.0)])
    with pytest.raises(InputError, match="end > start"):
        segments_from_ranges(t, [(1.0, 1.0)])


def test_despike_turns_single_frame_glitches_into_filled_gaps():
    t = np.arange(200) / RATE
    truth = smooth(t)
    x = truth.copy()
    x[70] += [0.2, 0.0, 0.0]          # one frame 20 cm off: 20 m/s in and out
    x[120:] += [0.0, 0.0, 0.15]       # a jump that stays (a re-labelled marker)
    out = despike(t, x, 5.0)
    assert np.isnan(out[69:72]).all()             # both sides of both fast steps
    assert np.isnan(out[119:121]).all()
    assert np.isfinite(out[:69]).all() and np.isfinite(out[72:119]).all()
    assert np.isfinite(out[121:]).all()
    filled = fill_gaps(t, out).samples
    assert_allclose(filled[69:72], truth[69:72], atol=1e-4)
    assert_allclose(despike(t, truth, 5.0), truth)                # a real motion is kept
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(InputError, match="max_speed"):
            despike(t, x, bad)
    with pytest.raises(InputError, match="times"):
        despike(t[::-1], x, 5.0)


def test_despike_the_glitches_of_the_rescaled_cmu_file():
    """60_10_scaled.bvh: a pose jump in frames 0–3 and single-frame glitches near frames
    316 and 360 (the hand jumps at > 10 m/s there)."""
    rec = read_recording(real("bvh/webxr-playground__60_10_scaled.bvh"), units="m")
    x = rec.channels["rHand"]
    out = despike(rec.times, x, 8.0)
    missing = np.flatnonzero(np.isnan(out[:, 0]))
    assert {0, 1, 2, 3, 316, 317, 360, 361} <= set(missing)
    assert missing.size < 20
    result = fill_gaps(rec.times, out)
    assert result.pieces[0][0] == 4                  # the pose jump is cut off
    assert len(result.pieces) == 1                   # the glitches are filled
    step = np.linalg.norm(np.diff(result.samples[4:], axis=0), axis=1) * rec.rate
    assert np.max(step) < 8.0
