"""The reduction's results as typed models: what `fits.json` holds, written once by
`jamsweep reduce` and read back through the same models by the summary, the figures and the
tests. A field that is missing, renamed or of the wrong type is an error naming it, not a
silent gap in a table or a figure.

Maps keyed by rho (``f"{rho:g}"``), by N, by exponent or factor name stay string-keyed dicts
of typed values: their keys are data, not schema. Optional, and None where absent: sections
only some campaigns have (the window scan and local exponents, the corrections, the selection,
the mechanics and its parts, the relations, the per-N fits, the collapse), fields older files
lack, and fits a section may not have (a branch without enough states has no slope). Measured
numbers are floats that may be NaN (written as null, read back as NaN, as the reduction holds
them); `report` is None where the report gives no value.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import Field, ValidationError, field_validator

from jamsweep.analysis.forcefit import REPORT_RHO
from jamsweep.analysis.results_base import (  # noqa: F401 (re-exported)
    Estimate,
    Exponent,
    Fitted,
    Note,
    PowerLaws,
    Real,
    StrictModel,
    WindowRow,
)
from jamsweep.analysis.results_mechanics import (  # noqa: F401 (re-exported)
    BulkAtJamming,
    GnBranch,
    GnCollapse,
    Instability,
    Mechanics,
    UnstableFraction,
)


class PhiC(StrictModel):
    value: Real
    stderr: Real
    n_samples: int


class WeightedSum(StrictModel):
    """Eq. 8's weights, fitted to phi_c per rho."""

    w1: float
    w1_stderr: float
    w2: float
    w2_stderr: float
    correlation: Real
    chi2: float
    dof: int
    residuals: dict[str, float]
    report: dict[str, float]


class GPlusConvergence(StrictModel):
    n_window: int
    n_resolved: int
    eta_plus_fixed_bins: dict[str, Exponent]
    eta_plus_matched_bins: dict[str, Exponent]


class DeltaG(StrictModel):
    slope: float
    slope_stderr: Real
    jump: Real
    jump_stderr: Real
    n_below: int
    report_slope: float


class CurvePoint(StrictModel):
    ours: float
    report: float


class ForceFit(StrictModel):
    """Eq. 15 on the pooled f* of one rho."""

    A0: Estimate
    A1: Estimate
    a0: Estimate
    a1: Estimate
    a2: Estimate
    n_forces: int
    curve: dict[str, CurvePoint]
    report_rho_1_4: dict[str, float] = Field(alias=f"report_rho_{REPORT_RHO:g}")
    n_runs: int


class B1Law(Exponent):
    predicted: Real


class B0Mean(StrictModel):
    mean: float
    stderr: Real
    pooled_a0: Real


class ForceCoefficients(PowerLaws):
    """Eqs. 17-21: the coefficients' shared exponents, B1's per rho, b0 against a0."""

    n_fitted: int
    n_failed: int
    note: str
    B1: dict[str, B1Law]
    b0: dict[str, B0Mean]


class LocalRow(StrictModel):
    """The slopes over one decade of Delta phi."""

    delta_phi_from: float
    delta_phi_to: float
    delta_phi_centre: float
    n_states: int
    pn2_median: float
    exponents: dict[str, Exponent]


class Split(StrictModel):
    """An exponent split into the exponents of measured factors (corrections module)."""

    n_states: int
    measured: Fitted
    minus_mu: Fitted
    mu: Fitted
    factors: dict[str, Fitted]
    sum_of_factors: float


class PressureSplit(Split):
    network_growth: float


class OverlapSplit(StrictModel):
    n_states: int
    measured: Fitted
    minus_mu: Fitted
    mu: Fitted
    f_star_max: Fitted
    a2: Fitted
    predicted_minus_mu: Fitted
    median_f_star_max: float
    median_gaussian_tail: float


class PeakSplit(Split):
    eta_plus: Estimate
    mu_minus_factors: float


def _empty_is_none(value: Any) -> Any:
    return None if value == {} else value  # a split with too few states is written as {}


class Corrections(StrictModel):
    pressure: PressureSplit | None
    max_overlap: OverlapSplit | None
    g_plus: PeakSplit | None
    note: str

    _none_when_empty = field_validator("pressure", "max_overlap", "g_plus", mode="before")(
        _empty_is_none
    )


class Counts(StrictModel):
    complete: int
    failed: int
    unreadable: int
    left_out: int | None = None


class SelectionUsed(StrictModel):
    config: str | None
    where: dict[str, str]
    allow_mixed: bool
    left_out: list[str]


class Relation(StrictModel):
    """One of Eqs. 17-21 against the fits: consistent, rejected or untested."""

    equation: str
    relation: str
    rho: str | None
    against: str
    measured: Real
    stderr: Real
    predicted: Real
    sigma: Real
    verdict: str


class PerN(StrictModel):
    """phi_c (or phi_J) per rho and the power laws over one N's runs."""

    phi_c: dict[str, PhiC]
    exponents: dict[str, Exponent]
    amplitudes: dict[str, dict[str, Estimate]] = Field(default_factory=dict)
    n_runs: int


class Branches(StrictModel):
    """The two branches of the N dZ collapse and where they meet (jamsweep.analysis.collapse)."""

    n_states: int
    n_samples: int | None = None  # fits.json before the finite-size study (0.3) lack it
    slope: float | None = None
    amplitude: float | None = None
    plateau: float | None = None
    meet_pn2: float | None = None
    meet_failed_resamples: int | None = None
    meet_log10_stderr: float | None = None


class Collapse(StrictModel):
    large_pn2: float
    small_pn2: float
    per_n: dict[str, Branches]
    all: Branches


class Fits(StrictModel):
    """Everything `jamsweep reduce` fits, as `DIR/tables/fits.json` holds it (docs/reduce.md).

    Maps keyed by rho use ``f"{rho:g}"`` (``"1.4"``); sections only some campaigns have are
    None where absent. `Reduced.fits` is one; `load_fits` reads one back.

    Examples
    --------
    >>> import jamsweep
    >>> fits = jamsweep.load_fits("results/demo/tables/fits.json")  # after `make demo`
    >>> "1.4" in fits.phi_c, fits.counts.failed
    (True, 0)
    >>> fits.collapse is None  # the N dZ collapse: quasistatic campaigns only
    True
    """

    phi_c: dict[str, PhiC]
    phi_c_method: str
    weighted_sum: WeightedSum | Note
    exponents: dict[str, Exponent]
    amplitudes: dict[str, dict[str, Estimate]]
    n_runs: int
    g_plus_convergence: GPlusConvergence
    delta_g: dict[str, DeltaG]
    force_fit: dict[str, ForceFit | Note]
    force_coefficients: ForceCoefficients | Note
    scaling_window: str
    window_scan: list[WindowRow] | None = None
    local_exponents: list[LocalRow] | None = None
    corrections: Corrections | None = None
    observables: str
    counts: Counts
    selection: SelectionUsed | None = None
    warnings: list[str]
    mechanics: Mechanics | None = None
    relations: list[Relation] | None = None
    per_n: dict[str, PerN] | None = None
    collapse: Collapse | None = None

    @property
    def quasistatic(self) -> bool:
        return self.phi_c_method.startswith("quasistatic")

    def nearest_force_fit(self, rho: float = REPORT_RHO) -> str | None:
        """The rho key of the fitted P(f*) nearest to rho (None if none was fitted)."""
        keys = [k for k, d in self.force_fit.items() if isinstance(d, ForceFit)]
        return min(keys, key=lambda k: abs(float(k) - rho)) if keys else None


class FitsError(ValueError):
    """A fits.json that the models do not accept: the message names the file and the fields.

    Examples
    --------
    >>> import jamsweep
    >>> try:
    ...     jamsweep.load_fits("configs/demo.yaml")
    ... except jamsweep.FitsError as err:
    ...     print(str(err).split(":")[0])
    configs/demo.yaml
    """


def parse_fits(data: dict, source: str = "fits") -> Fits:
    """Fits from a dict (a reduction's, or a fits.json read back); FitsError names each bad
    field by its path in the file."""
    try:
        return Fits.model_validate(data)
    except ValidationError as err:
        raise FitsError(f"{source}: {_fields(err)}") from None


def load_fits(path: Path | str) -> Fits:
    """A reduction's fits read back: DIR/tables/fits.json, or a committed copy of one.

    Parameters
    ----------
    path
        The fits.json file.

    Returns
    -------
    Fits
        The typed results; `summary` prints them as `jamsweep reduce` does.

    Raises
    ------
    FitsError
        The file is missing or not JSON, or a field is missing, renamed or of the wrong type
        (the message names each, by its path in the file).

    Examples
    --------
    >>> import jamsweep
    >>> fits = jamsweep.load_fits("results/demo/tables/fits.json")  # after `make demo`
    >>> fits.phi_c_method.split(":")[0]
    'z_jump'
    >>> jamsweep.summary(fits).splitlines()[0].endswith("0 failed, 0 unreadable")
    True
    """
    return _load(Fits, path)


def load_mechanics(path: Path | str) -> Mechanics:
    """A mechanics section saved on its own (docs/reproduction/mechanics-fits.json)."""
    return _load(Mechanics, path)


def _load(model: type[StrictModel], path: Path | str):
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        return model.model_validate(data)
    except (OSError, json.JSONDecodeError) as err:
        raise FitsError(f"{path}: {err}") from None
    except ValidationError as err:
        raise FitsError(f"{path}: {_fields(err)}") from None


def _fields(err: ValidationError) -> str:
    problems = []
    for e in err.errors()[:8]:
        where = ".".join(str(p) for p in e["loc"])
        problems.append(f"{where}: {e['msg'].lower()}")
    more = err.error_count() - len(problems)
    return "; ".join(problems) + (f" (and {more} more)" if more > 0 else "")
