"""Case files: the one place where every key, its type, bounds, default and unit live.

``from coupler.config import load_case, CaseError``; the machinery is in
:mod:`coupler.config.schema`, the tables in :mod:`coupler.config.tables`, the paper's
particle constants in :mod:`coupler.config.paper`. ``python -m coupler.config`` prints the
reference documentation (``docs/case_format.md``).
"""
from . import tables  # noqa: F401  (registers every table)
from .schema import (REQUIRED, SCHEMA, Case, CaseError, Key, Section, dump_case, load_case,
                     register_section, schema_markdown, validate)

__all__ = ["REQUIRED", "SCHEMA", "Case", "CaseError", "Key", "Section", "dump_case",
           "load_case", "register_section", "schema_markdown", "validate"]
