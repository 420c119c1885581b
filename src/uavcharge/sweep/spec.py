"""The sweep file: a base scenario, the parameters to vary, the seeds and the metrics to keep.

A sweep file is TOML::

    preset = "paper"                 # or: scenario = "base.toml" (relative to the sweep file)
    seeds = {start = 0, count = 20}  # or: seeds = [0, 1, 2]
    metrics = ["coverage_time_s"]    # optional; default: every summary key
    chunk = 50                       # optional: runs per Dask task and per run file

    [grid]                           # Cartesian product
    "fleet.n_mbs" = [10, 25, 50]

    [zip]                            # varied together, equal lengths
    "policy.stage1" = ["random", "milp"]
    "policy.stage2" = ["random", "milp"]
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import tomli_w
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    model_validator,
)

from uavcharge.scenario import MAX_SEED, Scenario, ScenarioError, read_toml

__all__ = ["MAX_CHUNK", "SeedRange", "SweepError", "SweepSpec"]

MAX_CHUNK = 10_000  # runs in one chunk at the most (one file of a few MB)
Seed = Annotated[int, Field(ge=0, le=MAX_SEED, strict=True)]


class SweepError(ScenarioError):
    """A sweep file, or the output folder it is run into, is invalid; the message says why."""


class SeedRange(BaseModel):
    """``seeds = {start = 0, count = 20}``: the seeds start, start + 1, …, start + count - 1."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    start: Seed = 0
    count: Annotated[int, Field(ge=1, le=10_000_000, strict=True)]

    @model_validator(mode="after")
    def _last_fits(self) -> SeedRange:
        if self.start + self.count - 1 > MAX_SEED:
            raise ValueError(
                f"the last seed, start + count - 1 = {self.start + self.count - 1}, "
                f"must be at most {MAX_SEED}"
            )
        return self


def _seeds_form(value: Any) -> str:
    # Picks the one form to validate against, so an error names only that form's fields.
    return "range" if isinstance(value, dict | SeedRange) else "list"


class SweepSpec(BaseModel):
    """A validated sweep file; see the module docstring for the format."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    preset: str | None = None
    scenario: Path | None = None  # resolved against the sweep file's folder by `from_toml`
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    zipped: dict[str, list[Any]] = Field(default_factory=dict, alias="zip")
    seeds: Annotated[
        Annotated[list[Seed], Field(min_length=1), Tag("list")]
        | Annotated[SeedRange, Tag("range")],
        Discriminator(_seeds_form),
    ] = Field(default_factory=lambda: [0])
    metrics: list[str] | None = None
    # Runs per Dask task and per run file; None sizes chunks from an estimate (sweep.chunks).
    # How the runs are sent, not what they are: it is no part of the sweep's identity.
    chunk: Annotated[int, Field(ge=1, le=MAX_CHUNK, strict=True)] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> SweepSpec:
        if (self.preset is None) == (self.scenario is None):
            raise ValueError("give exactly one base: preset = NAME or scenario = FILE")
        for table, lists in (("grid", self.grid), ("zip", self.zipped)):
            for key, values in lists.items():
                if not values:
                    raise ValueError(f"{table}.{key} must list at least one value")
        both = sorted(set(self.grid) & set(self.zipped))
        if both:
            raise ValueError(f"{', '.join(both)} appears in both grid and zip")
        lengths = {key: len(values) for key, values in self.zipped.items()}
        if len(set(lengths.values())) > 1:
            found = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            raise ValueError(f"zip lists must have equal lengths ({found})")
        seeds = self.seed_list
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds lists a seed twice: {seeds}")
        if self.metrics is not None and not self.metrics:
            raise ValueError("metrics must name at least one summary key (omit it to keep all)")
        return self

    # ------------------------------------------------------------------ derived
    @property
    def seed_list(self) -> list[int]:
        """The seeds, in order."""
        if isinstance(self.seeds, SeedRange):
            return list(range(self.seeds.start, self.seeds.start + self.seeds.count))
        return list(self.seeds)

    @property
    def parameters(self) -> list[str]:
        """The dotted keys that vary, grid keys first, in file order."""
        return [*self.grid, *self.zipped]

    def base_scenario(self) -> Scenario:
        """The scenario every task starts from."""
        if self.preset is not None:
            return Scenario.preset(self.preset)
        if self.scenario is None:  # the validator guarantees one base; invariants raise
            raise SweepError("a sweep needs a base: give 'preset' or 'scenario'")
        return Scenario.from_toml(self.scenario)

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, data: dict[str, Any], *, base_dir: Path | None = None) -> SweepSpec:
        """Validate a mapping; a relative ``scenario`` path is taken relative to ``base_dir``."""
        try:
            spec = cls.model_validate(data)
        except ValidationError as exc:
            raise SweepError(_describe(exc)) from None
        if spec.scenario is not None and base_dir is not None and not spec.scenario.is_absolute():
            spec = spec.model_copy(update={"scenario": (base_dir / spec.scenario).resolve()})
        return spec

    @classmethod
    def from_toml(cls, path: str | Path) -> SweepSpec:
        """Read and validate a sweep file; raise :class:`SweepError` naming the bad field."""
        path = Path(path)
        data = read_toml(path, "sweep file", SweepError)
        try:
            return cls.build(data, base_dir=path.parent)
        except SweepError as exc:
            raise SweepError(f"sweep file {str(path)!r}: {exc}") from None

    def to_toml(self) -> str:
        """The spec as a sweep file; a ``scenario`` path is written absolute so the copy runs."""
        data = self.model_dump(mode="json", by_alias=True, exclude_none=True)
        if self.scenario is not None:
            data["scenario"] = str(self.scenario.resolve())
        return tomli_w.dumps(data)


def _describe(exc: ValidationError) -> str:
    parts = []
    for err in exc.errors():
        loc = [str(p) for p in err["loc"]]
        if loc[:1] == ["seeds"] and loc[1:2] in (["list"], ["range"]):
            del loc[1]  # the form's tag, not a field the user wrote
        field = ".".join(loc)
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            parts.append(f"{field}: unknown key")
        elif err["type"] == "missing":
            parts.append(f"{field}: required")
        elif not field:
            parts.append(msg)
        else:
            parts.append(f"{field}={err.get('input')!r}: {msg}")
    return "; ".join(parts)
