"""``auvguide backseat check``: a pre-dive link check.

Opens the link as the driver does (exclusive, reconnecting every ``reconnect_s``), sends the data
request ``$OSD`` at the expected navigation rate (a request for data, never a motion command) and
listens for ``seconds``. Prints which sentences arrive and at what rate, and the lines rejected by
reason (checksum, parse failures, ...). Exit 0 only if ``$OSI`` navigation arrives at no less
than 80 % of ``expect_hz`` and an attitude (``$C`` or the ``$OSI`` heading) arrives; 1 otherwise.
"""

from __future__ import annotations

import sys
import time
from collections import Counter

from auvguide.backseat.iver import OSD, OSI, Compass, Garbage, format_message, parse
from auvguide.backseat.transport import Link

MIN_FRACTION = 0.8


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def link_check(url: str, *, seconds: float = 10.0, expect_hz: float = 5.0, baudrate: int = 19200,
               reconnect_s: float = 1.0, out=None) -> int:
    out = out or sys.stdout
    link = Link(url, baudrate=baudrate, reconnect_interval_s=reconnect_s)
    seen: Counter = Counter()
    bad: Counter = Counter()
    heading = False
    osd = format_message(OSD(("G", "C", "S", "P", "D")))
    period = 1.0 / expect_hz
    t0 = time.monotonic()
    t_end = t0 + seconds
    next_osd = t0
    last_err = ""
    open_s = None
    try:
        while time.monotonic() < t_end:
            link.poll()
            for kind, detail, _ in link.pop_events():
                if kind == "link_open_failed" and detail != last_err:
                    _say(f"auvguide backseat check: cannot open {url}: {detail} (retrying every {reconnect_s:g} s)")
                    last_err = detail
                elif kind == "link_lost":
                    _say(f"auvguide backseat check: link lost: {detail}")
                elif kind == "link_open" and open_s is None:
                    open_s = time.monotonic() - t0
            now = time.monotonic()
            if link.connected and now >= next_osd:
                link.write(osd)
                next_osd = now + period
            for item in link.read_lines():
                msg = item if isinstance(item, Garbage) else parse(item)
                if isinstance(msg, Garbage):
                    bad[msg.reason] += 1
                    continue
                name = "$C" if isinstance(msg, Compass) else "$" + type(msg).ID
                seen[name] += 1
                if isinstance(msg, Compass) or (isinstance(msg, OSI) and msg.true_heading_deg is not None):
                    heading = True
            link.wait_readable(min(0.05, max(0.0, t_end - time.monotonic())))
    finally:
        link.close()
    dur = seconds
    osi_hz = seen["$OSI"] / dur
    print(f"link check {url}: {dur:g} s" + (f", open after {open_s:.2f} s" if open_s is not None else ", never opened")
          + (f" (last error: {link.stats.last_error})" if open_s is None and link.stats.last_error else ""), file=out)
    print(f"  {'sentence':<9} {'count':>6} {'rate_hz':>8}", file=out)
    for name, n in sorted(seen.items()):
        print(f"  {name:<9} {n:>6} {n / dur:>8.2f}", file=out)
    total_bad = sum(bad.values())
    print(f"  rejected {total_bad}" + (": " + ", ".join(f"{r} {n}" for r, n in sorted(bad.items())) if bad else ""),
          file=out)
    ok = osi_hz >= MIN_FRACTION * expect_hz and heading
    verdict = "OK" if ok else "FAIL"
    why = [] if ok else ([f"$OSI at {osi_hz:.2f} Hz < {MIN_FRACTION:g} x {expect_hz:g} Hz"]
                         if osi_hz < MIN_FRACTION * expect_hz else []) + ([] if heading else ["no attitude ($C)"])
    print(f"  navigation: {verdict}" + (f" ({'; '.join(why)})" if why else f" ($OSI at {osi_hz:.2f} Hz)"), file=out)
    return 0 if ok else 1
