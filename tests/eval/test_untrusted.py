"""Text from models and users lands in every report format as text, and nothing links out of a run dir."""

import doctest
import json
import logging
import re

import pytest

from procompnav.cli import main
from procompnav.errors import EvaluationError
from procompnav.eval import untrusted
from procompnav.eval.html_report import INDEX_FILE, markdown_table_html
from procompnav.eval.report import write_report
from procompnav.eval.tables import Column, Table

# a run label typed at the shell: it sets the terminal's title, clears the screen, opens HTML
LABEL = "x \x1b]0;pwned\x07\x1b[2J <script>alert(1)</script> | y"
MATH_LABEL = r"tau $\tau_{0.7$"
SPLIT = "val\n\\input{/etc/hostname}"  # a split name that would leave a LaTeX % comment
CATEGORY = r"$\undefinedmacro$ <script>alert(2)</script>"
ANSWER = r"Yes, roughly $\frac{1}{2$ of it"


@pytest.fixture
def hostile(tmp_path, run_fake):
    """Run dirs a (plain) and b (model text with TeX, HTML and a line break in its records)."""
    run_fake(tmp_path / "a", n=3)
    run_fake(tmp_path / "b", n=3)
    path = tmp_path / "b" / "episodes.jsonl"
    records = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    for r in records:
        r.update(split=SPLIT, object_category=CATEGORY, nq=1, rl=2)
        r["dialogue"] = [
            {"step": 10, "question": "Is it <b>this</b> one?", "answer": ANSWER, "tokens": 2, "error": None}
        ]
        r["candidates"][0]["description"] = "a cabinet\n\\input{x} | <img src=y>"
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return tmp_path


def _code(line: str) -> str:
    """A LaTeX line without its comment (from the first % not escaped as \\%)."""
    m = re.search(r"(?<!\\)%", line)
    return line if m is None else line[: m.start()]


def test_latex_tables_keep_every_string_in_its_cell_and_comments_on_their_line(hostile):
    files = write_report([hostile / "a", hostile / "b"], hostile / "rep", labels=[LABEL, "b"], maps=0)
    texs = [p for name, p in files.items() if name.endswith(".tex")]
    assert texs
    for path in texs:
        for line in path.read_text(encoding="utf-8").splitlines():
            assert not re.search(r"(?<!\\textbackslash\{\})\\input", _code(line)), (path.name, line)
            assert "\x1b" not in line and "\x07" not in line


def test_tables_md_holds_no_raw_html_no_pipe_and_no_line_break_from_records(hostile):
    write_report([hostile / "a", hostile / "b"], hostile / "rep", labels=[LABEL, "b"], maps=0)
    md = (hostile / "rep" / "tables.md").read_text(encoding="utf-8")
    assert "<script" not in md and "<img" not in md and "\x1b" not in md
    assert not any(line.startswith("\\input") for line in md.splitlines())
    cols = None
    for line in md.splitlines():
        if not line.startswith("|"):
            cols = None  # between tables
            continue
        n = len(re.findall(r"(?<!\\)\|", line))
        cols = n if cols is None else cols
        assert n == cols, line  # a label's "|" is escaped, not a new cell


def test_report_prints_its_tables_without_terminal_escape_sequences(hostile, capsys):
    code = main(
        [
            "report",
            str(hostile / "a"),
            str(hostile / "b"),
            "--labels",
            LABEL,
            "b",
            "--out",
            str(hostile / "r"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "\x1b" not in out and "\x07" not in out
    assert "pwned" in out  # the label is shown, as text


def test_index_html_escapes_model_text(hostile):
    write_report([hostile / "a", hostile / "b"], hostile / "rep", labels=[LABEL, "b"], maps=1)
    page = (hostile / "rep" / INDEX_FILE).read_text(encoding="utf-8")
    assert "<script>alert" not in page and "<img src=y>" not in page and "<b>this</b>" not in page
    assert "&lt;script&gt;alert(1)" in page and "&lt;script&gt;alert(2)" in page


def test_a_table_cell_reaches_html_as_its_own_text_escaped_once():
    table = Table(
        "T <i>", "Method", [Column("", "Split", "split", "text")], [("a | <b> & c", ["&amp; [l](u)"])]
    )
    out = markdown_table_html(table.to_markdown())
    assert "<h3>T &lt;i&gt;</h3>" in out
    assert '<td class="l">a | &lt;b&gt; &amp; c</td>' in out
    assert '<td class="">&amp;amp; [l](u)</td>' in out


def test_pictures_draw_model_text_literally(hostile, capsys):
    """TeX in a label, a category and an answer is drawn as typed: report exits 0 with index.html."""
    rep = hostile / "rep"
    code = main(
        [
            "report",
            str(hostile / "a"),
            str(hostile / "b"),
            "--labels",
            MATH_LABEL,
            "b",
            "--maps",
            "2",
            "--out",
            str(rep),
        ]
    )
    assert code == 0
    assert (rep / INDEX_FILE).is_file() and (rep / "termination_steps.png").is_file()
    assert len(list((rep / "maps").rglob("*.png"))) == 4


def test_target_stage_bars_draw_a_label_literally(tmp_path):
    from procompnav.eval.plots import plot_target_stages
    from procompnav.eval.tables import Run

    rec = {"split": "val_seen", "extra": {"pool_quality": {"trigger_step": 50, "target_stage": "in_pool"}}}
    out = plot_target_stages([Run(MATH_LABEL, "procompnav", [rec])], tmp_path / "t.png")
    assert out.is_file()


def test_the_escaping_examples_hold():
    failures, tried = doctest.testmod(untrusted, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert tried >= 6 and failures == 0


# -- links out of a run directory ---------------------------------------------------------------------


@pytest.fixture
def secret(tmp_path):
    path = tmp_path / "outside" / "shadow"
    path.parent.mkdir()
    path.write_bytes(b"TOP SECRET\n")
    return path


def _report_holds(rep, data: bytes) -> list[str]:
    return [str(p) for p in rep.rglob("*") if p.is_file() and data in p.read_bytes()]


def test_a_collage_linked_out_of_the_run_dir_is_skipped_with_a_warning(tmp_path, run_fake, secret, caplog):
    run_fake(tmp_path / "a", n=3)
    folder = tmp_path / "a" / "collages" / "ep001"
    folder.mkdir(parents=True)
    (folder / "candidate_2.png").symlink_to(secret)
    from PIL import Image

    Image.new("RGB", (8, 8), (200, 10, 10)).save(folder / "real.png")
    (folder / "candidate_1.png").symlink_to(folder / "real.png")  # a link inside the run dir is fine
    with caplog.at_level(logging.WARNING):
        write_report([tmp_path / "a"], tmp_path / "rep", maps=0)
    assert _report_holds(tmp_path / "rep", b"TOP SECRET") == []
    page = (tmp_path / "rep" / INDEX_FILE).read_text(encoding="utf-8")
    assert "candidate_2.png" not in page and "collages/procompnav/ep001/candidate_1.png" in page
    assert "outside the run directory" in caplog.text and "candidate_2.png" in caplog.text


def test_a_recording_linked_out_of_the_run_dir_is_not_named(tmp_path, run_fake, secret, caplog):
    run_fake(tmp_path / "a", n=2)
    (tmp_path / "a" / "recordings").mkdir()
    (tmp_path / "a" / "recordings" / "ep000.rrd").symlink_to(secret)
    with caplog.at_level(logging.WARNING):
        write_report([tmp_path / "a"], tmp_path / "rep", maps=0)
    page = (tmp_path / "rep" / INDEX_FILE).read_text(encoding="utf-8")
    assert str(secret) not in page and "procompnav view" not in page
    assert "outside the run directory" in caplog.text


def test_a_config_linked_out_of_the_run_dir_is_not_read(tmp_path, run_fake, caplog):
    run_fake(tmp_path / "a", n=2)
    outside = tmp_path / "elsewhere.yaml"
    outside.write_text("eval:\n  maps_limit: 0\n", encoding="utf-8")
    (tmp_path / "a" / "config.yaml").unlink()
    (tmp_path / "a" / "config.yaml").symlink_to(outside)
    with caplog.at_level(logging.WARNING):
        write_report([tmp_path / "a"], tmp_path / "rep")  # maps: each run's saved maps_limit
    assert len(list((tmp_path / "rep" / "maps").rglob("*.png"))) == 2  # the default, not the outside 0
    assert "outside the run directory" in caplog.text


def test_records_linked_out_of_the_run_dir_are_refused(tmp_path, run_fake):
    run_fake(tmp_path / "a", n=2)
    records = tmp_path / "a" / "episodes.jsonl"
    moved = tmp_path / "elsewhere.jsonl"
    records.rename(moved)
    records.symlink_to(moved)
    with pytest.raises(EvaluationError, match="outside the run directory"):
        write_report([tmp_path / "a"], tmp_path / "rep", maps=0)
    assert main(["report", str(tmp_path / "a"), "--out", str(tmp_path / "rep2")]) == 2


def test_a_run_dir_given_as_a_link_is_read(tmp_path, run_fake):
    run_fake(tmp_path / "a", n=2)
    (tmp_path / "link").symlink_to(tmp_path / "a")
    files = write_report([tmp_path / "link"], tmp_path / "rep", maps=0)
    assert files[INDEX_FILE].is_file()
