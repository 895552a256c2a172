"""``python -m sixplusthree``: the ``sixplusthree`` command line (:func:`sixplusthree.cli.main`)."""

from __future__ import annotations

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
