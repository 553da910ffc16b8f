"""The researcher's pages under /admin: every route but the login page requires a logged-in researcher.

The blueprint is :mod:`server.admin.blueprint`; importing this package registers the pages' routes on it.
"""

from __future__ import annotations

from server.admin import auth, exports, study_views, views  # noqa: F401  (routes register on bp)
from server.admin.blueprint import bp

__all__ = ["bp"]
