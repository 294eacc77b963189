"""A scripted participant plays a 3-episode study in headless Chromium (Selenium with Debian's chromium-driver).

The real agent plays ``prochouse:val_seen?n=3`` with the offline models in the server, a
``procompnav study`` process of its own; the page is driven with real key presses and clicks. Skipped when Chromium, chromedriver or Selenium is
missing (``bash scripts/setup test`` installs them).
"""

import json
import shutil
import time

import pytest

from procompnav.eval.records import read_records
from procompnav.eval.report import load_runs
from procompnav.study.journal import AnswerJournal

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,900",
)


def _tool(*names):
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture
def browser(tmp_path):
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (the dev extra)")
    from selenium.webdriver.chrome.service import Service

    chromium = _tool("chromium", "chromium-browser", "google-chrome")
    driver_path = _tool("chromedriver")
    if chromium is None or driver_path is None:
        pytest.skip(
            "no Chromium or chromedriver: apt-get install chromium chromium-driver (scripts/setup test)"
        )
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path / 'chromium-profile'}")
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _wait(driver, condition, timeout=180.0):
    """Poll ``condition(driver)`` until it is truthy (the agent needs seconds per episode)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition(driver)
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(
        f"timed out; the page is in phase {driver.execute_script('return document.body.dataset.phase')}"
    )


def _phase(driver):
    return driver.execute_script("return [document.body.dataset.phase, document.body.dataset.qid]")


def _settled(driver):
    """(phase, qid) once the page shows a question, a result or the end; else None."""
    phase, qid = _phase(driver)
    return (phase, qid) if phase in ("result", "done") or (phase == "question" and qid) else None


def _press(driver, *keys):
    from selenium.webdriver.common.action_chains import ActionChains

    chain = ActionChains(driver)
    for key in keys:
        chain.send_keys(key)
    chain.perform()


@pytest.mark.slow
def test_a_scripted_participant_completes_three_episodes(browser, cli_study, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    (tmp_path / "consent.md").write_text("I agree that my answers are recorded.")
    (tmp_path / "protocol.yaml").write_text("target: both\nconsent_file: consent.md\n")
    out = tmp_path / "study"
    started = time.perf_counter()
    study = cli_study(
        "--dataset", "prochouse:val_seen?n=3", "--protocol", tmp_path / "protocol.yaml",
        "--scenes-dir", tmp_path / "datasets", "--out", out,
    )  # fmt: skip
    try:
        assert study.url.startswith("http://127.0.0.1:")
        browser.get(study.url)
        _wait(browser, lambda d: _phase(d)[0] == "start")
        field = browser.find_element(By.ID, "participant")
        field.send_keys("P01", Keys.ENTER)
        _wait(browser, lambda d: _phase(d)[0] == "intro")
        assert "my answers are recorded" in browser.find_element(By.ID, "consent").text
        browser.find_element(By.ID, "agree").click()
        browser.find_element(By.ID, "begin").click()

        journal = AnswerJournal(out / "P01")
        shown, progress, results = [], [], []
        reloaded = None
        while True:
            phase, qid = _wait(browser, _settled)
            if phase == "done":
                break
            progress.append(browser.find_element(By.ID, "progress").text)
            if phase == "result":
                results.append(browser.find_element(By.ID, "result-line").text)
                browser.find_element(By.ID, "next").click()
                _wait(browser, lambda d: _phase(d)[0] != "result")
                continue
            n = len(journal.entries())
            shown.append(browser.find_element(By.ID, "question").text)
            if n == 0:  # keys other than y / n / d do nothing; the y after them is the answer
                _press(browser, "x", "q", "1", Keys.ENTER, Keys.SPACE, "y")
                expected = "yes"
            elif reloaded is None:  # a reload shows the same open question; the click answers it
                browser.refresh()
                _wait(browser, lambda d, qid=qid: _phase(d) == ["question", qid])
                reloaded = qid
                browser.find_element(By.ID, "no").click()
                expected = "no"
            else:
                key = "dny"[n % 3]
                _press(browser, key)
                expected = {"d": "dont_know", "n": "no", "y": "yes"}[key]
            _wait(browser, lambda d, qid=qid: _phase(d)[1] != qid)
            entries = journal.entries()
            assert len(entries) == n + 1 and entries[-1]["answer"] == expected
        elapsed = time.perf_counter() - started
    finally:
        code, _, err = study.stop()
    assert code == 0, err
    records = read_records(out / "P01")
    assert len(records) == 3 and len(results) == 3
    dialogue = [e for r in records for e in r["dialogue"]]
    entries = journal.entries()
    assert len(dialogue) == len(entries) == len(shown) >= 3
    assert [e["answer"] for e in entries][:2] == ["yes", "no"]
    assert [e["question"] for e in entries] == shown  # what the page showed is what was recorded
    for e in dialogue:
        assert e["participant"] == "P01" and e["response_s"] >= 0 and e["robot_s"] >= 0
        if e["dont_know"]:
            assert e["value"] is None and e["unanswerable"]
    served = [e["served"] for e in dialogue]
    assert served[:2] == [1, 2] and set(served[2:]) == {1}  # the reload served the second question again
    assert {p.split(" of ")[1] for p in progress} == {"3"} and progress[0] == "Episode 1 of 3"
    assert progress[-1] == "Episode 3 of 3"
    meta = json.loads((out / "P01" / "study.json").read_text())
    assert meta["consent"]["given"]
    (run,) = load_runs([out / "P01"])
    assert len(run.records) == 3
    print(f"3-episode scripted study: {elapsed:.1f} s, {len(dialogue)} answers")
