"""The retransmit timer of a request/answer exchange, tuned to its measured round trip (pure; seconds).

Both ends of a MAVLink transfer need one: the ground station re-sends a request the vehicle has not
answered, the vehicle re-requests a mission item the ground station has not sent. Jacobson/Karels
smoothing as TCP does it (RFC 6298): a smoothed round trip ``srtt`` and its mean deviation
``rttvar``; the timeout is ``srtt + 4 rttvar``, at least ``srtt_multiple * srtt``, clamped to
[``min_s``, ``max_s``], and ``initial_s`` before the first sample. Karn's rule is the caller's:
sample only exchanges that were sent once, since the answer to a re-sent request cannot be matched
to a send.
"""

from __future__ import annotations

import math

#: each further re-send waits this factor longer, up to the timer's ``backoff_max`` times the first
#: wait: on a radio a missing answer is mostly loss, not congestion, and a long wait only delays the
#: re-send that gets through; the growth covers a link slower than measured so far
BACKOFF = 1.25


class RetransmitTimer:
    """Round-trip estimate and retransmit timeout of one link or partner."""

    def __init__(
        self,
        initial_s: float = 1.5,
        min_s: float = 0.2,
        max_s: float = 5.0,
        srtt_multiple: float = 1.0,
        backoff_max: float = 2.0,
    ):
        if not 0.0 < min_s <= initial_s <= max_s:
            raise ValueError(f"need 0 < min_s <= initial_s <= max_s, got {min_s}, {initial_s}, {max_s}")
        self.initial_s, self.min_s, self.max_s = initial_s, min_s, max_s
        self.srtt_multiple, self.backoff_max = srtt_multiple, backoff_max
        self.srtt: float | None = None
        self.rttvar = 0.0
        self.samples = 0

    def sample(self, rtt_s: float) -> None:
        """Record one measured round trip (s); non-finite or negative values are ignored."""
        if not math.isfinite(rtt_s) or rtt_s < 0.0:
            return
        if self.srtt is None:
            self.srtt, self.rttvar = rtt_s, rtt_s / 2.0
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt_s)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt_s
        self.samples += 1

    @property
    def timeout_s(self) -> float:
        """How long to wait for an answer before sending the request again."""
        if self.srtt is None:
            return self.initial_s
        wait = max(self.srtt_multiple * self.srtt, self.srtt + 4.0 * self.rttvar)
        return min(self.max_s, max(self.min_s, wait))

    def backed_off(self, attempt: int) -> float:
        """The timeout for the ``attempt``-th re-send of one request (0 = first send): grows by
        BACKOFF each time up to ``backoff_max`` times :attr:`timeout_s`, never past ``max_s``, so
        a re-send always fires."""
        return min(self.max_s, self.timeout_s * min(self.backoff_max, BACKOFF ** max(0, attempt)))
