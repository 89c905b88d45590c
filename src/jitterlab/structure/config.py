"""The ``[structure]`` scenario table: telescope mass properties, array-wing geometry and
stiffness, reduction and damping settings (SI; strings with units accepted in the TOML).

Every default marked ``estimate=True`` is an engineering estimate (EST in
../shared/reference/hst-parameters.md), not a published value. The boom wall thickness, the
blanket shear stiffness and the −V2 stiffness scale were chosen so that the coupled model
reproduces the paper's frequencies (≈0.1–0.12 Hz out-of-plane, ≈0.6–0.66 Hz in-plane, the two
wings ≈10 % apart); that is said where each is defined.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jitterlab.config import param
from jitterlab.errors import InputError

__all__ = ["StructureConfig", "HST_INERTIA"]

#: HST inertia about the c.g., V1-V2-V3 axes [kg·m²] (hst-parameters.md §1, SEC: course code /
#: Wie's textbook; the configuration epoch is not stated; entries treated as tensor elements).
HST_INERTIA = (36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0)


@dataclasses.dataclass(frozen=True)
class StructureConfig:
    """The ``[structure]`` table: rigid telescope + two solar-array wings (see `jitterlab.structure.wing`)."""

    # ---- rigid telescope
    telescope_mass: float = param(11110.0, unit="kg", gt=0.0, doc="telescope mass (whole vehicle)",
                                  source="PUB: 11,110 kg at launch, HubbleSite fact sheet (hst-parameters.md §1)")
    telescope_inertia: tuple[float, ...] = param(HST_INERTIA, unit="kg*m**2",
                                                 doc="inertia tensor about the c.g., row-major 3x3, V1-V2-V3",
                                                 source="SEC: hst-parameters.md §1 (course code; Wie)")
    mass_properties_include_arrays: bool = param(
        True, doc="true: telescope_mass/inertia are the whole vehicle's, so the arrays' rigid-body mass is "
        "subtracted from the rigid body before coupling", estimate=True,
        source="EST: a fact-sheet mass and a vehicle inertia normally include the arrays")
    # ---- geometry
    array_rotation: float = param(0.0, unit="rad", ge=-math.pi, le=math.pi, estimate=True,
                                  doc="rotation of both arrays about V2: 0 = array normal along +V3 (facing "
                                  "the Sun of the [orbit] attitude law), booms along ±V1; 90 deg = array plane "
                                  "V2-V3 (paper Figs. 7-8 and its transition model, tip forces along V1)",
                                  source="paper Fig. 1: arrays turn about V2 to face the Sun")
    attach_radius: float = param(2.1, unit="m", gt=0.0, estimate=True,
                                 doc="|V2| of the mast root (wing attach point) on the forward shell",
                                 source="EST: half the 4.2 m diameter (hst-parameters.md §1)")
    attach_v1: float = param(0.5, unit="m", estimate=True, doc="V1 of the attach points relative to the c.g.",
                             source="EST: forward shell, 0 to +1 m from the c.g. (hst-parameters.md §1)")
    mast_length: float = param(1.22, unit="m", gt=0.0, doc="primary-deployment mast length (along ±V2)",
                               source="PUB: 4-ft mast (hst-parameters.md §1); drum axis at |V2| ≈ 3.3 m")
    mast_bending_stiffness: float = param(8.0e4, unit="N*m**2", gt=0.0, estimate=True,
                                          doc="mast EI (and GJ = 0.77 EI)",
                                          source="EST: 0.1 m aluminium tube, 3 mm wall")
    mast_mass: float = param(8.0, unit="kg", ge=0.0, estimate=True, doc="mast mass (distributed)",
                             source="EST")
    wing_mass: float = param(159.0, unit="kg", gt=0.0, doc="mass of one wing (mast excluded)",
                             source="PUB (press): 350-lb array, Houston Chronicle (hst-parameters.md §3.1); "
                             "the drum/spar takes what the other parts leave")
    drum_length: float = param(2.5, unit="m", gt=0.0, doc="drum/spar length along V2 (= blanket width)",
                               source="PUB: wing 12.1 x 2.5 m (hst-parameters.md §3.1)")
    drum_bending_stiffness: float = param(4.0e5, unit="N*m**2", gt=0.0, estimate=True,
                                          doc="drum+spar EI (GJ = 0.77 EI)",
                                          source="EST: 0.2 m (PUB drum diameter) aluminium tube, 2 mm wall")
    actuator_mass: float = param(6.0, unit="kg", ge=0.0, estimate=True,
                                 doc="each of the two boom actuator assemblies, at the drum ends",
                                 source="EST")
    boom_offset: float = param(0.1, unit="m", ge=0.0, estimate=True,
                               doc="offset of the booms from the blanket plane, toward -normal (paper Fig. 2)",
                               source="EST: drum radius, from the ≈20 cm drum diameter (PUB)")
    # ---- blankets
    blanket_length: float = param(5.9, unit="m", gt=0.0, estimate=True,
                                  doc="deployed blanket / BI-STEM length, drum to spreader bar",
                                  source="EST: 12.1 m wing, central drum (hst-parameters.md §3.2)")
    blanket_areal_mass: float = param(1.0, unit="kg/m**2", gt=0.0, estimate=True,
                                      doc="blanket mass per area (cells, cover glass, Kapton, harness)",
                                      source="EST: 0.8-1.2 kg/m^2 (hst-parameters.md §3.2)")
    blanket_tension: float = param(10.0, unit="N", ge=0.0, estimate=True,
                                   doc="tension of one blanket, reacted drum <-> spreader bar: the booms carry "
                                   "it in compression as a follower load (hst-parameters.md §5.2 note)",
                                   source="EST: low end of 10-50 N (hst-parameters.md §3.2); the strings' "
                                   "stiffness raises the first out-of-plane mode, so 10 N keeps it near the "
                                   "paper's 0.12 Hz with the baseline boom")
    blanket_axial_stiffness: float = param(1.25e5, unit="N/m", gt=0.0, estimate=True,
                                           doc="membrane E·t of the blanket", source="EST: Kapton 2.5 GPa x 50 um")
    blanket_shear_stiffness: float = param(460.0, unit="N/m", ge=0.0, estimate=True,
                                           doc="effective in-plane membrane shear stiffness G·t of the "
                                           "blanket (cells on hinged, tension-stabilised panels)",
                                           source="EST, CHOSEN TO MATCH: puts the first in-plane wing modes near the "
                                           "paper's 0.6-0.66 Hz; no published value")
    n_strips: int = param(4, ge=1, doc="tensioned strips modelling one blanket across its width")
    # ---- booms (BI-STEM)
    boom_diameter: float = param(0.022, unit="m", gt=0.0, estimate=True, doc="BI-STEM diameter",
                                 source="EST: 22 mm (hst-parameters.md §3.2)")
    boom_wall: float = param(0.10e-3, unit="m", gt=0.0, estimate=True,
                             doc="effective wall of the two nested strips (I = π R³ t)",
                             source="EST: the baseline of hst-parameters.md §7 (EI = 80.7 N·m²); with the "
                             "blanket strings it puts the first out-of-plane modes at the paper's 0.11-0.12 Hz")
    boom_modulus: float = param(193e9, unit="Pa", gt=0.0, doc="Young's modulus", source="304/301 SS handbook")
    boom_shear_modulus: float = param(74e9, unit="Pa", gt=0.0, doc="shear modulus", source="SS handbook")
    boom_density: float = param(7900.0, unit="kg/m**3", gt=0.0, doc="density", source="SS handbook")
    boom_torsion_factor: float = param(0.05, gt=0.0, le=1.0, estimate=True,
                                       doc="torsion constant as a fraction of the closed tube's 2πR³t "
                                       "(open-section BI-STEM, strips partly interlocked)",
                                       source="EST: an open seam gives ~1e-4; friction between the strips raises it")
    spreader_bar_mass: float = param(3.5, unit="kg", ge=0.0, estimate=True, doc="spreader bar mass",
                                     source="EST: 2-5 kg (hst-parameters.md §3.2)")
    spreader_bar_bending_stiffness: float = param(2.0e4, unit="N*m**2", gt=0.0, estimate=True,
                                                  doc="spreader bar EI (GJ = 0.77 EI)", source="EST: 50 mm Al tube")
    wing_stiffness_scale: tuple[float, ...] = param(
        (1.0, 0.7), gt=0.0, estimate=True,
        doc="boom EI and blanket shear-stiffness factors of the (+V2, -V2) wings",
        source="EST: chosen so that the wings' first out-of-plane frequencies differ by 10 % (0.112 vs "
        "0.124 Hz; the strings, not scaled, carry part of the stiffness, hence not 0.81), the paper's "
        "assumption for the beating (Fig. 22); which wing is softer is not known")
    # ---- mesh and reduction
    boom_elements: int = param(12, ge=2, doc="beam elements per boom and per blanket strip")
    mass_matrix: str = param("consistent", choices=("consistent", "lumped"), doc="beam mass formulation")
    timoshenko: bool = param(False, doc="shear-deformable (Timoshenko) beam elements")
    fixed_interface_modes: int = param(40, ge=0, doc="Craig-Bampton fixed-interface modes per wing")
    max_frequency_hz: float = param(5.0, gt=0.0, doc="keep coupled flexible modes up to this frequency")
    max_flexible_modes: int = param(0, ge=0, doc="keep at most this many flexible modes (0: no limit)")
    # ---- damping
    damping_ratio: float = param(0.01, ge=0.0, lt=1.0, estimate=True, doc="modal damping of flexible modes",
                                 source="EST: 0.005-0.02 for deployed arrays (hst-parameters.md §3.2)")
    damping_ratios: tuple[float, ...] = param((), ge=0.0, lt=1.0, estimate=True,
                                              doc="per-mode damping of the first flexible modes, overriding "
                                              "damping_ratio for as many modes as given",
                                              source="EST: empty by default (every mode takes damping_ratio); for "
                                              "measured values, e.g. from the transfer-function test "
                                              "(jitterlab.telemetry.transfer), as hst-parameters.md §3.2 has none")

    def __post_init__(self):
        if len(self.telescope_inertia) != 9:
            raise InputError(f"telescope_inertia: expected 9 values (row-major 3x3), got {len(self.telescope_inertia)}")
        J = np.reshape(self.telescope_inertia, (3, 3))
        if not np.allclose(J, J.T):
            raise InputError("telescope_inertia: expected a symmetric 3x3 tensor")
        if np.linalg.eigvalsh(J).min() <= 0:
            raise InputError("telescope_inertia: expected a positive definite tensor")
        if len(self.wing_stiffness_scale) != 2:
            raise InputError("wing_stiffness_scale: expected two factors, (+V2 wing, -V2 wing)")

    @property
    def inertia(self) -> np.ndarray:
        """Telescope inertia tensor (3, 3) [kg·m²]."""
        return np.reshape(np.asarray(self.telescope_inertia, dtype=float), (3, 3))
