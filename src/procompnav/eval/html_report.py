"""``index.html``: the report as one browsable page, plain files, no server, no network.

The page holds the tables, the plots and one row per episode of every run (sortable by any
column: success, split, termination, ...; ``index.html#sort=termination`` or
``#sort=success:desc`` opens it sorted; filterable by text); each episode opens to its map,
dialogue, RCJ rounds, candidates (with their collages where the run wrote them), trajectory
(inline SVG, drawn from the record) and, where the run recorded one, its Rerun recording.
Everything is inline (CSS, JS, SVG) or a relative link to a file in the report folder, so the
folder can be copied and opened offline; no CDN, no fonts, no external script.

The script marks ``<body data-js="ok">`` once it has run (``<html data-js-error>`` on a
script error), so a headless browser can check that the page rendered.
"""

from __future__ import annotations

import html
import re
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.agents.record import round_answer
from procompnav.eval.metrics import aggregate
from procompnav.eval.tables import Run, Table
from procompnav.eval.untrusted import inside, markdown_plain, warn_outside

__all__ = ["INDEX_FILE", "episode_anchor", "markdown_table_html", "write_html_report"]

INDEX_FILE = "index.html"

_CSS = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222;max-width:1400px}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:center}
th{background:#f3f3f3}td.l,th.l{text-align:left}
#episodes th{cursor:pointer;user-select:none}#episodes th.asc:after{content:" \\25B2"}
#episodes th.desc:after{content:" \\25BC"}
tr.ok td.s{background:#d9f2d9}tr.fail td.s{background:#f8d7d7}tr.err td.s{background:#f2c46d}
.plots img{max-width:48%;margin-right:1%}details{margin:.4em 0 .8em 0}
details>summary{cursor:pointer;font-weight:600}.ep{display:flex;flex-wrap:wrap;gap:1em}
.ep img.map{max-width:720px;width:100%}pre{background:#f7f7f7;padding:.5em;white-space:pre-wrap;max-width:640px}
.coll img{height:120px;margin:2px;border:1px solid #ccc}svg{background:#fafafa;border:1px solid #ddd}
code{background:#f1f1f1;padding:0 3px}.muted{color:#777}
"""

# Sorting (numbers by value, text alphabetically), a text filter and the row count; no library.
_JS = """
(function(){
  var table=document.getElementById('episodes');
  var body=table.tBodies[0];
  function key(row,i){var c=row.cells[i];var v=c.getAttribute('data-v');return v===null?c.textContent:v;}
  function cmp(a,b){var x=parseFloat(a),y=parseFloat(b);
    if(!isNaN(x)&&!isNaN(y)&&String(x)===a.trim()&&String(y)===b.trim()){return x-y;}
    return a.localeCompare(b);}
  var heads=table.tHead.rows[0].cells;
  Array.prototype.forEach.call(heads,function(th,i){
    th.addEventListener('click',function(){
      var asc=!th.classList.contains('asc');
      Array.prototype.forEach.call(heads,function(h){h.classList.remove('asc','desc');});
      th.classList.add(asc?'asc':'desc');
      var rows=Array.prototype.slice.call(body.rows);
      rows.sort(function(a,b){var r=cmp(key(a,i),key(b,i));return asc?r:-r;});
      rows.forEach(function(r){body.appendChild(r);});
    });
  });
  // index.html#sort=COLUMN or #sort=COLUMN:desc opens sorted (a link to share, and for tests)
  var m=/sort=([^:&]+)(:desc)?/.exec(decodeURIComponent(location.hash));
  if(m){Array.prototype.forEach.call(heads,function(th){
    if(th.textContent===m[1]){th.click();if(m[2]){th.click();}}});}
  // index.html#<episode anchor> (the episode links) opens that episode's details
  function openTarget(){var id=decodeURIComponent(location.hash.slice(1));
    var el=id&&document.getElementById(id);
    if(el&&el.tagName==='DETAILS'){el.open=true;el.scrollIntoView();}}
  window.addEventListener('hashchange',openTarget);
  openTarget();
  var filter=document.getElementById('filter');
  var count=document.getElementById('count');
  function apply(){var q=filter.value.toLowerCase();var n=0;
    Array.prototype.forEach.call(body.rows,function(r){
      var show=!q||r.textContent.toLowerCase().indexOf(q)>=0;r.style.display=show?'':'none';if(show){n++;}});
    count.textContent=n+' of '+body.rows.length+' episodes shown';}
  filter.addEventListener('input',apply);
  apply();
  document.body.setAttribute('data-episodes',String(body.rows.length));
  document.body.setAttribute('data-js','ok');
})();
"""

_ERROR_JS = (
    "window.addEventListener('error',function(e){document.documentElement.setAttribute('data-js-error',"
    "String(e.message));});"
)


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "run"


def episode_anchor(label: str, episode_id: str) -> str:
    """The HTML id of an episode's section: ``ep-<run label>-<episode id>`` (path-safe)."""
    return f"ep-{_slug(label)}-{_slug(episode_id)}"


def markdown_table_html(markdown: str) -> str:
    """A table rendered by :meth:`Table.to_markdown` as HTML (title, header, rows).

    Each cell's text (:func:`~procompnav.eval.untrusted.markdown_plain`) is escaped once, for HTML.
    """
    lines = [ln for ln in markdown.strip().splitlines() if ln.strip()]
    title = markdown_plain(lines[0].strip("* ")) if lines and lines[0].startswith("**") else ""
    rows = [ln.strip().strip("|").split(" | ") for ln in lines if ln.lstrip().startswith("|")]
    rows = [
        [markdown_plain(c.strip()) for c in r]  # the cell's text (an escaped | is part of it)
        for r in rows
        if not re.fullmatch(r"[:\-| ]+", "|".join(r))
    ]
    if not rows:
        return f"<pre>{_e(markdown)}</pre>"
    out = [f"<h3>{_e(title)}</h3>" if title else "", "<table><thead><tr>"]
    out += [f'<th class="{"l" if i == 0 else ""}">{_e(c)}</th>' for i, c in enumerate(rows[0])]
    out.append("</tr></thead><tbody>")
    for r in rows[1:]:
        out.append(
            "<tr>"
            + "".join(f'<td class="{"l" if i == 0 else ""}">{_e(c)}</td>' for i, c in enumerate(r))
            + "</tr>"
        )
    out.append("</tbody></table>")
    return "".join(out)


def _trajectory_svg(record: dict[str, Any], size: int = 320) -> str:
    """The trajectory, start, goal, view points and candidates of a record as inline SVG (y up)."""
    info = record.get("episode_info") or {}
    traj = np.asarray(record.get("trajectory") or [], dtype=float).reshape(-1, 3)[:, :2]
    pts = [traj]
    cands = [c for c in record.get("candidates") or [] if c.get("position")]
    extra = [info.get("start_position"), info.get("goal_position"), *[c["position"] for c in cands]]
    extra += list(info.get("view_points") or [])
    pts += [np.asarray(p, dtype=float)[:2].reshape(1, 2) for p in extra if p]
    allp = np.concatenate(pts, axis=0) if any(len(p) for p in pts) else np.zeros((1, 2))
    lo, hi = allp.min(axis=0) - 0.75, allp.max(axis=0) + 0.75
    span = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-3))
    k = (size - 1) / span

    def px(x: float, y: float) -> str:
        return f"{(x - lo[0]) * k:.1f},{(hi[1] - y) * k:.1f}"

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" viewBox="0 0 {size} {size}">'
    ]
    for vp in info.get("view_points") or []:
        x, y = px(vp[0], vp[1]).split(",")
        parts.append(f'<circle cx="{x}" cy="{y}" r="1.5" fill="#2ca02c" opacity="0.5"/>')
    if len(traj) > 1:
        parts.append(
            '<polyline fill="none" stroke="#1f77b4" stroke-width="1.5" points="'
            + " ".join(px(x, y) for x, y in traj)
            + '"/>'
        )
    if info.get("start_position"):
        x, y = px(*info["start_position"][:2]).split(",")
        parts.append(
            f'<rect x="{float(x) - 4}" y="{float(y) - 4}" width="8" height="8" fill="#000"><title>start</title></rect>'
        )
    if info.get("goal_position"):
        x, y = px(*info["goal_position"][:2]).split(",")
        parts.append(
            f'<circle cx="{x}" cy="{y}" r="6" fill="#2ca02c" stroke="#000"><title>goal</title></circle>'
        )
    sel = record.get("selected_candidate")
    for c in cands:
        color = "#2ca02c" if c.get("is_target") else ("#d62728" if c.get("id") == sel else "#7f7f7f")
        x, y = px(c["position"][0], c["position"][1]).split(",")
        parts.append(
            f'<circle cx="{x}" cy="{y}" r="7" fill="none" stroke="{color}" stroke-width="2">'
            f"<title>candidate {_e(c.get('id'))}: {_e(c.get('description') or '')}</title></circle>"
            f'<text x="{float(x) + 8}" y="{float(y) - 6}" font-size="10">{_e(c.get("id"))}</text>'
        )
    if len(traj):
        x, y = px(*traj[-1]).split(",")
        parts.append(f'<circle cx="{x}" cy="{y}" r="4" fill="#1f77b4"><title>end</title></circle>')
    parts.append("</svg>")
    return "".join(parts)


def _dialogue_html(record: dict[str, Any]) -> str:
    turns = record.get("dialogue") or []
    if not turns:
        return '<p class="muted">No questions asked.</p>'
    lines = []
    for t in turns:
        q = " ".join(str(t.get("question", "")).split())
        lines.append(f"[step {t.get('step', '?')}] Q: {q}")
        err = f"  (error: {t['error']})" if t.get("error") else ""
        lines.append(f"    A: {t.get('answer', '')}{err}")
    return f"<pre>{_e(chr(10).join(lines))}</pre>"


def _rounds_html(record: dict[str, Any]) -> str:
    rounds = [r for r in record.get("rounds") or [] if "core" in r or "remainder" in r]
    if not rounds:
        return ""
    out = [
        "<table><thead><tr><th>run</th><th>step</th><th>pool</th><th>G<sub>c</sub></th><th>G<sub>r</sub></th>"
        '<th class="l">attribute</th><th>answer</th><th>U<sub>t+1</sub></th></tr></thead><tbody>'
    ]
    for r in rounds:
        answer = (round_answer(record, r) or {}).get("answer")  # layout 2: read from the dialogue
        g_c = r.get("refined_core") or r.get("core") or []
        g_r = r.get("refined_remainder") or r.get("remainder") or []
        out.append(
            "<tr>"
            + "".join(
                f"<td>{_e(v)}</td>"
                for v in (
                    r.get("run", ""),
                    r.get("step", ""),
                    list(r.get("pool") or []),
                    list(g_c),
                    list(g_r),
                )
            )
            + f'<td class="l">{_e(r.get("chosen_attribute") or "")}</td><td>{_e(answer or "")}</td>'
            + f"<td>{_e(list(r.get('pruned_pool') or []))}</td></tr>"
        )
    out.append("</tbody></table>")
    return "".join(out)


def _candidates_html(record: dict[str, Any], collages: dict[int, str]) -> str:
    cands = record.get("candidates") or []
    if not cands:
        return '<p class="muted">No candidates.</p>'
    sel = record.get("selected_candidate")
    out = [
        "<table><thead><tr><th>id</th><th>role</th><th>first seen</th><th>views</th>"
        '<th class="l">description</th><th>collage</th></tr></thead><tbody>'
    ]
    for c in cands:
        role = "target" if c.get("is_target") else ("distractor" if c.get("is_distractor") else "other")
        if c.get("id") == sel:
            role += ", chosen"
        img = collages.get(int(c.get("id", -1)))
        cell = f'<a href="{_e(img)}"><img src="{_e(img)}" loading="lazy" alt="collage"></a>' if img else "-"
        out.append(
            f"<tr><td>{_e(c.get('id'))}</td><td>{_e(role)}</td><td>{_e(c.get('first_seen_step', ''))}</td>"
            f'<td>{_e(c.get("views", ""))}</td><td class="l">{_e(c.get("description") or "")}</td>'
            f'<td class="coll">{cell}</td></tr>'
        )
    out.append("</tbody></table>")
    return "".join(out)


def _safe_episode(episode_id: str) -> str:
    """The folder name the agents use for an episode's collages (``agents.base._safe``)."""
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in episode_id) or "episode"


def _copy_collages(run: Run, record: dict[str, Any], out: Path) -> dict[int, str]:
    """Copy the run's collages of this episode into the report; candidate id -> relative path.

    A collage that is a link out of its run directory is skipped with a warning.
    """
    found: dict[int, str] = {}
    ep = _safe_episode(str(record.get("episode_id", "")))
    for d in run.dirs:
        folder = Path(d) / "collages" / ep
        for png in sorted(folder.glob("candidate_*.png")) if folder.is_dir() else []:
            m = re.fullmatch(r"candidate_(\d+)\.png", png.name)
            if not m or int(m.group(1)) in found:
                continue
            if not inside(d, png):
                warn_outside(d, png)
                continue
            rel = Path("collages") / _slug(run.label) / ep / png.name
            (out / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(png, out / rel)
            found[int(m.group(1))] = rel.as_posix()
    return found


def _recording(run: Run, record: dict[str, Any]) -> Path | None:
    from procompnav.eval.recording import recording_name

    for d in run.dirs:
        path = Path(d) / "recordings" / recording_name(str(record.get("episode_id", "")))
        if path.is_file():
            if inside(d, path):
                return path
            warn_outside(d, path)
    return None


def _row(run: Run, rec: dict[str, Any]) -> str:
    ok = bool(rec.get("success"))
    cls = "err" if rec.get("error") else ("ok" if ok else "fail")
    anchor = episode_anchor(run.label, str(rec.get("episode_id")))
    spl = float(rec.get("spl") or 0.0)
    cells = [
        f'<td class="l">{_e(run.label)}</td>',
        f'<td class="l"><a href="#{anchor}">{_e(rec.get("episode_id"))}</a></td>',
        f"<td>{_e(rec.get('split', ''))}</td>",
        f'<td class="l">{_e(rec.get("object_category", ""))}</td>',
        f'<td class="s" data-v="{int(ok)}">{"yes" if ok else "no"}</td>',
        f'<td data-v="{spl:.4f}">{spl:.2f}</td>',
        f"<td>{_e(rec.get('steps', 0))}</td>",
        f"<td>{_e(rec.get('nq', 0))}</td>",
        f"<td>{_e(rec.get('rl', 0))}</td>",
        f"<td>{_e(rec.get('pool_size', 0))}</td>",
        f"<td>{_e(rec.get('termination', ''))}</td>",
    ]
    return f'<tr class="{cls}" data-episode="{_e(rec.get("episode_id"))}">' + "".join(cells) + "</tr>"


def _episode_section(run: Run, rec: dict[str, Any], out: Path, files: dict[str, Path]) -> str:
    ep = str(rec.get("episode_id"))
    anchor = episode_anchor(run.label, ep)
    map_name = f"maps/{_slug(run.label)}/{_slug(ep)}.png"
    outcome = "success" if rec.get("success") else ("error" if rec.get("error") else "failure")
    parts = [
        f'<details id="{anchor}"><summary>{_e(run.label)} / {_e(ep)}: find the '
        f"{_e(rec.get('object_category', ''))} ({outcome}, {_e(rec.get('termination', ''))}, "
        f"{_e(rec.get('steps', 0))} steps, NQ {_e(rec.get('nq', 0))})</summary>",
        '<div class="ep">',
    ]
    if map_name in files:
        parts.append(
            f'<div><a href="{map_name}"><img class="map" src="{map_name}" loading="lazy" alt="map"></a></div>'
        )
    parts.append(f"<div><b>Trajectory</b><br>{_trajectory_svg(rec)}</div>")
    parts.append(f"<div><b>Dialogue</b>{_dialogue_html(rec)}</div>")
    parts.append("</div>")
    rounds = _rounds_html(rec)
    if rounds:
        parts.append(f"<b>RCJ rounds</b>{rounds}")
    parts.append(f"<b>Candidates</b>{_candidates_html(rec, _copy_collages(run, rec, out))}")
    rrd = _recording(run, rec)
    if rrd is not None:
        parts.append(f"<p>Recording: <code>procompnav view {_e(rrd.resolve())}</code></p>")
    if rec.get("error"):
        parts.append(f"<pre>{_e(str(rec['error'])[:4000])}</pre>")
    parts.append("</details>")
    return "".join(parts)


def write_html_report(
    out_dir: str | Path, runs: Sequence[Run], tables: dict[str, Table], files: dict[str, Path]
) -> Path:
    """Write ``index.html`` into the report folder (after its tables, plots and maps).

    Args:
        out_dir: the report folder (holds the plots and ``maps/`` that ``files`` names).
        runs: the report's runs; every episode record of each is listed.
        tables: the report's tables by file stem.
        files: the files written so far, by name relative to ``out_dir`` (plots, maps).

    Returns:
        The path of ``index.html``.
    """
    out = Path(out_dir)
    body = [
        "<h1>ProCompNav evaluation report</h1>",
        '<p><a href="#tables">Tables</a> · <a href="#plots">Plots</a> · <a href="#list">Episodes</a> · '
        '<a href="#details">Episode details</a></p><ul>',
    ]
    for run in runs:
        m = aggregate(run.records)
        body.append(
            f"<li><b>{_e(run.label)}</b> ({_e(run.agent)}): {m['episodes']} episodes, SR "
            f"{100 * m['sr']:.1f}, SPL {100 * m['spl']:.1f}, NQ {m['nq']:.2f}, RL {m['rl']:.1f}, "
            f"{m['errors']} errored; from {_e(', '.join(run.dirs))}</li>"
        )
    body.append('</ul><h2 id="tables">Tables</h2>')
    body += [markdown_table_html(t.to_markdown()) for t in tables.values()]
    plots = [name for name in ("termination_steps.png", "sr_vs_rl.png", "target_stages.png") if name in files]
    if plots:
        body.append('<h2 id="plots">Plots</h2><div class="plots">')
        body += [f'<a href="{p}"><img src="{p}" alt="{p}"></a>' for p in plots]
        body.append("</div>")
    n = sum(len(r.records) for r in runs)
    body.append(
        f'<h2 id="list">Episodes ({n})</h2><p>Click a column to sort; filter: <input id="filter" '
        'placeholder="e.g. val_seen, max_steps"> <span id="count"></span></p>'
    )
    heads = ["run", "episode", "split", "query", "success", "SPL", "steps", "NQ", "RL", "pool", "termination"]
    body.append(
        '<table id="episodes"><thead><tr>' + "".join(f"<th>{h}</th>" for h in heads) + "</tr></thead><tbody>"
    )
    body += [_row(run, rec) for run in runs for rec in run.records]
    body.append('</tbody></table><h2 id="details">Episode details</h2>')
    body += [_episode_section(run, rec, out, files) for run in runs for rec in run.records]
    page = (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>ProCompNav report</title><style>{_CSS}</style><script>{_ERROR_JS}</script></head>"
        f"<body>{''.join(body)}<script>{_JS}</script></body></html>"
    )
    path = out / INDEX_FILE
    path.write_text(page, encoding="utf-8")
    return path
