"""Codec: checksum examples of the protocol notes, round trips, garbage, hypothesis fuzzing."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.backseat import iver
from auvguide.backseat.iver import (
    ACK, DVL, GPRMC, OJW, OMP, OMS, OMSTART, OMSTOP, OPI, OSD, OSI, Compass, Garbage, IverConfig, ServoCommand,
    format_message, oms_from_si, oms_to_si, parse,
)
from auvguide.backseat.nmea import GARBAGE_REASONS, LineSplitter, checksum, frame, unframe
from auvguide.core.errors import ConfigError


def test_checksum_examples_of_the_notes():
    # shared/docs/iver-remote-helm.md 1.1: both examples are correct
    assert frame("OSD,C,G,Y,S,D") == "$OSD,C,G,Y,S,D*3E"
    assert frame("C82.8P-3.89R-2.63T20.3D3.2") == "$C82.8P-3.89R-2.63T20.3D3.2*78"
    assert checksum("OSD,C,G,Y,S,D") == 0x3E
    assert parse(b"$OSD,C,G,Y,S,D*3E") == OSD(("C", "G", "Y", "S", "D"))
    c = parse(b"$C82.8P-3.89R-2.63T20.3D3.2*78\r\n")
    assert c == Compass(82.8, -3.89, -2.63, 20.3, 3.2)
    # parse then format reproduces the example strings byte for byte
    assert format_message(c) == b"$C82.8P-3.89R-2.63T20.3D3.2*78\r\n"
    assert format_message(parse(b"$OSD,C,G,Y,S,D*3E")) == b"$OSD,C,G,Y,S,D*3E\r\n"


def test_checksum_is_zero_padded():
    cands = [f"{p},{i}" for p in ("OJW", "OMSTOP", "ACK", "OSD,G") for i in range(2000)] + [f"X{c}" for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZ"]
    body = next(b for b in cands if checksum(b) < 0x10)
    assert frame(body).endswith("*0" + format(checksum(body), "X"))


def test_goby_osd_with_empty_fields_round_trips():
    line = frame("OSD,G,C,S,P,,,,").encode()
    m = parse(line)
    assert m.requests == ("G", "C", "S", "P", "", "", "", "")
    assert format_message(m).rstrip() == line


def test_oms_depth_unit_follows_remote_helm_version():
    cmd = ServoCommand(psi=math.radians(-90.0), depth=2.0, max_pitch=math.radians(20), speed=1.5, timeout_s=5)
    v5 = oms_from_si(IverConfig(remote_helm_major=5), cmd)
    v4 = oms_from_si(IverConfig(remote_helm_major=4), cmd)
    assert v5.heading_deg == 270.0 and v5.depth == 2.0 and v5.speed_kn == round(1.5 / iver.KNOT, 2)
    assert v4.depth == round(2.0 / 0.3048, 2) == 6.56
    back = oms_to_si(IverConfig(remote_helm_major=4), v4)
    assert back.depth == pytest.approx(2.0, abs=0.002) and back.psi == pytest.approx(-math.pi / 2)


@pytest.mark.parametrize(
    "line, reason",
    [
        (b"$OSD,C,G,Y,S,D*3F", "checksum"),
        (b"$OSD,C,G,Y,S,D", "truncated"),
        (b"$OSD,C,G,Y,S,D*3", "truncated"),
        (b"OSD,C,G,Y,S,D*3E", "no_start"),
        (b"$OSD,C,G,\xffY*3E", "non_ascii"),
        (frame("XYZ,1,2").encode(), "unknown_id"),
        (frame("OMS,90.0,abc,20,2.5,5").encode(), "malformed"),
        (frame("OMS,400.0,2.0,20,2.5,5").encode(), "absurd"),
        (frame("OMS,90.0,2.0,20,2.5,500").encode(), "absurd"),
        (frame("OMS,nan,2.0,20,2.5,5").encode(), "malformed"),
        (frame("OSI,8080808080,N,1,40.1").encode(), "truncated"),
        (frame("C999.9P0R0T20D1").encode(), "absurd"),
        (frame("GPRMC,1,A,4061.0,N,08655.0,W,0,0,010125,,").encode(), "absurd"),
        (b"", "no_start"),
    ],
)
def test_garbage_is_a_value_with_its_reason(line, reason):
    g = parse(line)
    assert isinstance(g, Garbage) and g.reason == reason and g.reason in GARBAGE_REASONS


def test_splitter_handles_partial_lines_and_overlong():
    sp = LineSplitter(max_line=40)
    assert sp.feed(b"$OSD,G*00\r\n$OM") == [b"$OSD,G*00"]
    assert sp.pending == 3
    assert sp.feed(b"S,1") == []
    out = sp.feed(b"*00\r\n" + b"x" * 100 + b"\r\n$OJW,1*00\n")
    assert out[0] == b"$OMS,1*00"
    assert isinstance(out[1], Garbage) and out[1].reason == "overlong"
    assert out[2] == b"$OJW,1*00"


# ---------------------------------------------------------------------------------------------------
# property tests: format then parse is the identity; any byte string is survived
# ---------------------------------------------------------------------------------------------------

_text = st.text(alphabet="ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-", min_size=1, max_size=12)


def _fl(lo, hi, dec, optional=False):
    s = st.floats(lo, hi, allow_nan=False).map(lambda v: round(v, dec)).filter(lambda v: lo <= v <= hi)
    return st.one_of(st.none(), s) if optional else s


_byte5 = st.tuples(*[st.integers(0, 255)] * 5)

messages = st.one_of(
    st.builds(OSI, fins=_byte5, mode=st.sampled_from(["N", "S", "P", "M", "mP", "A", "W"]),
              next_wp=st.one_of(st.none(), st.integers(0, 500)), lat_deg=_fl(-90, 90, 8, True),
              lon_deg=_fl(-180, 180, 8, True), speed_kn=_fl(-20, 20, 2, True), dist_to_next=_fl(0, 1e6, 2, True),
              error_state=st.one_of(st.none(), st.sampled_from(["N", "Sop", "Stl", "Sle"])),
              altimeter_ft=_fl(-1, 1000, 2, True), park_time=st.one_of(st.none(), st.just("P0")),
              mag_decl_deg=_fl(-30, 30, 2, True), mission_name=st.one_of(st.none(), _text),
              remaining_time=_fl(0, 1e5, 1, True), true_heading_deg=_fl(0, 360, 2, True),
              depth_dfs=_fl(-10, 1000, 2, True), extra=st.lists(_text, max_size=3).map(tuple)),
    st.builds(Compass, _fl(0, 360, 2), _fl(-90, 90, 2), _fl(-180, 180, 2), _fl(-10, 60, 2), _fl(-100, 1000, 2)),
    st.builds(DVL, *[_fl(-20, 20, 3, True)] * 3, *[_fl(-1e4, 1e4, 2, True)] * 2, _fl(0, 1000, 2, True),
              _fl(0, 1000, 2, True)),
    st.builds(OPI, _fl(0, 100, 1, True), _fl(0, 1e4, 1, True), _fl(-1e3, 1e3, 1, True), _fl(0, 100, 2, True),
              _fl(-100, 100, 2, True), _fl(0, 1e4, 1, True), st.one_of(st.none(), st.sampled_from("CDF")),
              st.one_of(st.none(), st.integers(0, 1))),
    st.builds(ACK, st.integers(0, 99), st.integers(0, 1), st.one_of(st.none(), st.integers(0, 999))),
    st.builds(OSD, st.lists(st.sampled_from(["G", "C", "S", "P", "Y", "D", ""]), min_size=1, max_size=8).map(tuple)),
    st.builds(OMS, _fl(0, 360, 1), _fl(0, 1000, 2), _fl(0, 90, 1), _fl(0, 20, 2), st.integers(0, 120)),
    st.builds(OMP, fins=_byte5, timeout_s=st.integers(0, 120)),
    st.builds(OMSTART, *[st.integers(0, 1)] * 4, st.one_of(st.none(), _text), st.one_of(st.none(), _text)),
    st.builds(OMSTOP, st.integers(0, 1)),
    st.builds(OJW, st.integers(0, 100000)),
    st.builds(lambda la, lo, s: GPRMC.from_degrees(la, lo, utc="120000.00", speed_kn=s, date="010125"),
              st.floats(-89.9, 89.9), st.floats(-179.9, 179.9), st.floats(0, 30)),
)


@settings(max_examples=600, deadline=None)
@given(messages)
def test_format_then_parse_is_identity(msg):
    line = format_message(msg)
    assert line.endswith(b"\r\n") and line.startswith(b"$")
    back = parse(line)
    assert back == msg
    assert format_message(back) == line


@settings(max_examples=1500, deadline=None)
@given(st.binary(max_size=300))
def test_any_byte_string_is_survived(data):
    sp = LineSplitter()
    for item in sp.feed(data + b"\r\n"):
        out = item if isinstance(item, Garbage) else parse(item)
        assert isinstance(out, (Garbage, *iver.MESSAGE_TYPES.values(), Compass))
        if isinstance(out, Garbage):
            assert out.reason in GARBAGE_REASONS
    assert isinstance(unframe(data), (str, Garbage))


@settings(max_examples=800, deadline=None)
@given(messages, st.integers(0, 10_000), st.sampled_from(["flip", "drop", "insert", "trunc"]))
def test_mutated_sentences_never_raise_and_bad_checksums_are_caught(msg, seed, how):
    line = bytearray(format_message(msg).rstrip(b"\r\n"))
    i = seed % len(line)
    if how == "flip":
        line[i] ^= 1 << (seed % 8)
    elif how == "drop":
        del line[i]
    elif how == "insert":
        line.insert(i, (seed * 7) % 256)
    else:
        del line[i:]
    out = parse(bytes(line))
    if how == "flip" and 0 < i < len(line) - 3 and line[i] < 0x80 and out is not None and not isinstance(out, Garbage):
        # a single-bit flip inside the body changes the XOR: it can only parse if it hit the checksum digits
        raise AssertionError(f"bit flip at {i} accepted: {bytes(line)!r}")
    assert isinstance(out, (Garbage, *iver.MESSAGE_TYPES.values(), Compass))


def test_format_refuses_invalid_fields():
    with pytest.raises(ConfigError):
        format_message(OMS(heading_deg=400.0))
    with pytest.raises(ConfigError):
        format_message(OMP(fins=(0, 0, 0, 0, 300)))
    with pytest.raises(ConfigError):
        format_message(OSI(mode="A,B"))
