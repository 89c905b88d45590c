"""results.nc: a chain run as a CF-1.10 NetCDF4 file, one group per stage (xarray DataTree).

Layout: the root group carries the global attributes (``Conventions = "CF-1.10"``, ``title``,
``history``, ``source``, ``jitterlab_version``, ``scenario``, ``scenario_source``,
``scenario_hash``, ``stages_missing``, ``references``); each stage that ran is a group
(``/orbit``, ``/thermal``, ``/loads``, ``/structure``, ``/control``, ``/pointing``) holding its
dataset, made CF-conventional here:

- per-axis variables ``X_V1, X_V2, X_V3`` become one variable ``X`` with an ``axis`` dimension
  whose coordinate holds ``V1, V2, V3``;
- every ``units`` attribute is a UDUNITS-2 string (``"deg"`` -> ``"degree"``); a quantity in
  dB is stored as its linear magnitude (units ``"1"``, name without ``_db``); a variable whose
  entries have different units is split by unit (the loads' forces and moments, the
  mechanisms' drum and compensator coordinates); mass-normalised mode shapes are stated for a
  unit modal mass of 1 kg (translations ``"1"``, rotations ``"rad m-1"``);
- text labels over time (the orbital ``phase``) are stored as flags (``flag_values``,
  ``flag_meanings``);
- every variable has a ``long_name``.

One deviation, on purpose: the time coordinates are durations (units ``s``) from an orbital
event, since a scenario names no calendar instant for it; CF §4.4 calendar time coordinates
(``seconds since <instant>``) would need one, and an invented epoch would be wrong. Checkers
that recognise a coordinate named ``time`` expect ``standard_name = "time"`` (CF §5.1); that
finding is expected. Name labels (``axis``, ``controller``, load DOF names) are string-valued
coordinate variables, so that xarray selects by name (``sel(axis="V2")``); CF §6.1 would also
accept them as auxiliary label variables.

What is kept at which resolution: every variable on its stage's own grid, nothing decimated
(the closed-loop histories at the control rate, 40 Hz for HST; the loads on the thermal-loads
grid; the loop responses on the analysis frequency grid). Two derived quantities are left out:
the booms' curvature (it is −2·tip_deflection/L², stated on ``tip_deflection``) and the
load-to-attitude responses of the controllers not flown and of the load DOFs that the run's
loads do not act on (``jitterlab control`` gives them all).
Data variables with more than 10 000 values are stored as float32 with the mantissa rounded to
12 bits (`bitround32`: a relative error at most 1.2e-4 of each value, e.g. 1.2e-5 arcsec on a
0.1 arcsec attitude, a hundredth of the fine guidance sensors' 1.5e-3 arcsec noise and far
below any model uncertainty; their ``precision`` attribute says so);
coordinates and smaller arrays stay float64 at full precision. Everything is compressed (zlib level 6 with shuffle).
hst-1990 gives about 14 MB with the mechanisms in its closed loop (the per-wheel torques and
speeds at 40 Hz; the limit the tests hold it to is 15 MB).

Offers
------
cf_datatree(result, history=None)    ChainResult -> xarray.DataTree (the file's content)
write_results(result, path)          write it (NetCDF4, compressed); returns the path
cf_stage_dataset(name, ds)           one stage's Dataset made CF-conventional (as above)
bitround32(x, keepbits)              float32 with the mantissa rounded to keepbits bits
CF_CONVENTIONS                       "CF-1.10"
"""

from __future__ import annotations

import datetime
import re

import numpy as np
import xarray as xr

__all__ = ["cf_datatree", "write_results", "cf_stage_dataset", "bitround32", "CF_CONVENTIONS"]

CF_CONVENTIONS = "CF-1.10"
AXES = ("V1", "V2", "V3")
_FLOAT32_ABOVE = 10_000
_KEEPBITS = 12  # 2^-13 = 1.2e-4 relative: four significant digits
_UNIT_FIXES = {"deg": "degree", "N*m": "N m", "kg*m**2": "kg m2", "1/m": "m-1", "rad/s": "rad s-1",
               "m/s": "m s-1", "rad/N": "rad N-1"}
_COORD_NAMES = {"time": "time from the stage's origin (orbital noon for orbit-long histories)",
                "frequency": "frequency", "mode": "mode number (ascending frequency)", "node": "thermal node index",
                "controller": "controller name", "case": "thermal case"}
_AXIS_RE = re.compile(r"^(.*)_(V1|V2|V3)$")


def _attr(v):
    """A NetCDF-storable attribute value (numbers, strings, numeric 1-D arrays; else text)."""
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (int, float, str, np.integer, np.floating)):
        return v
    if v is None:
        return "none"
    arr = np.asarray(v) if isinstance(v, (list, tuple, np.ndarray)) else None
    if arr is not None and arr.dtype.kind in "if" and arr.ndim == 1:
        return arr
    return str(v)


def _stack_axes(ds: xr.Dataset) -> xr.Dataset:
    groups: dict[str, list[str]] = {}
    for v in ds.data_vars:
        m = _AXIS_RE.match(str(v))
        if m:
            groups.setdefault(m.group(1), []).append(str(v))
    for base, names in groups.items():
        if sorted(names) != [f"{base}_{a}" for a in AXES] or base in ds.variables:
            continue
        parts = [ds[f"{base}_{a}"] for a in AXES]
        if len({p.dims for p in parts}) != 1:
            continue
        attrs = dict(parts[0].attrs)
        if "long_name" in attrs:
            attrs["long_name"] = re.sub(r"\s*(about|,)?\s*V1\b", "", attrs["long_name"]).strip() or base
        da = xr.concat([p.drop_attrs() if hasattr(p, "drop_attrs") else p for p in parts],
                       dim=xr.DataArray(list(AXES), dims="axis", name="axis"))
        da = da.transpose(*parts[0].dims, "axis")
        da.attrs = attrs
        ds = ds.drop_vars(names).assign({base: da})
    if "axis" in ds.dims:
        ds = ds.assign_coords(axis=("axis", [str(a) for a in ds["axis"].values],
                                    {"long_name": "spacecraft body axis (V1-V2-V3 frame)"}))
    return ds


def _split_by(ds: xr.Dataset, var: str, dim: str, unit_of_entry, names_units: dict) -> xr.Dataset:
    """Split `var` along `dim` into one variable per unit: names_units = unit -> (name, dim name)."""
    da = ds[var]
    labels = [str(x) for x in ds[dim].values]
    units = [unit_of_entry(lab, i) for i, lab in enumerate(labels)]
    out = ds.drop_vars(var)
    for unit, (name, new_dim) in names_units.items():
        idx = [i for i, u in enumerate(units) if u == unit]
        if not idx:
            continue
        part = da.isel({dim: idx}).rename({dim: new_dim})
        coords = {c: part[c] for c in part.coords if new_dim in part[c].dims}
        part = part.drop_vars(list(coords))
        part = part.assign_coords({new_dim: (new_dim, [labels[i] for i in idx])})
        part.attrs = {**da.attrs, "units": unit}
        out = out.assign({name: part})
    return out


def _loads_fixes(ds: xr.Dataset) -> xr.Dataset:
    if "force" in ds and "load_dof" in ds["force"].dims and "load_unit" in ds.coords:
        lu = [str(u) for u in ds["load_unit"].values]
        ds = _split_by(ds, "force", "load_dof", lambda lab, i: "N" if lu[i] == "N" else "N m",
                       {"N": ("force", "force_dof"), "N m": ("moment", "moment_dof")})
        if "moment" in ds:
            ds["moment"].attrs["long_name"] = "internal moments on the array's named points"
        ds = ds.drop_vars([c for c in ("load_unit", "load_dof") if c in ds.variables
                           and not any(c in ds[v].dims for v in ds.data_vars)])
    if "mechanism" in ds.dims:
        kind = lambda lab, i: "drum" if lab.endswith("drum") else "compensator"  # noqa: E731
        for var, drum, comp in (("mechanism_x", ("rad", "drum_angle", "drum angle"),
                                 ("m", "compensator_position", "compensator slider position")),
                                ("mechanism_force", ("N m", "drum_torque", "drum spring torque"),
                                 ("N", "compensator_force", "compensator spring force"))):
            if var not in ds:
                continue
            da = ds[var]
            labels = [str(x) for x in ds["mechanism"].values]
            for k, (unit, name, long) in (("drum", drum), ("compensator", comp)):
                idx = [i for i, lab in enumerate(labels) if kind(lab, i) == k]
                if idx:
                    dim = "drum" if k == "drum" else "compensator"
                    part = da.isel(mechanism=idx).rename(mechanism=dim)
                    part = part.drop_vars([c for c in part.coords if dim in part[c].dims])
                    part = part.assign_coords({dim: (dim, [labels[i] for i in idx])})
                    part.attrs = {**da.attrs, "units": unit, "long_name": long}
                    ds = ds.assign({name: part})
            ds = ds.drop_vars(var)
        if not any("mechanism" in ds[v].dims for v in ds.data_vars):
            ds = ds.drop_vars([c for c in ds.coords if "mechanism" in ds[c].dims])
    return ds


def _loads_reduce(ds: xr.Dataset) -> xr.Dataset:
    if "curvature" in ds and "tip_deflection" in ds:
        L = ds["curvature"].attrs.get("boom_length_m")
        ds = ds.drop_vars("curvature")
        if L is not None:
            ds["tip_deflection"].attrs.update(
                boom_length_m=float(L), comment="the booms' thermal curvature is -2 tip_deflection / boom_length_m**2 "
                                                "(uniform along the boom)")
    return ds


def _control_reduce(ds: xr.Dataset, loaded=None) -> xr.Dataset:
    active = ds.attrs.get("controller")
    if "load_to_los" in ds and "controller" in ds["load_to_los"].dims:
        names = [str(x) for x in ds["controller"].values]
        if active in names:
            da = ds["load_to_los"].sel(controller=active).drop_vars("controller")
            comment = f"for the flown controller {active} only (jitterlab control gives the others)"
            if loaded is not None and "load_dof" in da.dims:
                keep = [str(n) for n in da["load_dof"].values if str(n) in loaded]
                if len(keep) < da.sizes["load_dof"]:
                    da = da.sel(load_dof=keep)
                    comment += "; for the load DOFs the run's loads act on"
            da.attrs = {**ds["load_to_los"].attrs, "comment": comment}
            ds = ds.drop_vars("load_to_los")
            if "load_dof" in ds.coords and not any("load_dof" in ds[v].dims for v in ds.data_vars):
                ds = ds.drop_vars("load_dof")      # the kept columns bring their own labels
            ds = ds.assign(load_to_los=da)
    return ds


def _structure_fixes(ds: xr.Dataset) -> xr.Dataset:
    if "phi_cg" in ds and "cg_dof" in ds.dims:
        da = ds["phi_cg"]
        labels = [str(x) for x in ds["cg_dof"].values]
        for kind, unit, long in (("x_", "1", "c.g. translation mode shapes"),
                                 ("rot_", "rad m-1", "c.g. rotation mode shapes")):
            idx = [i for i, lab in enumerate(labels) if lab.startswith(kind)]
            if not idx:
                continue
            name = "phi_translation" if kind == "x_" else "phi_rotation"
            part = da.isel(cg_dof=idx).rename(cg_dof="axis").drop_vars("cg_dof", errors="ignore")
            part = part.assign_coords(axis=("axis", [labels[i][len(kind):] for i in idx]))
            part.attrs = {"units": unit, "long_name": long,
                          "comment": "mass-normalised modes, stated for a unit modal mass of 1 kg "
                                     "(modal coordinate in m)"}
            ds = ds.assign({name: part.transpose(*[d for d in part.dims if d != "axis"], "axis")})
        ds = ds.drop_vars(["phi_cg", "cg_dof"], errors="ignore")
    return ds


def _phase_flags(ds: xr.Dataset) -> xr.Dataset:
    for v in list(ds.data_vars):
        da = ds[v]
        if da.dtype.kind in "OUS" and da.ndim == 1 and da.dims[0].endswith("time"):
            vals = np.asarray(da.values).astype(str)
            meanings = sorted(set(vals.tolist()))
            if len(meanings) > 100 or not all(re.fullmatch(r"[A-Za-z0-9_]+", m) for m in meanings):
                ds = ds.drop_vars(v)
                continue
            code = np.searchsorted(np.asarray(meanings), vals).astype(np.int8)
            ds[v] = (da.dims, code, {"long_name": da.attrs.get("long_name", v),
                                     "flag_values": np.arange(len(meanings), dtype=np.int8),
                                     "flag_meanings": " ".join(meanings)})
    return ds


def _units(ds: xr.Dataset) -> xr.Dataset:
    for v in list(ds.variables):
        da = ds[v]
        u = da.attrs.get("units")
        if u is None:
            continue
        u = str(u)
        if u == "dB" and da.dtype.kind == "f":
            name = str(v)[:-3] if str(v).endswith("_db") else f"{v}_magnitude"
            attrs = {**da.attrs, "units": "1",
                     "comment": f"linear magnitude; 20*log10 of it is the dB value ({v} in the chain's dataset)"}
            ds = ds.drop_vars(v).assign({name: (da.dims, 10.0 ** (da.values / 20.0), attrs)})
            continue
        if u in _UNIT_FIXES:
            ds[v].attrs["units"] = _UNIT_FIXES[u]
        elif str(v).endswith("_deg") and u in ("deg", "degree"):
            ds[v].attrs["units"] = "degree"
    return ds


def bitround32(x, keepbits: int) -> np.ndarray:
    """float32 copy of `x` with its mantissa rounded (half to even) to `keepbits` bits.

    The relative error is at most 2^−(keepbits+1); the dropped bits are zero, which is what
    makes the data compress (the idea of netCDF-4's BitRound quantisation, done here so that
    the file carries no library-private attribute). Non-finite values are kept as they are.

    Examples
    --------
    >>> y = bitround32(np.array([1.0 / 3.0, -2.0e-7, np.inf]), 17)
    >>> bool(abs(y[0] * 3 - 1) <= 2.0**-18), bool(np.isinf(y[2]))
    (True, True)
    """
    a = np.ascontiguousarray(np.asarray(x, dtype=np.float32))
    b = a.view(np.uint32).copy()
    drop = 23 - int(keepbits)
    if drop <= 0:
        return a.copy()
    half = np.uint32(1 << (drop - 1))
    mask = np.uint32((0xFFFFFFFF >> drop) << drop)
    r = ((b + (half - np.uint32(1)) + ((b >> np.uint32(drop)) & np.uint32(1))) & mask)
    out = r.view(np.float32)
    return np.where(np.isfinite(a), out, a)


def _quantise(ds: xr.Dataset) -> xr.Dataset:
    """Large float data variables -> float32 rounded to _KEEPBITS mantissa bits (see module doc)."""
    for v in list(ds.data_vars):
        da = ds[v]
        if da.dtype.kind == "f" and da.size > _FLOAT32_ABOVE:
            attrs = {**da.attrs, "precision": f"float32 with the mantissa rounded to {_KEEPBITS} bits: relative "
                                              f"error at most {2.0 ** -(_KEEPBITS + 1):.1e}"}
            ds[v] = (da.dims, bitround32(da.values, _KEEPBITS), attrs)
    return ds


def _encoding(ds: xr.Dataset) -> dict:
    enc = {}
    for v in ds.variables:
        da = ds[v]
        e: dict = {}
        if da.dtype.kind in "fiu":
            e.update(zlib=True, complevel=6, shuffle=True)
            if da.dtype.kind == "f":
                e["_FillValue"] = None
        enc[v] = e
    return enc


def cf_stage_dataset(name: str, ds: xr.Dataset, loaded=None) -> xr.Dataset:
    """One stage's dataset made CF-conventional (see the module docstring).

    Examples
    --------
    >>> t = np.arange(3.0)
    >>> ds = xr.Dataset({f"attitude_{a}": ("time", t, {"units": "rad"}) for a in AXES},
    ...                 coords={"time": ("time", t, {"units": "s"})})
    >>> out = cf_stage_dataset("control", ds)
    >>> out["attitude"].dims, out["axis"].values.tolist()
    (('time', 'axis'), ['V1', 'V2', 'V3'])
    """
    ds = ds.copy()
    ds.attrs = {k: _attr(v) for k, v in ds.attrs.items()}
    if name == "loads":
        ds = _loads_fixes(_loads_reduce(ds))
    if name == "control":
        ds = _control_reduce(ds, loaded)
    if name == "structure":
        ds = _structure_fixes(ds)
    ds = _phase_flags(ds)
    ds = _stack_axes(ds)
    ds = _units(ds)
    ds = _quantise(ds)
    for v in ds.variables:
        if str(v).endswith("time") and v in ds.dims and "units" not in ds[v].attrs:
            ds[v].attrs["units"] = "s"
        if v in ds.dims and "long_name" not in ds[v].attrs:
            ds[v].attrs["long_name"] = _COORD_NAMES.get(str(v), str(v).replace("_", " "))
        elif "long_name" not in ds[v].attrs:
            ds[v].attrs["long_name"] = str(v).replace("_", " ")
        if ds[v].dtype.kind in "fiu" and "units" not in ds[v].attrs and "flag_values" not in ds[v].attrs:
            ds[v].attrs["units"] = "1"
        ds[v].attrs.pop("_FillValue", None)
    return ds


def cf_datatree(result, history: str | None = None) -> xr.DataTree:
    """The content of results.nc for a `jitterlab.chain.ChainResult` (see the module docstring)."""
    from jitterlab.chain import STAGES
    from jitterlab.provenance import jitterlab_version, scenario_hash

    version = jitterlab_version()
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()
    sc = result.scenario
    root = xr.Dataset(attrs={
        "Conventions": CF_CONVENTIONS,
        "title": f"jitterlab run of scenario {sc.name}",
        "institution": "jitterlab (open-source spacecraft pointing-jitter toolkit)",
        "source": f"jitterlab {version}: orbit, thermal, loads, structure, control and pointing models",
        "history": history or f"{now} jitterlab {version}: run {sc.name}",
        "references": "Foster, Tinker, Nurre & Till, Solar-Array-Induced Disturbance of the Hubble Space "
                      "Telescope Pointing System, J. Spacecraft and Rockets 32(4), 1995",
        "comment": "one group per stage of the chain; time coordinates are durations in seconds from the "
                   "stage's origin (orbital noon for the orbit-long histories), not CF calendar times: a "
                   "scenario defines no calendar instant for that origin",
        "jitterlab_version": version,
        "scenario": sc.name,
        "scenario_source": sc.source,
        "scenario_hash": scenario_hash(sc),
        "stages_missing": ",".join(result.missing) or "none",
    })
    tree = {"/": root}
    loads = getattr(getattr(result, "loads", None), "dataset", None)
    loaded = None
    if isinstance(loads, xr.Dataset) and "load_dof" in loads.coords:
        loaded = {str(n) for n in loads["load_dof"].values}
    for name in STAGES:
        ds = getattr(getattr(result, name, None), "dataset", None)
        if isinstance(ds, xr.Dataset):
            tree[f"/{name}"] = cf_stage_dataset(name, ds, loaded if name == "control" else None)
    return xr.DataTree.from_dict(tree)


def write_results(result, path, history: str | None = None):
    """Write results.nc (NetCDF4, one group per stage, compressed); returns `path`."""
    dt = cf_datatree(result, history=history)
    enc = {node.path if node.path != "/" else "/": _encoding(node.to_dataset(inherit=False))
           for node in dt.subtree if node.has_data or node.path == "/"}
    enc = {k: v for k, v in enc.items() if v}
    dt.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=enc)
    return path
