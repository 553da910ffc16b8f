"""Researcher password strength: zxcvbn's estimate, with the demo password allowed only in demo mode.

A server refuses to create an account with a password below :data:`MIN_SCORE` (zxcvbn score 0-4, 3 = "safely
unguessable: moderate protection from an offline slow-hash scenario") and refuses to log in with one, unless the
demo setting is on (``JITTERLAB_DEMO=1``, what ``make demo`` sets for its ``admin / jitterlab`` account).
"""

from __future__ import annotations

import os

from zxcvbn import zxcvbn  # type: ignore[import-untyped]

MIN_SCORE = 3
MAX_LENGTH = 256  # the login form's limit; zxcvbn's cost grows with the length
DEMO_ENV = "JITTERLAB_DEMO"


def demo_mode(config: dict | None = None) -> bool:
    """Whether weak passwords are allowed: the app's ``DEMO`` setting, else ``JITTERLAB_DEMO=1``."""
    if config is not None and "DEMO" in config:
        return bool(config["DEMO"])
    return os.environ.get(DEMO_ENV) == "1"


def weakness(password: str, username: str = "") -> str | None:
    """Why ``password`` is too weak for a server (one line), or None when it is strong enough."""
    if len(password) > MAX_LENGTH:
        return f"it is longer than {MAX_LENGTH} characters"
    result = zxcvbn(password, user_inputs=[username, "jitterlab", "admin", "researcher"])
    if result["score"] >= MIN_SCORE:
        return None
    hint = result["feedback"].get("warning") or " ".join(result["feedback"].get("suggestions") or [])
    return (f"its strength is {result['score']} of 4 on zxcvbn's scale and a server needs at least {MIN_SCORE}"
            + (f" ({hint.rstrip('.')})" if hint else "") + "; a few unrelated words make a strong one")
