"""NMEA-style framing shared by every Iver sentence (sans-IO: no file, socket or clock here).

A sentence is ``$<body>*HH<CR><LF>`` where ``HH`` is the XOR of every byte strictly between ``$``
and ``*``, written as two upper-case hex digits, zero padded (as Goby3's ``nmea_sentence.cpp`` writes it; a client that builds it with
``hex(x)[2:]`` drops the leading zero below 0x10). See docs/backseat.md, "The protocol".

Nothing in this module raises on bad input: :func:`unframe` returns a :class:`Garbage` value that
names the reason, and :class:`LineSplitter` bounds the length of a line it buffers.
"""

from __future__ import annotations

from typing import NamedTuple

#: Reasons a line is rejected (the keys of the driver's garbage counters).
GARBAGE_REASONS = (
    "non_ascii",  # a byte >= 0x80 or a control character inside the line
    "no_start",  # does not start with '$'
    "truncated",  # no '*HH' checksum suffix, or fewer fields than the sentence has
    "checksum",  # checksum present but wrong
    "unknown_id",  # well framed, but not a sentence this codec knows
    "malformed",  # a field that does not parse (a letter where a number belongs, ...)
    "absurd",  # parses, but a value is outside its physical range (NaN, heading 400 deg, ...)
    "overlong",  # the line exceeded the splitter's maximum length before its terminator
)

MAX_LINE = 512
"""Longest line (bytes, without terminator) the splitter keeps; Iver sentences are < 200 bytes."""


def checksum(body: str | bytes) -> int:
    """XOR of the bytes of ``body`` (the text strictly between ``$`` and ``*``)."""
    data = body.encode("ascii", "replace") if isinstance(body, str) else bytes(body)
    c = 0
    for b in data:
        c ^= b
    return c


def frame(body: str) -> str:
    """``$body*HH`` (no terminator): the checksum is two upper-case hex digits, zero padded."""
    return f"${body}*{checksum(body):02X}"


def frame_line(body: str) -> bytes:
    """The bytes written on the wire: ``$body*HH\\r\\n`` (ASCII)."""
    return (frame(body) + "\r\n").encode("ascii")


class Garbage(NamedTuple):
    """A rejected line: ``reason`` is one of :data:`GARBAGE_REASONS`, ``detail`` says more."""

    reason: str
    detail: str
    line: bytes


def _printable_ascii(data: bytes) -> bool:
    return all(0x20 <= b < 0x7F for b in data)


def unframe(line: bytes | str, *, require_checksum: bool = True) -> str | Garbage:
    """The body of one line (terminator already removed or not), or :class:`Garbage`.

    Accepts ``$body*HH`` with upper- or lower-case hex. With ``require_checksum=False`` a line
    without ``*HH`` is accepted as well (a wrong checksum is still rejected).
    """
    # a str is encoded as UTF-8, so any character beyond ASCII stays a non-ASCII byte (rejected)
    raw = line.encode("utf-8", "surrogateescape") if isinstance(line, str) else bytes(line)
    data = raw.rstrip(b"\r\n")
    if not _printable_ascii(data):
        return Garbage("non_ascii", "byte outside printable ASCII", raw)
    if not data.startswith(b"$"):
        return Garbage("no_start", "line does not start with '$'", raw)
    text = data.decode("ascii")
    star = text.rfind("*")
    if star < 0:
        if require_checksum:
            return Garbage("truncated", "no '*HH' checksum", raw)
        if "$" in text[1:]:  # two sentences merged by a lost CR LF: their fields would be shifted
            return Garbage("truncated", "a second sentence start inside the line", raw)
        return text[1:]
    body, hh = text[1:star], text[star + 1 :]
    if len(hh) != 2 or any(c not in "0123456789abcdefABCDEF" for c in hh):
        return Garbage("truncated", f"checksum field {hh!r} is not two hex digits", raw)
    if "$" in body or "*" in body:
        return Garbage("truncated", "a second sentence start inside the line", raw)
    want = checksum(body)
    if int(hh, 16) != want:
        return Garbage("checksum", f"checksum {hh.upper()} != computed {want:02X}", raw)
    return body


class LineSplitter:
    """Turn a byte stream into lines (sans-IO). Handles partial lines and bounds the buffer.

    ``feed(data)`` returns the complete lines (without ``\\r\\n``) in arrival order. A line ends at
    ``\\n``; a ``\\r`` before it is dropped. A line longer than ``max_line`` is discarded up to its
    terminator and reported once as ``Garbage("overlong", ...)`` in the returned list.
    """

    def __init__(self, max_line: int = MAX_LINE):
        self.max_line = int(max_line)
        self._buf = bytearray()
        self._overlong = False

    def reset(self) -> None:
        """Forget a partial line (after a reconnection the first bytes belong to no line)."""
        self._buf.clear()
        self._overlong = False

    @property
    def pending(self) -> int:
        """Bytes of the current partial line held."""
        return len(self._buf)

    def feed(self, data: bytes) -> list[bytes | Garbage]:
        out: list[bytes | Garbage] = []
        start = 0
        n = len(data)
        while start < n:
            nl = data.find(b"\n", start)
            chunk = data[start:] if nl < 0 else data[start:nl]
            if not self._overlong:
                self._buf += chunk
                if len(self._buf) > self.max_line:
                    out.append(Garbage("overlong", f"line longer than {self.max_line} bytes", bytes(self._buf[:80])))
                    self._buf.clear()
                    self._overlong = True
            if nl < 0:
                break
            if self._overlong:
                self._overlong = False
            else:
                line = bytes(self._buf).rstrip(b"\r")
                if line:
                    out.append(line)
            self._buf.clear()
            start = nl + 1
        return out
