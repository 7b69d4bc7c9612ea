"""The documentation site documents the whole public API, every public name's example runs as
written, and the citation is of this version. (`make docs`, run by .ci/run, builds the site
strict: links, anchors and API names resolve.)"""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest
import yaml

import jamsweep
from jamsweep.analysis.reduce import write_tables
from jamsweep.campaign.task import make_tasks

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def after_make_demo(tmp_path_factory):
    """A directory where the examples' `configs/` and `results/demo` exist: the repository's
    configs, and a three-run stand-in for the demo campaign (N = 64), reduced as `make demo`
    reduces it (its tables/fits.json)."""
    here = tmp_path_factory.mktemp("examples")
    (here / "configs").symlink_to(ROOT / "configs")
    cfg = jamsweep.parse_config(
        {
            "name": "demo",
            "output": str(here / "results/demo"),
            "system": {"n_particles": 64},
            "grid": {"rho": [1.4], "phi": [0.82, 0.86, 0.9], "seeds": [1]},
            "relax": {"method": "hybrid", "damped_time": 1.0},
        }
    )
    for task in make_tasks(jamsweep.expand_grid(cfg)):
        assert all(r.status.written for r in task.execute(cfg.output))
    write_tables(cfg.output, jamsweep.reduce(cfg.output))
    return here


@pytest.mark.parametrize("name", sorted(jamsweep._API))
def test_every_public_name_has_an_example_that_runs(name, after_make_demo, monkeypatch):
    module, attr = jamsweep._API[name]
    obj = getattr(importlib.import_module(module), attr)
    tests = doctest.DocTestFinder(recurse=False).find(obj, name, globs={})
    examples = [t for t in tests if t.examples]
    assert examples, f"{module}.{attr}: its docstring has no example"
    monkeypatch.chdir(after_make_demo)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in examples:
        runner.run(test)
    assert runner.failures == 0, f"{module}.{attr}: its example fails (doctest output above)"


def test_the_api_page_documents_every_public_name():
    documented = set(re.findall(r"^::: (\S+)$", (ROOT / "docs/api.md").read_text(), re.M))
    public = {f"{module}.{attr}" for module, attr in jamsweep._API.values()}
    assert public - documented == set(), "docs/api.md lacks these public names"
    assert documented - public == set(), "docs/api.md documents names `import jamsweep` lacks"


def test_the_citation_is_of_this_version():
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["version"] == jamsweep.__version__
