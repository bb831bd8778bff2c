"""The tool library: catalog, split, physical loading, determinism, importer and its errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sapien
import trimesh

from atla_ms.tools import get_tool, list_tools, tool_names
from atla_ms.tools.generate import generate_tool
from atla_ms.tools.library import builtin_tools_dir
from atla_ms.tools.loader import build_tool

PAPER_TOOLS = {
    "axe",
    "chisel",
    "crowbar",
    "shovel",
    "hacksaw",
    "paintroller",
    "tweezer",
    "whisk",
    "needlenose",
    "plier",
    "gooseneck",
    "plier-open",
    "mallet",
    "hammer",
    "banana",
    "fork",
    "spoon",
    "knife",
    "spatula",
    "scissors",
    "wrench",
    "screwdriver",
    "clamp",
    "wok",
    "pickaxe",
    "faucet",
    "dustpan",
    "trowel",
    "ladle",
    "tongs",
    "gavel",
    "squeegee",
    "powerdrill",
    "wineglass",
    "shoehorn",
    "horseshoe",
}
PAPER_TEST = {"crowbar", "paintroller", "plier", "hammer", "spoon", "scissors", "faucet", "trowel", "wineglass"}


def atla_ms_cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "atla_ms.cli", *args], capture_output=True, text=True, env=env, timeout=600
    )


def test_library_has_the_papers_36_tools_and_split():
    assert set(tool_names(tools_dir=Path("/nonexistent"))) == PAPER_TOOLS
    assert set(tool_names("test", tools_dir=Path("/nonexistent"))) == PAPER_TEST
    assert len(tool_names("train", tools_dir=Path("/nonexistent"))) == 27


@pytest.mark.parametrize("name", sorted(PAPER_TOOLS))
def test_tool_metadata_matches_its_meshes(name):
    tool = get_tool(name)
    visual = trimesh.load(str(tool.visual_path), force="mesh", process=False)
    assert visual.is_watertight
    assert np.allclose(visual.extents, tool.dimensions, atol=1e-3)
    assert np.allclose(visual.center_mass, 0.0, atol=1e-4), "origin must be the centre of mass"
    assert tool.rest_height == pytest.approx(-visual.bounds[0][2], abs=1e-5)
    assert len(tool.collision_parts) == tool.num_convex_parts >= 1
    assert 0.01 <= max(tool.dimensions) <= 0.42
    hull_volume = sum(trimesh.convex.convex_hull(p).volume for p in tool.collision_parts)
    assert 0.8 * visual.volume <= hull_volume <= 2.5 * visual.volume, "convex parts must cover the solid"


@pytest.fixture(scope="module")
def physics_scene():
    scene = sapien.Scene()
    scene.set_timestep(1 / 120)
    scene.add_ground(0.0)
    return scene


@pytest.mark.parametrize("name", sorted(PAPER_TOOLS))
def test_tool_rests_stably_on_the_table(physics_scene, name):
    """Every tool builds with all its convex parts and its mass, and lies still for 2 s."""
    tool = get_tool(name)
    entity = build_tool(physics_scene, tool, mass=0.2, pose=sapien.Pose([0, 0, tool.rest_height + 0.002]))
    body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    try:
        assert len(body.get_collision_shapes()) == tool.num_convex_parts
        assert body.mass == pytest.approx(0.2, rel=1e-5)
        for _ in range(60):  # 0.5 s to settle from the 2 mm drop
            physics_scene.step()
        settled = entity.pose
        heights = []
        for _ in range(180):  # then 1.5 s during which it must not move
            physics_scene.step()
            heights.append(entity.pose.p[2])
        drift = np.linalg.norm(entity.pose.p - settled.p)
        turn = 2 * np.degrees(np.arccos(min(1.0, abs(float(np.dot(entity.pose.q, settled.q))))))
        assert drift < 0.003, f"{name} drifted {drift * 1000:.1f} mm"
        assert turn < 2.0, f"{name} turned {turn:.1f} degrees"
        assert max(heights) < tool.rest_height + 0.02, f"{name} was ejected"
        assert np.linalg.norm(body.linear_velocity) < 0.01
    finally:
        physics_scene.remove_entity(entity)


@pytest.mark.parametrize("name", ["knife", "fork"])
def test_regenerating_a_tool_gives_identical_files(tmp_path, name):
    generate_tool(name, root=tmp_path)
    for file in ("visual.obj", "collision.obj", "tool.json"):
        assert (tmp_path / name / file).read_bytes() == (builtin_tools_dir() / name / file).read_bytes(), file


def _user_mesh() -> trimesh.Trimesh:
    """A small mallet-like tool in millimetres: handle plus head."""
    handle = trimesh.creation.cylinder(radius=12, height=200, sections=16)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    head = trimesh.creation.box(extents=[40, 90, 40])
    head.apply_translation([100, 0, 0])
    return trimesh.boolean.union([handle, head], engine="manifold")


@pytest.fixture
def tools_dir(tmp_path, monkeypatch):
    directory = tmp_path / "user-tools"
    monkeypatch.setenv("ATLA_MS_TOOLS_DIR", str(directory))
    return directory


def test_import_round_trip(tmp_path, tools_dir):
    src = tmp_path / "mallet_mm.stl"
    _user_mesh().export(src)
    result = atla_ms_cli(
        "tools", "import", str(src), "--name", "my-mallet", "--scale", "0.001", "--mass", "0.4", "--split", "test"
    )
    assert result.returncode == 0, result.stderr
    tool = get_tool("my-mallet")
    assert tool.source == "imported" and tool.split == "test" and tool.mass == 0.4
    assert max(tool.dimensions) == pytest.approx(0.22, abs=0.005)
    assert tool.dimensions[0] == max(tool.dimensions), "long side laid along x"
    assert "my-mallet" in tool_names("test")
    listing = atla_ms_cli("tools", "list")
    assert "my-mallet" in listing.stdout and "37 tools" in listing.stdout

    scene = sapien.Scene()
    scene.add_ground(0.0)
    entity = build_tool(scene, tool, pose=sapien.Pose([0, 0, tool.rest_height + 0.001]))
    for _ in range(100):
        scene.step()
    assert abs(entity.pose.p[2] - tool.rest_height) < 0.005


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _export(mesh: trimesh.Trimesh, path: Path) -> Path:
    mesh.export(path)
    return path


def _open_sphere(path: Path) -> Path:
    sphere = trimesh.creation.icosphere(radius=0.05)
    sphere.update_faces(np.arange(len(sphere.faces) // 2))
    sphere.export(path)
    return path


BAD_INPUTS = {
    "missing": (lambda d: d / "nope.obj", "no such file"),
    "not-a-mesh": (lambda d: _write(d / "notes.txt", "this is not a mesh\n"), "not a mesh file"),
    "garbage": (lambda d: _write(d / "noise.stl", "this is not a mesh\n" * 20), "no triangles"),
    "empty": (lambda d: _write(d / "empty.obj", "# nothing\nv 0 0 0\nv 1 0 0\n"), "no triangles"),
    "nan": (
        lambda d: _write(d / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"),
        "NaN",
    ),
    "flat": (
        lambda d: _write(
            d / "flat.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\nf 3 2 1\nf 3 4 2\n"
        ),
        "flat",
    ),
    "too-large": (
        lambda d: _export(trimesh.creation.box(extents=[2.5, 0.1, 0.1]), d / "big.ply"),
        "outside 0.01-1.0 m",
    ),
    "too-small": (
        lambda d: _export(trimesh.creation.box(extents=[0.004, 0.002, 0.002]), d / "tiny.ply"),
        "outside 0.01-1.0 m",
    ),
    "open": (lambda d: _open_sphere(d / "open.stl"), "1 of its 1 part(s) are open surfaces"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_import_rejects_bad_input_cleanly(tmp_path, tools_dir, case):
    make, message = BAD_INPUTS[case]
    src = make(tmp_path)
    result = atla_ms_cli("tools", "import", str(src), "--name", "bad-tool")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0], result.stderr
    assert not tools_dir.exists() or not any(tools_dir.iterdir()), "nothing half-written"


def test_import_rejects_existing_name_and_coacd_failure(tmp_path, tools_dir, monkeypatch):
    src = tmp_path / "mallet.stl"
    _user_mesh().export(src)
    result = atla_ms_cli("tools", "import", str(src), "--name", "hammer", "--scale", "0.001")
    assert result.returncode == 2 and "already exists in the built-in library" in result.stderr

    import os

    env = dict(os.environ, ATLA_MS_COACD_TIMEOUT="0.01")
    result = atla_ms_cli("tools", "import", str(src), "--name", "slow", "--scale", "0.001", env=env)
    assert result.returncode == 2 and "convex decomposition failed" in result.stderr, result.stderr
    assert not tools_dir.exists() or not any(tools_dir.iterdir()), "nothing half-written"


def test_unknown_tool_is_one_clear_error(tmp_path, capsys):
    result = atla_ms_cli("tools", "show", "lightsaber", "--out", str(tmp_path / "x.png"))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert "unknown tool 'lightsaber'" in result.stderr
    from atla_ms.cli import main

    assert main(["tools", "generate", "lightsaber"]) == 2  # refused before any tool is written
    (error,) = capsys.readouterr().err.strip().splitlines()
    assert error.startswith("error: no procedural model for lightsaber: choose from axe, ")


def test_tools_show_writes_a_preview(tmp_path):
    out = tmp_path / "hammer.png"
    result = atla_ms_cli("tools", "show", "hammer", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert out.stat().st_size > 10_000


def test_tools_list_shows_36_tools():
    result = atla_ms_cli("tools", "list", "--tools-dir", "/nonexistent")
    assert result.returncode == 0
    assert "36 tools (27 train, 9 test)" in result.stdout
    assert all(name in result.stdout for name in PAPER_TOOLS)


def test_list_tools_rejects_unknown_split():
    from atla_ms.tools import ToolError

    with pytest.raises(ToolError, match="unknown split"):
        list_tools("validation")


# --- assemblies of closed parts, units, dry run ---------------------------------------------


def _box(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    box = trimesh.creation.box(extents=hi - lo)
    box.apply_translation((lo + hi) / 2)
    return box


def _assembly(*parts: trimesh.Trimesh) -> trimesh.Trimesh:
    """Closed parts in one mesh, vertices merged where they coincide (as a CAD export does)."""
    mesh = trimesh.util.concatenate(parts)
    mesh.merge_vertices()
    return mesh


ASSEMBLIES = {
    # an L-shaped hook: two boxes sharing one whole edge (four faces on that edge)
    "edge": lambda: _assembly(_box([0, 0, 0], [0.15, 0.02, 0.02]), _box([0.15, 0.02, 0], [0.17, 0.08, 0.02])),
    # a handle and a head of the same section end to end: the shared square is an inner wall
    "flush": lambda: _assembly(_box([0, 0, 0], [0.16, 0.02, 0.02]), _box([0.16, 0, 0], [0.2, 0.02, 0.02])),
    # two boxes meeting at a single corner
    "vertex": lambda: _assembly(_box([0, 0, 0], [0.12, 0.02, 0.02]), _box([0.12, 0.02, 0.02], [0.15, 0.05, 0.05])),
    # a handle and a head pressed face to face, and a cap against the head
    "faces": lambda: _assembly(
        _box([0, 0, 0], [0.16, 0.02, 0.02]),
        _box([0.16, -0.03, 0], [0.2, 0.05, 0.02]),
        _box([0.2, 0, 0], [0.21, 0.02, 0.02]),
    ),
}


@pytest.mark.parametrize("kind", sorted(ASSEMBLIES))
def test_an_assembly_of_touching_closed_parts_imports_and_works_in_a_task(tmp_path, tools_dir, kind):
    mesh = ASSEMBLIES[kind]()
    if kind == "edge":
        assert not mesh.is_watertight, "the shared edge belongs to four faces"
    src = _export(mesh, tmp_path / f"{kind}.stl")
    result = atla_ms_cli("tools", "import", str(src), "--name", f"asm-{kind}")
    assert result.returncode == 0, result.stderr
    assert "closed parts fused into one solid" in result.stdout
    tool = get_tool(f"asm-{kind}")
    parts_volume = sum(p.volume for p in trimesh.util.concatenate(mesh).split(only_watertight=False))
    assert tool.volume == pytest.approx(parts_volume, rel=0.02), "the fused solid holds what the parts held"
    # In its own process: this module's raw SAPIEN scenes hold a render device ManiSkill cannot share.
    steps = (
        "import gymnasium as gym, numpy as np; "
        f"env = gym.make('atla_ms.tasks:ToolPush-v1', tools=['{tool.name}']); env.reset(seed=0); "
        "rewards = [float(env.step(env.action_space.sample())[1]) for _ in range(5)]; "
        "print('rewards', all(np.isfinite(rewards)))"
    )
    run = subprocess.run([sys.executable, "-c", steps], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "rewards True" in run.stdout, run.stderr[-2000:]


def test_a_file_in_inches_imports_with_units_and_a_wrong_scale_is_explained(tmp_path, tools_dir):
    src = _export(_box([0, 0, 0], [9.0, 1.0, 1.0]), tmp_path / "bar_in.stl")  # 9 x 1 x 1 inches
    wrong = atla_ms_cli("tools", "import", str(src), "--name", "bar")
    assert wrong.returncode == 2 and "outside 0.01-1.0 m" in wrong.stderr and "pass --units in" in wrong.stderr
    result = atla_ms_cli("tools", "import", str(src), "--name", "bar", "--units", "in")
    assert result.returncode == 0, result.stderr
    assert max(get_tool("bar").dimensions) == pytest.approx(9 * 0.0254, abs=0.002)
    both = atla_ms_cli("tools", "import", str(src), "--name", "bar2", "--units", "in", "--scale", "0.0254")
    assert both.returncode == 2 and "not both" in both.stderr


def test_a_file_in_millimetres_gets_the_units_that_fix_it(tmp_path, tools_dir):
    src = _export(_box([0, 0, 0], [250.0, 30.0, 20.0]), tmp_path / "mm.stl")
    result = atla_ms_cli("tools", "import", str(src), "--name", "mm-tool")
    assert result.returncode == 2
    assert "looks like it is in millimetres: pass --units mm (--scale 0.001)" in result.stderr


def test_dry_run_prints_what_would_be_made_and_writes_no_tool(tmp_path, tools_dir):
    src = _export(ASSEMBLIES["edge"](), tmp_path / "hook.stl")
    preview = tmp_path / "hook.png"
    result = atla_ms_cli("tools", "import", str(src), "--name", "hook", "--dry-run", "--preview", str(preview))
    assert result.returncode == 0, result.stderr
    assert "dry run: hook would be" in result.stdout and "convex parts" in result.stdout and "kg" in result.stdout
    assert preview.stat().st_size > 10_000
    assert not tools_dir.exists() or not any(tools_dir.iterdir()), "no tool written"


def test_an_open_part_beside_a_closed_one_is_named(tmp_path, tools_dir):
    sheet = trimesh.Trimesh([[0.3, 0, 0], [0.4, 0, 0], [0.3, 0.1, 0]], [[0, 1, 2]])
    src = _export(_assembly(_box([0, 0, 0], [0.15, 0.02, 0.02]), sheet), tmp_path / "with_sheet.obj")
    result = atla_ms_cli("tools", "import", str(src), "--name", "sheet")
    assert result.returncode == 2 and "1 of its 2 part(s) are open surfaces (3 open edges in all)" in result.stderr
    assert not tools_dir.exists() or not any(tools_dir.iterdir())


def test_non_finite_coordinates_are_pointed_at():
    from atla_ms.errors import ToolError
    from atla_ms.tools.importer import _check_finite

    mesh = trimesh.creation.box()
    mesh.vertices[[2, 5]] = np.nan
    with pytest.raises(ToolError, match=r"2 of its 8 vertices have NaN or infinite coordinates \(vertex 2, 5"):
        _check_finite(mesh, Path("x.obj"))
