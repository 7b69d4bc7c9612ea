"""The building blocks of the typed results (jamsweep.analysis.results): the strict base model,
measured numbers, estimates, exponents and the power laws that several sections share."""

from __future__ import annotations

import json
import math
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

# a measured number: NaN where it could not be measured (an error from a single sample), which
# JSON writes as null; read back as NaN, so a reduction's Fits and a reloaded one are the same
Real = Annotated[float, BeforeValidator(lambda v: math.nan if v is None else v)]


class StrictModel(BaseModel):
    """Every results model: an unknown field is an error (a renamed one is not dropped)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    def to_json(self) -> str:
        """The JSON of the fields that were set, in the model's order; NaN as null (through
        pydantic's JSON: model_dump keeps NaN)."""
        text = self.model_dump_json(by_alias=True, exclude_unset=True)
        return json.dumps(json.loads(text), indent=1)


class Note(StrictModel):
    """A section that could not be fitted, and why."""

    note: str


class Estimate(StrictModel):
    value: Real
    stderr: Real


class Fitted(Estimate):
    n_points: int


class Exponent(Estimate):
    """A power law's exponent, shared by every rho, with the report's (or literature's) value
    and the range of x its points span."""

    report: float | None = None
    n_points: int
    delta_phi_window: list[float] | None = None
    delta_z_window: list[float] | None = None

    @property
    def window(self) -> list[float] | None:
        return self.delta_phi_window or self.delta_z_window


class PowerLaws(StrictModel):
    """Shared exponents, amplitudes per rho (then per amplitude name), over n_runs rows."""

    exponents: dict[str, Exponent]
    amplitudes: dict[str, dict[str, Estimate]] = Field(default_factory=dict)
    n_runs: int


class WindowRow(StrictModel):
    """The exponents refitted over one window of the scan."""

    delta_phi_from: float
    delta_phi_to: float
    pn2_above: float
    n_states: int
    rule: bool
    exponents: dict[str, Exponent]
