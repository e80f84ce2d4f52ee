"""STATUSTEXT chunking as MAVLink 2 defines it."""

from __future__ import annotations

import pytest

from autopilot.mavlink.statustext import TEXT_LEN, StatusTexts
from mavwire.dialect import mav


def _join(msgs) -> str:
    return "".join(m.text.split("\x00", 1)[0] if isinstance(m.text, str) else m.text.decode() for m in msgs)


def _roundtrip(msgs):
    codec = mav.MAVLink(None, 1, 1)
    parsed = []
    for m in msgs:
        parsed += codec.parse_buffer(m.pack(codec)) or []
    return parsed


def test_a_short_text_is_one_message_with_id_zero():
    (m,) = _roundtrip(StatusTexts().messages("x" * TEXT_LEN, mav.MAV_SEVERITY_INFO))
    assert (m.id, m.chunk_seq, m.text) == (0, 0, "x" * TEXT_LEN)


@pytest.mark.parametrize("length", [51, 99, 100, 150, 173])
def test_a_long_text_goes_in_numbered_chunks_ending_short(length):
    texts = StatusTexts()
    text = "".join(chr(ord("a") + i % 26) for i in range(length))
    msgs = _roundtrip(texts.messages(text, mav.MAV_SEVERITY_WARNING))
    assert {m.id for m in msgs} == {1} and [m.chunk_seq for m in msgs] == list(range(len(msgs)))
    assert len(msgs) == length // TEXT_LEN + 1  # a multiple of 50 ends with an empty chunk
    assert all(len(m.text) == TEXT_LEN for m in msgs[:-1]) and len(msgs[-1].text) < TEXT_LEN
    assert _join(msgs) == text and all(m.severity == mav.MAV_SEVERITY_WARNING for m in msgs)
    assert {m.id for m in _roundtrip(texts.messages(text, 6))} == {2}  # the next one: a new id
