"""Command-line entry point: ``stewart``."""

from __future__ import annotations

import argparse
import sys

from stewart import __version__


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stewart",
        description="Simulate and control Gough-Stewart platforms.",
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        # argparse exits on --help (0) and on a usage error (2); report it as a return code
        # so callers such as the tests need no subprocess.
        return exit_.code if isinstance(exit_.code, int) else 1
    if args.version:
        print(f"stewart {__version__}")
        return 0
    parser.print_usage(sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
