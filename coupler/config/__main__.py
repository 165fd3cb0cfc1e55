"""``python -m coupler.config``: the case-format reference (docs/case_format.md)."""
import sys

from coupler.config import schema_markdown

sys.stdout.write(schema_markdown())
