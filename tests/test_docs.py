"""The documentation site documents the whole public API, and its citation is of this version.
(`make docs`, run by .ci/run, builds the site strict: links, anchors and API names resolve.)"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

import jamsweep

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_page_documents_every_public_name():
    documented = set(re.findall(r"^::: (\S+)$", (ROOT / "docs/api.md").read_text(), re.M))
    public = {f"{module}.{attr}" for module, attr in jamsweep._API.values()}
    assert public - documented == set(), "docs/api.md lacks these public names"
    assert documented - public == set(), "docs/api.md documents names `import jamsweep` lacks"


def test_the_citation_is_of_this_version():
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["version"] == jamsweep.__version__
