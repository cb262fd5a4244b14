"""``python -m validate``: the same as the ``validate`` console script."""

from validate.cli import run

run()
