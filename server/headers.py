"""Security headers on every response: a strict Content-Security-Policy (no inline script or style anywhere),
nosniff, no referrer, frame-ancestors as configured, and HSTS when the session cookie is HTTPS-only.

``JITTERLAB_FRAME_ANCESTORS`` (setting ``FRAME_ANCESTORS``) lists the sites allowed to embed the pages in a frame,
e.g. ``https://app.prolific.com``; the default ``'none'`` allows none.
"""

from __future__ import annotations

import os

from flask import Flask, Response, request

# The participant app is one module script and one stylesheet (web/dist); three.js loads .glb files with fetch and
# may decode textures through blob: URLs and workers; figures in the report are data: URIs.
CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
       "connect-src 'self'; worker-src 'self' blob:; font-src 'self'; object-src 'none'; base-uri 'none'; "
       "form-action 'self'; frame-ancestors {ancestors}")
HSTS = "max-age=31536000; includeSubDomains"


def init_app(app: Flask) -> None:
    cfg = app.config
    cfg.setdefault("FRAME_ANCESTORS", os.environ.get("JITTERLAB_FRAME_ANCESTORS", "'none'"))
    ancestors = " ".join(str(cfg["FRAME_ANCESTORS"]).replace(",", " ").split()) or "'none'"
    csp = CSP.format(ancestors=ancestors)

    fixed = [("Content-Security-Policy", csp), ("X-Content-Type-Options", "nosniff"),
             ("Referrer-Policy", "no-referrer"), ("Cross-Origin-Opener-Policy", "same-origin"),
             ("Permissions-Policy", "camera=(), microphone=(), geolocation=(), payment=()")]
    if ancestors == "'none'":
        fixed.append(("X-Frame-Options", "DENY"))  # for browsers without CSP frame-ancestors
    if cfg.get("SESSION_COOKIE_SECURE"):
        fixed.append(("Strict-Transport-Security", HSTS))

    @app.after_request
    def _security_headers(resp: Response) -> Response:
        h = resp.headers
        h.extend(fixed)  # no view sets these
        if request.path.startswith("/admin"):
            # Researcher pages show responses: never kept in a shared cache or the browser's history cache.
            h.setdefault("Cache-Control", "no-store")
        return resp
