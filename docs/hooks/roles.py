"""MkDocs hook: show the reST roles of the docstrings (``:func:`simulate```) as plain code.

The package's docstrings are written in the NumPy style with Sphinx roles (``:func:``, ``:class:``,
``:mod:``, ``:data:``, ``:meth:``, ``:attr:``, ``:exc:``); mkdocstrings renders the Markdown of a
docstring, in which such a role would show as ``:func:`` followed by the code. This hook drops the role
and keeps the code (a leading ``~`` or ``.`` of a short reference is dropped too), and turns the
reST literal-block marker ``::`` that ends a paragraph into a single colon.

Formulas such as ``c[…](ρ, T)`` (an operator applied to (ρ, T)) read as a Markdown link; they are
shown as written: escaped in the pages before Markdown, and put back as text in rendered docstrings.
"""

from __future__ import annotations

import re

_ROLES = "func|class|mod|data|meth|attr|exc|obj|const|ref|term"
_ROLE = re.compile(rf":(?:py:)?(?:{_ROLES}):<code>~?\.?([^<]*)</code>")
_LITERAL = re.compile(r"::</p>")
#: ``[x](y)`` whose target has a space or a comma: a formula, never a link
_FORMULA_MD = re.compile(r'\[([^\]\n]*)\]\(([^)\n"]*[ ,][^)\n"]*)\)')
_FORMULA_HTML = re.compile(r'<a href="([^"]*[ ,][^"]*)">([^<]*)</a>')


#: fenced code blocks and inline code, left as they are
_CODE = re.compile(r"^(```|~~~).*?^\1[^\n]*$|`[^`\n]*`", re.S | re.M)


def _escape_formulas(text: str) -> str:
    return _FORMULA_MD.sub(lambda m: f"[{m[1]}]&#40;{m[2]})", text)


def on_page_markdown(markdown: str, **kwargs) -> str:
    """Keep formula brackets of a page out of Markdown's link syntax, outside code (the page's text
    is unchanged)."""
    out, pos = [], 0
    for m in _CODE.finditer(markdown):
        out += [_escape_formulas(markdown[pos:m.start()]), m.group(0)]
        pos = m.end()
    out.append(_escape_formulas(markdown[pos:]))
    return "".join(out)


def on_page_content(html: str, **kwargs) -> str:
    """Rewrite the rendered HTML of every page (called by MkDocs after Markdown → HTML)."""
    html = _ROLE.sub(r"<code>\1</code>", html)
    html = _FORMULA_HTML.sub(r"[\2](\1)", html)
    return _LITERAL.sub(":</p>", html)
