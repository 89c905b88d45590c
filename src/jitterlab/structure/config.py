"""The ``[structure]`` scenario table: how the structure stage meshes, reduces and truncates the
spacecraft of ``[spacecraft]`` (which describes the bus and the appendages themselves).

Offers
------
StructureConfig    mesh, reduction and truncation settings of the coupled free-free model
"""

from __future__ import annotations

import dataclasses

from jitterlab.config import param

__all__ = ["StructureConfig"]


@dataclasses.dataclass(frozen=True)
class StructureConfig:
    """The ``[structure]`` table: FE mesh, Craig-Bampton reduction and the modes kept."""

    boom_elements: int = param(12, ge=2, le=200, doc="beam elements per boom and per blanket strip")
    mass_matrix: str = param("consistent", choices=("consistent", "lumped"), doc="beam mass formulation")
    timoshenko: bool = param(False, doc="shear-deformable (Timoshenko) beam elements")
    fixed_interface_modes: int = param(40, ge=0, le=2000, doc="Craig-Bampton fixed-interface modes per appendage")
    max_frequency_hz: float = param(5.0, gt=0.0, le=1000.0, doc="keep coupled flexible modes up to this frequency")
    max_flexible_modes: int = param(0, ge=0, le=5000, doc="keep at most this many flexible modes (0: no limit)")
    damping_ratios: tuple[float, ...] = param((), ge=0.0, lt=1.0, estimate=True,
                                              doc="measured damping of the first coupled flexible modes, overriding "
                                              "the appendages' damping_ratio for as many modes as given",
                                              source="EST: empty by default (every mode takes its appendages' "
                                              "damping); for measured values, e.g. from the transfer-function test "
                                              "(jitterlab.telemetry.transfer)")
