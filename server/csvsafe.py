"""Writing CSV that a spreadsheet cannot run: OWASP's rule against CSV (formula) injection, for every CSV jitterlab
writes.

A text cell that begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return is a formula to Excel,
LibreOffice and Google Sheets; a Prolific id such as ``=HYPERLINK(...)`` would run when a researcher opens the
export. OWASP's fix is to prefix such a cell with a single quote, which spreadsheets show as text. The quote is
also put before a cell that already begins with one, so :func:`restore` undoes the rule exactly and a CSV read
back gives the original values. Numbers and booleans are never changed (``-1.5`` stays a number).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Mapping, Sequence

# https://owasp.org/www-community/attacks/CSV_Injection, plus the quote itself (so that the rule can be undone).
TRIGGERS = ("=", "+", "-", "@", "\t", "\r", "'")


def neutralise(value: object) -> object:
    """``value`` as a CSV cell: a text that starts with a trigger gets a leading ``'``; anything else as it is."""
    if isinstance(value, str) and value.startswith(TRIGGERS):
        return "'" + value
    return value


def restore(text: str) -> str:
    """The original text of a cell written by :func:`write_csv` (the inverse of :func:`neutralise`)."""
    return text[1:] if text.startswith("'") and text[1:].startswith(TRIGGERS) else text


def write_csv(columns: Sequence[str], rows: Iterable[Mapping[str, object]]) -> str:
    """``rows`` as CSV text (RFC 4180) with a header of ``columns``; None is an empty cell, every text cell is
    neutralised."""
    buf = io.StringIO()
    # RFC 4180 line ends (CRLF): the csv module then also quotes a cell holding a bare carriage return.
    writer = csv.writer(buf, lineterminator="\r\n")
    writer.writerow([neutralise(c) for c in columns])
    for row in rows:
        writer.writerow(["" if row.get(c) is None else neutralise(row[c]) for c in columns])
    return buf.getvalue()
