"""The README's and the documentation's tables are what `jamsweep reduce` prints for the committed
fits, and what the benchmarks saved."""

import json
from pathlib import Path

import pytest

from jamsweep.analysis.results import load_fits, load_mechanics
from jamsweep.analysis.summary import summary

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _page(name: str) -> str:
    return (DOCS / name).read_text()


def test_laptop_tables_are_what_reduce_prints():
    fits = load_fits(ROOT / "docs/reproduction/laptop-fits.json")
    readme = _page("results/laptop.md")
    table_lines = [line for line in summary(fits).splitlines() if line.startswith("|")]
    assert len(table_lines) > 40
    missing = [line for line in table_lines if line not in readme]
    assert not missing, "results/laptop.md out of date with laptop-fits.json:\n" + "\n".join(
        missing
    )


def test_summary_survives_json_nulls():
    fits = json.loads((ROOT / "docs/reproduction/laptop-fits.json").read_text())
    fits["exponents"]["mu"]["stderr"] = None  # NaN is written as null
    fits["amplitudes"]["1.4"]["A_z"]["stderr"] = None
    assert "| μ (352 runs)" in summary(fits)


def _first_table(text: str, after: str) -> list[str]:
    lines = text[text.index(after) :].splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("|"))
    end = next(k for k in range(start, len(lines)) if not lines[k].startswith("|"))
    return lines[start:end]


def test_readme_demo_table_is_what_the_demo_prints():
    """The demo's excerpt is the head of what `reduce` printed for the committed demo fits
    (docs/reproduction/demo-fits.json, the `make demo` of this machine)."""
    fits = load_fits(ROOT / "docs/reproduction/demo-fits.json")
    table = _first_table((ROOT / "README.md").read_text(), "`make demo` (44 runs")
    printed = [line for line in summary(fits).splitlines() if line.startswith("|")]
    assert len(table) > 10
    assert table == printed[: len(table)]


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.strip().strip("|").split("|")]


# the committed fits behind each results page the README's headline table points to
HEADLINE_FITS = {
    "docs/results/laptop.md": "laptop-fits.json",
    "docs/results/decades.md": "decades-fits.json",
    "docs/results/mechanics.md": "mechanics-fits.json",
}


def test_readme_headline_table_is_what_reduce_prints():
    """Every row of the README's headline table is a row `reduce` prints for the fits behind the
    page it points to (cells compared, the padding aside); the finite-size row is the pooled
    meeting point of the committed collapse."""
    from jamsweep.analysis.summary import collapse_lines, mechanics_lines

    table = _first_table((ROOT / "README.md").read_text(), "## Headline results")[2:]
    assert len(table) >= 12
    for line in table:
        *cells, page = _cells(line)
        target = page.split("](")[1].rstrip(")")
        if target == "docs/results/finite-size.md":
            fits = load_fits(DOCS / "reproduction/finite-size-fits.json")
            pooled = next(c for c in collapse_lines(fits.collapse) if c.startswith("| all"))
            assert _cells(pooled)[-1] == cells[1], line
            continue
        path = DOCS / "reproduction" / HEADLINE_FITS[target]
        if target == "docs/results/mechanics.md":  # the mechanics section alone
            printed = mechanics_lines(load_mechanics(path))
        else:
            printed = summary(load_fits(path)).splitlines()
        assert cells in [_cells(p) for p in printed if p.startswith("|")], line


@pytest.mark.slow
def test_demo_campaign_reproduces_the_committed_demo_fits(tmp_path):
    """`make demo` end to end (about 2 minutes on 2 cores): the same fits, bitwise, on this
    machine. Another CPU may round differently and pick other basins near phi_c."""
    import yaml
    from typer.testing import CliRunner

    from jamsweep.cli import app

    cfg = yaml.safe_load((ROOT / "configs/demo.yaml").read_text())
    cfg["output"] = str(tmp_path / "demo")
    (tmp_path / "demo.yaml").write_text(yaml.safe_dump(cfg))
    runner = CliRunner()
    assert runner.invoke(app, ["run", str(tmp_path / "demo.yaml")]).exit_code == 0
    assert runner.invoke(app, ["reduce", str(tmp_path / "demo")]).exit_code == 0
    ours = load_fits(tmp_path / "demo" / "tables" / "fits.json")
    committed = load_fits(ROOT / "docs/reproduction/demo-fits.json")
    assert summary(ours) == summary(committed)


def test_quasistatic_table_is_the_saved_benchmark_output():
    """Each row of the quasistatic guide's phi_J table is a row of `python
    benchmarks/jamming_point.py` as saved in docs/bench/jamming-point.md."""
    saved = (ROOT / "docs/bench/jamming-point.md").read_text().split("```")[1].splitlines()
    readme = _page("guide/quasistatic.md")
    rows = [line.split() for line in saved if line.strip()[:1].isdigit()]
    assert len(rows) >= 3
    for seed, start, _, t_jam, trials, _, phi_j, _, _, per_state, jammed in rows:
        row = f"| {seed} | {start} | {t_jam} | {trials} | {phi_j} | {jammed} | {per_state} |"
        assert row in readme, row
    median = next(line for line in saved if line.startswith("median"))
    assert f"φ_J in {float(median.split('phi_J ')[1].split(' s')[0]):.1f} s" in readme


def test_decades_table_is_what_reduce_prints():
    fits = load_fits(ROOT / "docs/reproduction/decades-fits.json")
    table = _first_table(_page("results/decades.md"), "# Critical scaling over decades")
    printed = [line for line in summary(fits).splitlines() if line.startswith("|")]
    assert len(table) >= 9
    assert table == printed[: len(table)]


def test_decades_window_scan_corrections_and_relations_are_what_reduce_prints():
    """The window scan, the local exponents, the relations and the corrections to scaling on
    the decades page are the tables reduce prints for the committed fits."""
    from jamsweep.analysis.summary import correction_lines, relation_lines, window_lines

    fits = load_fits(ROOT / "docs/reproduction/decades-fits.json")
    section = _page("results/decades.md")
    printed = window_lines(fits) + relation_lines(fits.relations)
    printed += correction_lines(fits.corrections)
    table_lines = [line for line in printed if line.startswith("|")]
    assert len(table_lines) > 40
    missing = [line for line in table_lines if line not in section]
    assert not missing, "results/decades.md out of date with decades-fits.json:\n" + "\n".join(
        missing
    )
    assert "| 1e-06 ≤ Δφ ≤ 1e-01, p N²/k_n > 10 (the rule) |" in section  # the rule is marked


def test_collapse_tables_are_what_reduce_prints_of_the_finite_size_campaign():
    """docs/reproduction/decades/collapse-N.md holds what `reduce` prints of the committed
    finite-size fits (the N dZ collapse, G N and the unstable fraction over N, the fits per N)
    and the cost table; the finite-size page quotes its tables."""
    from jamsweep.analysis.summary import collapse_lines, mechanics_over_n_lines, per_n_lines

    fits = load_fits(ROOT / "docs/reproduction/finite-size-fits.json")
    saved = (ROOT / "docs/reproduction/decades/collapse-N.md").read_text().splitlines()
    printed = (
        collapse_lines(fits.collapse)
        + mechanics_over_n_lines(fits.mechanics)
        + per_n_lines(fits.per_n)
    )
    assert len([line for line in printed if line.startswith("|")]) > 25
    missing = [line for line in printed if line and line not in saved]
    assert not missing, "collapse-N.md out of date with finite-size-fits.json:\n" + "\n".join(
        missing
    )
    section, remade = _page("results/finite-size.md").split(REMADE)
    quoted = [line for line in section.splitlines() if line.startswith("|")]
    assert len(quoted) >= 12
    assert [line for line in quoted if line not in saved] == []
    # the re-made campaign's section quotes its own saved reduce output and comparison table
    own = (ROOT / "docs/bench/newton/finite-size-reduce.txt").read_text().splitlines()
    own += (ROOT / "docs/bench/newton/finite-size.md").read_text().splitlines()
    quoted = [line.strip() for line in remade.splitlines() if line.strip().startswith("|")]
    assert len(quoted) >= 15 and [line for line in quoted if line not in own] == []


REMADE = "## Re-made with verified minima (N ≤ 8192)"


def test_finite_size_cost_is_the_saved_cost_table():
    """The finite-size page's cost in core-hours is the saved cost table's total."""
    import re

    saved = (ROOT / "docs/reproduction/decades/collapse-N.md").read_text()
    cost = saved[saved.index("cost on this machine") :].splitlines()
    total = float(_cells(next(r for r in cost if r.startswith("| all ")))[-1])
    quoted = re.search(r"The campaign took ([\d.]+) core-hours", _page("results/finite-size.md"))
    assert quoted and float(quoted.group(1)) == round(total / 60, 1)


def test_mechanics_tables_are_what_reduce_prints():
    """The mechanics page's tables are what `reduce` prints of the committed decades fits'
    mechanics (docs/reproduction/mechanics-fits.json)."""
    from jamsweep.analysis.summary import mechanics_lines

    fits = load_mechanics(ROOT / "docs/reproduction/mechanics-fits.json")
    section = _page("results/mechanics.md")
    table_lines = [line for line in mechanics_lines(fits) if line.startswith("|")]
    assert len(table_lines) > 10
    missing = [line for line in table_lines if line not in section]
    assert not missing, "results/mechanics.md out of date with mechanics-fits.json:\n" + "\n".join(
        missing
    )


def test_mechanics_speed_table_is_the_saved_benchmark_output():
    """Each row of the performance page's mechanics speed table is a row of `python
    benchmarks/mechanics.py` as saved in docs/bench/mechanics.md."""
    saved = (ROOT / "docs/bench/mechanics.md").read_text().split("```")[1].splitlines()
    readme = _page("performance.md")
    rows = [line.split() for line in saved if line.strip()[:1].isdigit()]
    assert len(rows) == 4
    for n, n_nr, mod, spec, _, factor, dense, b, g, _, jax, db, dg in rows:
        row = f"| {n} | {n_nr} | {mod} | {spec} |"
        assert row in readme, row
        assert f"| {factor} | {dense} | {b} | {g} | {jax} | {db} | {dg} |" in readme, n


def test_origin_table_is_the_saved_benchmark_output():
    """Each row of the quasistatic guide's origin table is a per-N median line of `python
    benchmarks/jamming_point.py --origin` as saved in docs/bench/origin.md, and so are the
    two exponents."""
    import re

    saved = (ROOT / "docs/bench/origin.md").read_text().split("```")[1]
    readme = _page("guide/quasistatic.md")
    medians = re.findall(
        r"N = (\d+): median growth run ([\d.]+) s, bisection origin ([\d.na]+) s, growth-start "
        r"origin ([\d.]+) s; growth start / growth run: median ([\d.]+)",
        saved,
    )
    assert len(medians) == 4
    for n, run, bisection, grown, ratio in medians:
        bisection = "—" if bisection == "nan" else bisection
        assert f"| {n} | {run} | {bisection} | {grown} | {ratio} |" in readme, n
    for what in ("growth-start origin", "growth run"):
        slope = re.search(rf"median {what} time ~ N\^([\d.]+)", saved).group(1)
        assert f"N^{slope}" in readme, what
