import numpy as np
import pytest

from procompnav.backends.offline.captioner import SceneGraphCaptioner, object_facts, related_objects
from procompnav.backends.offline.language import Nearby, parse_description
from procompnav.errors import BackendError, ConfigError

# ids: 1 cabinet, 2 box on top, 3 lamp next to it, 4 rug under it, 5 unrelated chair, 6/7 other cabinet + vase


def views_of(make_view, id_image):
    front = id_image((4, 30, 40, 0, 40), (1, 10, 30, 10, 30), (2, 5, 10, 15, 22))  # rug, cabinet, box
    side = id_image((1, 10, 30, 0, 20), (3, 0, 40, 25, 35))  # cabinet, lamp
    far = id_image((1, 15, 25, 15, 25), (5, 0, 40, 30, 40), (6, 0, 10, 0, 10), (7, 0, 3, 0, 5))
    return [make_view(front), make_view(side), make_view(far)]


def test_related_objects_read_relations_from_the_objects_side(scene):
    assert related_objects(scene, 1) == [("next_to", 3), ("on_top_of", 2), ("under", 4)]
    assert related_objects(scene, 4) == [("on_top_of", 1)]  # the cabinet stands on the rug


def test_describes_only_what_the_views_show(scene, make_view, id_image):
    cap = SceneGraphCaptioner(seed=0)
    cap.set_scene(scene)
    views = views_of(make_view, id_image)
    for subset in ([views[0]], [views[1]], [views[2]], views):
        text = cap.describe(np.zeros((8, 8, 3), np.uint8), subset, "cabinet")
        facts = parse_description(text, "cabinet")
        visible = cap.visible_ids(subset)
        shown = {scene.object(i).category for i in visible}
        for n in facts.nearby:
            assert n.category in shown, (text, visible)
        assert "chair" not in text and "vase" not in text  # visible but unrelated to cabinet 1


def test_more_views_mention_at_least_the_union_of_single_views(scene, make_view, id_image):
    cap = SceneGraphCaptioner(seed=3)
    cap.set_scene(scene)
    views = views_of(make_view, id_image)
    singles = [set(parse_description(cap.describe(None, [v], "cabinet"), "cabinet").nearby) for v in views]
    multi = set(parse_description(cap.describe(None, views, "cabinet"), "cabinet").nearby)
    assert set().union(*singles) <= multi
    assert len(multi) > max(len(s) for s in singles)  # aggregation makes a difference
    assert multi == {
        Nearby("on_top_of", "box", "blue", "square"),
        Nearby("next_to", "lamp", "white", "tall"),
        Nearby("under", "rug", "gray", "long"),
    }


def test_own_attributes_are_configurable(scene, make_view, id_image):
    cap = SceneGraphCaptioner()
    cap.set_scene(scene)
    views = views_of(make_view, id_image)
    f = parse_description(cap.describe(None, views, "cupboard"), "cupboard")
    assert dict(f.own) == {"color": "red", "shape": "rectangular", "material": "wood"}
    literal = SceneGraphCaptioner(attributes=("color", "shape"))  # App. H: "use only: color, shape"
    literal.set_scene(scene)
    assert dict(parse_description(literal.describe(None, views, "cupboard"), "cupboard").own) == {
        "color": "red",
        "shape": "rectangular",
    }
    chatty = SceneGraphCaptioner(attributes=("color", "shape", "material", "size"))
    chatty.set_scene(scene)
    f = parse_description(chatty.describe(None, views, "cupboard"), "cupboard")
    assert dict(f.own) == {"color": "red", "shape": "rectangular", "material": "wood", "size": "large"}
    with pytest.raises(ConfigError):
        SceneGraphCaptioner(attributes=("smell",))


def test_candidate_is_the_majority_instance_under_the_masks(scene, make_view, id_image):
    cap = SceneGraphCaptioner()
    cap.set_scene(scene)
    ids = id_image((1, 0, 20, 0, 40), (6, 20, 40, 0, 40), (7, 20, 26, 0, 6))
    mask_mostly_6 = np.zeros((40, 40), bool)
    mask_mostly_6[15:40] = True
    v = make_view(ids)
    v2 = type(v)(v.rgb, mask_mostly_6, v.box, v.pose, 0, ids)
    assert cap.candidate_id([v2]) == 6
    assert "yellow" in cap.describe(None, [v2], "cabinet")  # cabinet 6 has the yellow vase (visible)


def test_wording_is_deterministic_and_seeded(scene, make_view, id_image):
    views = views_of(make_view, id_image)
    texts = set()
    for seed in range(8):
        cap = SceneGraphCaptioner(seed=seed)
        cap.set_scene(scene)
        a, b = cap.describe(None, views, "cabinet"), cap.describe(None, views, "cabinet")
        assert a == b
        texts.add(a)
    assert len(texts) > 1


def test_noise_knobs(scene, make_view, id_image):
    views = views_of(make_view, id_image)
    clean = SceneGraphCaptioner()
    clean.set_scene(scene)
    _, truth = clean.facts(views)
    confused = SceneGraphCaptioner(color_confusion_rate=1.0)
    confused.set_scene(scene)
    _, f = confused.facts(views)
    assert f.get("color") != truth.get("color") and f.get("color") in ("orange", "pink")
    omitted = SceneGraphCaptioner(omit_rate=1.0)
    omitted.set_scene(scene)
    assert omitted.facts(views)[1].empty
    hallucinating = SceneGraphCaptioner(hallucination_rate=1.0)
    hallucinating.set_scene(scene)
    _, h = hallucinating.facts(views)
    assert set(h.nearby) > set(truth.nearby) and len(h.nearby) == len(truth.nearby) + 1
    # noise is a function of the input, not of call order
    assert hallucinating.facts(views) == hallucinating.facts(views)


def test_errors_are_actionable(scene, make_view, id_image):
    cap = SceneGraphCaptioner()
    v = make_view(id_image((1, 0, 10, 0, 10)))
    with pytest.raises(BackendError, match="set_scene"):
        cap.describe(None, [v], "cabinet")
    cap.set_scene(scene)
    bare = type(v)(v.rgb, v.mask, v.box, v.pose, 0, None)
    with pytest.raises(BackendError, match="captioner='vlm'"):
        cap.describe(None, [bare], "cabinet")


def test_object_facts_full_ground_truth(scene):
    f = object_facts(scene, 1)
    assert dict(f.own) == {
        "color": "red",
        "shape": "rectangular",
        "material": "wood",
        "size": "large",
        "room": "kitchen",
    }
    assert {n.category for n in f.nearby} == {"box", "lamp", "rug"}
