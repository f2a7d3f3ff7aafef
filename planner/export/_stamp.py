"""The build date written into programs: reproducible (same inputs → same bytes)."""

from __future__ import annotations

import os
from datetime import datetime, timezone

from planner.errors import InputError


def build_time(timestamp=None) -> datetime:
    """The date to write, UTC: ``SOURCE_DATE_EPOCH`` (integer seconds) when set, else
    ``timestamp`` (a `datetime`, or seconds since the epoch — e.g. the show file's mtime,
    passed by the caller), else the epoch itself (1970-01-01), never the clock."""
    env = os.environ.get("SOURCE_DATE_EPOCH")
    if env is not None and env.strip():
        try:
            return datetime.fromtimestamp(int(env.strip()), tz=timezone.utc)
        except (ValueError, OverflowError, OSError):
            raise InputError("must be an integer number of seconds", name="SOURCE_DATE_EPOCH",
                             value=env) from None
    if timestamp is None:
        return datetime.fromtimestamp(0, tz=timezone.utc)
    if isinstance(timestamp, datetime):
        if timestamp.tzinfo is None:
            raise InputError("a datetime must carry its time zone", name="timestamp",
                             value=str(timestamp))
        return timestamp.astimezone(timezone.utc).replace(microsecond=0)
    try:
        return datetime.fromtimestamp(int(float(timestamp)), tz=timezone.utc)
    except (TypeError, ValueError, OverflowError, OSError):
        raise InputError("must be a datetime or seconds since the epoch", name="timestamp",
                         value=timestamp) from None
