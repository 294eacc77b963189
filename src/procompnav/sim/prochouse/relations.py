"""Spatial relations of a generated house: support (on top of / under / next to) and adjacency."""

from __future__ import annotations

from procompnav.sim.prochouse.objects import PlacedObject
from procompnav.sim.scenegraph import Relation

__all__ = ["spatial_relations"]

_FURNITURE_NEAR = 0.35  # metres: furniture pieces of one room this close are "next_to" each other
_ON_TOP_NEAR = 0.25  # metres: small objects on one surface this close are "next_to" each other


def _gap(a: PlacedObject, b: PlacedObject) -> float:
    """Chebyshev gap between the two footprints in the floor plane (m; negative = overlapping)."""
    gx = max(a.aabb[0] - b.aabb[3], b.aabb[0] - a.aabb[3])
    gy = max(a.aabb[1] - b.aabb[4], b.aabb[1] - a.aabb[4])
    return max(gx, gy)


def spatial_relations(objs: list[PlacedObject]) -> list[Relation]:
    """Each small object's support relation, then ``next_to`` between near furniture and near small objects.

    Args:
        objs: the placed objects, in id order.

    Returns:
        Relations ``subject <kind> object`` in a deterministic order.
    """
    rels = [Relation(o.support[0], o.id, o.support[1]) for o in objs if o.support]
    floor = [o for o in objs if not o.small]
    for i, a in enumerate(floor):
        for b in floor[i + 1 :]:
            if a.room == b.room and _gap(a, b) < _FURNITURE_NEAR:
                rels.append(Relation("next_to", a.id, b.id))
    tops: dict[int, list[PlacedObject]] = {}
    for o in objs:
        if o.support and o.support[0] == "on_top_of":
            tops.setdefault(o.support[1], []).append(o)
    for group in tops.values():
        for i, a in enumerate(group):
            for b in group[i + 1 :]:
                if _gap(a, b) < _ON_TOP_NEAR:
                    rels.append(Relation("next_to", a.id, b.id))
    return rels
