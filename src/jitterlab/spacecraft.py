"""The spacecraft, described once: bus, appendages, booms, mechanisms, materials and finishes.

A scenario's ``[spacecraft]`` table describes physical objects, not stage inputs (pvlib's
``PVSystem`` / ``Array`` / ``Mount`` is the model). Every stage derives what it needs from it:
the thermal cross-section of a boom, the FE beam's section properties (EI, EA, GJ, mass per
length) and the thermoelastic loads all come from the same sleeves and the same material, so
the loads load the beam the structure stage builds.

Tables
------
``[spacecraft.bus]``                      mass, inertia, c.g., whether they include the appendages
``[spacecraft.appendages.NAME]``          one appendage; ``kind`` is one of `APPENDAGE_KINDS`:

- ``"bistem_wing"`` — a roll-out blanket wing (HST SA-I / SA-II style): mast, central drum
  (friction, optional brake), one or two blankets, two BI-STEM booms per blanket, spreader bars
  and a tension compensator (rails with friction, or bedsprings);
- ``"hinged_panels"`` — a rigid panel array on spring-damper hinges;
- ``"tip_mass_boom"`` — a boom with a tip mass (antenna, magnetometer).

``[spacecraft.templates.NAME]``           an appendage defined once; an appendage with
                                          ``template = "NAME"`` starts from it and changes only
                                          what it writes (per-instance overrides)
``[spacecraft.materials.NAME]``           user materials beside the built-in `MATERIALS`
``[spacecraft.surfaces.NAME]``            user surface finishes beside the built-in ones

The booms' geometry: ``boom.section`` is ``"bistem"`` (two overlapping open sleeves, seams
diametrically opposed), ``"stem"`` (one open sleeve) or ``"tube"`` (a closed thin tube); the
section properties come from `boom_section`, exactly (arc integrals of the same sleeves that the
thermal network discretises).

The array normal follows the Sun about the appendage's drive axis (`appendage_frame`) unless the
appendage sets ``orientation = "fixed"`` with its ``fixed_normal``.

Offers
------
SpacecraftConfig, BusConfig, BoomConfig, BlanketConfig, DrumConfig, CompensatorConfig,
BistemWingConfig, HingedPanelsConfig, TipMassBoomConfig, MaterialConfig    the tables
APPENDAGE_KINDS                     kind -> table class
MATERIALS                           built-in materials by name
expand_templates(raw)               resolve ``template =`` references in a raw scenario
material(spacecraft, name)          a material by name (user table first, then built-in)
boom_section(boom, material, ...)   the boom's section properties (EA, EI, GJ, mass per length)
appendage_frame(app, sun_B)         the appendage's (length, width, normal) axes in the body frame
AppendageFrame                      those axes and the mount point
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
from collections.abc import Mapping
from typing import Any

import numpy as np

from jitterlab.config import param, parse_section
from jitterlab.errors import InputError
from jitterlab.thermal.config import (ContactConfig, ShieldConfig, SleeveConfig, SurfaceConfig,
                                      DEFAULT_SURFACES)

__all__ = [
    "SpacecraftConfig", "BusConfig", "BoomConfig", "BlanketConfig", "DrumConfig", "CompensatorConfig",
    "BistemWingConfig", "HingedPanelsConfig", "TipMassBoomConfig", "MaterialConfig", "APPENDAGE_KINDS",
    "MATERIALS", "expand_templates", "material", "boom_section", "BoomSectionProperties", "appendage_frame",
    "AppendageFrame", "wings", "surfaces",
]


# --------------------------------------------------------------------------- materials
@dataclasses.dataclass(frozen=True, kw_only=True)
class MaterialConfig:
    """A structural material with its thermal properties (constant unless built in)."""

    youngs_modulus: float = param(unit="Pa", gt=0.0, doc="Young's modulus E")
    shear_modulus: float = param(unit="Pa", gt=0.0, doc="shear modulus G")
    density: float = param(unit="kg/m**3", gt=0.0, doc="density ρ")
    expansion: float = param(unit="1/K", ge=0.0, doc="linear thermal expansion coefficient α")
    conductivity: float = param(unit="W/(m*K)", gt=0.0, doc="thermal conductivity k")
    specific_heat: float = param(unit="J/(kg*K)", gt=0.0, doc="specific heat c_p")
    source: str = param("", doc="where the values come from")
    #: name of a built-in k(T), c_p(T) law (NIST fits) that replaces the constants in the thermal
    #: network; empty for the constants
    thermal_law: str = param("", choices=("", "ss304"), doc="temperature-dependent k(T), c_p(T) law "
                             "('ss304': NIST fits of AISI 304) replacing conductivity/specific_heat in the "
                             "thermal network")


#: Built-in materials. Handbook values (Incropera Table A.1; MIL-HDBK-5 for the moduli).
MATERIALS = types.MappingProxyType({
    # 301/304 stainless, the BI-STEM strip: E 193 GPa (hst-parameters.md §3.2: 193-200 GPa);
    # α EST 17e-6 /K (16-17e-6 for 301/17-7PH, §3.2); k(T), c_p(T) from the NIST 304 fits.
    "stainless-304": MaterialConfig(youngs_modulus=193e9, shear_modulus=74e9, density=7900.0, expansion=17e-6,
                                    conductivity=14.9, specific_heat=477.0, thermal_law="ss304",
                                    source="handbook 301/304 stainless; α EST (hst-parameters.md §3.2); "
                                    "NIST k(T), c_p(T)"),
    "beryllium-copper": MaterialConfig(youngs_modulus=128e9, shear_modulus=48e9, density=8250.0, expansion=17.8e-6,
                                       conductivity=105.0, specific_heat=420.0,
                                       source="handbook C17200 (STEM booms)"),
    "aluminium-6061": MaterialConfig(youngs_modulus=68.9e9, shear_modulus=26e9, density=2700.0, expansion=23.6e-6,
                                     conductivity=167.0, specific_heat=896.0, source="handbook 6061-T6"),
    "titanium-6al4v": MaterialConfig(youngs_modulus=113.8e9, shear_modulus=44e9, density=4430.0, expansion=8.6e-6,
                                     conductivity=6.7, specific_heat=526.0, source="handbook Ti-6Al-4V"),
    "cfrp-m55j": MaterialConfig(youngs_modulus=300e9, shear_modulus=5e9, density=1650.0, expansion=-0.5e-6,
                                conductivity=40.0, specific_heat=800.0,
                                source="EST: quasi-unidirectional M55J/epoxy laminate along the boom"),
})


# --------------------------------------------------------------------------- parts
@dataclasses.dataclass(frozen=True, kw_only=True)
class BusConfig:
    """``[spacecraft.bus]``: the rigid bus (for HST, the telescope) and its mass properties."""

    mass: float = param(unit="kg", gt=0.0, doc="mass (of the whole vehicle if include_appendages)")
    inertia: tuple[float, ...] = param(unit="kg*m**2", doc="inertia tensor about the c.g., row-major 3x3, body axes")
    cg: tuple[float, ...] = param((0.0, 0.0, 0.0), unit="m",
                                  doc="c.g. of those mass properties in the body frame (mount points are "
                                  "given in the same frame)")
    include_appendages: bool = param(True, estimate=True,
                                     doc="true: mass, inertia and c.g. are the whole vehicle's, so the appendages' "
                                     "rigid-body mass is subtracted before coupling",
                                     source="EST: a fact-sheet mass and a vehicle inertia normally include them")

    def __post_init__(self):
        if len(self.inertia) != 9:
            raise InputError(f"inertia: expected 9 values (row-major 3x3), got {len(self.inertia)}")
        J = np.reshape(self.inertia, (3, 3))
        if not np.allclose(J, J.T):
            raise InputError("inertia: expected a symmetric 3x3 tensor")
        if np.linalg.eigvalsh(J).min() <= 0:
            raise InputError("inertia: expected a positive definite tensor")
        if len(self.cg) != 3:
            raise InputError(f"cg: expected 3 coordinates, got {len(self.cg)}")

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia tensor (3, 3) [kg·m²]."""
        return np.reshape(np.asarray(self.inertia, dtype=float), (3, 3))


@dataclasses.dataclass(frozen=True, kw_only=True)
class BoomConfig:
    """A boom: length, cross-section, material, optics and shield — defined once, read by the
    thermal network, the FE beam and the thermoelastic loads alike."""

    length: float = param(unit="m", gt=0.0, doc="deployed length, root to tip")
    section: str = param("bistem", choices=("bistem", "stem", "tube"),
                         doc="'bistem': two open sleeves nested, seams opposed; 'stem': one open sleeve; "
                         "'tube': a closed thin tube (the outer sleeve with no seam)")
    diameter: float = param(unit="m", gt=0.0, le=1.0, doc="outer diameter")
    material: str = param("stainless-304", doc="material name (built-in or [spacecraft.materials])")
    outer: SleeveConfig = param(SleeveConfig(), doc="outer sleeve (the only one of a STEM or tube)")
    inner: SleeveConfig = param(SleeveConfig(), doc="inner sleeve of a BI-STEM")
    contact: ContactConfig = param(ContactConfig(), doc="inter-sleeve contact conductance of a BI-STEM")
    shield: ShieldConfig = param(ShieldConfig(), doc="thermal shield around the boom")
    torsion_factor: float = param(0.05, gt=0.0, le=1.0, estimate=True,
                                  doc="torsion constant as a fraction of the closed tube's 2πR³t of the same wall",
                                  source="EST: an open seam gives ~1e-4; friction between the strips raises it")
    max_length_factor: float = param(0.5, gt=0.0, le=1.0,
                                     doc="the compressive pre-load may use at most this fraction of the boom's "
                                     "critical (follower, Beck's column) load 20.05 EI/L²")

    def __post_init__(self):
        t_wall = self.outer.thickness + (self.inner.thickness if self.section == "bistem" else 0.0)
        if t_wall >= 0.25 * self.diameter:
            raise InputError(f"wall thickness ({t_wall:g} m) must be well below the radius ({0.5 * self.diameter:g} m)")
        if self.shield.enabled and self.shield.diameter <= self.diameter * 1.05:
            raise InputError(f"shield.diameter ({self.shield.diameter:g} m) must exceed the boom diameter "
                             f"({self.diameter:g} m) by a visible gap")


@dataclasses.dataclass(frozen=True, kw_only=True)
class BlanketConfig:
    """A solar-cell blanket rolled out from the drum to the spreader bar (its length is the
    boom's, its width the drum's)."""

    areal_mass: float = param(1.0, unit="kg/m**2", gt=0.0, estimate=True,
                              doc="mass per area (cells, cover glass, Kapton, harness)",
                              source="EST: 0.8-1.2 kg/m^2 (hst-parameters.md §3.2)")
    tension: float = param(10.0, unit="N", ge=0.0, estimate=True,
                           doc="tension of the blanket, reacted drum <-> spreader bar: the booms carry it in "
                           "compression as a follower load",
                           source="EST: low end of 10-50 N (hst-parameters.md §3.2)")
    axial_stiffness: float = param(1.25e5, unit="N/m", gt=0.0, estimate=True, doc="membrane E·t",
                                   source="EST: Kapton 2.5 GPa x 50 um")
    shear_stiffness: float = param(460.0, unit="N/m", ge=0.0, estimate=True,
                                   doc="effective in-plane membrane shear stiffness G·t (cells on hinged, "
                                   "tension-stabilised panels)", source="EST: no published value")
    n_strips: int = param(4, ge=1, le=64, doc="tensioned strips modelling the blanket across its width")
    expansion: float = param(6e-6, unit="1/K", ge=0.0, estimate=True,
                             doc="effective thermal expansion along its length",
                             source="EST: silicon cells and cover glass (2.6-3e-6) on Kapton (20e-6)")
    absorptance: float = param(0.75, gt=0.0, le=1.0, estimate=True, doc="solar absorptance of the cell side",
                               source="EST: typical BSFR silicon cells with cover glass")
    emittance: float = param(1.6, gt=0.0, le=2.0, estimate=True,
                             doc="sum of the front and back hemispherical emittances",
                             source="EST: 0.8 cover glass + 0.8 Kapton back")
    specific_heat: float = param(810.0, unit="J/(kg*K)", gt=0.0, estimate=True,
                                 doc="specific heat of the blanket laminate (heat capacity per area = "
                                 "areal_mass x specific_heat)",
                                 source="EST: cells, glass and Kapton, 700-1000 J/(kg K)")


@dataclasses.dataclass(frozen=True, kw_only=True)
class DrumConfig:
    """The blanket drum on its bearings (one per wing)."""

    length: float = param(2.5, unit="m", gt=0.0, doc="drum/spar length along the drive axis (= blanket width)")
    radius: float = param(0.1, unit="m", gt=0.0, doc="drum radius")
    bending_stiffness: float = param(4.0e5, unit="N*m**2", gt=0.0, estimate=True, doc="drum+spar EI (GJ = 0.77 EI)",
                                     source="EST: 0.2 m aluminium tube, 2 mm wall")
    inertia: float = param(0.5, unit="kg*m**2", gt=0.0, estimate=True,
                           doc="drum + rolled-up remainder of the blankets about its axis",
                           source="EST: 0.2 m drum of a few kg plus the stowed blanket roll")
    static_torque: float = param(0.20, unit="N*m", ge=0.0, estimate=True, doc="bearing breakaway friction torque",
                                 source="EST: a few percent of the negator-spring torque")
    kinetic_torque: float = param(0.12, unit="N*m", ge=0.0, estimate=True, doc="bearing kinetic friction torque",
                                  source="EST: 60 % of the static torque, typical dry-lubricant ratio")
    stribeck_velocity: float = param(1e-4, unit="rad/s", ge=0.0, estimate=True,
                                     doc="Stribeck velocity of the bearing friction", source="EST: 1e-5 m/s at the rim")
    damping_ratio: float = param(0.05, ge=0.0, lt=1.0, estimate=True,
                                 doc="viscous damping of the drum-blanket oscillator", source="EST")
    brake: bool = param(False, doc="drum brake engaged after deployment: the drum does not rotate, so it cannot slip")
    actuator_mass: float = param(6.0, unit="kg", ge=0.0, estimate=True,
                                 doc="each of the two boom actuator assemblies, at the drum ends", source="EST")

    def __post_init__(self):
        if self.static_torque < self.kinetic_torque:
            raise InputError(f"static_torque ({self.static_torque:g}) must not be below kinetic_torque "
                             f"({self.kinetic_torque:g})")


@dataclasses.dataclass(frozen=True, kw_only=True)
class CompensatorConfig:
    """The spreader-bar boom-length compensation at the boom tips."""

    kind: str = param("rails", choices=("rails", "bedsprings"),
                      doc="'rails': tapes, rollers and springs, the spreader bar sliding on rails with dry "
                      "friction; 'bedsprings': soft springs, no sliding")
    spring_stiffness: float = param(2000.0, unit="N/m", gt=0.0, estimate=True,
                                    doc="compensator tension-spring stiffness at one rail",
                                    source="EST: soft enough to absorb the ≈1 in. boom mismatch at tens of N")
    bedspring_stiffness: float = param(300.0, unit="N/m", gt=0.0, estimate=True,
                                       doc="total stiffness of the bedsprings at one boom tip",
                                       source="EST: 'soft bedsprings' (paper); 15 springs of ≈40 N/m")
    static_force: float = param(2.0, unit="N", ge=0.0, estimate=True, doc="rail breakaway friction",
                                source="EST: rollers and tapes under the blanket tension, μ_s ≈ 0.07")
    kinetic_force: float = param(1.2, unit="N", ge=0.0, estimate=True, doc="rail kinetic friction",
                                 source="EST: 60 % of static")
    stribeck_velocity: float = param(1e-5, unit="m/s", ge=0.0, estimate=True,
                                     doc="Stribeck velocity of the rail friction", source="EST")
    damping_ratio: float = param(0.05, ge=0.0, lt=1.0, estimate=True,
                                 doc="viscous damping of the slider on its spring", source="EST")

    def __post_init__(self):
        if self.static_force < self.kinetic_force:
            raise InputError(f"static_force ({self.static_force:g}) must not be below kinetic_force "
                             f"({self.kinetic_force:g})")


def _vec3(v, what):
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise InputError(f"{what}: expected 3 finite components, got {list(v)}")
    return np.asarray(v, dtype=float)


def _unit3(v, what):
    a = _vec3(v, what)
    n = float(np.linalg.norm(a))
    if n == 0:
        raise InputError(f"{what}: expected a non-zero vector")
    return a / n


@dataclasses.dataclass(frozen=True, kw_only=True)
class BistemWingConfig:
    """A roll-out blanket wing on BI-STEM booms (``kind = "bistem_wing"``).

    Geometry: the mast runs from the ``mount`` point along ``drive_axis`` (outward, the array
    drive's rotation axis) to the drum, which runs on along it; the blankets roll out from the
    drum along ± the length axis ℓ, their booms offset by ``boom_offset`` behind the blanket plane.
    The array normal n follows the Sun about the drive axis (`appendage_frame`).
    """

    kind: str = param("bistem_wing", choices=("bistem_wing",), doc="appendage kind")
    mount: tuple[float, ...] = param(unit="m", doc="mast root (the wing's interface) in the body frame")
    drive_axis: tuple[float, ...] = param(doc="outward unit vector along the mast and drum (the drive's axis)")
    mirror: bool = param(False, doc="a mirror image: the first blanket rolls out along n x w instead of w x n "
                         "(for a wing opposite another, so that both first blankets point the same way)")
    orientation: str = param("sun", choices=("sun", "fixed"),
                             doc="'sun': the array normal tracks the Sun about the drive axis; 'fixed': fixed_normal")
    fixed_normal: tuple[float, ...] = param((0.0, 0.0, 1.0), doc="array normal in the body frame when fixed")
    mass: float = param(unit="kg", gt=0.0, doc="mass of the wing, mast excluded (the drum and spar take what "
                        "the other parts leave)")
    mast_length: float = param(1.22, unit="m", gt=0.0, doc="primary-deployment mast length")
    mast_bending_stiffness: float = param(8.0e4, unit="N*m**2", gt=0.0, estimate=True,
                                          doc="mast EI (GJ = 0.77 EI)", source="EST: 0.1 m aluminium tube, 3 mm wall")
    mast_mass: float = param(8.0, unit="kg", ge=0.0, estimate=True, doc="mast mass (distributed)", source="EST")
    blankets: tuple[str, ...] = param(("fwd", "aft"), doc="names of the blankets: the first rolls out along +ℓ, "
                                      "the second (if any) along -ℓ")
    blanket: BlanketConfig = param(BlanketConfig(), doc="the blankets (both alike)")
    boom: BoomConfig = param(doc="the BI-STEM booms (two per blanket, all alike)")
    boom_offset: float = param(0.1, unit="m", gt=0.0, estimate=True,
                               doc="offset of the booms from the blanket plane, toward -n (a tension change ΔT "
                               "puts ΔT·offset/L out of plane at the tip)",
                               source="EST: the drum radius, from the ≈20 cm drum diameter")
    drum: DrumConfig = param(DrumConfig(), doc="the drum and its bearings")
    spreader_bar_mass: float = param(3.5, unit="kg", ge=0.0, estimate=True, doc="spreader bar mass",
                                     source="EST: 2-5 kg (hst-parameters.md §3.2)")
    spreader_bar_bending_stiffness: float = param(2.0e4, unit="N*m**2", gt=0.0, estimate=True,
                                                  doc="spreader bar EI (GJ = 0.77 EI)", source="EST: 50 mm Al tube")
    compensator: CompensatorConfig = param(CompensatorConfig(), doc="the boom-length compensator at the tips")
    seams_away_blanket: str = param("", doc="the blanket whose booms have their seams away from the Sun (the "
                                    "other's face it); '' for the first blanket")
    bowed_boom: str = param("", doc="a boom with a permanent bow, 'BLANKET/inboard' or 'BLANKET/outboard' ('' none)")
    bow_tip_deflection: float = param(0.0, unit="m", ge=0.0, estimate=True, doc="tip offset of that bow",
                                      source="EST")
    stiffness_factor: float = param(1.0, gt=0.0, le=2.0, estimate=True,
                                    doc="factor on the booms' bending stiffness and the blanket shear stiffness "
                                    "of this wing (1: as built from the section; the loads use the same EI)",
                                    source="EST: 1 unless a wing is known to differ (e.g. from a measured mode)")
    damping_ratio: float = param(0.01, ge=0.0, lt=1.0, estimate=True,
                                 doc="modal damping of the wing's flexible motion (coupled modes take the "
                                 "kinetic-energy-weighted mean of their appendages')",
                                 source="EST: 0.005-0.02 for deployed arrays (hst-parameters.md §3.2)")

    def __post_init__(self):
        _vec3(self.mount, "mount")
        w = _unit3(self.drive_axis, "drive_axis")
        if self.orientation == "fixed":
            n = _unit3(self.fixed_normal, "fixed_normal")
            if abs(float(n @ w)) > 0.99:
                raise InputError("fixed_normal: expected a direction not along drive_axis")
        if not 1 <= len(self.blankets) <= 2 or len(set(self.blankets)) != len(self.blankets):
            raise InputError(f"blankets: expected one or two distinct names, got {list(self.blankets)}")
        for b in self.blankets:
            if not b or "/" in b or ":" in b:
                raise InputError(f"blankets: {b!r} is not a valid name (no '/', ':' or empty)")
        if self.seams_away_blanket and self.seams_away_blanket not in self.blankets:
            raise InputError(f"seams_away_blanket: expected one of {list(self.blankets)}, got {self.seams_away_blanket!r}")
        if self.bowed_boom:
            allowed = [f"{b}/{e}" for b in self.blankets for e in ("inboard", "outboard")]
            if self.bowed_boom not in allowed:
                raise InputError(f"bowed_boom: expected '' or one of {', '.join(allowed)}, got {self.bowed_boom!r}")
        if self.bow_tip_deflection > self.boom.length:
            raise InputError("bow_tip_deflection: expected a value below boom.length")
        if self.boom.section != "bistem":
            raise InputError(f"boom.section: a BI-STEM wing needs 'bistem' booms, got {self.boom.section!r}")

    @property
    def seams_away(self) -> str:
        """The blanket whose booms have their seams away from the Sun."""
        return self.seams_away_blanket or self.blankets[-1]


@dataclasses.dataclass(frozen=True, kw_only=True)
class HingedPanelsConfig:
    """A rigid panel array on spring-damper hinges (``kind = "hinged_panels"``): a yoke from the
    mount along ``deploy_axis``, then ``n_panels`` rigid panels in a row, each hinged about
    ``hinge_axis`` to the previous one (the first to the yoke)."""

    kind: str = param("hinged_panels", choices=("hinged_panels",), doc="appendage kind")
    mount: tuple[float, ...] = param(unit="m", doc="root hinge of the yoke in the body frame")
    hinge_axis: tuple[float, ...] = param(doc="unit vector of the hinge lines")
    deploy_axis: tuple[float, ...] = param(doc="unit vector along which the panels extend (normal to hinge_axis)")
    n_panels: int = param(1, ge=1, le=20, doc="panels in the row")
    panel_length: float = param(unit="m", gt=0.0, doc="panel length along deploy_axis")
    panel_width: float = param(unit="m", gt=0.0, doc="panel width along hinge_axis")
    panel_mass: float = param(unit="kg", gt=0.0, doc="mass of one panel")
    hinge_stiffness: float = param(unit="N*m/rad", gt=0.0, doc="rotational stiffness of each hinge")
    hinge_damping: float = param(0.0, unit="N*m*s/rad", ge=0.0, doc="viscous damping of each hinge")
    yoke_length: float = param(0.0, unit="m", ge=0.0, doc="rigid yoke between the mount and the first hinge")
    damping_ratio: float = param(0.005, ge=0.0, lt=1.0, estimate=True,
                                 doc="structural modal damping besides the hinge dampers",
                                 source="EST: 0.2-1 % for panel arrays")

    def __post_init__(self):
        _vec3(self.mount, "mount")
        h = _unit3(self.hinge_axis, "hinge_axis")
        d = _unit3(self.deploy_axis, "deploy_axis")
        if abs(float(h @ d)) > 1e-6:
            raise InputError("deploy_axis: expected a direction normal to hinge_axis")


@dataclasses.dataclass(frozen=True, kw_only=True)
class TipMassBoomConfig:
    """A boom with a tip mass (``kind = "tip_mass_boom"``: antenna, magnetometer)."""

    kind: str = param("tip_mass_boom", choices=("tip_mass_boom",), doc="appendage kind")
    mount: tuple[float, ...] = param(unit="m", doc="boom root in the body frame")
    axis: tuple[float, ...] = param(doc="unit vector along the boom, outward")
    boom: BoomConfig = param(doc="the boom")
    tip_mass: float = param(unit="kg", ge=0.0, doc="tip mass")
    tip_inertia: tuple[float, ...] = param((0.0, 0.0, 0.0), unit="kg*m**2",
                                           doc="principal inertias of the tip mass about its c.g. (body axes)")
    damping_ratio: float = param(0.005, ge=0.0, lt=1.0, estimate=True, doc="modal damping of the boom",
                                 source="EST: 0.2-1 % for metallic booms")

    def __post_init__(self):
        _vec3(self.mount, "mount")
        _unit3(self.axis, "axis")
        if len(self.tip_inertia) != 3:
            raise InputError("tip_inertia: expected 3 principal inertias")


#: Appendage kind -> its table.
APPENDAGE_KINDS = types.MappingProxyType({
    "bistem_wing": BistemWingConfig,
    "hinged_panels": HingedPanelsConfig,
    "tip_mass_boom": TipMassBoomConfig,
})


def _parse_appendages(value, what):
    if not isinstance(value, Mapping):
        raise InputError(f"{what}: expected a table of named appendages")
    out = {}
    for name, table in value.items():
        where = f"{what}.{name}"
        if not isinstance(table, Mapping):
            raise InputError(f"{where}: expected a table")
        if not name or any(c in name for c in "/:. "):
            raise InputError(f"{where}: an appendage name may not be empty or contain '/', ':', '.' or spaces")
        kind = table.get("kind")
        if kind not in APPENDAGE_KINDS:
            raise InputError(f"{where} kind: expected one of {', '.join(map(repr, APPENDAGE_KINDS))}, got {kind!r}")
        out[str(name)] = parse_section(APPENDAGE_KINDS[kind], table, where)
    return types.MappingProxyType(out)


@dataclasses.dataclass(frozen=True, kw_only=True)
class SpacecraftConfig:
    """The ``[spacecraft]`` table: the bus and its appendages (see the module docstring)."""

    bus: BusConfig = param(doc="the rigid bus and its mass properties")
    appendages: Any = param(None, doc="appendages by name, each with its kind")
    materials: dict[str, MaterialConfig] | None = param(None, doc="user materials by name")
    surfaces: dict[str, SurfaceConfig] | None = param(None, doc="user surface finishes by name")
    templates: Any = param(None, doc="appendage templates by name (resolved before validation)")

    def __post_init__(self):
        if not isinstance(self.appendages, types.MappingProxyType):
            object.__setattr__(self, "appendages", _parse_appendages(self.appendages or {}, "appendages"))
        names = dict(MATERIALS)
        names.update(self.materials or {})
        surf = dict(DEFAULT_SURFACES)
        surf.update(self.surfaces or {})
        for name, app in self.appendages.items():
            boom = getattr(app, "boom", None)
            if boom is None:
                continue
            if boom.material not in names:
                raise InputError(f"appendages.{name}.boom.material: unknown material {boom.material!r}; known: "
                                 f"{', '.join(sorted(names))}")
            refs = [("outer.outside", boom.outer.outside), ("outer.inside", boom.outer.inside),
                    ("inner.outside", boom.inner.outside), ("inner.inside", boom.inner.inside)]
            if boom.shield.enabled:
                refs += [("shield.outside", boom.shield.outside), ("shield.inside", boom.shield.inside)]
            for where, s in refs:
                if s not in surf:
                    raise InputError(f"appendages.{name}.boom.{where}: unknown surface {s!r}; known: "
                                     f"{', '.join(sorted(surf))}")
            _check_boom_length(name, app, material(self, boom.material))
        for name, app in self.appendages.items():
            _check_mount(name, app, self.bus)


def _check_mount(name, app, bus):
    """A mount inside the bus's inertia ellipsoid-equivalent box is refused."""
    J = bus.inertia_matrix
    ev = np.linalg.eigvalsh(J)
    # the uniform box with these principal inertias has half-sides a_i = sqrt(3/2 (ΣI - 2 I_i)/m)
    tr = ev.sum()
    half = np.sqrt(np.maximum(1.5 * (tr - 2.0 * ev) / bus.mass, 0.0))
    r = np.asarray(app.mount, dtype=float) - np.asarray(bus.cg, dtype=float)
    # a conservative test: inside the sphere inscribed in that box
    if float(np.linalg.norm(r)) < 0.5 * float(half.min()):
        raise InputError(f"appendages.{name}.mount: {list(app.mount)} m lies inside the bus (within "
                         f"{0.5 * half.min():.3g} m of its c.g., from the bus inertia)")


#: Critical follower load of a cantilever (Beck's column), in units of EI/L².
_BECK = 20.05


def _check_boom_length(name, app, mat):
    """A boom must carry its compressive pre-load well below its critical load.

    The blanket tension reaches the boom tip through the spreader bar and stays tangent to the
    deflected boom (a follower load), so the critical load is Beck's column's, 20.05 EI/L²
    (Timoshenko & Gere; Beck 1952), not the dead-load Euler value π²EI/(4L²).
    """
    boom = app.boom
    sec = boom_section(boom, mat)
    EI = float(np.linalg.eigvalsh(sec.EI).min())
    P_cr = _BECK * EI / boom.length**2
    tension = getattr(getattr(app, "blanket", None), "tension", 0.0)
    load = 0.5 * tension
    if load > boom.max_length_factor * P_cr:
        L_max = math.sqrt(_BECK * EI * boom.max_length_factor / load)
        raise InputError(f"appendages.{name}.boom.length: {boom.length:g} m is too long for its section under the "
                         f"blanket tension ({load:g} N per boom against a buckling load of {P_cr:.3g} N; at most "
                         f"{L_max:.3g} m)")


def material(spacecraft: SpacecraftConfig | None, name: str) -> MaterialConfig:
    """A material by name: the spacecraft's own table first, then the built-in `MATERIALS`."""
    if spacecraft is not None and spacecraft.materials and name in spacecraft.materials:
        return spacecraft.materials[name]
    try:
        return MATERIALS[name]
    except KeyError:
        raise InputError(f"unknown material {name!r}; known: {', '.join(sorted(MATERIALS))}") from None


def surfaces(spacecraft: SpacecraftConfig | None) -> Mapping:
    """The surface finishes: built-in, updated by the spacecraft's own."""
    out = dict(DEFAULT_SURFACES)
    if spacecraft is not None and spacecraft.surfaces:
        out.update(spacecraft.surfaces)
    return types.MappingProxyType(out)


def wings(spacecraft: SpacecraftConfig | None) -> dict:
    """The BI-STEM wings of a spacecraft, by name, in declaration order."""
    if spacecraft is None:
        return {}
    return {n: a for n, a in spacecraft.appendages.items() if isinstance(a, BistemWingConfig)}


# --------------------------------------------------------------------------- templates
def expand_templates(raw: Mapping, where: str = "scenario") -> dict:
    """Resolve ``template = "NAME"`` in every ``spacecraft.appendages.*`` of a raw scenario.

    The appendage's own keys are deep-merged over ``spacecraft.templates.NAME`` (tables merge key
    by key; values and arrays replace); the ``template`` key is dropped.

    Examples
    --------
    >>> raw = {"spacecraft": {"templates": {"w": {"kind": "bistem_wing", "mass": 1.0}},
    ...                       "appendages": {"a": {"template": "w", "mass": 2.0}}}}
    >>> expand_templates(raw)["spacecraft"]["appendages"]["a"]
    {'kind': 'bistem_wing', 'mass': 2.0}
    """
    from jitterlab.config import _deep_merge

    sc = raw.get("spacecraft") if isinstance(raw, Mapping) else None
    if not isinstance(sc, Mapping):
        return dict(raw)
    apps = sc.get("appendages")
    templates = sc.get("templates") or {}
    if not isinstance(apps, Mapping):
        return dict(raw)
    if not isinstance(templates, Mapping):
        raise InputError(f"{where}: [spacecraft.templates]: expected a table of named templates")
    out = copy.deepcopy(dict(raw))
    new_apps = {}
    for name, table in apps.items():
        if isinstance(table, Mapping) and "template" in table:
            tname = table["template"]
            if not isinstance(tname, str) or tname not in templates:
                known = ", ".join(map(repr, templates)) or "none"
                raise InputError(f"{where}: [spacecraft.appendages.{name}] template: unknown template {tname!r}; "
                                 f"known: {known}")
            base = templates[tname]
            if not isinstance(base, Mapping):
                raise InputError(f"{where}: [spacecraft.templates.{tname}]: expected a table")
            merged = _deep_merge(dict(base), {k: v for k, v in table.items() if k != "template"})
            new_apps[name] = merged
        else:
            new_apps[name] = copy.deepcopy(table)
    out["spacecraft"] = dict(out["spacecraft"])
    out["spacecraft"]["appendages"] = new_apps
    out["spacecraft"].pop("templates", None)
    return out


# --------------------------------------------------------------------------- derived
@dataclasses.dataclass(frozen=True)
class BoomSectionProperties:
    """Section properties of a boom (about its modulus-weighted centroid).

    Attributes
    ----------
    EA : float [N]
    EI : ndarray (2, 2) [N·m²]
        Bending stiffness in the section axes (s, p) of the thermal convention: s along the
        array normal (toward the Sun), p = s × boom axis. ``EI[0, 0]`` resists out-of-plane
        (along s) deflection.
    GJ : float [N·m²]
    mass_per_length : float [kg/m]
    area : float [m²]
    phi, arc, radius, thickness : ndarray
        The sleeve arcs the properties were integrated over (seams away from the Sun).
    """

    EA: float
    EI: np.ndarray
    GJ: float
    mass_per_length: float
    area: float
    phi: np.ndarray
    arc: np.ndarray
    radius: np.ndarray
    thickness: np.ndarray


def sleeve_arcs(boom: BoomConfig, seams_away: bool = True):
    """(phi, arc, mid-wall radius, thickness) of the boom's sleeves, one arc per sleeve.

    The thermal network's nodes subdivide exactly these arcs (`jitterlab.thermal.bistem.build_boom`):
    outer sleeve at mid-radius R − t_o/2 with its seam at φ = π (seams away from the Sun) or 0,
    the inner sleeve at R − t_o − t_i/2 with its seam opposite.
    """
    R = 0.5 * boom.diameter
    to = boom.outer.thickness
    seam_outer = math.pi if seams_away else 0.0
    if boom.section == "tube":
        return (np.array([0.0]), np.array([2 * math.pi]), np.array([R - 0.5 * to]), np.array([to]))
    arcs = [(seam_outer + math.pi, 2 * math.pi - boom.outer.seam_gap, R - 0.5 * to, to)]
    if boom.section == "bistem":
        ti = boom.inner.thickness
        arcs.append((seam_outer, 2 * math.pi - boom.inner.seam_gap, R - to - 0.5 * ti, ti))
    phi, arc, r, h = (np.array(x, dtype=float) for x in zip(*arcs))
    return np.angle(np.exp(1j * phi)), arc, r, h


def boom_section(boom: BoomConfig, mat: MaterialConfig, seams_away: bool = True) -> BoomSectionProperties:
    """Section properties of a boom from its sleeves and material (exact arc integrals).

    Parameters
    ----------
    boom : BoomConfig
    mat : MaterialConfig
    seams_away : bool
        Seams away from (True) or toward the Sun; EI is the same, the centroid moves.

    Examples
    --------
    A closed tube, D = 22 mm, t = 0.1 mm, E = 193 GPa: EI = E π R_m³ t.

    >>> b = BoomConfig(length=5.9, section="tube", diameter=0.022, outer=SleeveConfig(thickness=1e-4))
    >>> s = boom_section(b, MATERIALS["stainless-304"])
    >>> R = 0.011 - 0.5e-4
    >>> round(float(s.EI[0, 0]) / (193e9 * math.pi * R**3 * 1e-4), 9)
    1.0
    """
    from jitterlab.loads.thermoelastic import section_properties

    phi, arc, r, h = sleeve_arcs(boom, seams_away)
    sp = section_properties(phi, arc, r, h, mat.youngs_modulus)
    area = float(np.sum(r * h * arc))
    R_m = float(np.sum(r * h * arc * r) / area)
    t_tot = area / (2 * math.pi * R_m)
    J_closed = 2.0 * math.pi * R_m**3 * t_tot
    factor = 1.0 if boom.section == "tube" else boom.torsion_factor
    return BoomSectionProperties(EA=float(sp.EA), EI=np.asarray(sp.EI), GJ=mat.shear_modulus * factor * J_closed,
                                 mass_per_length=mat.density * area, area=area, phi=phi, arc=arc, radius=r,
                                 thickness=h)


@dataclasses.dataclass(frozen=True)
class AppendageFrame:
    """Where an appendage is and how it faces, in the body frame.

    Attributes
    ----------
    name : str
    mount : ndarray (3,) [m]
        Mount point relative to the bus c.g.
    length_axis, width_axis, normal_axis : ndarray (3,)
        ℓ (first blanket / panel direction), w (drive axis, outward), n (array normal).
    """

    name: str
    mount: np.ndarray
    length_axis: np.ndarray
    width_axis: np.ndarray
    normal_axis: np.ndarray


def _clean(v):
    v = np.where(np.abs(v) < 1e-12, 0.0, v) + 0.0
    return v / np.linalg.norm(v)


def appendage_frame(name: str, app, sun_B, cg=(0.0, 0.0, 0.0)) -> AppendageFrame:
    """The appendage's axes in the body frame.

    For a wing the normal n is the Sun direction's component normal to the drive axis w (the
    array tracks the Sun about its drive), or ``fixed_normal`` (made normal to w); ℓ = w × n
    (n × w for a mirror image). A hinged panel array: w = hinge axis, ℓ = deploy axis,
    n = ℓ × w. A tip-mass boom: ℓ = its axis, w and n any pair completing the frame.

    Examples
    --------
    HST's +V2 wing with the Sun along +V3: booms along +V1, normal +V3.

    >>> from jitterlab.config import parse_section
    >>> w = BistemWingConfig(mount=(0.5, 2.1, 0.0), drive_axis=(0, 1, 0), mass=159.0,
    ...                      boom=BoomConfig(length=5.9, diameter=0.022))
    >>> f = appendage_frame("+V2", w, (0.0, 0.0, 1.0))
    >>> f.length_axis.tolist(), f.normal_axis.tolist()
    ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    """
    mount = np.asarray(app.mount, dtype=float) - np.asarray(cg, dtype=float)
    s = np.asarray(sun_B, dtype=float)
    s = s / np.linalg.norm(s)
    if isinstance(app, BistemWingConfig):
        w = _clean(np.asarray(app.drive_axis, dtype=float))
        if app.orientation == "fixed":
            ref = np.asarray(app.fixed_normal, dtype=float)
        else:
            ref = s
        n = ref - (ref @ w) * w
        if np.linalg.norm(n) < 1e-9:  # the Sun along the drive axis: any normal; keep +V3 or +V1
            trial = np.array([0.0, 0.0, 1.0]) if abs(w[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
            n = trial - (trial @ w) * w
        n = _clean(n)
        ell = _clean(np.cross(n, w) if app.mirror else np.cross(w, n))
        return AppendageFrame(name, mount, ell, w, n)
    if isinstance(app, HingedPanelsConfig):
        w = _clean(np.asarray(app.hinge_axis, dtype=float))
        ell = _clean(np.asarray(app.deploy_axis, dtype=float))
        return AppendageFrame(name, mount, ell, w, _clean(np.cross(ell, w)))
    ell = _clean(np.asarray(app.axis, dtype=float))
    trial = np.array([0.0, 0.0, 1.0]) if abs(ell[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    n = _clean(trial - (trial @ ell) * ell)
    return AppendageFrame(name, mount, ell, _clean(np.cross(n, ell)), n)
