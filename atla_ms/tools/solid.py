"""One closed solid from what a mesh file holds: a single body, a body with small holes, or
an assembly of closed parts that touch or overlap (what CAD programs export for a tool with a
handle: two boxes sharing an edge are each closed, but the shared edge belongs to four
faces, so the whole is not a manifold).

The mesh is split into bodies at its non-manifold edges and vertices (faces are joined only
across edges that exactly two faces share), each body's small holes are closed, the wall
between two parts pressed face to face is recognised and dropped (both copies of a shared
triangle, or a flat leftover whose corners are all the parts' corners), and the closed
bodies are fused into one valid solid with manifold3d. Any other body that stays open is
refused with how many there are and how many open edges they have: nothing else is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
import trimesh

from atla_ms.errors import ToolError


@dataclass(frozen=True)
class Solid:
    mesh: trimesh.Trimesh
    bodies: int
    """Closed bodies the file held (1 for a plain closed mesh)."""
    fused: bool
    """Whether bodies were fused by a boolean union."""


def open_edge_count(mesh: trimesh.Trimesh) -> int:
    """Edges that belong to one face only (the rim of a hole)."""
    return len(trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1))


def split_bodies(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """The mesh's bodies: faces connected across manifold edges only (``face_adjacency``
    holds just the edges two faces share), so that parts touching at an edge or a vertex
    come apart."""
    components = trimesh.graph.connected_components(mesh.face_adjacency, nodes=np.arange(len(mesh.faces)), min_len=1)
    bodies = []
    for faces in sorted(components, key=lambda c: int(np.min(c))):
        body = mesh.submesh([np.sort(faces)], append=True, repair=False)
        body.merge_vertices()
        bodies.append(body)
    return bodies


def _without_inner_walls(mesh: trimesh.Trimesh) -> np.ndarray:
    """A mask of the faces to keep: both copies of a triangle that two parts pressed face to
    face each have, with opposite windings, are the wall between them and go."""
    keep = np.ones(len(mesh.faces), bool)
    for pair in trimesh.grouping.group_rows(np.sort(mesh.faces, axis=1), require_count=2):
        a, b = mesh.face_normals[pair]
        if np.dot(a, b) < 0:
            keep[pair] = False
    return keep


def _is_inner_wall(part: trimesh.Trimesh, closed: list[trimesh.Trimesh]) -> bool:
    """A flat open part all of whose corners are corners of the closed parts: what is left of
    the wall between two parts of the same section pressed together, once each part's hole
    there has been closed (their triangulations of the shared face need not match)."""
    if not closed:
        return False
    centered = part.vertices - part.vertices.mean(0)
    singular = np.linalg.svd(centered, compute_uv=False)
    if singular[-1] > 1e-9 * max(singular[0], 1e-12):
        return False
    corners = {tuple(v) for b in closed for v in np.round(b.vertices, 9)}
    return all(tuple(v) in corners for v in np.round(part.vertices, 9))


def _closed(body: trimesh.Trimesh) -> trimesh.Trimesh:
    body = body.copy()
    if not body.is_watertight:
        trimesh.repair.fill_holes(body)
    trimesh.repair.fix_normals(body)
    if body.is_watertight and body.volume < 0:
        body.invert()
    return body


def _to_manifold(body: trimesh.Trimesh) -> manifold3d.Manifold:
    data = manifold3d.Mesh(
        vert_properties=np.asarray(body.vertices, np.float32), tri_verts=np.asarray(body.faces, np.uint32)
    )
    return manifold3d.Manifold(data)


def make_solid(mesh: trimesh.Trimesh, origin: str) -> Solid:
    """A closed solid from ``mesh`` (cleaned, repaired, fused), or a :class:`ToolError`
    naming the defect; ``origin`` names the file in messages."""
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(_without_inner_walls(mesh))
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    bodies = [_closed(body) for body in split_bodies(mesh)]
    closed = [b for b in bodies if b.is_watertight]
    bodies = closed + [b for b in bodies if not b.is_watertight and not _is_inner_wall(b, closed)]
    open_bodies = [b for b in bodies if not b.is_watertight]
    if open_bodies:
        edges = sum(open_edge_count(b) for b in open_bodies)
        raise ToolError(
            f"cannot import {origin}: {len(open_bodies)} of its {len(bodies)} part(s) are open surfaces "
            f"({edges} open edges in all) that could not be closed; close their holes (e.g. in Blender: "
            "3D-Print toolbox, or export solids rather than surfaces) and retry"
        )
    if len(bodies) == 1:
        return Solid(bodies[0], 1, False)
    solids = [_to_manifold(b) for b in bodies]
    rejected = [i for i, s in enumerate(solids) if s.status() != manifold3d.Error.NoError]
    if rejected:
        raise ToolError(f"cannot import {origin}: part {rejected[0]} of {len(bodies)} is not a valid solid to fuse")
    union = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    largest = max(b.volume for b in bodies)
    if union.status() != manifold3d.Error.NoError or union.is_empty() or union.volume() < 0.999 * largest:
        raise ToolError(f"cannot import {origin}: its {len(bodies)} parts could not be fused ({union.status()})")
    out = union.to_mesh()
    # Not merged by position: where parts touched along an edge, the solid keeps two copies of
    # the edge's vertices, which is what makes it a manifold.
    solid = trimesh.Trimesh(
        np.asarray(out.vert_properties[:, :3], np.float64), np.asarray(out.tri_verts), process=False
    )
    if not solid.is_watertight or solid.volume <= 0:
        raise ToolError(f"cannot import {origin}: fusing its {len(bodies)} parts gave no closed solid")
    return Solid(solid, len(bodies), True)
