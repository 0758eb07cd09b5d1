"""The TOML reader of the tests: the standard library's ``tomllib`` (Python 3.11 on), else its
backport ``tomli``, a test dependency on Python 3.10. ``from _toml import tomllib``."""

from __future__ import annotations

import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the backport
    import tomli as tomllib

__all__ = ["tomllib"]
