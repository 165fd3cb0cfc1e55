"""Case files: the one place where every key, its type, bounds, default and unit live.

A case is a TOML file with one table per physical part of a run. Each table is described
declaratively by a :class:`Section` holding :class:`Key` entries; validation, defaults and
the reference documentation (``docs/case_format.md``) are all derived from these tables.

Adding a part of the model (e.g. ``[particles]`` or ``[coupling]``) means adding one
``Section`` with :func:`register_section`; relations between keys that bounds cannot
express (``grid`` a multiple of the MPI rank count, a window inside the run) go into the
section's ``checks``, functions ``check(case, n_ranks)`` that raise :class:`CaseError`.

Usage::

    case = load_case("cases/Tur5.toml", n_ranks=comm.size, require=("fluid",))
    case["fluid"]["Re"]          # 5000.0, validated, defaults filled in

Regenerate the documentation with ``python -m coupler.cases > docs/case_format.md``.
"""
from __future__ import annotations

import json
import math
import os
import sys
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
            else:
                lines.append(f"{key} = {val!r}")
    return "\n".join(lines) + "\n"


def schema_markdown() -> str:
    """Reference documentation of every table and key, generated from :data:`SCHEMA`."""
    out = ["# Case file format", "",
           "Generated from `coupler/cases.py` by `python -m coupler.cases > "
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


# ---------------------------------------------------------------------------------------
# Tables of the fluid solver (paper section 3 and table tab:single-phase turbulence
# simulations). Other parts of the model register theirs in their own modules or below.
# ---------------------------------------------------------------------------------------

def _check_grid_ranks(case: Case, n_ranks: int) -> None:
    """`[fluid] grid` must be a multiple of the MPI rank count (x-slab decomposition)."""
    n = case["fluid"]["grid"]
    if n % n_ranks:
        raise CaseError(f"{case.path or 'case'}: [fluid] grid = {n}: must be a multiple "
                        f"of the number of MPI ranks ({n_ranks})")


def _check_grid_even(case: Case, n_ranks: int) -> None:
    """`[fluid] grid` must be even (real-to-complex FFT with a Nyquist plane)."""
    n = case["fluid"]["grid"]
    if n % 2:
        raise CaseError(f"{case.path or 'case'}: [fluid] grid = {n}: must be even")


def _check_window(case: Case, n_ranks: int) -> None:
    """`[run] t_average_start` must lie before `[run] t_end`."""
    run = case.get("run")
    if run and run["t_average_start"] >= run["t_end"]:
        raise CaseError(f"{case.path or 'case'}: [run] t_average_start = "
                        f"{run['t_average_start']}: must be < t_end = {run['t_end']}")


register_section("case", Section(
    doc="Identification of the case (free text, copied into outputs).",
    keys={
        "name": Key(str, None, "-", "case name used in output files and plots "
                                    "(default: the file name)"),
        "description": Key(str, "", "-", "one-line description"),
        "reference": Key(str, "", "-", "where the parameters come from (paper table ...)"),
    }))

register_section("fluid", Section(
    doc="Forced homogeneous isotropic turbulence in the periodic unit box, "
        "pseudo-spectral (paper eq. fluid momentum conservation). "
        "Eswaran-Pope forcing of the modes 0 < |k| <= k_f k_0, k_0 = 2 pi.",
    keys={
        "Re": Key(float, REQUIRED, "-", "Reynolds number Re = U0 L0 / nu; nu = 1/Re",
                  low=0.0, low_inclusive=False),
        "D_s": Key(float, REQUIRED, "-", "forcing parameter D_s = sigma^2 T_L L0^4 / nu^3 "
                                         "(paper table 2)", low=0.0),
        "T_L": Key(float, 1.0, "T0", "time scale of the Ornstein-Uhlenbeck forcing",
                   low=0.0, low_inclusive=False),
        "k_f": Key(float, 2.3, "k_0", "forcing cut-off: modes with |n| <= k_f are forced "
                                      "(paper: 2.3)", low=1.0, high=8.0),
        "grid": Key(int, 128, "nodes per edge", "N: N^3 grid, h = 1/N (paper: 128)",
                    low=8, high=2048),
        "cfl": Key(float, 0.5, "-", "CFL number dt * max(|u|+|v|+|w|) / h of the "
                                    "adaptive step (paper: <= 0.5)",
                   low=0.0, high=0.5, low_inclusive=False),
        "dt_max": Key(float, 0.05, "T0", "upper bound of the adaptive step (resolves the "
                                         "forcing time scale T_L)",
                      low=0.0, low_inclusive=False),
        "dt_fixed": Key(float, None, "T0", "fixed step instead of the CFL rule (tests, "
                                           "studies); instability is detected and stops "
                                           "the run", low=0.0, low_inclusive=False),
        "seed": Key(int, 12345, "-", "seed of the forcing (and initial field) random "
                                     "numbers; identical for any rank count", low=0),
        "init": Key(str, "rest", "-", "initial velocity: fluid at rest, or a random "
                                      "solenoidal field of rms init_urms",
                    choices=("rest", "random")),
        "init_urms": Key(float, 0.01, "U0", "rms velocity of the random initial field",
                         low=0.0, low_inclusive=False),
    },
    checks=[_check_grid_even, _check_grid_ranks]))

register_section("run", Section(
    doc="Run control of `coupler turbulence`: duration, averaging window, output cadence.",
    keys={
        "t_end": Key(float, 100.0, "T0", "simulated end time", low=0.0,
                     low_inclusive=False),
        "t_average_start": Key(float, 50.0, "T0", "start of the stationary window over "
                                                  "which the summary is averaged", low=0.0),
        "stats_every": Key(int, 10, "steps", "statistics (and spectra) sampling interval",
                           low=1),
        "checkpoint_every": Key(float, 10.0, "T0", "checkpoint interval (0: only at the "
                                                   "end)", low=0.0),
        "snapshot_every": Key(float, 0.0, "T0", "velocity snapshot interval (0: only at "
                                                "the end)", low=0.0),
        "threads": Key(int, 1, "-", "FFTW threads per rank (0: cores / ranks); more than 1 "
                                    "only pays on an otherwise idle machine", low=0),
        "mean_window": Key(float, 0.0, "T0", "also report statistics of the fluctuations "
                                             "about the point-wise time mean over "
                                             "consecutive windows of this length from "
                                             "t_average_start (keys *_fluct of the "
                                             "summary; 0: off); see docs/table2.md",
                           low=0.0),
    },
    checks=[_check_window]))


# Tables of the other parts of the model, registered by their owners' modules.
from .coupling import case_schema  # noqa: E402,F401  ([particles], [coupling])


if __name__ == "__main__":
    # `python -m coupler.cases`: run as __main__, so document the imported module's schema
    # (which holds every registered table)
    from coupler import cases as _registered
    sys.stdout.write(_registered.schema_markdown())
