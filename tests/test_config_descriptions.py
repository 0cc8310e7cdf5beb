"""Each profile key is described twice, in its dataclass and in config/schema/: they agree.

The docstring under a dataclass field is the short form read beside the code; the schema's
``description`` is the long form a profile's reader sees, and may say more. Both begin
with the same clause: what the key is and its unit (text up to the first ``(``, ``;``,
``:``, `` - `` or the end of the first sentence).
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
import textwrap

import pytest

from windswarm.config import load_schema

SECTIONS = [
    ("wind", "windswarm.wind.config:WindConfig"),
    ("swarm", "windswarm.swarm.config:SwarmConfig"),
    ("train", "windswarm.training.sac:SACConfig"),
    ("evaluation", "windswarm.evaluation.protocol:EvalConfig"),
]


def field_docstrings(cls: type) -> dict[str, str]:
    """Field name -> the string literal right under it in the class body."""
    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    return {
        a.target.id: b.value.value
        for a, b in zip(body, body[1:], strict=False)
        if isinstance(a, ast.AnnAssign)
        and isinstance(b, ast.Expr)
        and isinstance(b.value, ast.Constant)
        and isinstance(b.value.value, str)
    }


def first_clause(text: str) -> str:
    """What a description says first: the key and its unit (markup and spacing ignored)."""
    flat = " ".join(text.replace("`", "").split())
    return re.split(r"\s*[(;:]|\s-\s|\.(?:\s|$)", flat, maxsplit=1)[0].strip().rstrip(".")


def test_first_clause_is_what_and_unit():
    assert first_clause("Time step, s (1/15 s: 15 Hz).") == "Time step, s"
    assert first_clause("Norm, ``l1`` (paper) or ``l2``.") == "Norm, l1"
    assert first_clause("step - drag from the wind") == "step"
    assert first_clause("Root seed: every\n    stream.") == "Root seed"


@pytest.mark.parametrize(("section", "target"), SECTIONS)
def test_dataclass_and_schema_descriptions_begin_alike(section, target):
    module, name = target.split(":")
    docs = field_docstrings(getattr(importlib.import_module(module), name))
    schema = load_schema()["properties"][section]["properties"]
    missing = sorted(set(schema) - set(docs))
    assert not missing, f"{target}: fields without a docstring: {missing}"
    differ = {
        key: (first_clause(docs[key]), first_clause(spec["description"]))
        for key, spec in schema.items()
        if first_clause(docs[key]) != first_clause(spec["description"])
    }
    assert not differ, f"{section}: (dataclass, schema) first clauses differ: {differ}"
