"""Shared hypothesis settings and strategies for the property-based (fuzz) tests.

Every fuzz test runs derandomized (the same examples on every run, so a failure reproduces) with no
example database (nothing is written into the checkout) and a bounded example count so the whole set
stays a few seconds of the suite.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

# hypothesis caches (unicode tables, source constants) go to the temp dir, never into the checkout
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "cropwing-hypothesis")


def fuzz_settings(max_examples: int) -> settings:
    """Derandomized, database-free settings for ``max_examples`` examples of one property."""
    return settings(
        derandomize=True,
        database=None,
        max_examples=max_examples,
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


#: numbers as a hostile file gives them: huge, tiny, negative zero, NaN, infinities
wild_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e300, -1e300, 1e-300, math.nan, math.inf, -math.inf]),
)
wild_ints = st.one_of(st.integers(-(2**70), 2**70), st.sampled_from([0, -1, 2**31, 2**63, -(2**63)]))

#: JSON-like values (what json.loads can return), nested a few levels
json_values = st.recursive(
    st.none() | st.booleans() | wild_ints | wild_floats | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5),
    max_leaves=20,
)


def one_line(message: str) -> bool:
    """The project's rule for an error message: one non-empty line."""
    return bool(message.strip()) and "\n" not in message.strip()
