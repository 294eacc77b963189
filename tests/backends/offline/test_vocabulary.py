import pytest

from procompnav.backends.offline.vocabulary import CONFUSABLE_COLORS, Vocabulary, default_vocabulary


def test_knows_the_prochouse_catalog():
    catalog = pytest.importorskip("procompnav.sim.prochouse.catalog")
    v = default_vocabulary()
    for color in catalog.COLORS:
        assert v.canonical("color", color) == color
    for material in catalog.MATERIALS:
        assert v.canonical("material", material) == material
    for room in catalog.ROOM_TYPES:
        assert v.canonical("room", room) == room
    for cat in (*catalog.FURNITURE, *catalog.SMALL):
        assert v.canonical("category", cat) == cat
    for shape in ("square", "wide", "tall", "cubic", "long", "rectangular"):  # catalog.shape_of's words
        assert v.canonical("shape", shape) == shape
    for color, options in CONFUSABLE_COLORS.items():
        assert color in catalog.COLORS and all(o in catalog.COLORS for o in options)


def test_synonyms_and_plurals():
    v = default_vocabulary()
    assert (
        v.category("Cupboard") == "cabinet"
        and v.category("couch") == "sofa"
        and v.category("television") == "tv"
    )
    assert (
        v.canonical("category", "boxes") == "box"
        and v.canonical("category", "coffee tables") == "coffee table"
    )
    assert v.canonical("material", "wooden") == "wood" and v.canonical("color", "grey") == "gray"
    assert v.canonical("color", "wooden") is None
    assert v.category("spaceship") == "spaceship"
    assert v.lookup(["light", "blue", "box"], 0) == (2, "color", "light blue")


def test_custom_vocabulary():
    v = Vocabulary.build({"color": ["mauve"], "category": ["widget"]}, {"category": {"gizmo": "widget"}})
    assert v.category("gizmos") == "widget" and v.canonical("color", "mauve") == "mauve"
    assert v.with_categories(["doohickey"]).category("doohickey") == "doohickey"


def test_every_synonym_query_of_the_generator_resolves_to_its_category():
    # val_seen_synonyms asks for "writing table", "lavatory", ...: the ground-truth detector and
    # the language models must know them, or no candidate is ever detected
    from procompnav.backends.offline.vocabulary import default_vocabulary
    from procompnav.sim.prochouse.catalog import SYNONYMS

    vocab = default_vocabulary()
    for category, synonym in SYNONYMS.items():
        assert vocab.category(synonym) == category, synonym
