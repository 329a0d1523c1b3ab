"""Differences between the Python versions auvguide supports (3.10 and later).

``tomllib`` is in the standard library from Python 3.11; on 3.10 the same parser is the ``tomli``
package (a core dependency there, ``tomli; python_version < "3.11"``)::

    from auvguide._compat import tomllib
"""

from __future__ import annotations

import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["tomllib"]
