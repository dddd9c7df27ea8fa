"""Named flat parameter vectors: the one place that owns names, masks and packing.

A :class:`ParameterLayout` is an ordered tuple of unique names (``j2.a``, ``j3.beta``,
``base.rz``, ``tool.z``, and, in identification, ``rig.x``, ``w1.offset`` …). Selection is by
exact name or shell-style glob (``j*.theta``, ``base.*``), never by substring.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import ModelError
from wirecal.geometry import as_float_array
from wirecal.kinematics._units import parameter_unit


@dataclass(frozen=True)
class ParameterLayout:
    """Ordered unique parameter names with packing, unpacking and glob masks."""

    names: tuple[str, ...]

    def __post_init__(self) -> None:
        names = tuple(self.names)
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ModelError(f"parameter names must be unique, repeated: {dup}")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "_index", {n: i for i, n in enumerate(names)})

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index  # type: ignore[attr-defined]

    def __add__(self, other: ParameterLayout) -> ParameterLayout:
        return ParameterLayout(self.names + other.names)

    def index(self, name: str) -> int:
        """Position of ``name``; unknown names raise :class:`ModelError` listing the known."""
        try:
            return self._index[name]  # type: ignore[attr-defined]
        except KeyError:
            raise ModelError(
                f"unknown parameter {name!r}; known parameters start {list(self.names[:8])}"
            ) from None

    def units(self) -> tuple[str, ...]:
        """SI unit of every parameter (:func:`wirecal.kinematics.parameter_unit`)."""
        return tuple(parameter_unit(n) for n in self.names)

    def is_angle(self) -> NDArray[np.bool_]:
        """True where a parameter is an angle [rad], shape (n,)."""
        return np.array([u == "rad" for u in self.units()], dtype=bool)

    def select(self, patterns: str | Iterable[str]) -> NDArray[np.bool_]:
        """Mask of the names matching any of ``patterns`` (exact names or globs).

        A pattern that matches nothing raises :class:`ModelError`: a typo in ``--free`` must
        not silently free nothing.
        """
        if isinstance(patterns, str):
            patterns = [patterns]
        mask = np.zeros(len(self.names), dtype=bool)
        for pattern in patterns:
            hit = np.array([fnmatch.fnmatchcase(n, pattern) for n in self.names], dtype=bool)
            if not hit.any():
                raise ModelError(f"parameter pattern {pattern!r} matches no parameter")
            mask |= hit
        return mask

    def mask(
        self, free: str | Iterable[str] | None = None, fix: str | Iterable[str] | None = None
    ) -> NDArray[np.bool_]:
        """Free mask: ``free`` patterns (all when ``None``) minus ``fix`` patterns."""
        m = np.ones(len(self.names), dtype=bool) if free is None else self.select(free)
        if fix is not None:
            m &= ~self.select(fix)
        return m

    def pack(self, values: Mapping[str, float], default: ArrayLike | None = None) -> NDArray:
        """Flat vector from a ``{name: value}`` mapping; missing names from ``default``."""
        what = f"{len(self.names)} numbers"
        out = (
            np.zeros(len(self.names))
            if default is None
            else as_float_array(default, "default", what, ModelError).copy()
        )
        if out.shape != (len(self.names),):
            raise ModelError(f"default must have {len(self.names)} values, got {out.shape}")
        for name, value in values.items():
            out[self.index(name)] = float(value)
        return out

    def unpack(self, vector: ArrayLike) -> dict[str, float]:
        """``{name: value}`` from a flat vector (any values: a std vector may hold inf)."""
        v = as_float_array(vector, "vector", f"{len(self.names)} numbers", ModelError).ravel()
        if v.shape != (len(self.names),):
            raise ModelError(f"vector must have {len(self.names)} values, got {v.shape}")
        return {n: float(x) for n, x in zip(self.names, v, strict=True)}

    def subset(self, mask: ArrayLike) -> ParameterLayout:
        """The layout of the names where ``mask`` is true."""
        m = np.asarray(mask, dtype=bool)
        return ParameterLayout(tuple(n for n, keep in zip(self.names, m, strict=True) if keep))

    def names_where(self, mask: Sequence[bool] | NDArray[np.bool_]) -> list[str]:
        return [n for n, keep in zip(self.names, mask, strict=True) if keep]
