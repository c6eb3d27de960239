#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures of a parachute-sim sweep, like the paper's: steady Ta against eps for each Ca,
U_cell/U against eps, the steady silhouettes, the Ca_cell(Ta, eps) surface, how steep its
inversion is (mu_s change per 0.01 of Ta) and the share of
one cell's mu_s uncertainty that comes from not knowing which way up it entered.

Reads DIR/sweep.json and every DIR/case-*/summary.json (finished cases; a case still running or
not started is drawn as missing). The surface panel needs a grid from the surface file:

    parachute-sim surface DIR --out surface.h5 [--allow-incomplete]
    parachute-surface grid surface.h5 --out grid.csv
    calib_sim/app/scripts/plot_sweep.py DIR --grid grid.csv --out-dir docs/images

Needs Debian's python3-matplotlib (scripts/install-deps.sh --plots). Every figure says how many
of the grid's cases were steady, so an incomplete sweep is never shown as a finished one.
"""
import argparse
import csv
import json
import math
import os
import sys


def fail(message):
    print(f"plot_sweep: error: {message}", file=sys.stderr)
    sys.exit(2)


def load_sweep(directory):
    path = os.path.join(directory, "sweep.json")
    try:
        with open(path) as f:
            sweep = json.load(f)
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    except json.JSONDecodeError as e:
        fail(f"{path}: not JSON ({e})")
    nodes = []
    for case in sweep["cases"]:
        node = {"ca": case["capillary_number"], "size": case["size_confinement"], "folder": case["folder"],
                "status": "missing"}
        summary_path = os.path.join(directory, case["folder"], "summary.json")
        if os.path.exists(summary_path):
            try:
                with open(summary_path) as f:
                    s = json.load(f)
            except json.JSONDecodeError as e:
                fail(f"{summary_path}: not JSON ({e})")
            node.update(status=s.get("status", "missing"), ta=s.get("taylor_deformation"),
                        eps=s.get("confinement"), velocity_ratio=s.get("velocity_ratio"),
                        ca_cell=s.get("cell_capillary_number"), silhouette=s.get("silhouette_xy_over_h"),
                        ta_xz=s.get("taylor_deformation_xz"), eps_xz=s.get("confinement_xz"))
            # The surface node: the mean of the two views where the run recorded both (as
            # parachute-sim surface takes it).
            both = node["ta"] is not None and node["ta_xz"] is not None and node["eps_xz"] is not None
            node["ta_node"] = 0.5 * (node["ta"] + node["ta_xz"]) if both else node["ta"]
            node["eps_node"] = 0.5 * (node["eps"] + node["eps_xz"]) if both else node["eps"]
        nodes.append(node)
    return sweep, nodes


def load_grid(path):
    ta, eps, ca, rel = [], [], [], []
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"--grid {path}: {e.strerror}")
    for row in rows:
        try:
            ta.append(float(row["taylor_deformation"]))
            eps.append(float(row["confinement"]))
            ca.append(float(row["cell_capillary_number"]) if row["cell_capillary_number"] else math.nan)
            value = row.get("orientation_relative_sd")  # absent in grids of older tools
            rel.append(float(value) if value else math.nan)
        except (KeyError, ValueError):
            fail(f"--grid {path}: not a grid written by parachute-surface grid (row {row})")
    return ta, eps, ca, rel


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep_dir", help="the sweep's --out folder")
    parser.add_argument("--grid", help="CSV from parachute-surface grid (for the surface panel)")
    parser.add_argument("--out-dir", default=".", help="where the PNG files go")
    parser.add_argument("--prefix", default="sweep", help="file name prefix")
    args = parser.parse_args()

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError:
        fail("needs python3-matplotlib and python3-numpy (apt install python3-matplotlib)")

    sweep, nodes = load_sweep(args.sweep_dir)
    cas = sweep["capillary_axis"]
    sizes = sweep["size_axis"]
    steady = [n for n in nodes if n["status"] == "steady"]
    unsteady = [n for n in nodes if n["status"] == "unsteady"]
    diverged = [n for n in nodes if n["status"] == "diverged"]
    state = (f"{len(steady)} of {len(nodes)} cases steady, {len(unsteady)} unsteady, "
             + (f"{len(diverged)} diverged, " if diverged else "")
             + f"{len(nodes) - len(steady) - len(unsteady) - len(diverged)} not finished")
    if len(steady) < len(nodes):
        state = "INCOMPLETE SWEEP: " + state
    os.makedirs(args.out_dir, exist_ok=True)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(cas)))
    written = []

    def save(fig, name):
        fig.tight_layout()
        path = os.path.join(args.out_dir, f"{args.prefix}-{name}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    # Ta and U_cell/U against eps, one line per Ca: steady nodes filled, unsteady open (their
    # last values, not a steady state), missing ones left out.
    for key, label, name in (("ta", "Taylor deformation Ta (x-y projection)", "ta-vs-eps"),
                             ("velocity_ratio", "U_cell / U", "velocity-ratio-vs-eps")):
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        for colour, ca in zip(colours, cas):
            column = sorted((n for n in nodes if n["ca"] == ca and n["status"] in ("steady", "unsteady")),
                            key=lambda n: n["size"])
            if not column:
                continue
            ax.plot([n["eps"] for n in column], [n[key] for n in column], "-", color=colour, lw=1,
                    label=f"Ca {ca:.3g}")
            for n in column:
                filled = n["status"] == "steady"
                ax.plot(n["eps"], n[key], "o", color=colour, mfc=colour if filled else "white", ms=6)
        ax.set_xlabel("confinement eps = 2 sqrt(A / pi) / H (x-y projection)")
        ax.set_ylabel(label)
        ax.set_title(f"{sweep['name']}: {state}\n(filled: steady; open: unsteady, last values)", fontsize=8)
        ax.legend(fontsize=7, ncol=2)
        ax.grid(alpha=0.3)
        save(fig, name)

    # Silhouettes: rows = sizes, columns = Ca; flow to the right, channel walls at y = +-1/2 H.
    fig, axes = plt.subplots(len(sizes), len(cas), figsize=(1.3 * len(cas), 1.0 * len(sizes) + 0.6),
                             sharex=True, sharey=True, squeeze=False)
    for i, size in enumerate(sizes):
        for j, ca in enumerate(cas):
            ax = axes[i][j]
            ax.axhline(0.5, color="0.6", lw=0.6)
            ax.axhline(-0.5, color="0.6", lw=0.6)
            node = next(n for n in nodes if n["ca"] == ca and n["size"] == size)
            if node.get("silhouette") and node["status"] in ("steady", "unsteady"):  # not a diverged one
                xy = np.array(node["silhouette"], dtype=float).reshape(-1, 2)  # flat x, y pairs / H
                xy = np.vstack([xy, xy[:1]])
                style = "-" if node["status"] == "steady" else "--"
                ax.plot(xy[:, 0], xy[:, 1], style, color="k" if node["status"] == "steady" else "tab:red", lw=0.8)
            else:
                ax.text(0.5, 0.5, "-", transform=ax.transAxes, ha="center", va="center", color="0.5")
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(f"Ca {ca:.3g}", fontsize=7)
            if j == 0:
                ax.set_ylabel(f"size {size:.3g}", fontsize=7)
    fig.suptitle(f"steady x-y silhouettes (red dashed: unsteady, last shape)\n{state}", fontsize=8)
    save(fig, "silhouettes")

    # The surface Ca_cell(Ta, eps) from the grid, with the steady nodes on it.
    if args.grid:
        ta, eps, ca, rel = load_grid(args.grid)
        ta_axis = sorted(set(ta))
        eps_axis = sorted(set(eps))
        if len(ta_axis) * len(eps_axis) != len(ta):
            fail(f"--grid {args.grid}: not a full grid ({len(ta)} rows, {len(ta_axis)} x {len(eps_axis)} axes)")
        values = np.array(ca).reshape(len(eps_axis), len(ta_axis))
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
        if np.isfinite(values).any():
            mesh = ax.pcolormesh(ta_axis, eps_axis, np.log10(values), shading="auto", cmap="magma")
            bar = fig.colorbar(mesh, ax=ax)
            bar.set_label("log10 Ca_cell")
        def draw_nodes(ax):
            # Each steady node at the mean of its two views, a line to each view.
            for n in steady:
                if n.get("ta_xz") is not None and n.get("eps_xz") is not None:
                    ax.plot([n["ta"], n["ta_xz"]], [n["eps"], n["eps_xz"]], "-", color="0.45", lw=0.7)
                ax.plot(n["ta_node"], n["eps_node"], "o", mfc="white", mec="k", ms=5)
                ax.annotate(f"{n['ca_cell']:.2f}", (n["ta_node"], n["eps_node"]), fontsize=6, xytext=(3, 3),
                            textcoords="offset points")
            ax.set_xlabel("Taylor deformation Ta (mean of the x-y and x-z views)")
            ax.set_ylabel("confinement eps (mean of the views)")

        for n in steady:
            if n["ta_node"] is None:
                fail(f"{n['folder']}: steady but its summary.json has no taylor_deformation")
        draw_nodes(ax)
        ax.set_title(f"Ca_cell(Ta, eps) (white: outside the domain; dots: steady nodes, Ca_cell;\n"
                     f"lines: to the node's x-y and x-z views)\n{state}", fontsize=8)
        save(fig, "surface")

        rel_values = np.array(rel).reshape(len(eps_axis), len(ta_axis))
        if np.isfinite(rel_values).any():
            fig, ax = plt.subplots(figsize=(6.4, 4.8))
            mesh = ax.pcolormesh(ta_axis, eps_axis, 100.0 * rel_values, shading="auto", cmap="viridis",
                                 vmin=0.0, vmax=min(60.0, float(np.nanmax(100.0 * rel_values))))
            bar = fig.colorbar(mesh, ax=ax)
            bar.set_label("1-sigma of mu_s from the orientation alone, %")
            draw_nodes(ax)
            inside = rel_values[np.isfinite(rel_values)]
            ax.set_title(f"orientation's share of one cell's mu_s uncertainty (median {100 * np.median(inside):.1f} %"
                         f" over the domain)\n{state}", fontsize=8)
            save(fig, "orientation")

        # How far one cell's mu_s moves for an error of 0.01 in its Ta: mu_s is eta U_cell / Ca_cell,
        # so d ln mu_s = -(d ln Ca_cell / d Ta) dTa; central differences along Ta, and the
        # domain's edge points, whose neighbour is outside, are left out.
        if np.isfinite(values).sum() > 0 and len(ta_axis) > 2:
            with np.errstate(invalid="ignore", divide="ignore"):
                slope = np.gradient(np.log(values), np.array(ta_axis), axis=1)
            shift = 100.0 * 0.01 * np.abs(slope)
            inside = shift[np.isfinite(shift)]
            if inside.size:
                fig, ax = plt.subplots(figsize=(6.4, 4.8))
                mesh = ax.pcolormesh(ta_axis, eps_axis, shift, shading="auto", cmap="cividis",
                                     vmin=0.0, vmax=float(np.percentile(inside, 95)))
                bar = fig.colorbar(mesh, ax=ax)
                bar.set_label("mu_s change per 0.01 of Ta, % (scale to the 95th pct.)")
                draw_nodes(ax)
                ax.set_title(f"how steep the inversion is (median {np.median(inside):.1f} % of mu_s per 0.01 of Ta"
                             f" over the domain)\n{state}", fontsize=8)
                save(fig, "sensitivity")
    for path in written:
        print(path)


if __name__ == "__main__":
    main()
