"""Compose the built-in corpus's paragraphs from the authored facts.

Paragraph ``k`` of a feature joins the ``k``-th pair of its five facts (ten pairs) with the
``k``-th sentence frame of that feature, so each paragraph has its own wording and its own
pair of details. ``{name}``/``{Name}`` is the tool's name in a sentence ("a pair of
scissors"); ``{a}`` and ``{b}`` are the two facts.
"""

from __future__ import annotations

from itertools import combinations

from atla_ms.language.authored import FEATURES, facts

FRAMES: dict[str, tuple[str, ...]] = {
    "shape": (
        "{Name} {a}, and it {b}.",
        "{Name} {a}. It also {b}.",
        "In shape, {name} {a}; it {b}.",
        "The shape of {name} is easy to recognise: it {a} and {b}.",
        "{Name} {a}. In addition, it {b}.",
        "Seen as a whole, {name} {a}, and it {b}.",
        "Typically, {name} {a}. It {b}.",
        "Looking at its form, {name} {a}; it also {b}.",
        "{Name} {a}, while it also {b}.",
        "{Name} {a}. Another feature of its shape is that it {b}.",
    ),
    "geometry": (
        "Geometrically, {name} {a}, and it {b}.",
        "In terms of geometry, {name} {a}. It also {b}.",
        "The geometry of {name} can be described as follows: it {a}, and it {b}.",
        "From a geometric point of view, {name} {a}; it {b}.",
        "{Name} {a}. Geometrically, it also {b}.",
        "As a geometric object, {name} {a} and {b}.",
        "In its proportions, {name} {a}. Moreover, it {b}.",
        "Measured and described geometrically, {name} {a}, and it {b}.",
        "The form of {name} is simple to state: it {a}; it {b}.",
        "{Name} {a}. In its geometry, it also {b}.",
    ),
    "common use": (
        "{Name} {a}, and it {b}.",
        "Commonly, {name} {a}. It also {b}.",
        "In everyday life, {name} {a}; it {b}.",
        "{Name} {a}. It is also true that it {b}.",
        "The most common uses are these: {name} {a}, and it {b}.",
        "In practice, {name} {a}. Often it {b}.",
        "{Name} {a}; in addition, it {b}.",
        "People usually find that {name} {a}, and that it {b}.",
        "As a rule, {name} {a}. It {b}.",
        "{Name} {a}. Among its other common uses, it {b}.",
    ),
    "purpose": (
        "The purpose of {name} is clear: it {a}, and it {b}.",
        "{Name} {a}. It also {b}.",
        "In terms of purpose, {name} {a}; it {b}.",
        "Above all, {name} {a}. Beyond that, it {b}.",
        "{Name} {a}, and it {b}.",
        "The reason {name} exists is that it {a}; it also {b}.",
        "By design, {name} {a}. Furthermore, it {b}.",
        "{Name} {a}; its purpose is also that it {b}.",
        "Its purpose stated simply: {name} {a}, and it {b}.",
        "{Name} {a}. As a second purpose, it {b}.",
    ),
}

PAIRS = tuple(combinations(range(5), 2))  # ten pairs of five facts


def compose_paragraphs(tool: str) -> dict[str, list[str]]:
    """The ten paragraphs of each feature for a built-in tool."""
    name, tool_facts = facts()[tool]
    out = {}
    for feature in FEATURES:
        items = tool_facts[feature]
        out[feature] = [
            FRAMES[feature][k].format(name=name, Name=name[0].upper() + name[1:], a=items[i], b=items[j])
            for k, (i, j) in enumerate(PAIRS)
        ]
    return out
