"""jitterlab serve: the development server (production: gunicorn, see server/README.md)."""

from __future__ import annotations

import argparse

HELP = "Run the survey server for development (production: gunicorn -w 4 'server:create_app()')."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=5000, help="TCP port (default 5000)")
    parser.add_argument("--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)")
    parser.add_argument("--debug", action="store_true", help="Flask debug mode (reloader, debugger): never public")


def run(args: argparse.Namespace) -> int:
    if not 0 < args.port < 65536:
        raise ValueError(f"--port must be 1-65535, got {args.port}")
    from sqlalchemy.exc import OperationalError

    from server import create_app

    try:
        app = create_app()
    except OperationalError as exc:
        raise ValueError(f"DATABASE_URL: cannot use the database ({exc.orig})") from None
    print(f"jitterlab: serving on http://{args.host}:{args.port}/  (admin: /admin, participants: /s/SURVEY_ID)")
    try:
        app.run(host=args.host, port=args.port, debug=args.debug, threaded=True, use_reloader=args.debug)
    except OSError as exc:
        raise ValueError(f"--port {args.port}: cannot listen on {args.host} ({exc.strerror})") from None
    return 0
