"""The column map of a LAMMPS ``dump local`` from the input script (or log) that wrote it.

A ``dump local`` header names its columns ``c_pl[2]``: which ``compute
pair/local`` keyword each column holds is written only in the input
script.  :func:`column_map_from_script` reads the script's ``variable``,
``compute``, ``uncompute``, ``pair_style``, ``dump``, ``undump``,
``dump_modify ... colname``, ``include`` and ``clear`` commands (``dump
local``, ``local/gz`` and ``local/zstd``; every other
line is skipped, so a LAMMPS log, which echoes each command, works too) and
derives the column mapping of :func:`granfabric.adapters.lammps.iter_frames`.

The input grammar followed (LAMMPS manual, "Parsing rules"): a line ending
in ``&`` continues on the next; ``#`` outside quotes starts a comment;
``$x`` and ``${name}`` are replaced by the variable's value (``index``,
``loop``, ``world``, ``universe``, ``uloop``: the first value; ``string``,
``getenv``, ``format``; ``equal``: the formula evaluated when it is plain
arithmetic of numbers and other such variables); ``$(expression)`` likewise;
text in quotes is not substituted.  An ``index``-like variable defined twice
keeps its first value, as LAMMPS does.  Wildcards in dump arguments
(``c_pl[*]``, ``c_pl[2*4]``) are expanded from the compute's value count.

What the keywords mean (LAMMPS documentation of ``compute pair/local`` and
``compute property/local``, and verified on the fixtures in
``reference_data/lammps`` for the granular styles):

* ``property/local`` ``patom1``/``patom2`` (or ``natom1``/``natom2``): the
  atom ids of the pair, ``id1`` and ``id2``;
* ``pair/local`` ``fx fy fz``: the force on atom 1 due to atom 2
  (``force_on="id1"``); for the granular styles ``gran/hooke``,
  ``gran/hooke/history`` and ``gran/hertz/history`` the *normal* part only
  (``force_normal``), their ``p1 p2 p3`` being the tangential part
  (``force_tangential``); for other pair styles the whole pair force
  (``force``);
* ``pair/local`` ``force``: the signed magnitude of the (normal) pair force,
  mapped to ``normal_force`` so that it is checked against the vectors.

Other keywords (``dist``, ``eng``, ``p4``, ...) are not needed and are left
out of the map.  What cannot be derived raises
:class:`~granfabric.errors.FormatError` naming the script and line.
"""

from __future__ import annotations

import ast
import operator
import os
import re
from collections.abc import Mapping, Sequence

from granfabric.errors import FormatError, OptionError

from ._text import read_lines

__all__ = ["GRANULAR_STYLES", "column_map_from_script", "local_dump_columns"]

#: Pair styles whose ``compute pair/local`` ``fx fy fz`` is the normal part of the force and ``p1 p2
#: p3`` the tangential part (accelerator suffixes such as ``/omp`` and ``/kk`` are stripped first).
GRANULAR_STYLES = ("gran/hooke", "gran/hooke/history", "gran/hertz/history")

_SUFFIXES = ("/omp", "/kk", "/gpu", "/intel", "/opt")
_INDEX_LIKE = ("index", "loop", "world", "universe", "uloop")
_PAIR_LOCAL_VALUES = re.compile(r"dist|eng|force|fx|fy|fz|dx|dy|dz|p[1-9][0-9]*")
_PROPERTY_LOCAL = re.compile(r"[npbadi](atom[1-4]|type[1-4]?)")
_COLUMN = re.compile(r"([cf])_([A-Za-z0-9_]+)(?:\[([0-9]*)(\*?)([0-9]*)\])?")
_VAR = re.compile(r"\$(?:\{([A-Za-z0-9_]+)\}|\(([^()]*)\)|([A-Za-z0-9_]))")
_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}


class _Unresolved(Exception):
    """A variable the parser cannot evaluate (only an error when its text is needed)."""


def _arith(text: str, lookup) -> float:
    """Plain arithmetic of numbers (``+ - * / ^``, parentheses, ``v_name``) or raise :class:`_Unresolved`."""
    src = re.sub(r"\bv_([A-Za-z0-9_]+)", lambda m: f"(__v_{m.group(1)})", text.replace("^", "**"))
    try:
        tree = ast.parse(src.strip(), mode="eval")
    except SyntaxError:
        raise _Unresolved(text) from None

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.Name) and node.id.startswith("__v_"):
            return float(_arith(lookup(node.id[4:]), lookup))
        raise _Unresolved(text)

    try:
        return ev(tree)
    except (ZeroDivisionError, OverflowError, RecursionError):
        raise _Unresolved(text) from None


def _number_text(v: float) -> str:
    return str(int(v)) if v == int(v) and abs(v) < 1e15 else repr(v)


class _Script:
    """The state of the commands read so far: variables, computes, the pair style and the local dumps."""

    def __init__(self, variables: Mapping[str, str] | None):
        self.fixed = dict(variables or {})  # -var on the command line: index style, first wins
        self.clear()

    def clear(self) -> None:
        self.vars: dict[str, tuple[str, str]] = {k: ("index", str(v)) for k, v in self.fixed.items()}
        self.computes: dict[str, tuple[str, list[str], str, int]] = {}  # id -> style, args, file, line
        self.pair_style: tuple[str, str, int] | None = None
        self.dumps: dict[str, dict] = {}  # open local dumps by id
        self.seen: list[dict] = []  # every dump local defined, in order

    # -------------------------------------------------------------- variables
    def value(self, name: str) -> str:
        if name not in self.vars:
            raise _Unresolved(name)
        style, text = self.vars[name]
        if style == "equal":
            return _number_text(_arith(text, self.value))
        return text

    def substitute(self, line: str) -> str:
        """``$x``, ``${name}`` and ``$(expr)`` outside quotes; unresolved ones stay as they are."""
        out, quote, i = [], None, 0
        while i < len(line):
            ch = line[i]
            if quote:
                out.append(ch)
                if ch == quote:
                    quote = None
                i += 1
                continue
            if ch in "'\"":
                quote = ch
                out.append(ch)
                i += 1
                continue
            m = _VAR.match(line, i) if ch == "$" else None
            if m is None:
                out.append(ch)
                i += 1
                continue
            name, expr, short = m.groups()
            try:
                if expr is not None:
                    text = _number_text(_arith(expr, self.value))
                else:
                    text = self.value(name or short)
            except _Unresolved:
                text = m.group(0)
            out.append(text)
            i = m.end()
        return "".join(out)

    def define(self, words: list[str]) -> None:
        if len(words) < 3:
            return
        name, style, args = words[1], words[2], words[3:]
        if style == "delete":
            self.vars.pop(name, None)
            return
        if style in _INDEX_LIKE:
            if name not in self.vars and args:
                self.vars[name] = ("index", "1" if style in ("loop", "uloop") else args[0])
        elif style in ("string", "equal", "format", "getenv"):
            if style == "getenv":
                val = os.environ.get(args[0], "") if args else ""
                self.vars[name] = ("string", val)
            elif style == "format" and len(args) == 2:
                try:
                    self.vars[name] = ("string", args[1] % float(self.value(args[0])))
                except (_Unresolved, TypeError, ValueError):
                    self.vars.pop(name, None)
            else:
                self.vars[name] = (style if style == "equal" else "string", " ".join(args))
        else:
            self.vars.pop(name, None)  # atom, vector, file, python, ...: not evaluated here


def _logical_lines(path: str, lines: list[str]):
    """(line number of the start, text) of each command: ``&`` continuations joined, comments cut."""
    buf, start = "", 0
    for k, raw in enumerate(lines, 1):
        text = raw.rstrip()
        if not buf:
            start = k
        if text.endswith("&"):
            buf += text[:-1] + " "
            continue
        buf += text
        yield start, _strip_comment(buf)
        buf = ""
    if buf:
        yield start, _strip_comment(buf)


def _strip_comment(line: str) -> str:
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


def _split(line: str) -> list[str]:
    """Words, with quoted words kept whole (quotes removed)."""
    return [a or b or c for a, b, c in re.findall(r'"([^"]*)"|\'([^\']*)\'|(\S+)', line)]


def _read(script: _Script, path: str, depth: int = 0) -> None:
    if depth > 20:
        raise FormatError("include nested more than 20 deep", path=path)
    for lineno, line in _logical_lines(path, read_lines(path)):
        words = line.split()
        if not words:
            continue
        cmd = words[0]
        if cmd not in ("variable", "compute", "uncompute", "pair_style", "dump", "undump", "dump_modify", "include"):
            if cmd == "clear":
                script.clear()
            continue
        words = _split(script.substitute(line))  # LAMMPS substitutes the whole line before the command runs
        if cmd == "variable":
            script.define(words)
        elif cmd == "compute" and len(words) >= 4:
            script.computes[words[1]] = (words[3], words[4:], path, lineno)
        elif cmd == "uncompute" and len(words) >= 2:
            script.computes.pop(words[1], None)
        elif cmd == "pair_style" and len(words) >= 2:
            style = words[1]
            for s in _SUFFIXES:
                style = style.removesuffix(s)
            script.pair_style = (style, path, lineno)
        elif cmd == "dump" and len(words) >= 4 and words[3] in ("local", "local/gz", "local/zstd"):
            d = {
                "id": words[1],
                "file": words[5] if len(words) > 5 else "",
                "args": words[6:],
                "path": path,
                "line": lineno,
                "computes": dict(script.computes),
                "pair_style": script.pair_style,
                "colname": {},
                "script": script,
            }
            script.dumps[words[1]] = d
            script.seen.append(d)
        elif cmd == "undump" and len(words) >= 2:
            script.dumps.pop(words[1], None)
        elif cmd == "dump_modify" and len(words) >= 2 and words[1] in script.dumps:
            rest = words[2:]
            for k, w in enumerate(rest[:-1]):
                if w == "colname":
                    if rest[k + 1] == "default":
                        script.dumps[words[1]]["colname"] = {}
                    elif k + 2 < len(rest):
                        script.dumps[words[1]]["colname"][rest[k + 1]] = rest[k + 2]
        elif cmd == "include" and len(words) >= 2:
            inc = words[1]
            if not os.path.isabs(inc):
                inc = os.path.join(os.path.dirname(path), inc)
            if os.path.exists(inc):
                _read(script, inc, depth + 1)


def _values(style: str, args: list[str]) -> list[str]:
    """The values a local compute produces, in order (its keywords such as ``cutoff radius`` left out)."""
    if style == "pair/local":
        out = []
        for a in args:
            if not _PAIR_LOCAL_VALUES.fullmatch(a):
                break
            out.append(a)
        return out
    if style == "property/local":
        out = []
        for a in args:
            if not _PROPERTY_LOCAL.fullmatch(a):
                break
            out.append(a)
        return out
    return []


def _cutoff(args: list[str]) -> str | None:
    for k, a in enumerate(args[:-1]):
        if a == "cutoff":
            return args[k + 1]
    return None


class _DumpView:
    """One ``dump local`` line resolved: its column names and what each one is."""

    def __init__(self, d: dict):
        self.d = d
        self.where = {"path": d["path"], "line": d["line"]}
        self.columns: list[str] = []
        self.meaning: dict[str, tuple[str, str, str]] = {}  # column -> (compute id, style, value)
        for arg in d["args"]:
            if arg == "index":
                self.columns.append(arg)
                continue
            m = _COLUMN.fullmatch(arg)
            if m is None:
                if "$" in arg:
                    raise FormatError(
                        f"dump {d['id']}: the argument {arg!r} holds a variable this reader cannot evaluate",
                        **self.where,
                    )
                self.columns.append(arg)
                continue
            kind, cid, lo, star, hi = m.groups()
            comp = (d["computes"].get(cid) or d["script"].computes.get(cid)) if kind == "c" else None
            vals = _values(comp[0], comp[1]) if comp else []
            bracketed = lo is not None
            if bracketed and not star and not lo:
                self.columns.append(arg)
                continue
            if star:
                if not vals:
                    raise FormatError(
                        f"dump {d['id']}: cannot expand {arg!r}: compute {cid} is not a pair/local or "
                        "property/local compute of this script",
                        **self.where,
                    )
                a, b = int(lo) if lo else 1, int(hi) if hi else len(vals)
                idx = list(range(a, b + 1))
                names = [f"{kind}_{cid}[{k}]" for k in idx]
            else:
                idx = [int(lo)] if lo else [1]
                names = [arg]
            for k, name in zip(idx, names, strict=True):
                self.columns.append(name)
                if comp and 1 <= k <= len(vals) and (len(vals) > 1) == bracketed:
                    self.meaning[name] = (cid, comp[0], vals[k - 1])
        # dump_modify colname renames a column by its 1-based number or its name
        ren = {}
        for key, new in d["colname"].items():
            if key.lstrip("-").isdigit():
                k = int(key)
                k = k - 1 if k > 0 else len(self.columns) + k
                if 0 <= k < len(self.columns):
                    ren[self.columns[k]] = new
            elif key in self.columns:
                ren[key] = new
        if ren:
            self.meaning = {ren.get(c, c): v for c, v in self.meaning.items()}
            self.columns = [ren.get(c, c) for c in self.columns]

    def describe(self) -> str:
        return f"{self.d['path']} line {self.d['line']}: dump {self.d['id']} local ... {' '.join(self.d['args'])}"

    def mapping(self) -> dict:
        """The column mapping of this dump, or FormatError naming what is missing."""
        d, where = self.d, self.where
        by_value: dict[str, list[tuple[str, str]]] = {}
        for col, (cid, _style, val) in self.meaning.items():
            by_value.setdefault(val, []).append((col, cid))
        out: dict = {}
        for key, names in (("id1", ("patom1", "natom1")), ("id2", ("patom2", "natom2"))):
            hit = [c for n in names for c, _ in by_value.get(n, [])]
            if not hit:
                raise FormatError(
                    f"dump {d['id']} writes no atom ids of the pair ({key}: compute property/local patom1 patom2 "
                    "in the dump); the contacts cannot be paired with the atoms",
                    **where,
                )
            out[key] = hit[0]
        fcols = [by_value.get(a, []) for a in ("fx", "fy", "fz")]
        if not all(fcols):
            missing = [a for a, c in zip(("fx", "fy", "fz"), fcols, strict=True) if not c]
            raise FormatError(
                f"dump {d['id']} writes no force vector (compute pair/local fx fy fz; missing "
                f"{' '.join(missing)}); the scalar force or dist alone cannot give the Love-Weber stress",
                **where,
            )
        fcid = fcols[0][0][1]
        ps = d["pair_style"] or d["script"].pair_style
        if ps is None:
            raise FormatError(
                f"dump {d['id']}: the script has no pair_style line, and what compute pair/local fx fy fz and pN "
                "mean depends on it (normal part only for the granular styles); pass the mapping yourself",
                **where,
            )
        style = ps[0]
        vec = tuple(c[0][0] for c in fcols)
        comp = d["computes"].get(fcid) or d["script"].computes.get(fcid)
        if style in GRANULAR_STYLES:
            out["force_normal"] = vec
            pcols = [[c for c, cid in by_value.get(p, []) if cid == fcid] for p in ("p1", "p2", "p3")]
            if not all(pcols):
                raise FormatError(
                    f"dump {d['id']} writes the normal part of the force only (compute pair/local fx fy fz of "
                    f"pair_style {style}, {ps[1]} line {ps[2]}); its tangential part is p1 p2 p3 of the same "
                    "compute, which the dump lacks: the stress would miss it. Pass the mapping yourself "
                    "(force_normal=...) to read the normal forces only",
                    **where,
                )
            out["force_tangential"] = tuple(c[0] for c in pcols)
            if comp is not None and _cutoff(comp[1]) != "radius":
                raise FormatError(
                    f"compute {fcid} pair/local has no 'cutoff radius' ({comp[2]} line {comp[3]}): its rows are "
                    "every pair within the pair cutoff, touching or not, so they are not the contacts (unless "
                    "each atom type has one radius). Pass the mapping yourself to take the rows as contacts: "
                    + repr(out | {"force_on": "id1"}),
                    **where,
                )
        elif style in ("granular", "hybrid", "hybrid/overlay", "hybrid/scaled") or style.startswith("gran"):
            raise FormatError(
                f"pair_style {style} ({ps[1]} line {ps[2]}): what compute pair/local fx fy fz and pN hold for "
                f"it is not recognised (recognised: {', '.join(GRANULAR_STYLES)}, or a non-granular style); pass "
                "the mapping yourself",
                **where,
            )
        else:
            out["force"] = vec
        out["force_on"] = "id1"
        scalar = [c for c, cid in by_value.get("force", []) if cid == fcid]
        if scalar:
            out["normal_force"] = scalar[0]
        return out


def local_dump_columns(path) -> list[str] | None:
    """The column names of a ``dump local`` file's first ``ITEM: ENTRIES`` header, or None if it has none.

    Reads the first lines only.
    """
    from ._text import open_binary

    with open_binary(os.fspath(path)) as fh:
        for _ in range(64):
            line = fh.readline(1 << 16)
            if not line:
                break
            if line.startswith(b"ITEM: ENTRIES"):
                return line.decode("ascii", "replace").split()[2:]
    return None


def column_map_from_script(
    script, columns: Sequence[str] | None = None, *, variables: Mapping[str, str] | None = None
) -> dict:
    """The column mapping of a ``dump local`` file from the LAMMPS input script (or log) that wrote it.

    Parameters
    ----------
    script : path-like
        The LAMMPS input script, or the log of its run (plain or compressed).
        ``include`` files are followed, relative to the script's folder.
    columns : sequence of str, optional
        The column names of the dump (its ``ITEM: ENTRIES`` header): the
        ``dump local`` line of the script that writes exactly these columns
        is used.  Without them every ``dump local`` of the script must give
        the same map.
    variables : mapping, optional
        Variables set on the command line (``-var name value``); they take
        precedence over the script's ``index`` definitions.

    Returns
    -------
    dict
        The mapping of :func:`granfabric.adapters.lammps.iter_frames`:
        ``id1``, ``id2``, ``force`` or ``force_normal`` + ``force_tangential``,
        ``force_on`` (``"id1"``), and ``normal_force`` when the dump holds
        ``compute pair/local force``.

    Raises
    ------
    FormatError
        Naming the script and line: no ``dump local`` (or none writing
        ``columns``), dumps that disagree, a dump without atom ids or force
        vectors, a granular dump without the tangential part or without
        ``cutoff radius``, an unrecognised pair style, a variable that cannot
        be evaluated where it is needed.
    OptionError
        ``columns`` that is not a sequence of strings.
    """
    path = os.fspath(script)
    if columns is not None and (isinstance(columns, str) or not all(isinstance(c, str) for c in columns)):
        raise OptionError("columns must be a sequence of column names", option="columns", value=columns)
    state = _Script(variables)
    _read(state, path)
    views = [_DumpView(d) for d in state.seen]
    if not views:
        raise FormatError(
            "no 'dump ID group local N file ...' line: the script writes no dump local to take the columns from",
            path=path,
        )
    if columns is not None:
        cols = list(columns)
        fit = [v for v in views if v.columns == cols]
        if not fit:
            listed = "; ".join(v.describe() for v in views)
            raise FormatError(
                f"no dump local of this script writes the columns {' '.join(cols)}; its dump local lines: {listed}",
                path=path,
            )
        views = fit
    maps = [v.mapping() for v in views]
    if any(m != maps[0] for m in maps[1:]):
        listed = "; ".join(v.describe() for v in views)
        raise FormatError(
            f"the script's dump local lines give different column maps ({listed}); give the dump's columns "
            "(columns=, or read the dump with columns_from=, which takes them from its header)",
            path=path,
        )
    return maps[0]
