# SPDX-License-Identifier: BSD-3-Clause
"""A sweep on threads and on a local Dask cluster: the control model's sphere count against
the potential magnitude, first on threads of this process (the engine releases the GIL), then
on a LocalCluster of two worker processes (hence the __main__ guard). The table is written
after every batch and a rerun resumes; prints the energy ratio of every run."""

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

import touchless

GRID = {"control_spheres": [1, 2, 3], "phi_max_V": [15e3, 20e3]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--quick", action="store_true", help="0.2 h runs instead of 24 h")
    p.add_argument("--out", default=".", help="directory of the tables and the figure")
    args = p.parse_args()
    out = Path(args.out)
    hours = 0.2 if args.quick else 24.0

    threads = touchless.sweep("fig8", grid=GRID, hours=hours, workers=2, out=out / "sweep_threads.parquet",
                              progress=False)  # fmt: skip
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address="127.0.0.1:0") as cluster, \
            Client(cluster) as client:  # fmt: skip
        dask = touchless.sweep("fig8", grid=GRID, hours=hours, client=client, out=out / "sweep_dask.parquet",
                               progress=False)  # fmt: skip
    for df, where in ((threads, "threads"), (dask, "dask")):
        ratio = df["T_final_ratio"]
        print(f"{where}: {len(df)} runs, T/T0 from {ratio.min():.6g} to {ratio.max():.6g}")

    fig, ax = plt.subplots()
    for n, rows in threads.groupby("control_spheres"):
        ax.plot(rows["phi_max_V"] / 1e3, rows["T_final_ratio"], "o-", label=f"{n} control spheres")
    ax.set(xlabel="phi_max [kV]", ylabel="T / T0"), ax.legend()
    fig.savefig(out / "sweep.png", dpi=100)


if __name__ == "__main__":
    main()
