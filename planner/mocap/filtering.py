"""Zero-phase low-pass filtering of marker samples (Butterworth, forward and backward).

`lowpass(samples, rate, cutoff)` designs a Butterworth low-pass of the given order as
second-order sections (`scipy.signal.butter(..., output="sos")`) and runs it forwards and
backwards (`scipy.signal.sosfiltfilt`): no phase lag, and a gain of |H(f)|², so exactly
1/2 (−6 dB) at the cut-off frequency and an effective order twice the design order.
NaN gaps are not filtered across: each run of finite samples is filtered on its own
(runs shorter than the filter's default padding are padded less).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import float_array
from planner.errors import InputError
from planner.mocap.gaps import runs

#: Default cut-off, Hz (a common choice for human arm movement).
CUTOFF = 6.0
ORDER = 4


@dataclass(frozen=True)
class LowPass:
    """The filter applied: cut-off (Hz, gain 1/2 there), design order, sampling rate."""

    cutoff: float
    order: int
    rate: float

    @property
    def description(self) -> str:
        return (f"butterworth order {self.order}, zero-phase (sosfiltfilt), "
                f"gain 1/2 at {self.cutoff:g} Hz")

    def sos(self) -> np.ndarray:
        from scipy.signal import butter

        return butter(self.order, self.cutoff, btype="low", output="sos", fs=self.rate)


def lowpass(samples, rate: float, cutoff: float = CUTOFF, *, order: int = ORDER,
            name: str = "samples") -> tuple[np.ndarray, LowPass]:
    """Zero-phase low-pass filter along axis 0.

    Args:
        samples: shape (N,) or (N, d), any unit, NaN in gaps.
        rate: sampling rate, Hz.
        cutoff: cut-off frequency, Hz, 0 < cutoff < rate / 2.
        order: Butterworth design order (each pass), ≥ 1.

    Returns:
        (filtered samples, the same shape; `LowPass` describing the filter).
    """
    from scipy.signal import sosfiltfilt

    x = float_array(samples, name)
    if x.ndim not in (1, 2) or x.shape[0] < 2:
        raise InputError("must have shape (N,) or (N, d) with N >= 2", name=name,
                         value=x.shape)
    if not np.isfinite(rate) or rate <= 0:
        raise InputError("must be a positive rate in Hz", name="rate", value=rate)
    if not np.isfinite(cutoff) or not 0 < cutoff < rate / 2:
        raise InputError("must lie between 0 and the Nyquist frequency", name="cutoff",
                         value=cutoff, valid=f"0 < cutoff < {rate / 2:g} Hz")
    if int(order) != order or order < 1:
        raise InputError("must be a positive integer", name="order", value=order)
    spec = LowPass(cutoff=float(cutoff), order=int(order), rate=float(rate))
    sos = spec.sos()
    flat = x.reshape(x.shape[0], -1)
    out = np.full_like(flat, np.nan)
    ok = np.isfinite(flat).all(axis=1)
    default_pad = 3 * (2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(),
                                              (sos[:, 5] == 0).sum()))
    for a, b in runs(ok):
        if b - a < 2:
            out[a:b] = flat[a:b]
            continue
        out[a:b] = sosfiltfilt(sos, flat[a:b], axis=0, padlen=min(default_pad, b - a - 1))
    return out.reshape(x.shape), spec
