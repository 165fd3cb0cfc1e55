"""The case-file machinery: keys, tables, validation, TOML reading and writing.

A case is a TOML file with one table per physical part of a run. Each table is described
declaratively by a :class:`Section` holding :class:`Key` entries; validation, defaults and
the reference documentation (``docs/case_format.md``) are all derived from these tables.

The tables themselves are in :mod:`coupler.config.tables` (registered when
:mod:`coupler.config` is imported). Adding a part of the model means adding one
``Section`` there with :func:`register_section`; relations between keys that bounds cannot
express (``grid`` a multiple of the MPI rank count, a window inside the run) go into the
section's ``checks``, functions ``check(case, n_ranks)`` that raise :class:`CaseError`.

Usage::

    case = load_case("cases/Tur5.toml", n_ranks=comm.size, require=("fluid",))
    case["fluid"]["Re"]          # 5000.0, validated, defaults filled in

Regenerate the documentation with ``python -m coupler.config > docs/case_format.md``.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

REQUIRED = object()
"""Sentinel default: the key must be given in the case file."""


class CaseError(ValueError):
    """A case file that cannot be run; the message names the file, table and key."""


@dataclass(frozen=True)
class Key:
    """One case-file key.

    ``type`` is ``float``, ``int``, ``str`` or ``bool`` (an int is accepted for a float);
    ``low``/``high`` are bounds, exclusive unless ``low_inclusive``/``high_inclusive``;
    ``choices`` restricts strings; ``default`` is :data:`REQUIRED` or a value (``None``
    means "optional, unset").
    """
    type: type
    default: Any
    unit: str
    doc: str
    low: float | None = None
    high: float | None = None
    low_inclusive: bool = True
    high_inclusive: bool = True
    choices: tuple | None = None

    def bounds_text(self) -> str:
        """Human-readable admissible range, e.g. ``> 0`` or ``(0, 0.5]``."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.low is not None and self.high is not None:
            lo = "[" if self.low_inclusive else "("
            hi = "]" if self.high_inclusive else ")"
            return f"{lo}{self.low:g}, {self.high:g}{hi}"
        if self.low is not None:
            return (">= " if self.low_inclusive else "> ") + f"{self.low:g}"
        if self.high is not None:
            return ("<= " if self.high_inclusive else "< ") + f"{self.high:g}"
        return ""

    def coerce(self, where: str, value: Any) -> Any:
        """Check type and bounds of ``value``; return it (ints promoted to float)."""
        if self.type is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise CaseError(f"{where} = {value!r}: must be a number")
            value = float(value)
            if not math.isfinite(value):
                raise CaseError(f"{where} = {value!r}: must be finite")
        elif self.type is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise CaseError(f"{where} = {value!r}: must be an integer")
        elif not isinstance(value, self.type):
            raise CaseError(f"{where} = {value!r}: must be of type {self.type.__name__}")
        if self.choices is not None and value not in self.choices:
            raise CaseError(f"{where} = {value!r}: must be {self.bounds_text()}")
        if self.low is not None:
            bad = value < self.low if self.low_inclusive else value <= self.low
            if bad:
                raise CaseError(f"{where} = {value!r}: must be {self.bounds_text()}")
        if self.high is not None:
            bad = value > self.high if self.high_inclusive else value >= self.high
            if bad:
                raise CaseError(f"{where} = {value!r}: must be {self.bounds_text()}")
        return value


@dataclass
class Section:
    """A TOML table: its documentation, keys and cross-key checks."""
    doc: str
    keys: dict[str, Key]
    checks: list[Callable[["Case", int], None]] = field(default_factory=list)


SCHEMA: dict[str, Section] = {}


def register_section(name: str, section: Section) -> None:
    """Add a table to the case format (each owner registers its own part once)."""
    if name in SCHEMA:
        raise ValueError(f"case section [{name}] registered twice")
    SCHEMA[name] = section


class Case(dict):
    """A validated case: ``{table: {key: value}}`` with defaults filled in.

    ``path`` is the file it came from (or ``None``); tables absent from the file and
    not required are absent here too.
    """
    path: str | None = None

    def label(self) -> str:
        """Case name for messages and output files."""
        meta = self.get("case", {})
        if meta.get("name"):
            return meta["name"]
        return os.path.splitext(os.path.basename(self.path))[0] if self.path else "case"


def validate(data: dict, *, n_ranks: int = 1, require: tuple[str, ...] = (),
             source: str = "case") -> Case:
    """Validate a parsed case dictionary against :data:`SCHEMA`.

    ``n_ranks`` is the MPI rank count the case will run on (decomposition checks);
    ``require`` lists tables that must be present. Raises :class:`CaseError`.
    """
    case = Case()
    for name in data:
        if name not in SCHEMA:
            raise CaseError(f"{source}: unknown table [{name}] "
                            f"(known: {', '.join(sorted(SCHEMA))})")
        if not isinstance(data[name], dict):
            raise CaseError(f"{source}: [{name}] must be a table")
    for name in require:
        if name not in data:
            raise CaseError(f"{source}: missing table [{name}]")
    for name, section in SCHEMA.items():
        if name not in data and name not in require:
            continue
        given = data.get(name, {})
        for key in given:
            if key not in section.keys:
                raise CaseError(f"{source}: unknown key [{name}] {key} "
                                f"(known: {', '.join(section.keys)})")
        values = {}
        for key, spec in section.keys.items():
            where = f"{source}: [{name}] {key}"
            if key in given:
                values[key] = spec.coerce(where, given[key])
            elif spec.default is REQUIRED:
                raise CaseError(f"{where}: required key missing ({spec.doc})")
            else:
                values[key] = spec.default
        case[name] = values
    case.path = source if source != "case" else None
    for name in list(case):
        for check in SCHEMA[name].checks:
            check(case, n_ranks)
    return case


def load_case(path: str, *, n_ranks: int = 1, require: tuple[str, ...] = (),
              overrides: dict[str, dict] | None = None) -> Case:
    """Read and validate a TOML case file.

    ``overrides`` (``{table: {key: value}}``, e.g. from command-line options) replace
    file values before validation, so they are checked by the same rules.
    """
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise CaseError(f"case file {path!r} not found") from None
    except IsADirectoryError:
        raise CaseError(f"case file {path!r} is a directory, not a TOML file") from None
    except OSError as exc:
        raise CaseError(f"case file {path!r} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not a text (UTF-8 TOML) file") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: not valid TOML: {exc}") from None
    for table, kv in (overrides or {}).items():
        data.setdefault(table, {}).update({k: v for k, v in kv.items() if v is not None})
    case = validate(data, n_ranks=n_ranks, require=require, source=path)
    case.path = path
    return case


def dump_case(case: Case) -> str:
    """The validated case (defaults filled in) as TOML text, for the run directory."""
    lines = [f"# case as run (from {case.path})" if case.path else "# case as run"]
    for table, values in case.items():
        lines.append(f"\n[{table}]")
        for key, val in values.items():
            if val is None:
                continue
            if isinstance(val, str):
                lines.append(f"{key} = {json.dumps(val)}")  # a valid TOML basic string
            elif isinstance(val, bool):
                lines.append(f"{key} = {'true' if val else 'false'}")
            elif isinstance(val, list):                 # [ensemble] members
                lines.append(f"{key} = [\n" + "".join(f"  {_inline_table(v)},\n" for v in val)
                             + "]")
            else:
                lines.append(f"{key} = {val!r}")
    return "\n".join(lines) + "\n"


def _inline_table(value) -> str:
    """A TOML inline table (or scalar) for :func:`dump_case`."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_inline_table(v)}" for k, v in value.items()) + "}"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def schema_markdown() -> str:
    """Reference documentation of every table and key, generated from :data:`SCHEMA`."""
    out = ["# Case file format", "",
           "Generated from `coupler/config/tables.py` by `python -m coupler.config > "
           "docs/case_format.md`; do not edit by hand.", "",
           "A case is a TOML file. Unknown tables or keys, values of the wrong type or "
           "outside the range below, and impossible combinations are refused before "
           "anything runs, with a message naming the table and key. All quantities are "
           "in the paper's units (box edge L0 = 1, U0 = 1, rho_f = 1, T0 = L0/U0).", ""]
    for name, section in SCHEMA.items():
        out += [f"## [{name}]", "", section.doc, "",
                "| key | type | default | range | unit | meaning |",
                "|---|---|---|---|---|---|"]
        for key, spec in section.keys.items():
            default = "**required**" if spec.default is REQUIRED else (
                "unset" if spec.default is None else f"`{spec.default!r}`")
            cells = [f"`{key}`", spec.type.__name__, default, spec.bounds_text(),
                     spec.unit, spec.doc]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        if section.checks:
            out += ["", "Checks across keys:", ""]
            out += [f"- {check.__doc__.strip()}" for check in section.checks]
        out.append("")
    return "\n".join(out)
