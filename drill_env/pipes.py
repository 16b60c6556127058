"""API drill pipes of the paper's Table 8 and the unit helpers they need.

Diameters in the table are inches; everything this module returns is SI (metres).
"""

from __future__ import annotations

from dataclasses import dataclass

INCH_M = 0.0254
"""One inch in metres."""


@dataclass(frozen=True)
class PipeSpec:
    """One row of the paper's Table 8 (API drill pipe).

    Attributes:
        name: the paper's model name, e.g. ``"5 b"``.
        outside_diameter_in: outside diameter, inches.
        inside_diameter_in: inside diameter, inches.
        upset: True for the internal-external upset ("b") models, False for ordinary ("a").
    """

    name: str
    outside_diameter_in: float
    inside_diameter_in: float
    upset: bool

    @property
    def outside_diameter_m(self) -> float:
        """Outside diameter, m."""
        return self.outside_diameter_in * INCH_M

    @property
    def inside_diameter_m(self) -> float:
        """Inside diameter, m."""
        return self.inside_diameter_in * INCH_M


TABLE8: dict[str, PipeSpec] = {
    p.name: p
    for p in (
        PipeSpec("4 1/2 a", 4.5, 3.826, False),
        PipeSpec("4 1/2 b", 4.5, 3.640, True),
        PipeSpec("5 a", 5.0, 4.276, False),
        PipeSpec("5 b", 5.0, 4.000, True),
        PipeSpec("5 1/2 a", 5.5, 4.778, False),
        PipeSpec("5 1/2 b", 5.5, 4.670, True),
        PipeSpec("6 5/8 a", 6.625, 5.965, False),
        PipeSpec("6 5/8 b", 6.625, 5.901, True),
    )
}
"""The paper's Table 8, keyed by model name, in the paper's order."""

PIPE_NAMES: tuple[str, ...] = tuple(TABLE8)
"""Table 8 model names in the paper's order (smallest to largest)."""

DEFAULT_PIPE = "5 b"
"""The paper's default pipe (Table 1: 5 in / 4 in, shaded in Table 8)."""


def pipe_spec(name: str) -> PipeSpec:
    """Return the Table 8 row called ``name``.

    Raises:
        ValueError: if ``name`` is not one of :data:`PIPE_NAMES`.
    """
    try:
        return TABLE8[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"pipe: unknown drill pipe {name!r}; valid Table 8 names are {list(PIPE_NAMES)}"
        ) from None
