"""A report as a list of blocks, written as Markdown (figures as files beside it) and as one
self-contained HTML page (figures embedded as base64 PNG, no external resource).

Workflow::

    from petalsim.report.document import Document
    doc = Document("Title")
    doc.heading("Section").para("Text with `code`.").table(["a", "b"], [["1", "2"]])
    doc.figure("figures/fig10.png", "Caption")
    doc.write(folder)                    # folder/report.md and folder/report.html

The HTML page marks each figure ``<img class="figure">`` and sets ``data-figures-loaded="n/m"`` on
its ``<body>`` once the page has loaded (an image counts when the browser decoded it), so a
headless browser's DOM dump tells whether every figure rendered.
"""
from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Document"]


@dataclass
class Document:
    title: str
    blocks: list = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> "Document":
        self.blocks.append(("heading", level, text))
        return self

    def para(self, text: str) -> "Document":
        self.blocks.append(("para", text))
        return self

    def bullets(self, items) -> "Document":
        self.blocks.append(("bullets", list(items)))
        return self

    def table(self, header, rows, id: str | None = None) -> "Document":
        self.blocks.append(("table", list(header), [list(map(str, r)) for r in rows], id))
        return self

    def figure(self, path, caption: str) -> "Document":
        """A PNG figure; ``path`` relative to the report's folder."""
        self.blocks.append(("figure", str(path), caption))
        return self

    def code(self, text: str, summary: str | None = None) -> "Document":
        """A preformatted block (in HTML folded under ``summary`` when given)."""
        self.blocks.append(("code", text, summary))
        return self

    # ------------------------------------------------------------------ Markdown
    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            kind = b[0]
            if kind == "heading":
                out += ["#" * b[1] + " " + b[2], ""]
            elif kind == "para":
                out += [b[1], ""]
            elif kind == "bullets":
                out += [f"- {item}" for item in b[1]] + [""]
            elif kind == "table":
                _, header, rows, _ = b
                out.append("| " + " | ".join(header) + " |")
                out.append("| " + " | ".join("---" for _ in header) + " |")
                out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows]
                out.append("")
            elif kind == "figure":
                out += [f"![{b[2]}]({b[1]})", "", f"*{b[2]}*", ""]
            elif kind == "code":
                if b[2]:
                    out.append(f"{b[2]}:")
                out += ["```", b[1].rstrip(), "```", ""]
        return "\n".join(out)

    # ------------------------------------------------------------------ HTML
    def html(self, folder) -> str:
        folder = Path(folder)
        body = [f"<h1>{_inline(self.title)}</h1>"]
        for b in self.blocks:
            kind = b[0]
            if kind == "heading":
                body.append(f"<h{b[1]}>{_inline(b[2])}</h{b[1]}>")
            elif kind == "para":
                body.append(f"<p>{_inline(b[1])}</p>")
            elif kind == "bullets":
                body.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in b[1]) + "</ul>")
            elif kind == "table":
                _, header, rows, tid = b
                attr = f' id="{html.escape(tid)}"' if tid else ""
                head = "".join(f"<th>{_inline(h)}</th>" for h in header)
                trs = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows)
                body.append(f"<table{attr}><thead><tr>{head}</tr></thead><tbody>{trs}</tbody></table>")
            elif kind == "figure":
                data = base64.b64encode((folder / b[1]).read_bytes()).decode("ascii")
                cap = _inline(b[2])
                body.append(f'<figure><img class="figure" alt="{html.escape(b[2])}" '
                            f'src="data:image/png;base64,{data}"><figcaption>{cap}</figcaption></figure>')
            elif kind == "code":
                pre = f"<pre>{html.escape(b[1].rstrip())}</pre>"
                body.append(f"<details><summary>{_inline(b[2])}</summary>{pre}</details>" if b[2] else pre)
        return _PAGE.format(title=html.escape(self.title), body="\n".join(body))

    def write(self, folder, stem: str = "report") -> tuple[Path, Path]:
        """``folder/<stem>.md`` and ``folder/<stem>.html``; returns both paths."""
        folder = Path(folder)
        md, page = folder / f"{stem}.md", folder / f"{stem}.html"
        text = self.html(folder)                  # reads the figures first: fails before writing
        md.write_text(self.markdown(), encoding="utf-8")
        page.write_text(text, encoding="utf-8")
        return md, page


def _inline(text: str) -> str:
    """Escape, then `code` -> <code> and **bold** -> <strong> (the Markdown the report uses)."""
    t = html.escape(text, quote=False)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", t)


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; line-height: 1.45; }}
table {{ border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }}
th, td {{ border: 1px solid #bbb; padding: 0.3em 0.5em; vertical-align: top; text-align: left; }}
th {{ background: #eee; }}
figure {{ margin: 1.5em 0; }} img.figure {{ max-width: 100%; }}
figcaption {{ font-style: italic; font-size: 0.9em; }}
pre {{ background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }}
code {{ background: #f2f2f2; padding: 0 0.2em; }}
</style></head>
<body data-figures-loaded="pending">
{body}
<script>
window.addEventListener("load", function () {{
  var imgs = document.querySelectorAll("img.figure"), ok = 0;
  imgs.forEach(function (im) {{ if (im.complete && im.naturalWidth > 0) ok++; }});
  document.body.setAttribute("data-figures-loaded", ok + "/" + imgs.length);
}});
</script>
</body></html>
"""
