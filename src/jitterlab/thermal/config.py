"""The ``[thermal]`` scenario table: BI-STEM boom cross-section, surfaces, contact, shield, solver.

Every default is SI. Values marked EST are engineering estimates (docs/reference/
hst-parameters.md says so for every BI-STEM thermal property: diameter, strip thickness,
coating, contact conductance); PUB are quoted from the paper; DER derived from it.

Tables
------
[thermal]               diameter, nodes_per_sleeve, cases, worst_case, penumbra, boom_axis, ...
[thermal.outer]         outer sleeve: thickness, seam_gap, outside/inside surface names
[thermal.inner]         inner sleeve: the same
[thermal.surfaces.NAME] absorptance, emittance (add any name; referenced by the sleeves/shield)
[thermal.contact]       mean_conductance, mean_pressure, pressure_profile, radiation
[thermal.shield]        the 1993 bellows shield: enabled, diameter, thickness, nodes, surfaces, material,
                        open ends, bellows folds
[thermal.solver]        Crank-Nicolson tolerances and step caps, periodic convergence, output grid
"""

from __future__ import annotations

import dataclasses
import math
import types

from jitterlab.config import param
from jitterlab.errors import InputError

__all__ = ["SurfaceConfig", "SleeveConfig", "ContactConfig", "ShieldConfig", "SolverConfig", "SHIELD_ENDS",
           "ThermalConfig", "ThermalSettings", "thermal_problem", "DEFAULT_SURFACES", "default_pressure_profile"]

PSI = 6894.757293168


@dataclasses.dataclass(frozen=True)
class SurfaceConfig:
    """Optical properties of one surface finish (solar absorptance, IR hemispherical emittance)."""

    absorptance: float = param(0.5, ge=0.0, le=1.0, doc="solar absorptance α_s")
    emittance: float = param(0.13, gt=0.0, le=1.0, doc="infrared hemispherical emittance ε (gray)")


#: Surfaces available without declaring them. All EST (hst-parameters.md §4: "BI-STEM α_s / ε
#: not found"; handbook-typical cases); the paper's Fig. 15 lists the real ones but was not readable.
DEFAULT_SURFACES = types.MappingProxyType({
    # EST: polished/bare stainless, the sheet's worst case (α≈0.4-0.5, ε≈0.1-0.15)
    "bare_ss": SurfaceConfig(absorptance=0.5, emittance=0.13),
    # EST: silver-plated stainless (α≈0.05-0.1, ε≈0.02-0.05)
    "silver": SurfaceConfig(absorptance=0.08, emittance=0.04),
    # EST: black paint
    "black": SurfaceConfig(absorptance=0.9, emittance=0.85),
    # EST: aluminised (second-surface) FEP Teflon film, 5 mil: α≈0.10-0.16, ε≈0.7-0.8
    "teflon": SurfaceConfig(absorptance=0.12, emittance=0.75),
    # EST: vapour-deposited aluminium, ε≈0.03-0.05
    "aluminium": SurfaceConfig(absorptance=0.1, emittance=0.05),
})


def default_pressure_profile(n: int = 12, mean_pressure: float = 0.074 * PSI, amplitude: float = 0.8):
    """EST inter-sleeve contact pressure [Pa] at n equally spaced angles from the outer seam.

    ``p(θ) = p̄ (1 − a cos 2θ)``: lowest at the two seams (θ = 0 at the outer sleeve's seam and
    θ = π at the inner one, where a free strip edge cannot press), highest midway; mean p̄.
    This shape is an assumption: the paper's Fig. 16 (estimated pressure versus position) was
    not readable.

    Examples
    --------
    >>> p = default_pressure_profile()
    >>> round(sum(p) / len(p) / PSI, 6)
    0.074
    """
    return tuple(mean_pressure * (1.0 - amplitude * math.cos(2.0 * 2.0 * math.pi * k / n)) for k in range(n))


@dataclasses.dataclass(frozen=True)
class SleeveConfig:
    """One BI-STEM element (sleeve): a strip formed into an open circular section."""

    thickness: float = param(0.05e-3, unit="m", gt=0.0, le=5e-3, estimate=True,
                             doc="strip thickness",
                             source="EST: hst-parameters.md §3 baseline t_eff = 0.1 mm for the two nested strips, split equally")
    seam_gap: float = param(math.radians(30.0), unit="rad", ge=0.0, lt=math.pi,
                            doc="angular width of the open seam (the strip covers 2π − gap)",
                            source="DER from the paper: 11 nodes of 30 deg per sleeve cover 330 deg")
    outside: str = param("bare_ss", doc="surface name of the strip's outer face")
    inside: str = param("bare_ss", doc="surface name of the strip's inner face")


@dataclasses.dataclass(frozen=True)
class ContactConfig:
    """Inter-sleeve contact conductance, proportional to the contact pressure."""

    mean_conductance: float = param(2.5 * 1055.05585262 / 3600.0 / 0.09290304 * 1.8, unit="W/(m**2*K)", ge=0.0,
                                    doc="heat-transfer coefficient at the mean contact pressure",
                                    source="PUB: paper, 2.5 Btu/(h ft^2 F) at the average 0.074 psi")
    mean_pressure: float = param(0.074 * PSI, unit="Pa", gt=0.0,
                                 doc="mean contact pressure that `mean_conductance` corresponds to",
                                 source="PUB: paper, 0.074 psi")
    pressure_profile: tuple[float, ...] = param(default_pressure_profile(), unit="Pa", ge=0.0, estimate=True,
                                                doc="contact pressure at equally spaced angles from the outer seam "
                                                    "(periodic, interpolated linearly); h = mean_conductance p / mean_pressure",
                                                source="EST: shape 1 - 0.8 cos 2θ assumed (paper Fig. 16 not readable), mean 0.074 psi")
    radiation: str = param("parallel", choices=("parallel", "floor", "none"),
                           doc="linearised inter-sleeve radiation 4σε*T̄³ per area (ε* of the two facing faces): "
                               "'parallel' adds it to the contact conductance (two heat paths across the interface), "
                               "'floor' uses it only as a lower bound max(h, h_rad) (the paper's wording), "
                               "'none' leaves it out",
                           source="heat crosses a contact interface by solid contact and by radiation across the "
                                  "gaps between the asperities at the same time (Gilmore, Spacecraft Thermal Control "
                                  "Handbook, ch. 'Interface conductance'), so the two add")

    def __post_init__(self):
        if len(self.pressure_profile) < 1:
            raise InputError("pressure_profile: expected at least one value")


SHIELD_ENDS = ("closed", "root", "tip", "both")


@dataclasses.dataclass(frozen=True)
class ShieldConfig:
    """The 1993 thermal shield: a bellows around the boom (paper, Figs. 26-27).

    The shield is a cylinder (`diameter`) as long as the boom (it deploys and retracts with it),
    of a film (`thickness`, its own material and optics) folded into a bellows whose folds have
    the half-angle `convolution_half_angle` (90 deg: a smooth cylinder). Its ends are closed or
    open to space (`ends`, `end_open_fraction`). The boom sees the shield's inner face and,
    through the open ends, space, with the view factors of the finite annular cavity
    (`jitterlab.thermal.viewfactors.annulus_end_view_factors`); see `jitterlab.thermal.bistem`.
    """

    enabled: bool = param(False, doc="model the shield (hst-1993)")
    diameter: float = param(50e-3, unit="m", gt=0.0, estimate=True,
                            doc="shield (bellows) mean diameter",
                            source="EST: about twice the boom diameter (Fig. 26 not readable)")
    thickness: float = param(0.127e-3, unit="m", gt=0.0, estimate=True,
                             doc="film thickness", source="EST: 5 mil aluminised FEP film")
    nodes: int = param(12, ge=3, le=720, doc="nodes around the shield")
    outside: str = param("teflon", doc="surface of the outer face (PUB: Teflon)")
    inside: str = param("aluminium", doc="surface of the inner face (PUB: aluminium)")
    density: float = param(2150.0, unit="kg/m**3", gt=0.0, estimate=True, doc="film density",
                           source="EST: FEP Teflon handbook value")
    specific_heat: float = param(1170.0, unit="J/(kg*K)", gt=0.0, estimate=True, doc="film specific heat",
                                 source="EST: FEP Teflon handbook value")
    conductivity: float = param(0.2, unit="W/(m*K)", gt=0.0, estimate=True,
                                doc="film conductivity (circumferential conduction of the bellows)",
                                source="EST: FEP Teflon handbook value; the aluminium layer is too thin to matter")
    ends: str = param("closed", choices=SHIELD_ENDS,
                      doc="which ends of the shield are open to space: 'closed' (none: the ideal shield), "
                          "'root' (at the drum), 'tip' (at the spreader bar) or 'both'; a closed end acts as "
                          "a mirror (the enclosure is then as long again)")
    end_open_fraction: float = param(1.0, gt=0.0, le=1.0,
                                     doc="open fraction of the annular gap between boom and shield at an open end "
                                         "(the rest is blocked by the end fitting, taken as a mirror)")
    convolution_half_angle: float = param(math.pi / 2, unit="rad", gt=0.0, le=math.pi / 2,
                                          doc="half-angle of the bellows folds (90 deg: a smooth cylinder); the "
                                              "folds are V-grooves that raise the apparent emittance and absorptance "
                                              "of both faces (ε_a = ε / (ε + (1 − ε) sin θ)) and add film "
                                              "(1 / sin θ per metre: heat capacity and circumferential conduction)")


@dataclasses.dataclass(frozen=True)
class SolverConfig:
    """Transient solver settings (Crank-Nicolson with Newton and step control)."""

    method: str = param("crank-nicolson", choices=("crank-nicolson", "bdf"),
                        doc="transient integrator: implicit theta-method with Newton, or the scipy solve_ivp "
                            "BDF reference path (sparse analytic Jacobian)")
    theta: float = param(0.5, ge=0.5, le=1.0, doc="0.5 Crank-Nicolson, 1 backward Euler")
    ivp_rtol: float = param(1e-6, gt=0.0, lt=1.0, doc="relative tolerance of the solve_ivp path (its atol is `atol`)")
    atol: float = param(0.01, unit="K", gt=0.0, doc="local error tolerance per step")
    dt_max: float = param(60.0, unit="s", gt=0.0, doc="largest step")
    dt_min: float = param(1e-3, unit="s", gt=0.0, doc="smallest step (Newton failure there raises)")
    penumbra_steps: int = param(10, ge=1, doc="at least this many steps through each penumbra ramp")
    dt_after_sun_entry: float = param(5.0, unit="s", gt=0.0,
                                      doc="step cap for `fine_window` after sun entry (resolves the gradient build-up)")
    fine_window: float = param(300.0, unit="s", ge=0.0, doc="window after the penumbra with finer output and steps")
    periodic_tol: float = param(1e-3, unit="K", gt=0.0, doc="orbit-to-orbit change for a converged periodic state")
    max_orbits: int = param(30, ge=1, doc="orbits tried to reach the periodic state")
    output_dt: float = param(10.0, unit="s", gt=0.0, doc="output spacing")
    output_dt_fine: float = param(0.5, unit="s", gt=0.0, doc="output spacing around the terminators")

    def __post_init__(self):
        if self.dt_min > self.dt_max:
            raise InputError(f"dt_min ({self.dt_min} s) must not exceed dt_max ({self.dt_max} s)")


_CASES = ("seams_away", "seams_toward")


def _check_cases(cases, worst_case) -> None:
    """The cases checks shared by `ThermalSettings` and the `ThermalConfig` derived from it."""
    if not cases:
        raise InputError("cases: expected at least one of 'seams_away', 'seams_toward'")
    for c in cases:
        if c not in _CASES:
            raise InputError(f"cases: unknown case {c!r}; expected 'seams_away' or 'seams_toward'")
    if len(set(cases)) != len(cases):
        raise InputError("cases: each case at most once")
    if worst_case not in cases:
        raise InputError(f"worst_case: {worst_case!r} is not among cases {list(cases)}")


@dataclasses.dataclass(frozen=True)
class ThermalSettings:
    """The ``[thermal]`` table: how the boom cross-sections of the spacecraft are simulated.

    The booms themselves (diameter, sleeves, optics, contact, shield, material) are described
    once in ``[spacecraft]``; `thermal_problem` combines one boom with these settings.
    """

    nodes_per_sleeve: int = param(11, ge=2, le=2000, doc="nodes per sleeve (the paper: 11 of 30 deg)")
    cases: tuple[str, ...] = param(_CASES, doc="boom configurations to simulate: seams_away, seams_toward")
    worst_case: str = param("seams_away", choices=_CASES,
                            doc="case reported in the summary (PUB: seams away from the Sun is the worst case)")
    penumbra: str = param("disk", choices=("disk", "linear"),
                          doc="solar flux through the penumbra: disk-overlap fraction, or a linear ramp (the paper's model)")
    internal_radiation: bool = param(True, doc="radiation exchange inside the tube (crossed strings)")
    space_temperature: float = param(2.7, unit="K", ge=0.0, doc="deep-space sink temperature")
    solver: SolverConfig = param(SolverConfig(), doc="transient solver")

    def __post_init__(self):
        _check_cases(self.cases, self.worst_case)


@dataclasses.dataclass(frozen=True)
class ThermalConfig(ThermalSettings):
    """One boom's thermal problem: the ``[thermal]`` settings (inherited from `ThermalSettings`)
    with the boom's cross-section, finishes, contact, shield, material and axis
    (`thermal_problem` derives it from ``[spacecraft]``)."""

    diameter: float = param(22e-3, unit="m", gt=0.0, le=1.0, estimate=True,
                            doc="outer diameter of the boom",
                            source="EST: hst-parameters.md §7 baseline D = 22 mm (SA-I BI-STEM size not found)")
    outer: SleeveConfig = param(SleeveConfig(), doc="outer sleeve")
    inner: SleeveConfig = param(SleeveConfig(), doc="inner sleeve")
    surfaces: dict[str, SurfaceConfig] | None = param(None, doc="extra or overriding surface finishes by name")
    contact: ContactConfig = param(ContactConfig(), doc="inter-sleeve contact conductance")
    shield: ShieldConfig = param(ShieldConfig(), doc="the 1993 thermal shield")
    density: float = param(7900.0, unit="kg/m**3", gt=0.0, doc="strip density (AISI 304)")
    material_law: str = param("ss304", choices=("ss304", "constant"),
                              doc="strip k(T), c_p(T): the NIST AISI 304 fits, or the constants below")
    conductivity: float = param(14.9, unit="W/(m*K)", gt=0.0, doc="strip conductivity (material_law 'constant')")
    specific_heat: float = param(477.0, unit="J/(kg*K)", gt=0.0,
                                 doc="strip specific heat (material_law 'constant')")
    boom_axis: tuple[float, ...] = param((1.0, 0.0, 0.0), doc="boom axis in the body frame (V1 for HST)")
    boom_length: float = param(5.9, unit="m", gt=0.0, le=1000.0,
                               doc="boom length (the shield's length: its end view factors)")

    def __post_init__(self):
        merged = dict(DEFAULT_SURFACES)
        if self.surfaces:
            merged.update(self.surfaces)
        object.__setattr__(self, "surfaces", types.MappingProxyType(merged))
        refs = [("outer.outside", self.outer.outside), ("outer.inside", self.outer.inside),
                ("inner.outside", self.inner.outside), ("inner.inside", self.inner.inside)]
        if self.shield.enabled:
            refs += [("shield.outside", self.shield.outside), ("shield.inside", self.shield.inside)]
        for where, name in refs:
            if name not in merged:
                raise InputError(f"{where}: unknown surface {name!r}; known surfaces: {', '.join(sorted(merged))}")
        super().__post_init__()
        if len(self.boom_axis) != 3 or math.hypot(*self.boom_axis) == 0:
            raise InputError(f"boom_axis: expected a non-zero 3-vector, got {list(self.boom_axis)}")
        t_wall = self.outer.thickness + self.inner.thickness
        if t_wall >= 0.5 * self.diameter:
            raise InputError(f"outer.thickness + inner.thickness ({t_wall:g} m) must be well below the radius "
                             f"({0.5 * self.diameter:g} m)")
        if self.shield.enabled and self.shield.diameter <= self.diameter * 1.05:
            raise InputError(f"shield.diameter ({self.shield.diameter:g} m) must exceed the boom diameter "
                             f"({self.diameter:g} m) by a visible gap")


def thermal_problem(scenario, appendage: str) -> ThermalConfig:
    """The thermal problem of one appendage's boom: its ``[spacecraft]`` boom (diameter, sleeves,
    optics, contact, shield, material) in its own frame (boom axis = the wing's length axis,
    which faces the Sun as the array tracks it) with the scenario's ``[thermal]`` settings.
    """
    import numpy as np

    from jitterlab.orbit import sun_direction_body
    from jitterlab.spacecraft import appendage_frame, material, surfaces

    sc = scenario.require("spacecraft")
    app = sc.appendages[appendage]
    boom = app.boom
    settings = getattr(scenario, "thermal", None) or ThermalSettings()
    frame = appendage_frame(appendage, app, sun_direction_body(getattr(scenario, "attitude", None)), sc.bus.cg)
    mat = material(sc, boom.material)
    if boom.section != "bistem":
        raise InputError(f"[spacecraft.appendages.{appendage}] boom.section: the thermal network models BI-STEM "
                         f"booms; got {boom.section!r}")
    return ThermalConfig(**{f.name: getattr(settings, f.name) for f in dataclasses.fields(ThermalSettings)},
                         diameter=boom.diameter, outer=boom.outer, inner=boom.inner, surfaces=dict(surfaces(sc)),
                         contact=boom.contact, shield=boom.shield, density=mat.density,
                         material_law=mat.thermal_law or "constant", conductivity=mat.conductivity,
                         specific_heat=mat.specific_heat, boom_length=boom.length,
                         boom_axis=tuple(float(x) for x in np.asarray(frame.length_axis)))
