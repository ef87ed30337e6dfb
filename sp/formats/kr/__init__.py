"""The ``.sp`` text: the seed's knowledge representation as Prolog-style facts.

Reading follows ``docs/sp-format.md`` (the shared design folder): facts ``name(arg, ...).``, ``%``
comments, the seed's number forms (``0.25E+01``, ``-(0.10E+01)``), references between facts,
``partlist``, ``units``, ``attributes(...)``, and ``envelope(...)`` (ignored). Every error is one
:class:`~sp.errors.SceneError` naming the file, line, column and fact.

sp extends the grammar, where IGES has entities the seed's grammar lacks, with these solids::

    block(size(x, y, z), corner(x, y, z), xaxis(x, y, z), zaxis(x, y, z))
    wedge(size(x, y, z), topx(t), corner(...), xaxis(...), zaxis(...))
    cylinder(height(h), radius(r), center(x, y, z), axis(x, y, z))
    cone(height(h), radius(r), topradius(r2), center(...), axis(...))
    sphere(radius(r), center(x, y, z))
    torus(major(r1), minor(r2), center(...), axis(...))
    ellipsoid(lengths(a, b, c), center(...), xaxis(...), zaxis(...))

Names. A name is written plain (``bolt_1``: a lowercase letter, then letters, digits and ``_``)
or quoted, between single quotes (``'Bolt M6'``, ``'block'``, ``'Part-1.2'``). A quoted name may
hold any character but a line break; inside it ``\\'`` stands for a quote, ``\\\\`` for a backslash,
``\\n``, ``\\t`` and ``\\r`` for those control characters and ``\\uXXXX`` (four hex digits) for
any other character. A quoted name is always a name, never a keyword: the reserved words (the
solids, curves and fields such as ``block``, ``union``, ``line``, ``center``) and ``partlist`` and
``units`` name a fact only when quoted (``'block'(union(a, b)).``), and a quoted name cannot be a
functor anywhere but at the head of a fact. The writer quotes exactly the names that need it, so
any part name from CAD (the model's names are any non-empty text) round-trips.

Geometric checks (lines that chain, planar polygons, zero lengths) use a tolerance of 1e-9 times
the model size: the largest coordinate or length in the file (attribute values, envelopes, conic
coefficients and angles do not count). An error about a curve that shows only in the plane a solid
gives it (a conic's end point off the curve) is reported where the curve is defined, naming the
solid.

Writing gives one fact per line in the seed's layout (the part, then its subparts, curves and lines,
depth-first); reading a written file and writing it again gives the same bytes.

Parsing, reference resolution and writing are iterative, so deep trees and long chains of
references never reach Python's recursion limit. A small file must not buy unbounded work, so the
reader states its limits and refuses what is beyond them with a SceneError naming the file and line:
terms nest at most :data:`MAX_TERM_DEPTH` deep; a part's Boolean operations nest at most
:data:`sp.mesh.MAX_CSG_DEPTH` (10,000) deep, counted through references; a part holds at most
:data:`sp.mesh.MAX_CSG_PRIMITIVES` (10,000) distinct primitives. A union or intersection that names
the same solid many times costs that solid once (they are idempotent).
"""

from __future__ import annotations

from pathlib import Path

from ... import model as m
from ...errors import SceneError
from .build import MAX_CURVE_DEPTH, Builder
from .syntax import MAX_TERM_DEPTH, RESERVED, Parser, Source, check_nesting, quote
from .writer import dumps, write

__all__ = ["read", "loads", "dumps", "write", "quote", "MAX_BYTES", "MAX_TERM_DEPTH", "MAX_CURVE_DEPTH",
           "RESERVED"]

#: Larger ``.sp`` files are refused with a clear error instead of exhausting memory.
MAX_BYTES = 64 * 1024 * 1024


def read(path) -> m.Assembly:
    """Read a ``.sp`` file."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError as e:
        raise SceneError(f"cannot read: {e.strerror}", path=str(path)) from None
    if size > MAX_BYTES:
        raise SceneError(f"file is {size / 2**20:.0f} MiB; .sp files are read up to "
                         f"{MAX_BYTES / 2**20:.0f} MiB", path=str(path))
    try:
        data = p.read_bytes()
    except OSError as e:
        raise SceneError(f"cannot read: {e.strerror}", path=str(path)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        src = Source(data[: e.start].decode("utf-8", "replace"), str(path))
        line, col = src.where(e.start)
        raise SceneError("not UTF-8 text", path=str(path), line=line, column=col) from None
    return loads(text, path=str(path))


def loads(text: str, path: str = "<string>") -> m.Assembly:
    """Read ``.sp`` text; ``path`` is used in error messages."""
    if len(text) > MAX_BYTES:
        raise SceneError(f"text is {len(text) / 2**20:.0f} MiB; .sp is read up to "
                         f"{MAX_BYTES / 2**20:.0f} MiB", path=path)
    if text.startswith("\ufeff"):  # a byte order mark some editors write: not part of the text
        text = text[1:]
    src = Source(text, path)
    check_nesting(src)
    parser = Parser(src)
    facts = parser.facts()
    return Builder(src, facts).assembly()

