"""A partner's measured round trip and the re-request timeout derived from it (pure; seconds).

Jacobson/Karels smoothing as TCP does it (RFC 6298): a smoothed round trip ``srtt`` and its mean
deviation ``rttvar``. The timeout is ``srtt + 4 rttvar`` but at least ``2 srtt`` (a round trip of two
uniform one-way delays reaches about twice its mean, and a re-request sent while the answer is still
on its way costs a client that counts re-sends one of them), clamped to [MIN_S, MAX_S]. Before the
first sample it is INITIAL_S. The caller applies Karn's rule: it samples only requests sent once.
"""

from __future__ import annotations

import math

INITIAL_S = 0.6
MIN_S = 0.3
MAX_S = 2.5
#: each further re-request of the same item waits this factor longer, up to BACKOFF_MAX times the
#: first wait: on a radio a missing item is mostly loss, not congestion, and a long wait only
#: delays the request that gets through; the growth covers a link slower than measured so far
BACKOFF = 1.25
BACKOFF_MAX = 1.6


class RoundTrip:
    """One partner's round trip (request sent -> its item back, wall clock)."""

    def __init__(self) -> None:
        self.srtt: float | None = None
        self.rttvar = 0.0
        self.samples = 0

    def sample(self, rtt_s: float) -> None:
        """Record one round trip (s); non-finite or negative values are ignored."""
        if not math.isfinite(rtt_s) or rtt_s < 0.0:
            return
        if self.srtt is None:
            self.srtt, self.rttvar = rtt_s, rtt_s / 2.0
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt_s)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt_s
        self.samples += 1

    def timeout_s(self, attempt: int = 0) -> float:
        """How long to wait for an answer before asking again, on the ``attempt``-th re-request
        (0: the first wait). Always finite and at most MAX_S: a re-request always fires."""
        if self.srtt is None:
            base = INITIAL_S
        else:
            base = max(2.0 * self.srtt, self.srtt + 4.0 * self.rttvar)
        base = min(MAX_S, max(MIN_S, base))
        return min(MAX_S, base * min(BACKOFF_MAX, BACKOFF ** max(0, attempt)))
