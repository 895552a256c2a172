"""Lay the stage results out: one Markdown document (``report.md``) and the same content as one
self-contained HTML page (``index.html``: CSS inline, figures as base64 data URIs, a table of
contents; no server, no internet).

Each stage contributes the ``report.md`` its study wrote, with its headings moved one level down
under the stage heading and its relative links pointed at where the report put the files
(``figures/<section>-<stage>/``, ``data/<section>-<stage>/``, ``sections/<section>-<stage>/``).
Figures the study wrote but did not reference are appended, so that every figure is on the page.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from .paper import verdict_text

FIGURE_SUFFIXES = (".png", ".svg", ".jpg", ".jpeg", ".gif")
DATA_SUFFIXES = (".csv", ".npz", ".npy", ".json", ".yaml", ".yml", ".xml", ".urdf")
_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".gif": "image/gif"}

CSS = """
:root { --fg: #1d232a; --muted: #5b6672; --line: #d8dde3; --ok: #1f7a3a; --bad: #b3261e; --bg-bad: #fdecea;
        --accent: #2457a6; --code: #f3f5f7; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); font: 16px/1.55 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
nav#toc { position: fixed; top: 0; left: 0; bottom: 0; width: 270px; overflow-y: auto; padding: 1.2em 1em;
          border-right: 1px solid var(--line); background: #fafbfc; font-size: 14px; }
nav#toc ul { list-style: none; padding-left: 0.9em; margin: 0.2em 0; }
nav#toc > ul { padding-left: 0; }
nav#toc a { color: var(--fg); text-decoration: none; }
nav#toc a:hover { color: var(--accent); text-decoration: underline; }
main { margin-left: 290px; max-width: 1100px; padding: 1.5em 2em 4em; }
h1 { font-size: 1.9em; margin-top: 0; } h2 { border-bottom: 2px solid var(--line); padding-bottom: 0.2em; margin-top: 2.2em; }
h3 { margin-top: 1.8em; } h4 { margin-top: 1.4em; }
a { color: var(--accent); }
img { max-width: 100%; height: auto; border: 1px solid var(--line); border-radius: 4px; margin: 0.4em 0; }
#key_figures + p img { width: 32%; margin-right: 0.6%; vertical-align: top; }
#paper_comparison + p + table { font-size: 13px; } small { color: var(--muted); }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 14px; width: 100%; }
td { overflow-wrap: break-word; }
th, td { border: 1px solid var(--line); padding: 0.3em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f2f5; }
code { background: var(--code); padding: 0.05em 0.3em; border-radius: 3px; font-size: 0.92em; }
pre { background: var(--code); padding: 0.8em; overflow-x: auto; border-radius: 4px; }
.stage { border-left: 4px solid var(--line); padding: 0.1em 0 0.4em 1em; margin: 1.5em 0; }
.stage.ok { border-left-color: var(--ok); }
.stage.failed { border-left-color: var(--bad); background: var(--bg-bad); }
.badge { display: inline-block; font-size: 12px; padding: 0.05em 0.5em; border-radius: 9px; color: #fff; }
.badge.ok { background: var(--ok); } .badge.failed { background: var(--bad); }
.muted { color: var(--muted); font-size: 14px; }
.verdict-agrees { color: var(--ok); } .verdict-differs { color: var(--bad); font-weight: 600; }
@media (max-width: 900px) { nav#toc { position: static; width: auto; border-right: 0; } main { margin-left: 0; } }
"""


def stage_dir_name(section: str, name: str) -> str:
    """The folder name of a stage in the report (``section-name``)."""
    return f"{section}-{name}"


def placement(section: str, name: str, rel: str) -> str:
    """Where the report puts a stage file (relative to the report folder)."""
    d = stage_dir_name(section, name)
    suffix = Path(rel).suffix.lower()
    if suffix in FIGURE_SUFFIXES:
        return f"figures/{d}/{rel}"
    if suffix in DATA_SUFFIXES:
        return f"data/{d}/{rel}"
    return f"sections/{d}/{rel}"


def slug(text: str) -> str:
    """GitHub-style heading anchor."""
    s = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return s.replace(" ", "-")


_LINK = re.compile(r"(!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\()([^)\s]+)((?:\s+\"[^\"]*\")?\))")
_SRC = re.compile(r"""((?:src|href)=["'])([^"']+)(["'])""")


def rewrite_links(md: str, mapping: dict[str, str]) -> tuple[str, set[str]]:
    """Point relative links of ``md`` that name a stage file at its place in the report.
    Returns the new text and the set of stage files referenced."""
    used: set[str] = set()

    def fix(target: str) -> str:
        t = target[2:] if target.startswith("./") else target
        if t in mapping:
            used.add(t)
            return mapping[t]
        return target

    md = _LINK.sub(lambda m: m.group(1) + fix(m.group(2)) + m.group(3), md)
    md = _SRC.sub(lambda m: m.group(1) + fix(m.group(2)) + m.group(3), md)
    return md, used


def shift_headings(md: str, by: int = 1) -> str:
    """Move every ATX heading ``by`` levels down (outside fenced code blocks)."""
    out, fenced = [], False
    for line in md.splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
        if not fenced and re.match(r"#{1,6} ", line):
            level = len(line) - len(line.lstrip("#"))
            line = "#" * min(6, level + by) + line[level:]
        out.append(line)
    return "\n".join(out)


def split_first_heading(md: str) -> tuple[str | None, str]:
    """(text of the first heading if the document starts with one, the rest)."""
    lines = md.strip("\n").splitlines()
    if lines and re.match(r"#{1,6} ", lines[0]):
        return lines[0].lstrip("#").strip(), "\n".join(lines[1:])
    return None, "\n".join(lines)


def stage_markdown(rec: dict, study_md: str | None, mapping: dict[str, str]) -> tuple[str, str]:
    """(heading text, Markdown body) of one stage in the report."""
    title = rec["title"]
    status = rec["status"]
    meta = f"stage `{rec['section']}/{rec['name']}`"
    if status == "ok":
        meta += f", {rec['elapsed_s']:.1f} s" + (" (from the cache)" if rec.get("cached") else "")
    body: list[str] = []
    heading = title
    if status != "ok":
        meta += " (the failure is from the cache)" if rec.get("cached") else ""
        body += [f"*{meta}*", "", f"**Failed:** `` {rec['error']} ``", ""]
        tb = [f for f in rec.get("files", []) if f.endswith("traceback.txt")]
        if tb:
            body += [f"[Traceback]({tb[0]})", ""]
        return heading, "\n".join(body)
    text, used = rewrite_links(study_md or "", mapping)
    first, rest = split_first_heading(text)
    if first:
        meta += f"; the study's heading: {first}"
    body += [f"*{meta}*", "", shift_headings(rest, 1).strip(), ""]
    extra = [f for f in sorted(mapping) if Path(f).suffix.lower() in FIGURE_SUFFIXES and f not in used]
    if extra:
        body += ["Further figures of this stage:", ""]
        body += [f"![{Path(f).stem}]({mapping[f]})\n" for f in extra]
    # the study's data files; not its output marker (a dot file that records the command line)
    files = [f for f in sorted(mapping) if not mapping[f].startswith("figures/") and f != "report.md" and f not in used
             and not Path(f).name.startswith(".")]
    if files:
        body += ["Files: " + ", ".join(f"[{f}]({mapping[f]})" for f in files), ""]
    return heading, "\n".join(body)


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    esc = lambda c: str(c).replace("|", "/").replace("\n", " ")  # noqa: E731
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]


def paper_table_markdown(rows: list[dict]) -> str:
    """The paper-vs-ours table as Markdown rows (quantity with its note, paper, where and the paper's robot, kind,
    ours, verdict with its reason)."""
    out = [
        "Every number the paper states about the robot, beside ours. *Where*: the paper's section and the set its "
        "number is about (Sec. VII's workspace study, `paper_workspace`, or the prototype of Sec. IX-XI); ours are of "
        "this report's set. *Input*: a number we take from the paper; *result*: computed by a study of this report; "
        "*model*, *context*: shown, not graded.",
        "",
    ]
    table = []
    for r in rows:
        ours = r["ours_text"] + (f" {r['unit']}" if r["ours"] is not None and r["unit"] else "")
        if r["ours"] is None:
            ours += f" ({r['reason']})" if r.get("reason") else ""
        quantity = r["quantity"] + (f" <br><small>{r['note']}</small>" if r.get("note") else "")
        where = r["where"] + ("" if r["paper_robot"] in ("-", "") else f"; {r['paper_robot']}")
        table.append([quantity, r["paper"], where, r["kind"], ours, verdict_text(r)])
    out += _md_table(["quantity", "paper", "where", "kind", "ours", "verdict"], table)
    return "\n".join(out) + "\n"


#: The figures shown under the headline table, when their stage ran: (section, stage, file, caption).
KEY_FIGURES = (
    ("workspace", "translational", "fig3_layers.png", "Fig. 3: translational workspace"),
    ("workspace", "orientational", "fig4_orientational.png", "Fig. 4: orientational workspace"),
    ("workspace", "orientational", "fig5_zero_torsion.png", "Fig. 5: largest tilt at zero torsion"),
    ("singularity", "locus", "locus.png", "Fig. 7: set-two locus and the free box"),
    ("dynamics", "table", "fig1_perceived_mass.png", "perceived mass over a layer"),
    ("control", "interaction", "fig15_displacement.png", "Fig. 15: the simulated interaction"),
)


def key_figures_markdown(sections: list[dict]) -> str:
    """The key figures (:data:`KEY_FIGURES`) of the stages that ran, each linking to its stage, or "" for none."""
    where = {(st["section"], st["name"]): st for s in sections for st in s["stages"] if st.get("status") == "ok"}
    out = []
    for section, name, file, caption in KEY_FIGURES:
        st = where.get((section, name))
        target = (st or {}).get("mapping", {}).get(file)
        if target:
            out.append(f"[![{caption}]({target})](#{section}-{name})")
    return "\n".join(out) + "\n" if out else ""


def _when(iso: str) -> str:
    """``2026-12-21T18:01:05+00:00`` as ``2026-12-21 18:01 UTC`` (other text unchanged)."""
    m = re.match(r"(\d{4}-\d\d-\d\d)T(\d\d:\d\d)(?::\d\d(?:\.\d+)?)?\+00:00$", str(iso))
    return f"{m.group(1)} {m.group(2)} UTC" if m else str(iso)


def document(meta: dict, sections: list[dict], paper_rows: list[dict]) -> list[dict]:
    """The report as blocks: ``{"kind": "intro"|"section"|"stage"|"paper", ...}`` with Markdown text;
    both renderers walk the same list, so the two files carry the same content."""
    blocks = []
    ok = sum(1 for s in sections for st in s["stages"] if st["status"] == "ok")
    n = sum(len(s["stages"]) for s in sections)
    params_file = Path(str(meta["params_file"])).name  # the file's name: the builder's paths mean nothing to a reader
    intro = [
        f"Parameter set **{meta['params']}** (`{params_file}`), {meta['mode']} mode, sixplusthree "
        f"{meta['version']}; built in {meta['elapsed_s']:.0f} s on {_when(meta['generated'])}. "
        f"{ok} of {n} stages ran ({meta['n_cached']} from the cache); the table below gives every number the "
        "paper states beside ours, the sections follow, and the stages with their times close the page.",
        "",
    ]
    blocks.append({"kind": "intro", "title": meta["title"], "md": "\n".join(intro) + "\n"})
    blocks.append({"kind": "paper", "id": "paper_comparison", "title": "Paper vs ours", "md": paper_table_markdown(paper_rows)})
    key = key_figures_markdown(sections)
    if key:
        blocks.append({"kind": "paper", "id": "key_figures", "title": "Key figures", "md": key})
    for s in sections:
        blocks.append({"kind": "section", "id": s["key"], "title": s["title"], "md": s.get("intro", "")})
        for st in s["stages"]:
            blocks.append({"kind": "stage", "id": f"{st['section']}-{st['name']}", "status": st["status"],
                           "title": st["heading"], "md": st["md"]})
    status_rows = [[f"[{st['section']}/{st['name']}](#{st['section']}-{st['name']})", st["title"], st["status"],
                    f"{st['elapsed_s']:.1f} s" + (" (cached)" if st.get("cached") else ""), st.get("error") or ""]
                   for s in sections for st in s["stages"]]
    stages_md = ["A failed stage is shown with its error where its section would be; the others still run.", ""]
    stages_md += _md_table(["stage", "what", "status", "time", "error"], status_rows)
    blocks.append({"kind": "paper", "id": "stages", "title": "Stages", "md": "\n".join(stages_md) + "\n"})
    return blocks


def to_markdown(blocks: list[dict]) -> str:
    """The report's blocks as one Markdown document."""
    out = []
    toc = ["## Contents", ""]
    for b in blocks:
        if b["kind"] in ("section", "paper"):
            toc.append(f"- [{b['title']}](#{slug(b['title'])})")
        elif b["kind"] == "stage":
            toc.append(f"  - [{b['title']}](#{b['id']})")
    toc_done = False
    for b in blocks:
        if b["kind"] == "section" and not toc_done:  # the contents follow the results (the headline table first)
            out += ["\n".join(toc), ""]
            toc_done = True
        if b["kind"] == "intro":
            out += [f"# {b['title']}", "", b["md"]]
        elif b["kind"] in ("section", "paper"):
            out += [f"## {b['title']}", "", b["md"], ""]
        else:
            out += [f'<a id="{b["id"]}"></a>', "", f"### {b['title']}", "", b["md"], ""]
    return re.sub(r"\n{3,}", "\n\n", "\n".join(out)).strip() + "\n"


def _markdown_html(md: str) -> str:
    import markdown

    return markdown.markdown(md, extensions=["tables", "fenced_code", "sane_lists"], output_format="html")


def _embed_images(page: str, root: Path) -> str:
    """Replace ``src="figures/..."`` by data URIs of the files under ``root``."""

    def sub(m):
        src = html.unescape(m.group(2))
        p = root / src
        suffix = p.suffix.lower()
        if suffix in _MIME and p.is_file() and not src.startswith(("http:", "https:", "data:", "/")):
            data = base64.b64encode(p.read_bytes()).decode()
            return f'{m.group(1)}data:{_MIME[suffix]};base64,{data}{m.group(3)}'
        return m.group(0)

    return re.sub(r"""(<img[^>]*?\ssrc=")([^"]+)(")""", sub, page)


def to_html(blocks: list[dict], root: Path) -> str:
    """The page; figures under ``root`` (the staging report folder) are embedded."""
    title = next((b["title"] for b in blocks if b["kind"] == "intro"), "Report")
    toc, body = [], []
    open_section = False
    toc.append("<ul>")
    for b in blocks:
        t = html.escape(b["title"])
        if b["kind"] == "intro":
            body.append(f"<h1>{t}</h1>\n{_markdown_html(b['md'])}")
        elif b["kind"] in ("section", "paper"):
            if open_section:
                toc.append("</ul></li>")
            toc.append(f'<li><a href="#{b["id"]}">{t}</a><ul>')
            open_section = True
            body.append(f'<h2 id="{b["id"]}">{t}</h2>\n{_markdown_html(b["md"])}')
        else:
            cls = "ok" if b["status"] == "ok" else "failed"
            mark = "" if b["status"] == "ok" else ' <span class="badge failed">failed</span>'
            toc.append(f'<li><a href="#{b["id"]}">{t}</a>{mark}</li>')
            body.append(f'<section class="stage {cls}" id="{b["id"]}">\n<h3>{t}{mark}</h3>\n{_markdown_html(b["md"])}\n</section>')
    if open_section:
        toc.append("</ul></li>")
    toc.append("</ul>")
    page = (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
        f"<nav id=\"toc\"><strong>Contents</strong>\n{''.join(toc)}</nav>\n<main>\n" + "\n".join(body) + "\n</main>\n</body>\n</html>\n"
    )
    page = page.replace("<td>agrees", '<td class="verdict-agrees">agrees').replace("<td>differs", '<td class="verdict-differs">differs')
    page = page.replace("<td>failed</td>", '<td><span class="badge failed">failed</span></td>')
    page = page.replace("<td>ok</td>", '<td><span class="badge ok">ok</span></td>')
    return _embed_images(page, root)
