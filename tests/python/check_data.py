"""Reads what `maglev-bif render` wrote the way a researcher would, with numpy, pandas,
xarray and matplotlib (run by tests/data_files.rs).

Usage: check_data.py OUT_DIR MANIFEST.json, where the manifest lists the rendered scenes as
{"scene": path of the scene file, "stem": output stem, "kind": plot kind, "set": [--set
overrides]}. Oracles: the scene files themselves (axes: range and steps, parameters), the
units of MODEL.md, and the .npy files written beside (read by numpy.load).

Checks: every CSV in OUT_DIR reads with numpy.genfromtxt(names=True) and pandas.read_csv
with the same columns and rows; the data file of every scene opens with
xarray.open_dataset; for bifurcation diagrams and chaos maps the coordinates equal the
scene's axes, units and attributes are as MODEL.md gives them, and one diagram is re-plotted
with matplotlib (Agg). Prints one line per check and exits non-zero on the first failure.
"""

import json
import sys
import tomllib
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import xarray as xr  # noqa: E402

# MODEL.md §6: units of the parameters the maglev scenes sweep (dimensionless is "1", as in
# CF); the scenes of other bundled models take them from their model file (models/NAME.toml).
UNITS = {"kp": "A/m", "kd": "A s/m", "ka": "A s^2/m", "F0": "N", "Omega": "1"}
MAGLEV = ("linearized", "full")
MODELS = Path(__file__).resolve().parents[2] / "models"


def unit(scene, p):
    """The unit of parameter p of the scene's model, as the data file writes it."""
    model = scene.get("model", "linearized")
    if model in MAGLEV:
        return UNITS[p]
    u = tomllib.loads((MODELS / f"{model}.toml").read_text())["parameters"][p]["unit"]
    return "1" if u == "-" else u


def scene_with_overrides(entry):
    """The scene file as a dict, with the --set overrides applied by dotted path."""
    scene = tomllib.loads(Path(entry["scene"]).read_text())
    for assignment in entry["set"]:
        path, raw = assignment.split("=", 1)
        value = tomllib.loads(f"v = {raw}")["v"]
        node = scene
        keys = path.strip().split(".")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return scene


def check(cond, what):
    if not cond:
        raise SystemExit(f"FAILED: {what}")


def check_csvs(out):
    csvs = sorted(out.glob("*.csv"))
    check(csvs, f"CSV files in {out}")
    for path in csvs:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            arr = np.genfromtxt(path, delimiter=",", names=True)
        frame = pd.read_csv(path)
        arr = np.atleast_1d(arr)
        check(list(arr.dtype.names) == list(frame.columns), f"{path.name}: same columns in numpy and pandas")
        check(len(arr) == len(frame) > 0, f"{path.name}: same rows in numpy and pandas")
        numeric = frame.select_dtypes(include="number")
        check(numeric.shape[1] == frame.shape[1], f"{path.name}: every column is numeric")
        print(f"ok csv {path.name}: {len(frame.columns)} columns, {len(frame)} rows")


def axis_values(axis):
    return np.linspace(axis["range"][0], axis["range"][1], axis["steps"])


def check_common(ds, scene, stem):
    check(ds.attrs["title"] == scene["title"], f"{stem}: title attribute")
    check(ds.attrs["output"] == stem, f"{stem}: output attribute")
    check(ds.attrs["plot.kind"] == scene["plot"]["kind"], f"{stem}: plot.kind attribute")
    for name, value in scene.get("params", {}).items():
        check(np.isclose(ds.attrs[f"params.{name}"], value, rtol=1e-12), f"{stem}: params.{name}")
    if scene.get("model", "linearized") in MAGLEV:
        check(ds.attrs["params.kp.units"] == "A/m", f"{stem}: params.kp.units")
    check(ds.attrs["scene"].lstrip().startswith("#"), f"{stem}: resolved scene text")
    for name, var in ds.variables.items():
        check("units" in var.attrs and "long_name" in var.attrs, f"{stem}: units and long_name of {name}")


def check_bifurcation(ds, scene, out, stem):
    x = scene["plot"]["x"]
    p = x["param"]
    check(ds[p].dims == (p,), f"{stem}: {p} is a dimension coordinate")
    check(np.allclose(ds[p].values, axis_values(x), rtol=1e-12, atol=0), f"{stem}: {p} values are the scene's axis")
    check(ds[p].attrs["units"] == unit(scene, p), f"{stem}: {p} units")
    obs = scene["plot"].get("observable", "u")
    bins = scene["plot"]["bins"]
    check(ds["count"].dims == (obs, p), f"{stem}: count over ({obs}, {p})")
    check(ds[obs].size == bins, f"{stem}: {bins} bins")
    check(np.all(np.diff(ds[obs].values) > 0), f"{stem}: bin centres increase")
    check(ds["count"].dtype == np.uint32, f"{stem}: counts stay unsigned integers")
    npy = np.load(out / f"{stem}.npy")
    check(np.array_equal(ds["count"].values, npy), f"{stem}: count equals the .npy histogram")
    lo, hi = ds[obs].attrs["range"]
    edges = np.linspace(lo, hi, bins + 1)
    check(np.allclose(ds[obs].values, 0.5 * (edges[1:] + edges[:-1])), f"{stem}: bin centres within the y range")
    if "y_range" in scene["plot"]:
        check(np.allclose([lo, hi], scene["plot"]["y_range"]), f"{stem}: the scene's y range")
    check(ds.attrs["plot.samples"] == scene["plot"]["samples"], f"{stem}: plot.samples attribute")


def check_chaos_map(ds, scene, out, stem):
    px, py = scene["plot"]["x"]["param"], scene["plot"]["y"]["param"]
    for axis, p in (("x", px), ("y", py)):
        check(ds[p].dims == (p,), f"{stem}: {p} is a dimension coordinate")
        check(np.allclose(ds[p].values, axis_values(scene["plot"][axis]), rtol=1e-12, atol=1e-15), f"{stem}: {p} values")
        check(ds[p].attrs["units"] == unit(scene, p), f"{stem}: {p} units")
    check(ds["lle"].dims == (py, px), f"{stem}: lle over ({py}, {px})")
    check(ds["lle"].attrs["units"] == "1/s", f"{stem}: lle in 1/s")
    npy = np.load(out / f"{stem}.lle.npy")
    check(np.array_equal(ds["lle"].values, npy, equal_nan=True), f"{stem}: lle equals the .lle.npy grid")


def replot(ds, scene, path):
    """The bifurcation diagram re-plotted from the data file alone (as in the README)."""
    p = scene["plot"]["x"]["param"]
    obs = scene["plot"].get("observable", "u")
    fig, ax = plt.subplots(figsize=(4, 3))
    np.log1p(ds["count"]).plot.pcolormesh(ax=ax, x=p, y=obs, cmap="Greys", add_colorbar=False)
    ax.set_xlabel(f"{p} [{ds[p].attrs['units']}]")
    fig.savefig(path, dpi=80)
    plt.close(fig)
    check(path.stat().st_size > 1000, f"re-plot {path}")
    print(f"ok re-plot {path.name}")


def main():
    out, manifest = Path(sys.argv[1]), json.loads(Path(sys.argv[2]).read_text())
    check_csvs(out)
    checked = {"bifurcation": 0, "chaos_map": 0}
    for entry in manifest:
        stem, kind = entry["stem"], entry["kind"]
        scene = scene_with_overrides(entry)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            ds = xr.open_dataset(out / f"{stem}.zarr")
        check_common(ds, scene, stem)
        if kind == "bifurcation":
            check_bifurcation(ds, scene, out, stem)
            if checked["bifurcation"] == 0:
                replot(ds, scene, out / f"{stem}.replot.png")
            checked["bifurcation"] += 1
        elif kind == "chaos_map":
            check_chaos_map(ds, scene, out, stem)
            checked["chaos_map"] += 1
        print(f"ok data {stem}.zarr ({kind}): {', '.join(ds.data_vars)}")
    check(all(checked.values()), f"a bifurcation diagram and a chaos map were checked: {checked}")
    print(f"{len(manifest)} data files and every CSV read back")


if __name__ == "__main__":
    main()
