"""The ``.sp`` text as terms: the tokenizer, the parser (facts of terms, with an explicit stack), the
reserved words, and how names are quoted. The format and its names: :mod:`sp.formats.kr`."""

from __future__ import annotations

import bisect
import math
import re
from dataclasses import dataclass

import numpy as np

from ... import model as m
from ...errors import SceneError
from ...mesh import MAX_CSG_DEPTH

__all__ = ["Term", "Fact", "Source", "Parser", "quote", "check_nesting", "RESERVED", "BOOLEANS", "PRIMS",
           "CURVES", "NOT_NUMBERS", "ATOM", "MAX_TERM_DEPTH"]

#: Terms (compound terms and lists) nest at most this deep: a Boolean tree written inline at the
#: deepest that sp meshes, and room for the primitive inside it.
MAX_TERM_DEPTH = MAX_CSG_DEPTH + 64

_TOKEN = re.compile(
    r"""
    (?P<ws>[ \t\r\f\v]+)
  | (?P<nl>\n)
  | (?P<comment>%[^\n]*)
  | (?P<num>(?:[0-9]+(?:\.[0-9]+)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[a-z][A-Za-z0-9_]*)
  | (?P<qname>'(?:[^'\\\n]|\\[^\n])*')
  | (?P<punct>[()\[\],.\-])
    """,
    re.VERBOSE,
)
_QUOTED_OR_COMMENT = re.compile(r"%[^\n]*|'(?:[^'\\\n]|\\[^\n])*'")
_ESCAPE = re.compile(r"\\(u[0-9A-Fa-f]{4}|.)")
_ESCAPES = {"\\": "\\", "'": "'", "n": "\n", "t": "\t", "r": "\r"}

BOOLEANS = {"union": m.Union, "intersection": m.Intersection, "difference": m.Difference}
PRIMS = {"lexsolid", "revsolid", "block", "wedge", "cylinder", "cone", "sphere", "torus", "ellipsoid"}
CURVES = {"polygon", "circarc", "conicarc", "composite"}
#: Atoms that people write for numbers that .sp does not have.
NOT_NUMBERS = {"nan", "inf", "infinity"}
RESERVED = (set(BOOLEANS) | PRIMS | CURVES | {
    "partlist", "units", "line", "start", "end", "center", "radius", "normal", "type", "coefficients",
    "locus", "attributes", "envelope", "ellipse", "parabola", "hyperbola", "size", "corner", "xaxis",
    "zaxis", "topx", "height", "axis", "topradius", "major", "minor", "lengths"})

ATOM = re.compile(r"[a-z][A-Za-z0-9_]*\Z")


# ------------------------------------------------------------------------------------------- terms


class Term:
    """A parsed term: ``kind`` is 'term' (functor with args), 'atom', 'num' or 'list'."""

    __slots__ = ("kind", "value", "args", "line", "col")

    def __init__(self, kind, value, args, line, col):
        self.kind, self.value, self.args, self.line, self.col = kind, value, args, line, col

    def describe(self) -> str:
        if self.kind == "term":
            return f"{self.value}(...)"
        if self.kind == "atom":
            return f"name '{self.value}'"
        if self.kind == "num":
            return "a number"
        return "a list"


@dataclass
class Fact:
    name: str
    args: list
    line: int
    col: int
    kind: str = ""  # 'line', 'curve', 'solid', 'partlist', 'units'
    quoted: bool = False  # its name was written in quotes: a name, never a keyword


class Source:
    def __init__(self, text: str, path: str):
        self.text = text
        self.path = path
        self.line_starts = [0] + [i + 1 for i, ch in enumerate(text) if ch == "\n"] if len(text) < 4096 else None
        if self.line_starts is None:
            starts = [0]
            find = text.find
            i = find("\n")
            while i >= 0:
                starts.append(i + 1)
                i = find("\n", i + 1)
            self.line_starts = starts

    def where(self, pos: int) -> tuple[int, int]:
        i = bisect.bisect_right(self.line_starts, pos) - 1
        return i + 1, pos - self.line_starts[i] + 1

    def error(self, msg: str, line: int | None, col: int | None, fact: str | None = None) -> SceneError:
        return SceneError(msg, path=self.path, line=line, column=col, entity=fact)


def _tokens(src: Source):
    """Yield (kind, value, line, col); kind is 'num', 'name', a punctuation character, or 'eof'."""
    text = src.text
    pos = 0
    n = len(text)
    match = _TOKEN.match
    line = 1
    line_start = 0
    while pos < n:
        mt = match(text, pos)
        if mt is None:
            ch = text[pos]
            col = pos - line_start + 1
            if ch.isupper() or ch == "_":
                raise src.error(f"names start with a lowercase letter, not {ch!r}", line, col)
            if ch == "+":
                raise src.error("unexpected '+': numbers have no plus sign (write 1.5, not +1.5)", line, col)
            if ch == "'":
                raise src.error("a quoted name is not closed on its line (names in quotes end with ')",
                                line, col)
            if ch.isalpha():
                raise src.error(f"unexpected {ch!r}", line, col)
            raise src.error(f"unexpected character {ch!r}", line, col)
        kind = mt.lastgroup
        end = mt.end()
        if kind == "nl":
            line += 1
            line_start = end
        elif kind in ("ws", "comment"):
            pass
        elif kind == "num":
            # a number must not run straight into a name (1.0E+01x, 1.0D0)
            if end < n and (text[end].isalnum() or text[end] == "_"):
                stop = end
                while stop < n and (text[stop].isalnum() or text[stop] in "_.+-"):
                    stop += 1
                hint = " (exponents are written with E: 1.0E0)" if text[end] in "Dd" else ""
                raise src.error(f"bad number {text[pos:stop]!r}{hint}", line, pos - line_start + 1)
            yield ("num", text[pos:end], line, pos - line_start + 1)
        elif kind == "name":
            yield ("name", text[pos:end], line, pos - line_start + 1)
        elif kind == "qname":
            if end - pos == 2:
                raise src.error("an empty quoted name ('')", line, pos - line_start + 1)
            yield ("qname", _unquote(src, text[pos + 1:end - 1], line, pos - line_start + 1), line,
                   pos - line_start + 1)
        else:
            yield (text[pos], text[pos], line, pos - line_start + 1)
        pos = end
    yield ("eof", "", line, pos - line_start + 1)


def _unquote(src: Source, body: str, line: int, col: int) -> str:
    """The name a quoted name stands for (see the module's notes on names)."""
    if "\\" not in body:
        return body

    def one(mt):
        e = mt.group(1)
        if e in _ESCAPES:
            return _ESCAPES[e]
        if len(e) == 5:
            return chr(int(e[1:], 16))
        raise src.error(f"unknown escape '\\{e}' in a quoted name (use \\\\, \\', \\n, \\t, \\r or "
                        "\\uXXXX)", line, col)

    return _ESCAPE.sub(one, body)


def quote(name: str) -> str:
    """A name as ``.sp`` text: plain where it is a plain name and no reserved word, else quoted."""
    if ATOM.match(name) and name not in RESERVED and name not in ("partlist", "units"):
        return name
    out = []
    for ch in name:
        if ch == "\\":
            out.append("\\\\")
        elif ch == "'":
            out.append("\\'")
        elif ch in "\n\t\r":
            out.append({"\n": "\\n", "\t": "\\t", "\r": "\\r"}[ch])
        elif ord(ch) < 32 or 0x7f <= ord(ch) < 0xa0 or ord(ch) in (0x2028, 0x2029, 0x85):
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return "'" + "".join(out) + "'"


class Parser:
    def __init__(self, src: Source):
        self.src = src
        self.toks = _tokens(src)
        self.fact: str | None = None
        self.at_head = False  # the next primary is a fact's head (the one place for a quoted functor)
        self.prev: tuple | None = None
        self.tok = next(self.toks)

    def advance(self):
        t = self.tok
        self.prev = t
        self.tok = next(self.toks)
        return t

    def err(self, msg, tok=None):
        t = tok or self.tok
        return self.src.error(msg, t[2], t[3], self.fact)

    def expect(self, kind, what=None):
        if self.tok[0] != kind:
            got = "end of file" if self.tok[0] == "eof" else repr(self.tok[1])
            raise self.err(f"expected {what or repr(kind)}, got {got}")
        return self.advance()

    def number(self, tok, negative=False) -> Term:
        try:
            v = float(tok[1])
        except ValueError:  # pragma: no cover - the regex only admits valid floats
            raise self.err(f"bad number {tok[1]!r}", tok)
        if not math.isfinite(v):
            raise self.err(f"number {tok[1]!r} is out of range", tok)
        if negative:
            v = -v
        return Term("num", v, None, tok[2], tok[3])

    def primary(self):
        """A number, an atom, or the opening of a compound term or list (returned as a frame)."""
        t = self.tok
        if t[0] == "num":
            self.advance()
            return self.number(t)
        if t[0] == "-":
            self.advance()
            if self.tok[0] == "num":
                return self.number(self.advance(), negative=True)
            if self.tok[0] == "(":
                self.advance()
                neg = False
                if self.tok[0] == "-":
                    self.advance()
                    neg = True
                num = self.expect("num", "a number after '-('")
                self.expect(")", "')' closing '-('")
                return self.number(num, negative=not neg)
            raise self.err("expected a number after '-'")
        if t[0] == "qname":
            self.advance()
            if self.tok[0] == "(":
                if not self.at_head:
                    raise self.err(f"a quoted name ({quote(t[1])}) names a fact or refers to one; it "
                                   "cannot be a solid, curve or field", t)
                self.at_head = False
                self.advance()
                return Term("term", t[1], [], t[2], t[3])
            return Term("atom", t[1], None, t[2], t[3])
        if t[0] == "name":
            self.at_head = False
            self.advance()
            if self.tok[0] == "(":
                self.advance()
                return Term("term", t[1], [], t[2], t[3])
            return Term("atom", t[1], None, t[2], t[3])
        if t[0] == "[":
            self.advance()
            return Term("list", None, [], t[2], t[3])
        got = "end of file" if t[0] == "eof" else repr(t[1])
        raise self.err(f"expected a term, got {got}")

    def term(self) -> Term:
        """A term, parsed with an explicit stack (arbitrarily deep nesting)."""
        stack: list[Term] = []
        while True:
            v = self.primary()
            if v.kind in ("term", "list") and not v.args:
                closer = ")" if v.kind == "term" else "]"
                if self.tok[0] == closer:  # f() or []
                    self.advance()
                    if v.kind == "term":
                        raise self.err(f"'{v.value}()' needs arguments", (None, None, v.line, v.col))
                else:
                    if len(stack) >= MAX_TERM_DEPTH:
                        raise self.err(f"terms nested more than {MAX_TERM_DEPTH} deep (sp reads Boolean "
                                       f"trees up to {MAX_CSG_DEPTH} deep)", (None, None, v.line, v.col))
                    stack.append(v)
                    continue
            while True:
                if not stack:
                    return v
                top = stack[-1]
                top.args.append(v)
                closer = ")" if top.kind == "term" else "]"
                if self.tok[0] == ",":
                    self.advance()
                    break
                if self.tok[0] == closer:
                    self.advance()
                    v = stack.pop()
                    continue
                got = "end of file" if self.tok[0] == "eof" else repr(self.tok[1])
                raise self.err(f"expected ',' or '{closer}', got {got}")

    def facts(self) -> list[Fact]:
        try:
            return self._facts()
        except SceneError as e:
            # a lexical error (raised by the tokenizer, which knows no facts) inside a fact names it
            if e.entity is None and self.fact is not None:
                raise SceneError(e.message, path=e.path, line=e.line, column=e.column,
                                 entity=self.fact) from None
            raise

    def _facts(self) -> list[Fact]:
        out = []
        while self.tok[0] != "eof":
            self.fact = None
            t = self.tok
            if t[0] not in ("name", "qname"):
                got = repr(t[1])
                raise self.err(f"expected the name of a fact, got {got}")
            self.fact = t[1]
            self.at_head = True
            head = self.term()
            self.at_head = False
            if head.kind != "term":
                raise self.src.error(f"fact '{head.value}' needs arguments: {head.value}(...).",
                                     head.line, head.col, head.value)
            if self.tok[0] != ".":
                got = "end of file" if self.tok[0] == "eof" else repr(self.tok[1])
                # the full stop is missing right after the fact's last token, not where the next
                # token happens to be (often the next line)
                p = self.prev
                raise self.src.error(f"expected '.' at the end of the fact, got {got}",
                                     p[2], p[3] + len(p[1]), self.fact)
            self.fact = None  # the token after the full stop belongs to the next fact
            self.advance()
            out.append(Fact(head.value, head.args, head.line, head.col, quoted=t[0] == "qname"))
        return out


def check_nesting(src: Source) -> None:
    """Refuse text whose brackets nest deeper than :data:`MAX_TERM_DEPTH` before parsing it: a
    vectorised count of ``(``/``[`` minus ``)``/``]`` (comments blanked), so that a file nested
    100,000 deep is refused in a fraction of a second, not after tokenizing everything up to the
    point where the parser would find it."""
    text = src.text
    if text.count("(") + text.count("[") <= MAX_TERM_DEPTH:
        return
    if "%" in text or "'" in text:  # brackets in comments and quoted names do not nest
        text = _QUOTED_OR_COMMENT.sub(lambda mt: " " * len(mt.group()), text)
    raw = text.encode("utf-8")
    b = np.frombuffer(raw, dtype=np.uint8)
    step = (b == 40).view(np.int8) + (b == 91).view(np.int8) - (b == 41).view(np.int8) - (b == 93).view(np.int8)
    depth = np.cumsum(step, dtype=np.int32)
    over = np.argmax(depth > MAX_TERM_DEPTH)
    if depth[over] > MAX_TERM_DEPTH:
        line, col = src.where(len(raw[:over].decode("utf-8")))
        raise src.error(f"terms nested more than {MAX_TERM_DEPTH} deep (sp reads Boolean trees up to "
                        f"{MAX_CSG_DEPTH} deep)", line, col)

