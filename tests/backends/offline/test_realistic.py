"""The realistic profile's error models: rates hold on large fixed-seed samples, draws are deterministic."""

import doctest
import importlib

import numpy as np
import pytest

from procompnav.backends.offline.captioner import SceneGraphCaptioner
from procompnav.backends.offline.confusion import CONFUSABLE_CATEGORIES, confusable_categories
from procompnav.backends.offline.detector import LARGE_AREA_FRAC, GroundTruthDetector
from procompnav.backends.offline.drift import COLOR_DRIFT, MATERIAL_DRIFT, may_denote, surface_words
from procompnav.backends.offline.entailment import FactEntailmentModel, calibrated_margin
from procompnav.backends.offline.language import ENTAILED, NEUTRAL, Nearby, parse_description
from procompnav.backends.offline.reasoner import OfflineMatchingReasoner
from procompnav.backends.offline.vocabulary import default_vocabulary
from procompnav.core.types import Question
from procompnav.sim.prochouse import catalog
from procompnav.sim.scenegraph import Room, SceneGraph, SceneObject
from procompnav.sim.types import AgentPose, CameraIntrinsics, Observation
from procompnav.users.knowledge import FILLER_SENTENCES, OracleKnowledge, PerceptionErrors
from procompnav.users.oracle import OracleUser
from procompnav.users.tokens import count_tokens

N = 3000  # samples per rate; a binomial rate p is within ±0.03 of its mean at 3 sigma for any p


def _views(make_view, id_image):
    # cabinet 1 with its box (on top), lamp (next to) and rug (under) all in view
    return [
        make_view(id_image((4, 30, 40, 0, 40), (1, 10, 30, 10, 30), (2, 5, 10, 15, 22), (3, 0, 40, 32, 38)))
    ]


def _caption_facts(cap, scene, views, seeds):
    out = []
    for s in seeds:
        cap.seed = s
        out.append(parse_description(cap.describe(None, views, "cabinet"), "cabinet"))
    return out


# ---- captioner -----------------------------------------------------------------------------------
def test_caption_omission_rates_hold(scene, make_view, id_image):
    cap = SceneGraphCaptioner(omit_rate=0.33, color_omit_rate=0.05)
    cap.set_scene(scene)
    facts = _caption_facts(cap, scene, _views(make_view, id_image), range(N))
    color_kept = np.mean([f.get("color") is not None for f in facts])
    material_kept = np.mean([f.get("material") is not None for f in facts])
    box_kept = np.mean([any(n.category == "box" for n in f.nearby) for f in facts])
    assert abs(color_kept - 0.95) < 0.03
    assert abs(material_kept - 0.67) < 0.03
    assert abs(box_kept - 0.67) < 0.03


def test_caption_paraphrase_rate_and_words(scene, make_view, id_image):
    cap = SceneGraphCaptioner(paraphrase_rate=0.3)
    cap.set_scene(scene)
    views = _views(make_view, id_image)
    vocab = default_vocabulary()
    drifted = 0
    for s in range(N):
        cap.seed = s
        text = cap.describe(None, views, "cabinet")
        colors = surface_words(text, vocab, "color")
        own_words = {w for c, ws in colors.items() for w in ws if c == "red"}
        assert own_words <= {"red", *COLOR_DRIFT["red"]}
        drifted += bool(own_words - {"red"})
        assert "red" in colors  # red's paraphrases (crimson, maroon) still parse as red
    assert abs(drifted / N - 0.3) < 0.03


def test_caption_relation_and_attribute_errors(scene, make_view, id_image):
    cap = SceneGraphCaptioner(relation_error_rate=0.262, attribute_error_rate=0.104)
    cap.set_scene(scene)
    facts = _caption_facts(cap, scene, _views(make_view, id_image), range(N))
    box_wrong = np.mean(
        [not any(n == Nearby("on_top_of", "box", "blue", "square") for n in f.nearby) for f in facts]
    )
    material_wrong = np.mean([f.get("material") != "wood" for f in facts])
    assert abs(box_wrong - 0.262) < 0.03
    assert abs(material_wrong - 0.104) < 0.03


def test_captions_are_deterministic_for_the_same_views(scene, make_view, id_image):
    kw = dict(
        omit_rate=0.33,
        hallucination_rate=0.094,
        color_confusion_rate=0.104,
        paraphrase_rate=0.3,
        relation_error_rate=0.262,
        attribute_error_rate=0.104,
    )
    views = _views(make_view, id_image)
    a, b = SceneGraphCaptioner(seed=5, **kw), SceneGraphCaptioner(seed=5, **kw)
    a.set_scene(scene)
    b.set_scene(scene)
    first = [a.describe(None, views, "cabinet") for _ in range(3)]
    assert len(set(first)) == 1 and b.describe(None, views, "cabinet") == first[0]


# ---- vocabulary drift ------------------------------------------------------------------------------
def test_every_drift_word_parses():
    vocab = default_vocabulary()
    for color, words in COLOR_DRIFT.items():
        for w in words:
            assert vocab.canonical("color", w) is not None, w
            assert may_denote(w, color, vocab), (w, color)
    for material, words in MATERIAL_DRIFT.items():
        for w in words:
            assert vocab.canonical("material", w) == material, w


# ---- detector --------------------------------------------------------------------------------------
def _furniture_scene():
    def o(i, cat):
        return SceneObject(i, cat, {"color": "brown", "material": "wood"}, 1, (0, 0, 0), (1, 1, 1))

    objs = (o(1, "cabinet"), o(2, "dresser"), o(3, "chair"), o(4, "nightstand"))
    return SceneGraph("furniture", objs, (Room(1, "bedroom", (0, 0, 5, 5)),), ())


def _obs(ids, step):
    ids = np.asarray(ids, dtype=np.int32)
    return Observation(
        np.zeros((*ids.shape, 3), np.uint8),
        np.full(ids.shape, 2.0, np.float32),
        AgentPose(0.0, 0.0, 0.0),
        np.eye(4),
        CameraIntrinsics.from_hfov(ids.shape[1], ids.shape[0], 60.0),
        step,
        False,
        ids,
    )


def test_lookalikes_fire_at_their_rate_and_others_never():
    det = GroundTruthDetector(min_area_frac=0.01, lookalike_rate=0.1, miss_rate=0.15)
    det.set_scene(_furniture_scene())
    ids = np.zeros((40, 40), np.int32)
    ids[0:20, 0:20], ids[0:20, 20:40], ids[20:40, 0:20], ids[20:40, 20:40] = 1, 2, 3, 4
    hits = {1: 0, 2: 0, 3: 0, 4: 0}
    for step in range(N):
        for d in det.detect(_obs(ids, step), "cupboard"):
            hits[d.instance_id] += 1
            assert d.label == "cupboard"
    assert abs(hits[1] / N - 0.85) < 0.03  # the cabinet itself: 15 % missed
    assert abs(hits[2] / N - 0.1) < 0.03 and abs(hits[4] / N - 0.1) < 0.03  # dresser, nightstand
    assert hits[3] == 0  # a chair is no cabinet look-alike


def test_small_instances_are_missed_more():
    det = GroundTruthDetector(min_area_frac=0.002, miss_rate=0.1, small_miss_rate=0.5)
    assert det.miss_probability(0.002) == pytest.approx(0.5)
    assert det.miss_probability(LARGE_AREA_FRAC) == pytest.approx(0.1)
    assert det.miss_probability(0.5) == pytest.approx(0.1)
    assert 0.1 < det.miss_probability(0.01) < 0.5
    assert GroundTruthDetector(miss_rate=0.2).miss_probability(0.003) == 0.2  # off: size-independent


def test_confusion_table_covers_only_catalog_categories():
    known = set(catalog.FURNITURE) | set(catalog.SMALL)
    for query, others in CONFUSABLE_CATEGORIES.items():
        assert query in known and set(others) <= known and query not in others
    assert confusable_categories("bedside table") == CONFUSABLE_CATEGORIES["nightstand"]
    assert confusable_categories("spaceship") == ()


# ---- NLI -------------------------------------------------------------------------------------------
def _pairs(statement, claim, n=N):
    return [f"{statement} Note {k}." for k in range(n)], [f"the cabinet has the attribute {claim}"] * n


def test_graded_nli_error_rate_and_calibration():
    nli = FactEntailmentModel(graded=True, error_rate=0.088, paraphrase_error_rate=0.23)
    premises, hyps = _pairs("The cabinet is red.", "red color")
    logits = nli.logits(premises, hyps)
    assert abs(np.mean(logits.argmax(1) != 0) - 0.088) < 0.03
    p = np.exp(logits) / np.exp(logits).sum(1, keepdims=True)
    assert p.max(1) == pytest.approx(0.912)  # the winner's probability is the model's accuracy
    assert calibrated_margin(0.088) == pytest.approx(np.log(2 * 0.912 / 0.088))


def test_graded_nli_paraphrase_pairs_err_more():
    nli = FactEntailmentModel(graded=True, error_rate=0.088, paraphrase_error_rate=0.23)
    premises, hyps = _pairs("The cabinet is silver.", "gray color")
    assert nli.paraphrased(premises[0], hyps[0]) and not nli.paraphrased("The cabinet is grey.", hyps[0])
    logits = nli.logits(premises, hyps)
    assert abs(np.mean(logits.argmax(1) != 0) - 0.23) < 0.03


def test_paraphrase_aware_nli_leaves_related_colours_open():
    crisp = FactEntailmentModel()
    aware = FactEntailmentModel(paraphrase_aware=True)
    h = "the cabinet has the attribute white color"
    assert crisp.verdict("The cabinet is cream.", h) == "contradicted"
    assert aware.verdict("The cabinet is cream.", h) == NEUTRAL
    assert aware.verdict("The cabinet is red.", h) == "contradicted"  # states otherwise
    assert aware.verdict("A wooden cabinet.", h) == NEUTRAL  # silent
    assert aware.verdict("The cabinet is ivory.", h) == ENTAILED


def test_paraphrase_aware_reasoner():
    crisp, aware = OfflineMatchingReasoner(), OfflineMatchingReasoner(paraphrase_aware=True)
    facts = "The cabinet is white."
    assert crisp.score("The cabinet is cream.", facts, "cabinet") < 5.0
    assert aware.score("The cabinet is cream.", facts, "cabinet") == 5.0  # open, not contradicted


# ---- user ------------------------------------------------------------------------------------------
ERRORS = PerceptionErrors(color=0.104, attribute=0.104, existence=0.146, relation=0.262, small_factor=2.0)


def test_user_error_depends_on_how_hard_the_attribute_is(scene):
    k = OracleKnowledge(scene, 1)
    assert k.error_probability("red color", ERRORS) == pytest.approx(0.104)
    assert k.error_probability("a lamp next to it", ERRORS) == pytest.approx(1 - (1 - 0.146) * (1 - 0.262))
    # the box on top is small: every judgement about it is twice as hard
    small = 1 - (1 - 0.292) * (1 - 0.208) * (1 - 0.524)
    assert k.error_probability("a blue box on top", ERRORS) == pytest.approx(small)
    assert k.error_probability("red color", PerceptionErrors()) == 0.0


def test_user_flip_rate_holds(scene):
    user = OracleUser(OracleKnowledge(scene, 1), np.random.default_rng(0), perception=ERRORS)
    q = Question("Is it red?", "yes_no", "cabinet", "red color")
    answers = [user.answer(q).value for _ in range(N)]
    assert abs(1 - np.mean(answers) - 0.104) < 0.03
    assert user.flipped == answers.count(False)


def test_vlm_open_answers_have_a_vlm_length_and_state_the_target(scene):
    user = OracleUser(
        OracleKnowledge(scene, 1),
        np.random.default_rng(1),
        perception=PerceptionErrors(),
        open_answer_tokens=115,
    )
    lengths = []
    for _ in range(50):
        a = user.answer(Question("What color is the cabinet?", "open", "cabinet"))
        lengths.append(a.tokens)
        f = parse_description(a.text, "cabinet")
        assert f.get("color") == "red" and f.get("material") == "wood"
        assert a.text.startswith("It is red")  # the asked fact first
    assert 100 <= np.mean(lengths) <= 135


def test_filler_sentences_state_nothing():
    for s in FILLER_SENTENCES:
        assert parse_description(s, "cabinet").empty, s


def test_yes_no_answers_are_two_tokens_when_punctuated(scene):
    user = OracleUser(OracleKnowledge(scene, 1), np.random.default_rng(0), yes_no_punctuated=True)
    a = user.answer(Question("Is it red?", "yes_no", "cabinet", "red color"))
    assert a.text == "Yes." and a.tokens == 2 == count_tokens("No.")


@pytest.mark.parametrize("name", ["confusion", "drift", "entailment"])
def test_docstring_examples_run(name):
    module = importlib.import_module(f"procompnav.backends.offline.{name}")
    failures, tried = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert tried > 0 and failures == 0
