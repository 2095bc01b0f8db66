"""The fast CI subset of the mutation fuzzer (``benchmarks/fuzz_readers.py`` is the long run).

Each format gets :data:`CASES` seeded cases over its real fixtures and the
mutation kinds of :mod:`fuzzing.mutators`, run in two worker processes
(timeout, memory limit) and classified against the independent strict parse
of :mod:`fuzzing.oracle`.  One test per (format, mutation kind) requires
that no case of that cell ends in a bad outcome (error without file, frames
lost, undocumented exception, silent wrong answer, hang).

The readers' known defects (issue 17) make some cells fail today: they are
listed in :data:`KNOWN`, (format, kind) -> the issue's item, as strict
xfails, so that a fix turns its cells into XPASS failures and the marker is
removed with the fix.  A failure shows the first bad cases with their
``--case FIXTURE KIND SEED`` for the benchmark script to reproduce.
"""

from __future__ import annotations

import pytest
from fuzzing import mutators, oracle, runner

#: cases per format in CI
CASES = 150

#: (format, mutation kind) -> the defect of issue 17 that makes the cell fail today.  The cells of the
#: other defects the fuzzer found first (box bounds, header counts, periodic flags, cut gzip streams,
#: duplicated LIGGGHTS rows, non-finite CSV results, CSV files cut at a row boundary, quotes in YADE
#: rows) pass since the readers were fixed.  What is left cannot be seen in a format granfabric does
#: not control: YADE's export.text has no row count, so a cut inside its last line that leaves a
#: shorter number is a valid file (README, "Reading simulator output").
KNOWN: dict[tuple[str, str], str] = {}


def _cells():
    out = []
    for g, fixtures in runner.GROUPS.items():
        kinds = sorted({k for f in fixtures for k in runner.kinds_of(f)})
        for k in kinds:
            marks = [pytest.mark.xfail(strict=True, reason=KNOWN[g, k])] if (g, k) in KNOWN else []
            out.append(pytest.param(g, k, marks=marks, id=f"{g}-{k}"))
    return out


@pytest.fixture(scope="module")
def results():
    jobs = [j for g in runner.GROUPS for j in runner.jobs(g, CASES)]
    res = runner.run(jobs, workers=2, timeout=30.0)
    assert len(res) == len(jobs)
    assert not [r for r in res if r.outcome == "harness error"]
    group_of = {f: g for g, fs in runner.GROUPS.items() for f in fs}
    cells: dict = {}
    for r in res:
        cells.setdefault((group_of[r.fixture], r.kind), []).append(r)
    return cells


@pytest.mark.parametrize(("group", "kind"), _cells())
def test_no_bad_outcome(results, group, kind):
    cell = results.get((group, kind), [])
    assert cell, "no case ran in this cell"
    bad = [r for r in cell if r.outcome in runner.BAD or r.printed]
    lines = [f"--case {r.fixture} {r.kind} {r.seed}: {r.outcome}: {r.note} -> {r.detail[:160]}" for r in bad[:5]]
    assert not bad, f"{len(bad)} of {len(cell)} cases bad:\n" + "\n".join(lines)


# ---------------------------------------------------------------- the harness itself
@pytest.mark.parametrize("fixture", sorted(runner.FIXTURES))
def test_oracle_accepts_the_fixtures_and_agrees_with_the_reader(fixture, tmp_path):
    """Unmutated, every fixture is valid for the oracle and read as it says (checks the oracle on real data)."""
    texts = {r: t for r, (t, _) in runner._originals(fixture).items()}
    v = runner.verdict(fixture, texts)
    assert v.error is None and v.frames and not v.doubtful
    fx = runner.FIXTURES[fixture]
    import granfabric

    paths = [str(runner.DATA / rel) for _, rel in fx.files]
    kw = {role: p for (role, _), p in zip(fx.files[1:], paths[1:], strict=True)}
    kw.update(fx.options)
    frames = list(granfabric.io.iter_frames(paths[0], fx.format, **kw))
    assert len(frames) == (len(v.frames) if fx.mode == "iter" else 1)
    for fr, a in zip(frames, v.frames, strict=False):
        assert runner._differs(runner._summary(fr), a) is None


def test_cases_are_reproducible():
    a = runner.build("lammps-shear3d", "number", 7)
    b = runner.build("lammps-shear3d", "number", 7)
    c = runner.build("lammps-shear3d", "number", 8)
    assert a.written == b.written and a.note == b.note
    assert a.written != c.written


@pytest.mark.parametrize(
    ("fixture", "kind", "seed", "outcome"),
    [
        # a contact row moved into the next frame, between atoms 1.06 (r1 + r2) apart: they do not touch
        ("lammps-frames", "swap_lines", 87, "documented error"),
        # the unused c_pl[1] (dist) header renamed: the frame is still what the file says
        ("lammps-frames", "number", 92, "right answer"),
        # a tab for an atom coordinate's last digit: within the pos tolerance, no reader tells it from round-off
        ("liggghts-oedo3d", "flip_byte", 635, "legitimate change"),
    ],
)
def test_cases_of_the_10000_case_run(fixture, kind, seed, outcome, tmp_path):
    """The three silent wrong answers of session 6's 10,000-case LAMMPS/LIGGGHTS run, after the fix."""
    r = runner.run_case(fixture, kind, seed, str(tmp_path))
    assert r.outcome == outcome, (r.outcome, r.detail)


def test_every_kind_changes_the_file():
    for fixture in runner.FIXTURES:
        orig = runner._originals(fixture)
        for kind in runner.kinds_of(fixture):
            changed = [runner.build(fixture, kind, s) for s in range(3)]
            assert any(c.texts[c.role] != orig[c.role][0] or c.incomplete for c in changed), (fixture, kind)


@pytest.mark.parametrize(
    ("old", "new", "why"),
    [
        (b"ITEM: NUMBER OF ATOMS\n900\n", b"ITEM: NUMBER OF ATOMS\n899\n", "expected ITEM: TIMESTEP after 899 rows"),
        (b"ITEM: NUMBER OF ATOMS\n900\n", b"ITEM: NUMBER OF ATOMS\n1_000\n", "not a non-negative integer"),
        (b"ITEM: BOX BOUNDS pp pp pp\n", b"ITEM: BOX BOUNDS pp 0p pp\n", "bad periodicity flag"),
        (b"ITEM: BOX BOUNDS pp pp pp\n", b"ITEM: BOX BOUNDS pp pp\n", "three periodicity flags"),
    ],
)
def test_oracle_refuses(old, new, why):
    texts = {r: t for r, (t, _) in runner._originals("lammps-biax2d").items()}
    assert old in texts["atoms"]
    texts["atoms"] = texts["atoms"].replace(old, new, 1)
    v = runner.verdict("lammps-biax2d", texts)
    assert not v.frames and why in v.error


def test_oracle_number_grammar():
    for ok in ("1", "-0.5", "1e-3", ".5", "5.", "+2E+07"):
        assert oracle.FLOAT_RE.fullmatch(ok)
    for bad in ("1_000", "inf", "nan", "0x10", "\u0661", "1e", ""):
        assert not oracle.FLOAT_RE.fullmatch(bad)
    assert set(mutators.KINDS) >= {"crlf", "gzip_cut", "header_count", "periodic_flags"}


def test_readme_reliability_table_is_generated_from_the_committed_runs():
    from fuzzing import report

    readme = (runner.ROOT / "README.md").read_text(encoding="utf-8")
    i = readme.index("<!-- fuzz:begin")
    j = readme.index(report.END) + len(report.END)
    assert readme[i:j] == report.readme_section(runner.ROOT), (
        "README.md's reliability table is stale: run python benchmarks/update_readme_fuzz.py"
    )
    rows = report.table(runner.ROOT)  # the last committed run of each format: no bad outcome
    for g, (row, name) in rows.items():
        bad = {o: int(row[o]) for o in (*runner.BAD, "printed")}
        assert not any(bad.values()), (name, g, bad)
