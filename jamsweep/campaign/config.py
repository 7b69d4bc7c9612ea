"""Campaign configuration: pydantic v2 models and the one YAML reader (`load_config`).

Every key has a default (see configs/example.yaml, which lists them all with comments); unknown
keys are errors; every error names the file, the field path and what was expected.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import Field, ValidationError, field_validator, model_validator

from jamsweep.sim.settings import FrozenModel, Integration, Observables, QuasiStatic, Relax


class ConfigError(ValueError):
    """A config that cannot be used; the message names the file, the field and what was expected.

    Examples
    --------
    >>> import jamsweep
    >>> jamsweep.parse_config({"grid": {"rho": [0.5]}}, "mine.yaml")
    Traceback (most recent call last):
        ...
    jamsweep.campaign.config.ConfigError: mine.yaml: invalid configuration (1 error(s))
      grid: Value error, grid.rho must be >= 1 (sigma_L/sigma_S), got [0.5]
    """


# Largest damping ratio zeta = eta_0 / sqrt(k_n / m_ij) accepted (for the S-S pair, the most
# damped): beyond it the dashpot, not the spring, limits the explicit time step, and
# h = dt_fraction * t_c (Eq. 5) grows without bound as zeta -> 1. The report's zeta is 0.007-0.017.
MAX_DAMPING_RATIO = 0.5


class Range(FrozenModel):
    """Inclusive range: `{start, stop, num}` (linspace; `log: true` for geomspace) or
    `{start, stop, step}`."""

    start: float
    stop: float
    num: int | None = Field(default=None, ge=1)
    step: float | None = Field(default=None, gt=0)
    log: bool = False

    @model_validator(mode="after")
    def _one_of_num_step(self) -> Range:
        if (self.num is None) == (self.step is None):
            raise ValueError("give exactly one of 'num' or 'step'")
        if self.stop < self.start:
            raise ValueError(f"stop ({self.stop}) must be >= start ({self.start})")
        if self.num == 1 and self.stop != self.start:
            raise ValueError("num = 1 gives only 'start': use num >= 2 or a list")
        if self.log and (self.num is None or self.start <= 0):
            raise ValueError("log: true needs 'num' and start > 0")
        return self

    def values(self) -> list[float]:
        if self.num is not None:
            space = np.geomspace if self.log else np.linspace
            return [float(v) for v in space(self.start, self.stop, self.num)]
        n = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
        return [self.start + k * self.step for k in range(n)]


# one range, or a list of values and ranges (e.g. sparse far from phi_c, dense near it)
FloatAxis = list[float | Range] | Range


def _axis_values(axis: FloatAxis) -> list[float]:
    parts = [axis] if isinstance(axis, Range) else axis
    values = [v for p in parts for v in (p.values() if isinstance(p, Range) else [p])]
    # Canonical floats: linspace round-off must not create new run ids (0.8250000000000001).
    return [float(f"{v:.12g}") for v in values]


class System(FrozenModel):
    n_particles: int = Field(default=1024, ge=2, description="N, a 50:50 large/small mixture")

    @field_validator("n_particles")
    @classmethod
    def _even(cls, n: int) -> int:
        if n % 2:
            raise ValueError(f"must be even for a 50:50 mixture, got {n}")
        return n


class Grid(FrozenModel):
    rho: FloatAxis = Field(default_factory=lambda: [1.4], description="size ratio sigma_L/sigma_S")
    phi: FloatAxis = Field(default_factory=lambda: [0.86], description="target area fraction")
    seeds: list[Annotated[int, Field(ge=0)]] | Range = Field(default_factory=lambda: [1])
    delta_phi: FloatAxis | None = Field(
        default=None, description="protocol: quasistatic: phi - phi_J of each state"
    )
    n_particles: list[int] | None = Field(
        default=None,
        description="N as an axis (in place of system.n_particles): one campaign spans N",
    )

    def rho_values(self) -> list[float]:
        return _axis_values(self.rho)

    def phi_values(self) -> list[float]:
        return _axis_values(self.phi)

    def delta_phi_values(self) -> list[float]:
        return [] if self.delta_phi is None else _axis_values(self.delta_phi)

    def seed_values(self) -> list[int]:
        if isinstance(self.seeds, Range):
            return [int(round(v)) for v in self.seeds.values()]
        return list(self.seeds)

    @model_validator(mode="after")
    def _ranges(self) -> Grid:
        rhos, phis, seeds = self.rho_values(), self.phi_values(), self.seed_values()
        dphis = self.delta_phi_values()
        if self.delta_phi is not None and (bad := [d for d in dphis if not 0.0 < d < 0.5]):
            raise ValueError(f"grid.delta_phi must be in (0, 0.5), got {bad}")
        named = (("rho", rhos), ("phi", phis), ("seeds", seeds), ("delta_phi", dphis))
        for name, vals in named:
            if not vals and (name != "delta_phi" or self.delta_phi is not None):
                raise ValueError(f"grid.{name} is empty")
            if len(set(vals)) != len(vals):
                twice = sorted({v for v in vals if vals.count(v) > 1})
                raise ValueError(f"grid.{name} has repeated values: {twice}")
        if bad := [r for r in rhos if not r >= 1.0]:
            raise ValueError(f"grid.rho must be >= 1 (sigma_L/sigma_S), got {bad}")
        if bad := [p for p in phis if not 0.0 < p < 1.0]:
            raise ValueError(f"grid.phi must be in (0, 1), got {bad}")
        if bad := [s for s in seeds if s < 0]:
            raise ValueError(f"grid.seeds must be >= 0, got {bad}")
        if self.n_particles is not None:
            ns = self.n_particles
            if not ns:
                raise ValueError("grid.n_particles is empty")
            if len(set(ns)) != len(ns):
                raise ValueError(f"grid.n_particles has repeated values: {sorted(ns)}")
            if bad := [n for n in ns if n < 2 or n % 2]:
                raise ValueError(f"grid.n_particles must be even and >= 2 (50:50), got {bad}")
        return self


class Contact(FrozenModel):
    k_n: float = Field(default=1.0e4, gt=0, description="spring constant, m_u/t_u^2")
    eta_n: float = Field(default=1.0, ge=0, description="dashpot coefficient, m_u/t_u")


class Growth(FrozenModel):
    rate: float = Field(default=0.04, gt=0, description="g_r of Eq. 2, 1/t_u")
    initial_fraction: float = Field(default=0.7, gt=0, lt=1, description="sigma(0)/sigma(t_0)")
    init: Literal["rsa", "random"] = "rsa"


class Record(FrozenModel):
    series_interval: float = Field(default=0.5, gt=0, description="time-series sampling, t_u")
    snapshot_interval: float = Field(
        default=0.0, ge=0, description="full snapshots every this many t_u (0: none)"
    )


class Config(FrozenModel):
    """A whole campaign: the protocol, the grid of runs and every physical and numerical setting.

    Immutable and complete: every key has a default (`configs/example.yaml` lists them all with
    comments), unknown keys are errors. Made by `load_config` or `parse_config`; expanded into
    runs by `expand_grid`.

    Examples
    --------
    >>> import jamsweep
    >>> cfg = jamsweep.load_config("configs/demo.yaml")
    >>> cfg.protocol, cfg.grid.rho_values(), cfg.n_values()
    ('independent', [1.4, 2.4], [512])
    """

    name: str = "campaign"
    output: Path = Path("results/campaign")
    protocol: Literal["independent", "shared-growth", "quasistatic"] = Field(
        default="independent",
        description="independent: each phi grows from its own phi(0), as in the report; "
        "shared-growth: one growth path per sample to the grid's highest phi, each phi "
        "branching off it; quasistatic: each sample's own jamming point phi_J and states at "
        "phi_J + grid.delta_phi (docs/protocol.md)",
    )
    system: System = System()
    grid: Grid = Grid()
    contact: Contact = Contact()
    growth: Growth = Growth()
    integration: Integration = Integration()
    relax: Relax = Relax()
    record: Record = Record()
    observables: Observables = Observables()
    quasistatic: QuasiStatic = QuasiStatic()

    @model_validator(mode="after")
    def _protocol_axes(self) -> Config:
        quasistatic = self.protocol == "quasistatic"
        if quasistatic and self.grid.delta_phi is None:
            raise ValueError(
                "protocol: quasistatic needs grid.delta_phi (phi - phi_J of each state)"
            )
        if not quasistatic and self.grid.delta_phi is not None:
            raise ValueError(f"grid.delta_phi is for protocol: quasistatic, not {self.protocol}")
        if quasistatic and "phi" in self.grid.model_fields_set:
            raise ValueError(
                "grid.phi is not used by protocol: quasistatic (each state's phi is its sample's "
                "phi_J + delta_phi; the start packing is bracketed by quasistatic.start_lo and "
                "start_hi): remove it"
            )
        return self

    @model_validator(mode="after")
    def _one_n(self) -> Config:
        if self.grid.n_particles is not None and "n_particles" in self.system.model_fields_set:
            raise ValueError(
                "N is given twice: system.n_particles and grid.n_particles; keep one "
                "(grid.n_particles makes N an axis of the campaign)"
            )
        return self

    def resolved(self) -> dict:
        """Every key with its value, as run files store the config (config_yaml): without the
        N axis, growth start and their values unless used, so files are as before them, and
        without system.n_particles when N is an axis (the dump loads back)."""
        out = self.model_dump(mode="json")
        if self.grid.n_particles is None:
            del out["grid"]["n_particles"]
        else:
            del out["system"]["n_particles"]
        out["relax"] = self.relax.without_default_finish(out["relax"])
        out["quasistatic"] = self.quasistatic.stored()
        return out

    def n_values(self) -> list[int]:
        """N of every run: the grid's N axis, or system.n_particles."""
        return self.grid.n_particles or [self.system.n_particles]

    @model_validator(mode="after")
    def _contact_resolved(self) -> Config:
        from jamsweep.sim.units import damping_ratio, pair_mass

        k_n, eta_n = self.contact.k_n, self.contact.eta_n
        for rho in self.grid.rho_values():
            zeta = damping_ratio(k_n, eta_n, pair_mass(rho, "ss"))
            if zeta > MAX_DAMPING_RATIO:
                raise ValueError(
                    f"contact.eta_n = {eta_n:g} with contact.k_n = {k_n:g} gives a damping ratio "
                    f"{zeta:.3g} > {MAX_DAMPING_RATIO} for the small-small pair at rho = {rho:g} "
                    "(the report's is ~0.01): lower contact.eta_n or raise contact.k_n"
                )
        return self


def _format_error(path: Path, err: ValidationError) -> str:
    lines = [f"{path}: invalid configuration ({err.error_count()} error(s))"]
    for e in err.errors():
        loc = ".".join(
            str(p) for p in e["loc"] if not str(p).startswith(("list[", "Range", "function"))
        )
        got = e.get("input")
        got_txt = "" if isinstance(got, dict) else f" (got {got!r})"
        lines.append(f"  {loc or '<top level>'}: {e['msg']}{got_txt}")
    return "\n".join(lines)


def parse_config(data: object, source: Path | str = "<config>") -> Config:
    """Validate a mapping (a parsed YAML file, or one built in Python) into a Config.

    Parameters
    ----------
    data
        The config's keys, nested as in the YAML file; None is the all-defaults config.
    source
        What error messages call the config (its file name).

    Returns
    -------
    Config
        The validated, immutable config with every default filled in.

    Raises
    ------
    ConfigError
        If `data` is not a mapping or a field is unknown or invalid; the message names
        `source`, the field and what was expected.

    Examples
    --------
    >>> import jamsweep
    >>> cfg = jamsweep.parse_config({"system": {"n_particles": 256}, "grid": {"rho": [1.4]}})
    >>> cfg.n_values(), cfg.grid.rho_values()
    ([256], [1.4])
    """
    source = Path(source)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: top level must be a mapping of keys, got {type(data).__name__}"
        )
    try:
        return Config.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_error(source, err)) from None


def load_config(path: Path | str) -> Config:
    """Read and validate a YAML campaign config.

    Parameters
    ----------
    path
        The YAML file (`configs/example.yaml` lists every key).

    Returns
    -------
    Config
        The validated, immutable config.

    Raises
    ------
    ConfigError
        If the file cannot be read, is not YAML, or a field is invalid; the message names the
        file, the field and what was expected.

    Examples
    --------
    >>> import jamsweep
    >>> cfg = jamsweep.load_config("configs/demo.yaml")
    >>> cfg.name, cfg.system.n_particles
    ('demo', 512)
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read config: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {err}") from None
    return parse_config(data, path)
