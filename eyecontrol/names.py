"""Muscle names: the anatomical names, their accepted aliases, and the labels of results.

A plant is a list of named muscles (:class:`eyecontrol.params.PlantParams`).
The canonical names are anatomical: ``lateral_rectus``, ``medial_rectus``,
``superior_rectus``, ``inferior_rectus``, ``superior_oblique`` and
``inferior_oblique``.  Every entry point also accepts the paper's short names
of the recti (``lateral``, ``superior``, ``medial``, ``inferior``) and the
clinical abbreviations (``LR``, ``MR``, ``SR``, ``IR``, ``SO``, ``IO``), in any
case, with ``-`` or a space for ``_``.

The paper's four recti keep the paper's order (lateral, superior, medial,
inferior, Figure 11) and, in results, the paper's short names and CSV columns
(``lateral_N``), so that scripts written for the four-recti toolkit still read
them.  Any other muscle set is labelled by its anatomical names, and its CSV
columns carry them as suffixes (``force_superior_oblique_N``).
"""

from __future__ import annotations

from collections.abc import Sequence

from .errors import InvalidInput

__all__ = [
    "RECTI",
    "OBLIQUES",
    "SIX_MUSCLES",
    "SHORT_NAMES",
    "ABBREVIATIONS",
    "canonical_name",
    "muscle_index",
    "is_paper_set",
    "labels",
    "abbreviation",
    "force_columns",
]

#: The paper's four recti, in the paper's order (Figure 11).
RECTI = ("lateral_rectus", "superior_rectus", "medial_rectus", "inferior_rectus")
OBLIQUES = ("superior_oblique", "inferior_oblique")
#: The six extra-ocular muscles: the recti in the paper's order, then the obliques.
SIX_MUSCLES = RECTI + OBLIQUES
#: The paper's short names of the recti, as results of the four-recti plant label them.
SHORT_NAMES = {"lateral_rectus": "lateral", "superior_rectus": "superior", "medial_rectus": "medial",
               "inferior_rectus": "inferior"}
ABBREVIATIONS = {"lateral_rectus": "LR", "medial_rectus": "MR", "superior_rectus": "SR", "inferior_rectus": "IR",
                 "superior_oblique": "SO", "inferior_oblique": "IO"}

_ALIASES: dict[str, str] = {}
for _name in SIX_MUSCLES:
    _ALIASES[_name] = _name
    _ALIASES[ABBREVIATIONS[_name].lower()] = _name
for _name, _short in SHORT_NAMES.items():
    _ALIASES[_short] = _name


def _key(name: str) -> str:
    return name.strip().lower().replace("-", "_").replace(" ", "_")


def canonical_name(name: str) -> str:
    """The anatomical name of ``name`` when it is one of the six muscles or an alias; else ``name`` normalised.

    A muscle outside the six (an imported model may have others) keeps its own
    name, lower-cased with ``_`` for ``-`` and spaces.
    """
    if not isinstance(name, str) or not name.strip():
        raise InvalidInput(f"a muscle name must be a non-empty string, got {name!r}")
    key = _key(name)
    return _ALIASES.get(key, key)


def muscle_index(names: Sequence[str], name: str, what: str = "muscle") -> int:
    """The index of muscle ``name`` (any accepted alias) in the plant's ``names``; InvalidInput naming both."""
    key = canonical_name(name)
    if key not in names:
        accepted = ", ".join(f"{n} ({ABBREVIATIONS[n]})" if n in ABBREVIATIONS else n for n in names)
        raise InvalidInput(f"unknown {what} {name!r}: this plant has the muscles {accepted}")
    return list(names).index(key)


def is_paper_set(names: Sequence[str]) -> bool:
    """True for exactly the paper's four recti in the paper's order."""
    return tuple(names) == RECTI


def labels(names: Sequence[str]) -> list[str]:
    """The muscle labels of results: the paper's short names for the paper's set, else the names."""
    return [SHORT_NAMES[n] for n in names] if is_paper_set(names) else list(names)


def abbreviation(name: str) -> str:
    """``LR``, ``SO``, ... for the six muscles; the name itself for any other."""
    return ABBREVIATIONS.get(name, name)


def force_columns(names: Sequence[str], quantity: str = "force", unit: str = "N") -> list[str]:
    """CSV columns of a per-muscle quantity: ``lateral_N`` ... for the paper's set, else ``force_<name>_N``."""
    if is_paper_set(names):
        return [f"{SHORT_NAMES[n]}_{unit}" for n in names]
    return [f"{quantity}_{n}_{unit}" for n in names]
