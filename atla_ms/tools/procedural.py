"""Procedural models of the paper's 36 tools (App. A1), at real-world proportions.

No public mesh set of these tools can be fetched, so each tool is assembled from primitive
solids (:mod:`atla_ms.tools.shapes`) with the features its descriptions talk about: a
hammer's heavy head and claw, a crowbar's hooked end, a trowel's blade on an offset neck, a
wineglass's foot, stem and bowl. Every tool is built lying (or standing) in a stable resting
pose on a table at z = 0, long axis along x.

Sizes are those of a real hand-held specimen. Tools that come in many sizes are modelled as
the hand-sized variant that a tabletop arm with an 8 cm gripper can handle (a hatchet for the
axe, a camping shovel for the shovel, a small wok); the longest tool is 0.41 m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import trimesh

from atla_ms.tools.household_models import (
    banana,
    dustpan,
    faucet,
    fork,
    knife,
    ladle,
    scissors,
    shoehorn,
    spatula,
    spoon,
    tongs,
    whisk,
    wineglass,
    wok,
)
from atla_ms.tools.workshop_models import (
    axe,
    chisel,
    clamp,
    crowbar,
    gavel,
    gooseneck,
    hacksaw,
    hammer,
    horseshoe,
    mallet,
    needlenose,
    paintroller,
    pickaxe,
    plier,
    plier_open,
    powerdrill,
    screwdriver,
    shovel,
    squeegee,
    trowel,
    tweezer,
    wrench,
)

#: Test tools of the paper's split; the other 27 are for training.
TEST_TOOLS = ("crowbar", "paintroller", "plier", "hammer", "spoon", "scissors", "faucet", "trowel", "wineglass")


@dataclass(frozen=True)
class ToolSpec:
    """How to build one library tool and what it weighs in the real world."""

    name: str
    build: Callable[[], trimesh.Trimesh]
    mass: float
    """Typical real-world mass in kg (tasks override it with their own, see the task specs)."""
    note: str
    """Which real specimen the model follows."""

    @property
    def split(self) -> str:
        return "test" if self.name in TEST_TOOLS else "train"


SPECS: dict[str, ToolSpec] = {
    spec.name: spec
    for spec in [
        ToolSpec("axe", axe, 0.75, "hatchet, 0.39 m"),
        ToolSpec("chisel", chisel, 0.2, "25 mm wood chisel"),
        ToolSpec("crowbar", crowbar, 0.9, "0.41 m pry bar with a hooked end"),
        ToolSpec("shovel", shovel, 0.9, "camping shovel with T-grip"),
        ToolSpec("hacksaw", hacksaw, 0.5, "junior-to-full hacksaw frame, 0.3 m blade"),
        ToolSpec("paintroller", paintroller, 0.3, "0.18 m paint roller on a cage frame"),
        ToolSpec("tweezer", tweezer, 0.02, "12 cm pointed tweezer"),
        ToolSpec("whisk", whisk, 0.1, "balloon whisk, 0.27 m"),
        ToolSpec("needlenose", needlenose, 0.15, "needle-nose plier, 0.18 m"),
        ToolSpec("plier", plier, 0.25, "combination plier, 0.16 m"),
        ToolSpec("gooseneck", gooseneck, 0.18, "bent-nose (gooseneck) plier"),
        ToolSpec("plier-open", plier_open, 0.25, "combination plier with open jaws"),
        ToolSpec("mallet", mallet, 0.6, "rubber mallet, 0.3 m"),
        ToolSpec("hammer", hammer, 0.6, "claw hammer, 0.3 m"),
        ToolSpec("banana", banana, 0.15, "ripe banana, 0.19 m chord"),
        ToolSpec("fork", fork, 0.05, "dinner fork, 0.21 m"),
        ToolSpec("spoon", spoon, 0.04, "dessert spoon, 0.19 m"),
        ToolSpec("knife", knife, 0.12, "kitchen utility knife, 0.23 m"),
        ToolSpec("spatula", spatula, 0.1, "turner spatula, 0.3 m"),
        ToolSpec("scissors", scissors, 0.1, "office scissors, 0.19 m"),
        ToolSpec("wrench", wrench, 0.15, "13 mm combination wrench"),
        ToolSpec("screwdriver", screwdriver, 0.1, "flat-blade screwdriver, 0.22 m"),
        ToolSpec("clamp", clamp, 0.35, "small C-clamp"),
        ToolSpec("wok", wok, 0.9, "22 cm wok with a stick handle"),
        ToolSpec("pickaxe", pickaxe, 1.0, "hand pick, 0.36 m handle"),
        ToolSpec("faucet", faucet, 0.6, "kitchen faucet with a gooseneck spout, detached"),
        ToolSpec("dustpan", dustpan, 0.25, "hand dustpan with a short handle"),
        ToolSpec("trowel", trowel, 0.2, "garden trowel, 0.28 m"),
        ToolSpec("ladle", ladle, 0.15, "soup ladle, 0.3 m"),
        ToolSpec("tongs", tongs, 0.12, "kitchen tongs, 0.25 m"),
        ToolSpec("gavel", gavel, 0.25, "judge's gavel"),
        ToolSpec("squeegee", squeegee, 0.2, "25 cm window squeegee"),
        ToolSpec("powerdrill", powerdrill, 1.4, "cordless drill with battery"),
        ToolSpec("wineglass", wineglass, 0.15, "red-wine glass, 0.18 m tall"),
        ToolSpec("shoehorn", shoehorn, 0.04, "19 cm shoehorn"),
        ToolSpec("horseshoe", horseshoe, 0.45, "steel horseshoe, 0.13 m"),
    ]
}


def build_mesh(name: str) -> trimesh.Trimesh:
    """The watertight visual mesh of a library tool, resting on z = 0."""
    if name not in SPECS:
        raise KeyError(f"no procedural model for tool {name!r}; known: {', '.join(sorted(SPECS))}")
    mesh = SPECS[name].build()
    if not mesh.is_watertight or mesh.volume <= 0 or mesh.body_count != 1:
        raise RuntimeError(f"procedural model of {name!r} is not one closed solid; fix its parts in procedural.py")
    return mesh
