"""jitterlab preview BUNDLE SET_ID OUT: a still image of one set's characters, labelled with their variants."""

from __future__ import annotations

import argparse

HELP = ("Draw one set of a built bundle as a still PNG (the characters side by side, each labelled with its "
        "variant from key.json), from the .glb files alone.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bundle", metavar="BUNDLE", help="bundle directory written by `jitterlab build`")
    parser.add_argument("set_id", metavar="SET_ID", help="the set to draw (e.g. jitter-1)")
    parser.add_argument("out", metavar="OUT", help="PNG file to write")
    parser.add_argument("--time", type=float, default=1.0, help="seconds into the animation (default 1.0)")


def run(args: argparse.Namespace) -> int:
    from processing.stimuli.preview import render_set

    print(render_set(args.bundle, args.set_id, args.out, time_s=args.time))
    return 0
