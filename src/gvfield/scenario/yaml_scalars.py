"""The plain scalars of scenario files (internal): YAML 1.2 numbers and booleans, the YAML 1.1 forms refused.

PyYAML resolves plain scalars by YAML 1.1, where ``yes``/``no``/``on``/``off`` are booleans, ``010`` is
octal (8), ``0b1`` binary and ``1:30`` sexagesimal (90), and ``1e-3`` is text. :class:`Resolver12` reads
plain scalars as YAML 1.2 (and JSON) does — booleans only ``true``/``false``, decimal (or ``0x``)
integers, ``1e-3`` a float, ``=`` text — and gives the YAML 1.1 forms that YAML 1.2 reads otherwise a tag
of their own, :data:`YAML11`, which :mod:`~gvfield.scenario.yaml_lines` refuses with
:func:`yaml11_problem`; :func:`quoting` makes a dumper quote every string the loader would not read as
that string.
"""

from __future__ import annotations

import json
import re
from typing import ClassVar

import yaml

__all__ = ["FLOAT_12", "YAML11", "YAML11_HINTS", "Resolver12", "quoting", "yaml11_problem"]

#: A float in exponent form without a dot (``1e-3``), as in YAML 1.2 and JSON.
FLOAT_12 = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
#: The YAML 1.1 plain scalars a YAML 1.2 reader would read otherwise (refused, see :class:`Resolver12`).
YAML11 = "tag:gvfield,2026:yaml11"
YAML11_BOOL = re.compile(r"^(?:yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF)$")
YAML11_NUMBER = re.compile(
    r"^(?:[-+]?0[0-9_]+"  # 010: octal in YAML 1.1 (8), decimal in YAML 1.2 (10)
    r"|[-+]?0b[01_]+"  # binary (YAML 1.1 only)
    r"|[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?)$"  # 1:30 sexagesimal (90 in YAML 1.1)
)
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_INT = re.compile(r"^(?:[-+]?(?:0|[1-9][0-9_]*)|[-+]?0x[0-9a-fA-F_]+)$")
_FLOAT = re.compile(
    r"^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?|[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
#: What a refused YAML 1.1 scalar is there, and what to write instead.
YAML11_HINTS = (
    (YAML11_BOOL, "a boolean", "write true or false"),
    (re.compile(r".*:"), "a sexagesimal (base 60) number", "write the number"),
    (re.compile(r"^[-+]?0b"), "a binary number", "write it in decimal"),
    (re.compile(r""), "an octal number (a leading zero)", "write it without the leading zero"),
)


class Resolver12(yaml.resolver.Resolver):
    """YAML 1.2-like plain scalars: booleans are only true/false, numbers are decimal (or 0x hexadecimal),
    ``1e-3`` is a float, ``=`` is text; the YAML 1.1 forms that 1.2 reads otherwise (yes/no/on/off,
    010, 0b1, 1:30) resolve to a tag of their own, refused with a hint at their key."""

    yaml_implicit_resolvers: ClassVar[dict] = {
        first: [
            (tag, regexp)
            for tag, regexp in resolvers
            if tag.rsplit(":", 1)[-1] in ("merge", "null", "timestamp")
        ]
        for first, resolvers in yaml.resolver.Resolver.yaml_implicit_resolvers.items()
    }


for _tag, _regexp, _first in (
    ("tag:yaml.org,2002:bool", _BOOL, "tTfF"),
    (YAML11, YAML11_BOOL, "yYnNoO"),
    (YAML11, YAML11_NUMBER, "-+0123456789"),
    ("tag:yaml.org,2002:int", _INT, "-+0123456789"),
    ("tag:yaml.org,2002:float", _FLOAT, "-+0123456789."),
    ("tag:yaml.org,2002:float", FLOAT_12, "-+0123456789"),
):
    Resolver12.add_implicit_resolver(_tag, _regexp, list(_first))


def quoting(cls: type) -> type:
    """Give ``cls`` its own copy of the implicit resolvers, plus the plain scalars :class:`Resolver12` reads
    as numbers or refuses (written quoted, then)."""
    cls.yaml_implicit_resolvers = {k: list(v) for k, v in cls.yaml_implicit_resolvers.items()}
    cls.add_implicit_resolver("tag:yaml.org,2002:float", FLOAT_12, list("-+0123456789"))
    cls.add_implicit_resolver(YAML11, YAML11_NUMBER, list("-+0123456789"))
    cls.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
    return cls


def yaml11_problem(value: str, where: str) -> str:
    """Why the plain scalar ``value`` (of YAML 1.1, at ``where``) is refused: what YAML 1.1 reads, what to
    write instead."""
    what, advice = next((w, a) for pattern, w, a in YAML11_HINTS if pattern.match(value))
    try:
        old = yaml.safe_load(value)  # what PyYAML's YAML 1.1 reader makes of it
    except yaml.YAMLError:  # pragma: no cover - the patterns are YAML 1.1 scalars
        old = value
    return (
        f"must not be {value}, {what} in YAML 1.1 ({json.dumps(old)}) but text in YAML 1.2, which "
        f"scenario files follow; {advice}, or quote it for text: '{value}' (at {where})"
    )
