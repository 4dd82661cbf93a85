"""The body argument every command that takes a body shares: a body file or a bundled name."""

from __future__ import annotations

import argparse

from rigbridge import data

BODY_HELP = "body XML file, or a bundled name (" + ", ".join(data.BODIES) + ")"


def add_body(parser: argparse.ArgumentParser, *flags: str, **options: object) -> None:
    """Add the body argument (positional ``body`` unless ``flags`` name an option)."""
    parser.add_argument(*(flags or ("body",)), help=BODY_HELP, **options)  # type: ignore[arg-type]
