"""MkDocs hook: every top-level page of ``docs/`` is in the navigation, even one added without editing
``mkdocs.yml``.

A Markdown file directly in ``docs/`` that the ``nav`` of ``mkdocs.yml`` does not name is appended to
its "User guide" section (titled by its first ``# heading``), so a new page is never left out of the
site; pages in sub-folders (the gallery, the API reference) must be listed (``validation:
omitted_files: warn`` still reports them, which ``--strict`` turns into an error).
"""

from __future__ import annotations

from pathlib import Path

SECTION = "User guide"


def _named(nav) -> set[str]:
    out: set[str] = set()
    if isinstance(nav, str):
        out.add(nav)
    elif isinstance(nav, dict):
        for v in nav.values():
            out |= _named(v)
    elif isinstance(nav, list):
        for v in nav:
            out |= _named(v)
    return out


def _title(path: Path) -> str:
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    return path.stem.replace("_", " ")


def on_config(config, **kwargs):
    """Append the unlisted top-level pages to the "User guide" section of the nav."""
    nav = config.get("nav")
    if not nav:
        return config
    named = _named(nav)
    missing = [p for p in sorted(Path(config["docs_dir"]).glob("*.md")) if p.name not in named]
    if not missing:
        return config
    section = next((item[SECTION] for item in nav if isinstance(item, dict) and SECTION in item), None)
    if section is None:
        section = []
        nav.append({SECTION: section})
    for p in missing:
        section.append({_title(p): p.name})
    return config
