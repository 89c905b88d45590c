"""The ``[loads]`` scenario table: boom thermoelastic data, the transition assumption of the paper,
blanket thermal data, and the drum and spreader-bar compensator mechanisms with their friction.

Every default marked ``estimate=True`` is an engineering estimate (EST in
docs/reference/hst-parameters.md), not a measured or published value; the reasoning is in
its ``source``. The friction levels in particular are not published anywhere reached here: they
were chosen so that thermal growth over an orbit makes a handful of slips (the paper's
"series of disturbances" through the orbital day), and are the first thing to vary in a sweep.
"""

from __future__ import annotations

import dataclasses
import math

from jitterlab.config import param
from jitterlab.errors import InputError
from jitterlab.spacecraft import (  # the wing's parts, defined once there
    BistemWingConfig,
    BlanketConfig,
    CompensatorConfig,
    DrumConfig,
)

__all__ = ["LoadsConfig", "LoadsSettings", "loads_problem", "DrumConfig", "CompensatorConfig", "WINGS", "BLANKETS",
           "BOOMS", "boom_names"]

#: The two wings, the two blankets of a wing (rolled out forward, +V1, and aft from the central
#: drum) and the two BI-STEM booms of a blanket (nearer / farther from the telescope along V2).
WINGS = ("+V2", "-V2")
BLANKETS = ("fwd", "aft")
BOOMS = ("inboard", "outboard")


def boom_names(wing: str | None = None, blankets=BLANKETS) -> tuple[str, ...]:
    """The booms of one wing (or of HST's two wings) as ``"WING/BLANKET/BOOM"``.

    Examples
    --------
    >>> boom_names()[:2]
    ('+V2/fwd/inboard', '+V2/fwd/outboard')
    >>> boom_names("solar", ("main",))
    ('solar/main/inboard', 'solar/main/outboard')
    """
    ws = WINGS if wing is None else (wing,)
    return tuple(f"{w}/{b}/{m}" for w in ws for b in blankets for m in BOOMS)


def _check_steps(cfg) -> None:
    """The checks shared by `LoadsSettings` and the `LoadsConfig` derived from it."""
    if cfg.output_step < cfg.friction_step:
        raise InputError(f"output_step ({cfg.output_step:g} s) must not be below friction_step "
                         f"({cfg.friction_step:g} s)")
    if cfg.transition_duration < 2.0 * cfg.transition_rise_time:
        raise InputError(f"transition_duration ({cfg.transition_duration:g} s) must be at least twice "
                         f"transition_rise_time ({cfg.transition_rise_time:g} s)")


@dataclasses.dataclass(frozen=True)
class LoadsSettings:
    """The ``[loads]`` table: the paper's transition assumption and the integration settings.

    The booms, blankets and mechanisms are described once in ``[spacecraft]``;
    `loads_problem` combines one wing with these settings.
    """

    transition_gradient: float = param(28.0, unit="K", gt=0.0,
                                       doc="boom gradient (hottest minus coldest node) after sun entry, "
                                       "seams away from the Sun, behind the quarter-sine tip forces",
                                       source="PUB: 'a nominal 28 °C thermal gradient' (paper, Fig. 21)")
    transition_gradient_source: str = param(
        "config", choices=("config", "thermal"),
        doc="gradient behind the quarter-sine tip forces: 'config' = transition_gradient and seams_toward_ratio "
        "(the paper's assumption); 'thermal' = the thermal stage's peak gradients of the two cases",
        source="modelling choice")
    seams_toward_ratio: float = param(0.6, ge=0.0, le=1.0, estimate=True,
                                      doc="gradient of the seams-toward booms relative to seams-away",
                                      source="EST: the paper says only that seams away is the worst case")
    transition_rise_time: float = param(60.0, unit="s", gt=0.0,
                                        doc="quarter-sine build-up time of the gradient and tip forces",
                                        source="PUB: 'assumed to build up over a 60-s period' (paper, Fig. 21)")
    transition_duration: float = param(600.0, unit="s", gt=0.0, le=86400.0,
                                       doc="simulated span of the open-loop transition response")
    transition_step: float = param(0.05, unit="s", gt=0.0, le=1.0,
                                   doc="time step of the transition response (exact first-order hold)")
    friction_model: str = param("karnopp", choices=("karnopp", "lugre"),
                                doc="friction law of the orbit simulation (both are tested to agree)")
    friction_step: float = param(2e-3, unit="s", gt=0.0, le=0.05, doc="integration step of the stick-slip simulation")
    output_step: float = param(0.1, unit="s", gt=0.0, le=10.0, doc="sampling of the orbit force/torque histories")
    warmup_orbits: int = param(1, ge=0, le=5, doc="orbits simulated before the reported one (periodic state)")
    simulate_orbit: bool = param(True, doc="simulate the mechanisms with the structure over the orbit; false: no "
                                 "stick-slip (no slips, mechanism histories or orbit response), the orbit loads "
                                 "are the booms' thermal end moments alone, and the transition responses are "
                                 "the same (they do not use the orbit simulation)")

    def __post_init__(self):
        _check_steps(self)


@dataclasses.dataclass(frozen=True)
class LoadsConfig(LoadsSettings):
    """One wing's loads problem: the ``[loads]`` settings (inherited from `LoadsSettings`) with
    the wing's booms, blankets, mechanisms and frame (`loads_problem` derives it from
    ``[spacecraft]``)."""

    # ---- booms: thermoelastic
    boom_modulus: float = param(193e9, unit="Pa", gt=0.0, doc="BI-STEM Young's modulus",
                                source="handbook 301/304 SS (hst-parameters.md §3.2: 193-200 GPa)")
    boom_expansion: float = param(17e-6, unit="1/K", gt=0.0, estimate=True,
                                  doc="BI-STEM thermal expansion coefficient",
                                  source="EST: 16-17e-6 /K for 301/17-7PH SS (hst-parameters.md §3.2)")
    boom_length: float = param(5.9, unit="m", gt=0.0, estimate=True, doc="boom length, drum to spreader bar",
                               source="EST: 12.1 m wing with a central drum (hst-parameters.md §3.2)")
    section_radius: float = param(0.011, unit="m", gt=0.0, estimate=True,
                                  doc="boom radius, used only when no thermal-stage cross-section is available",
                                  source="EST: 22 mm BI-STEM (hst-parameters.md §3.2)")
    section_wall: float = param(0.15e-3, unit="m", gt=0.0, estimate=True,
                                doc="effective boom wall, used only without a thermal-stage cross-section",
                                source="EST: as [structure] boom_wall (0.1-0.2 mm, two nested strips)")
    seams_away_blanket: str = param("aft", estimate=True,
                                    doc="the blanket whose booms have their seams away from the Sun (the other "
                                    "blanket's face it), on both wings",
                                    source="PUB: one blanket each way (paper); which one is not stated: EST")
    bowed_boom: str = param("", doc="the boom with a permanent bow ('' for none)",
                            source="PUB: the inboard boom of the upper blanket on the -V2 array had a significant "
                            "curvature (paper Fig. 6); 'upper' = fwd is an EST mapping")
    bow_tip_deflection: float = param(0.5, unit="m", ge=0.0, estimate=True,
                                      doc="tip offset of that bow (out of the array plane)",
                                      source="EST: a 12 deg twist (PUB) across the 2.5 m spreader bar ≈ 0.5 m")
    tension_offset: float = param(0.1, unit="m", ge=0.0, estimate=True,
                                  doc="offset between the boom axis and the blanket base (paper Fig. 2): a "
                                  "tension change ΔT puts ΔT·offset/L out of plane at the tip (the wing's "
                                  "boom_offset, the same geometric offset the FE model has)",
                                  source="EST: the drum radius")
    # ---- blankets (drive of the drum)
    # (the wing's blanket, `jitterlab.spacecraft.BlanketConfig`: its defaults, one definition)
    blanket_axial_stiffness: float = param(BlanketConfig.axial_stiffness, unit="N/m", gt=0.0, estimate=True,
                                           doc="membrane E·t of the blanket (the wing's blanket axial_stiffness)",
                                           source="the wing's blanket axial_stiffness (jitterlab.spacecraft)")
    blanket_strips: int = param(BlanketConfig.n_strips, ge=1, le=64, doc="strips of the FE blanket across its width")
    spreader_bar_mass: float = param(BistemWingConfig.spreader_bar_mass, unit="kg", gt=0.0, estimate=True,
                                     doc="the spreader bar's mass (the wing's spreader_bar_mass): each of its two "
                                     "ends on its rail carries half",
                                     source="the wing's spreader_bar_mass (jitterlab.spacecraft)")
    blanket_expansion: float = param(BlanketConfig.expansion, unit="1/K", ge=0.0, estimate=True,
                                     doc="effective thermal expansion of the blanket along its length",
                                     source="the wing's blanket expansion (jitterlab.spacecraft)")
    blanket_absorptance: float = param(BlanketConfig.absorptance, gt=0.0, le=1.0, estimate=True,
                                       doc="solar absorptance of the cell side",
                                       source="the wing's blanket absorptance (jitterlab.spacecraft)")
    blanket_emittance: float = param(BlanketConfig.emittance, gt=0.0, le=2.0, estimate=True,
                                     doc="sum of the front and back hemispherical emittances",
                                     source="the wing's blanket emittance (jitterlab.spacecraft)")
    blanket_heat_capacity: float = param(BlanketConfig.areal_mass * BlanketConfig.specific_heat,
                                         unit="J/(m**2*K)", gt=0.0, estimate=True,
                                         doc="blanket heat capacity per area",
                                         source="the wing's blanket areal_mass x specific_heat (jitterlab.spacecraft)")
    boom_absorptance: float = param(0.5, gt=0.0, le=1.0, estimate=True,
                                    doc="boom solar absorptance, used only without a thermal stage",
                                    source="EST: bare SS worst case (hst-parameters.md §5.3)")
    boom_emittance: float = param(0.13, gt=0.0, le=1.0, estimate=True,
                                  doc="boom emittance, used only without a thermal stage",
                                  source="EST: bare SS (hst-parameters.md §5.3)")
    boom_heat_capacity: float = param(556.0, unit="J/(m**2*K)", gt=0.0, estimate=True,
                                      doc="boom wall heat capacity per area, used only without a thermal stage",
                                      source="EST: 7900 kg/m^3 x 469 J/(kg K) x 0.15 mm")
    # ---- mechanisms
    drum: DrumConfig = param(DrumConfig(), doc="the wing's drum (jitterlab.spacecraft.DrumConfig)")
    compensator: CompensatorConfig = param(CompensatorConfig(),
                                           doc="the wing's compensator (jitterlab.spacecraft.CompensatorConfig)")
    # ---- the wing these loads act on (derived from [spacecraft] by `loads_problem`)
    wing: str = param("+V2", doc="name of the wing")
    blankets: tuple[str, ...] = param(BLANKETS, doc="its blankets (the first along +ℓ, the second along -ℓ)")
    length_axis: tuple[float, ...] = param((1.0, 0.0, 0.0), doc="ℓ in the body frame")
    width_axis: tuple[float, ...] = param((0.0, 1.0, 0.0), doc="w (drive axis) in the body frame")
    normal_axis: tuple[float, ...] = param((0.0, 0.0, 1.0), doc="n (array normal) in the body frame")
    stiffness_factor: float = param(1.0, gt=0.0, le=2.0, doc="factor on the booms' EI (as the FE beam's)")
    section_EI: tuple[float, ...] = param((), unit="N*m**2",
                                          doc="the booms' section EI (s-s, s-p, p-s, p-p) of the FE beam, before "
                                          "the knockdown; empty: from the closed tube of section_radius/wall")

    def __post_init__(self):
        if self.bowed_boom and self.bowed_boom not in boom_names(self.wing, self.blankets):
            raise InputError(f"bowed_boom: expected '' or one of {', '.join(boom_names(self.wing, self.blankets))}, "
                             f"got {self.bowed_boom!r}")
        super().__post_init__()
        if not math.isfinite(self.bow_tip_deflection) or self.bow_tip_deflection > self.boom_length:
            raise InputError("bow_tip_deflection: expected a value below boom_length")


def _bar_mass(wing: str, app) -> float:
    """The spreader bar's mass, which its two ends carry on the compensator rails (> 0)."""
    if not app.spreader_bar_mass > 0.0:
        raise InputError(f"spacecraft.appendages.{wing}.spreader_bar_mass: expected > 0 kg (the bar's ends are "
                         f"the compensator's sliding masses), got {app.spreader_bar_mass}")
    return float(app.spreader_bar_mass)


def loads_problem(scenario, wing: str) -> LoadsConfig:
    """The loads problem of one BI-STEM wing: its booms' material and section (the FE beam's EI),
    blankets, mechanisms and frame from ``[spacecraft]`` with the ``[loads]`` settings."""
    import numpy as np

    from jitterlab.orbit import sun_direction_body
    from jitterlab.spacecraft import appendage_frame, boom_section, material, surfaces

    sc = scenario.require("spacecraft")
    app = sc.appendages[wing]
    st = getattr(scenario, "loads", None) or LoadsSettings()
    mat = material(sc, app.boom.material)
    frame = appendage_frame(wing, app, sun_direction_body(getattr(scenario, "attitude", None)), sc.bus.cg)
    sec = boom_section(app.boom, mat)
    finish = surfaces(sc)[app.boom.outer.outside]
    bowed = f"{wing}/{app.bowed_boom}" if app.bowed_boom else ""
    wall = float(np.sum(sec.thickness * sec.arc * sec.radius) / (2 * math.pi * float(np.mean(sec.radius))))
    blankets = tuple(app.blankets)
    seams_away = app.seams_away
    return LoadsConfig(
        **{f.name: getattr(st, f.name) for f in dataclasses.fields(LoadsSettings)},
        boom_modulus=mat.youngs_modulus, boom_expansion=mat.expansion, boom_length=app.boom.length,
        section_radius=0.5 * app.boom.diameter, section_wall=wall, seams_away_blanket=seams_away,
        bowed_boom=bowed, bow_tip_deflection=app.bow_tip_deflection, tension_offset=app.boom_offset,
        blanket_axial_stiffness=app.blanket.axial_stiffness, blanket_strips=app.blanket.n_strips,
        spreader_bar_mass=_bar_mass(wing, app),
        blanket_expansion=app.blanket.expansion, blanket_absorptance=app.blanket.absorptance,
        blanket_emittance=app.blanket.emittance,
        blanket_heat_capacity=app.blanket.areal_mass * app.blanket.specific_heat,
        boom_absorptance=finish.absorptance, boom_emittance=finish.emittance,
        boom_heat_capacity=mat.density * mat.specific_heat * wall,
        drum=app.drum, compensator=app.compensator, wing=wing, blankets=blankets,
        length_axis=tuple(map(float, frame.length_axis)), width_axis=tuple(map(float, frame.width_axis)),
        normal_axis=tuple(map(float, frame.normal_axis)), stiffness_factor=app.stiffness_factor,
        section_EI=tuple(float(x) for x in np.asarray(sec.EI).ravel()))
