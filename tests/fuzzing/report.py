"""The README's reliability table, generated from committed outputs of ``benchmarks/fuzz_readers.py``.

Each file under ``reference_data/fuzz/`` is the whole output of one run
(``--output``): its first line names the command, the second the number of
cases, the time, the workers and the machine load, then the outcome table.
:func:`readme_section` joins the tables of every file, in the order of their
names (a format in a later file replaces its row of an earlier one: a rerun
after a fix), into the text between the README's ``<!-- fuzz:begin``
and ``<!-- fuzz:end -->`` markers; ``benchmarks/update_readme_fuzz.py``
writes it and ``tests/test_fuzz_readers.py`` checks it, so no figure is
copied by hand.
"""

from __future__ import annotations

import pathlib
import re

from . import runner

FUZZ_DIR = "reference_data/fuzz"
BEGIN = f"<!-- fuzz:begin - generated from {FUZZ_DIR}/*.txt by benchmarks/update_readme_fuzz.py; do not edit -->"
END = "<!-- fuzz:end -->"
_RUN = re.compile(r"^(\d+) cases in (\d+) s \(([\d.]+) cases/s, (\d+) workers, load ([\d.]+) ([\d.]+) ([\d.]+)\)$")


def parse_run(text: str) -> dict:
    """Command, cases, seconds, workers, load and the table rows (format -> cells) of one run's output."""
    lines = text.splitlines()
    if not lines or not lines[0].startswith("$ python benchmarks/fuzz_readers.py"):
        raise ValueError("not an output of benchmarks/fuzz_readers.py --output (no command line first)")
    m = _RUN.match(lines[1])
    if m is None:
        raise ValueError(f"second line is not the run summary: {lines[1]!r}")
    head = [c.strip() for c in lines[3].strip("|").split("|")]
    rows = {}
    for ln in lines[5:]:
        if not ln.startswith("| "):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows[cells[0]] = dict(zip(head, cells, strict=True))
    return {
        "command": lines[0][2:],
        "cases": int(m[1]),
        "seconds": int(m[2]),
        "workers": int(m[4]),
        "load": (float(m[5]), float(m[6]), float(m[7])),
        "columns": head,
        "rows": rows,
    }


def runs(root: pathlib.Path) -> dict[str, dict]:
    """Every committed run, by file name."""
    return {p.name: parse_run(p.read_text()) for p in sorted((root / FUZZ_DIR).glob("*.txt"))}


def table(root: pathlib.Path) -> dict[str, tuple[dict, str]]:
    """Format -> (its row, the file it comes from): the last committed run of each format."""
    out: dict = {}
    for name, r in runs(root).items():
        for g, row in r["rows"].items():
            out[g] = (row, name)
    return out


def readme_section(root: pathlib.Path) -> str:
    """The README's generated reliability table and the runs it comes from."""
    all_runs = runs(root)
    cols = ["format", "cases", *runner.OUTCOMES, "printed"]
    table: dict = {}
    source: dict = {}
    for name, r in all_runs.items():
        if r["columns"] != cols:
            raise ValueError(f"{name}: columns {r['columns']} are not {cols}")
        for g, row in r["rows"].items():
            table[g] = row
            source[g] = name
    out = [BEGIN, "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for g in runner.GROUPS:
        if g in table:
            out.append("| " + " | ".join(table[g][c] for c in cols) + " |")
    missing = [g for g in runner.GROUPS if g not in table]
    out.append("")
    for name, r in all_runs.items():
        used = [g for g in r["rows"] if source[g] == name]
        later = [g for g in r["rows"] if source[g] != name]
        out.append(
            f"- `{FUZZ_DIR}/{name}`: `{r['command']}`, {r['cases']} cases in {r['seconds']} s on "
            f"{r['workers']} workers, load {min(r['load']):g}-{max(r['load']):g} (2-core machine shared with other "
            f"jobs); the rows of {', '.join(used) or 'none'}"
            + (
                f" (its {', '.join(later)} rows were replaced by a later run: a rerun after a fix, or a larger one)"
                if later
                else ""
            )
            + "."
        )
    if missing:
        out.append(f"- Not in a committed run: {', '.join(missing)}.")
    out += ["", END]
    return "\n".join(out)


def update_readme(root: pathlib.Path) -> bool:
    """Rewrite the README's section; True if it changed."""
    path = root / "README.md"
    text = path.read_text(encoding="utf-8")
    i = text.index("<!-- fuzz:begin")
    j = text.index(END) + len(END)
    new = text[:i] + readme_section(root) + text[j:]
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


__all__ = ["BEGIN", "END", "FUZZ_DIR", "parse_run", "readme_section", "runs", "table", "update_readme"]
