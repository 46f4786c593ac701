"""Typed results that keep item access: :class:`Risk` (what ``Plan.risk``
returns, the ``risk.json`` document) and :class:`Execution` (``Plan.execution``,
the flight in the world with aerodynamics).

Each wraps the dict the core gives (``r["risk"]["probability"]`` works as
before) and adds typed properties, ``to_dict()``, ``to_pandas()`` (pandas
optional) and pickling.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Iterator, Optional

__all__ = ["Result", "Risk", "Execution"]


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - exercised where pandas is absent
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pandas


class Result(Mapping):
    """A result read like the dict it wraps: ``r[key]``, ``key in r``,
    ``r.get``, ``r.keys()``; equal to another result or dict with the same items."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any]):
        self._data = dict(data)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def to_dict(self) -> dict[str, Any]:
        """The wrapped dict (a shallow copy)."""
        return dict(self._data)

    def __reduce__(self):
        return (type(self), (self._data,))


class Risk(Result):
    """A plan flown in perturbed worlds (``arslrm risk``; the ``risk.json`` document)."""

    __slots__ = ()

    @property
    def _risk(self) -> dict[str, Any]:
        return self._data["risk"]

    @property
    def probability(self) -> float:
        """Collisions over flights."""
        return self._risk["probability"]

    @property
    def interval(self) -> tuple[float, float]:
        """95 % Wilson interval of the probability."""
        lo, hi = self._risk["interval"]
        return (lo, hi)

    @property
    def collisions(self) -> int:
        """Flights that collided or diverged."""
        return self._risk["collisions"]

    @property
    def runs(self) -> int:
        """Perturbed flights."""
        return self._risk["runs"]

    @property
    def seed(self) -> int:
        """Seed of the perturbed worlds."""
        return self._risk["seed"]

    @property
    def min_clearance(self) -> Optional[dict[str, float]]:
        """Minimum clearance over the flights: n, min, q1, median, q3, max [m]."""
        return self._risk["min_clearance"]

    @property
    def worst(self) -> Optional[dict[str, Any]]:
        """The worst flight and the parts of its world that make it crash."""
        return self._risk["worst"]

    @property
    def flights(self) -> list[dict[str, Any]]:
        """Every flight, in world order (``risk.csv``'s rows)."""
        return self._risk["flights"]

    def to_pandas(self):
        """One row per perturbed flight (``risk.csv``'s columns)."""
        return _pandas().DataFrame(self.flights)

    def __repr__(self) -> str:
        lo, hi = self.interval
        return (
            f"Risk({self._data.get('planner')!r}, {self.collisions}/{self.runs} collided, "
            f"p = {self.probability:.3f} [{lo:.3f}, {hi:.3f}])"
        )


class Execution(Result):
    """A plan's flight in the world with aerodynamics: every ``TRACE_COLUMNS``
    array (numpy), the measurements, ``outcome``, ``first_violation``, ``crash``."""

    __slots__ = ()

    @property
    def collided(self) -> bool:
        """The flight violated the margin or the limits, or diverged."""
        return self._data["collided"]

    @property
    def outcome(self) -> str:
        """``completed``, ``collision`` or ``divergence``."""
        return self._data["outcome"]

    @property
    def min_clearance(self) -> Optional[float]:
        """Smallest exact clearance [m]."""
        return self._data["min_clearance"]

    @property
    def duration(self) -> float:
        """Flight duration [s]."""
        return self._data["duration"]

    @property
    def first_violation(self) -> Optional[dict[str, Any]]:
        """Where and when it first broke the margin (None when clear)."""
        return self._data.get("first_violation")

    def to_pandas(self):
        """The recorded columns, one row per step."""
        from ._core import TRACE_COLUMNS

        return _pandas().DataFrame({c: self._data[c] for c in TRACE_COLUMNS})

    def __repr__(self) -> str:
        return f"Execution({self.outcome}, collided={self.collided}, {self.duration:.2f} s)"
