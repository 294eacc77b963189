"""Ground-truth text descriptions of scene-graph objects (episode instructions, TextNav goals)."""

from __future__ import annotations

from procompnav.sim.scenegraph import SceneGraph, SceneObject

__all__ = ["describe", "full_description", "material_adjective", "noun_phrase", "plural"]

_MATERIAL_ADJ = {"wood": "wooden", "wicker": "wicker", "stone": "stone"}


def material_adjective(material: str) -> str:
    """``"wood"`` -> ``"wooden"``; other materials are their own adjective."""
    return _MATERIAL_ADJ.get(material, material)


def noun_phrase(obj: SceneObject, name: str | None = None) -> str:
    """``"a red cabinet"`` (colour and category; ``name`` replaces the category word)."""
    color = obj.attributes.get("color", "")
    words = " ".join(w for w in (color, name or obj.category) if w)
    return ("an " if words[:1] in "aeiou" else "a ") + words


def describe(sg: SceneGraph, instance_id: int, name: str | None = None) -> tuple[str, str]:
    """Intrinsic (size, colour, material, shape) and extrinsic (room, relations) descriptions.

    Args:
        sg: the scene graph.
        instance_id: the object.
        name: the word used for the object's category (a synonym on synonym splits).

    Returns:
        ``(intrinsic, extrinsic)``, e.g. ``("A large red wooden cabinet with a tall shape.",
        "It is in the kitchen. A blue vase is on top of it. It is next to a white sink.")``.
    """
    obj = sg.object(instance_id)
    a = obj.attributes
    word = name or obj.category
    adjs = " ".join(
        w for w in (a.get("size", ""), a.get("color", ""), material_adjective(a.get("material", ""))) if w
    )
    intrinsic = f"A {adjs} {word}" + (f" with a {a['shape']} shape." if a.get("shape") else ".")
    room = sg.room(obj.room)
    parts = [f"It is in the {room.type}."] if room is not None else []
    # group identical neighbours: "It is next to two pink chairs." rather than the same sentence twice
    groups: dict[tuple[str, bool, str], int] = {}
    for r in sorted(sg.relations_of(instance_id), key=lambda r: (r.kind, r.subject, r.object)):
        other = sg.get(r.object if r.subject == instance_id else r.subject)
        if other is not None:
            key = (
                r.kind,
                r.subject == instance_id or r.kind == "next_to",
                " ".join(w for w in (other.attributes.get("color", ""), other.category) if w),
            )
            groups[key] = groups.get(key, 0) + 1
    for (kind, subject, words), n in groups.items():
        rel = kind.replace("_", " ")
        thing = (
            f"{_NUMBERS.get(n, str(n))} {_plural(words)}"
            if n > 1
            else ("an " if words[:1] in "aeiou" else "a ") + words
        )
        if subject:
            parts.append(f"It is {rel} {thing}.")
        else:
            parts.append(f"{thing[0].upper()}{thing[1:]} {'are' if n > 1 else 'is'} {rel} it.")
    return intrinsic, " ".join(parts)


_NUMBERS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}


def plural(word: str) -> str:
    """English plural of one noun: ``"chair"`` -> ``"chairs"``, ``"shelf"`` -> ``"shelves"``, ``"box"`` -> ``"boxes"``."""
    if word.endswith("f"):
        return word[:-1] + "ves"
    if word.endswith(("s", "x", "ch", "sh")):
        return word + "es"
    return word + "s"


def _plural(words: str) -> str:
    """Plural of the last word: ``"pink chair"`` -> ``"pink chairs"``."""
    head, _, last = words.rpartition(" ")
    return f"{head} {plural(last)}".strip()


def full_description(sg: SceneGraph, instance_id: int, name: str | None = None) -> str:
    """Intrinsic and extrinsic description joined (the CoIN ``instruction``)."""
    intrinsic, extrinsic = describe(sg, instance_id, name)
    return f"{intrinsic} {extrinsic}".strip()
