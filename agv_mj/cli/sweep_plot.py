"""``agv-mj sweep-plot``: a sweep's metric over two of its parameters, and where the engines disagree."""

from __future__ import annotations

from agv_mj.formats.options import ENGINE_NAMES


def register(sub) -> None:
    p = sub.add_parser("sweep-plot", help="figure of a sweep's results: a metric over two parameters, and the engines' disagreement")
    p.add_argument("results", help="results table written by agv-mj sweep (.parquet)")
    p.add_argument("-o", "--output", required=True, help="figure (.png, .svg or .pdf)")
    p.add_argument("--x", help="parameter on the x axis (default: the first varied)")
    p.add_argument("--y", help="parameter on the y axis (default: the second varied)")
    p.add_argument("--metric", default="final_yaw_rad", help="metric shown (default: final_yaw_rad)")
    p.add_argument("--engine", default="mujoco", choices=list(ENGINE_NAMES), help="whose metric (default: mujoco)")
    p.set_defaults(func=run)


FIXED = {"variant", "engine", "disagreement_m", "disagrees", "status"}


def run(args) -> int:
    from pathlib import Path

    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import atomic_write, check_output, require_outputs
    from agv_mj.formats.validate import did_you_mean
    from agv_mj.studies.closed_loop import TRACK_METRICS
    from agv_mj.studies.sweep import BRAKE_METRICS
    from agv_mj.studies.sweep import METRICS as OPEN_LOOP

    METRICS = OPEN_LOOP + BRAKE_METRICS + TRACK_METRICS

    src = Path(args.results)
    if not src.is_file():
        raise SpecError([Problem(str(src), "", None, "file not found" if not src.exists() else "is not a file")])
    require_outputs(check_output(args.output, flag="-o", suffixes=(".png", ".svg", ".pdf"), inputs=[args.results]))
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(src)
    except Exception as e:  # pyarrow's ArrowInvalid and friends
        raise SpecError([Problem(str(src), "", None, f"is not a Parquet table: {str(e).splitlines()[0]}")]) from None
    cols = table.column_names
    params = [c for c in cols if c not in FIXED and c not in METRICS]
    problems = []
    if not {"variant", "engine", "disagreement_m"} <= set(cols):
        problems.append(Problem(str(src), "columns", None, "is not an agv-mj sweep table (no variant, engine, disagreement_m columns)"))
    x = args.x or (params[0] if params else None)
    y = args.y or (params[1] if len(params) > 1 else None)
    for flag, v, allowed in (("--x", x, params), ("--y", y, params), ("--metric", args.metric, [m for m in METRICS if m in cols])):
        if v is None or v not in allowed:
            problems.append(
                Problem(
                    "command line",
                    flag,
                    v,
                    "is not a column of the table" if v else "needs a second varied parameter",
                    choices=tuple(allowed),
                    hint=did_you_mean(v, allowed) if v else None,
                )
            )
    if problems:
        raise SpecError(problems)
    rows = table.to_pylist()
    atomic_write(args.output, lambda tmp: _figure(rows, x, y, args.metric, args.engine, tmp, args.output))
    print(f"wrote {args.output}")
    return 0


def _cells(rows, x, y, value, reduce):
    import numpy as np

    cells: dict = {}
    for r in rows:
        cells.setdefault((r[x], r[y]), []).append(value(r))
    keys = sorted(cells)
    return (
        np.array([k[0] for k in keys], dtype=float),
        np.array([k[1] for k in keys], dtype=float),
        np.array([reduce(cells[k]) for k in keys], dtype=float),
    )


def _figure(rows, x, y, metric, engine, tmp, name) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    mine = [r for r in rows if r["engine"] == engine and r["status"] == "ok"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5.2))
    X, Y, V = _cells(mine, x, y, lambda r: r[metric], lambda v: float(np.mean(v)))
    sa = a.scatter(X, Y, c=V, cmap="viridis", s=60, marker="s")
    fig.colorbar(sa, ax=a, label=f"{metric} ({engine}; mean over the other parameters)")
    X2, Y2, D = _cells(mine, x, y, lambda r: r["disagreement_m"], lambda v: float(np.nanmax(v)))
    _, _, F = _cells(mine, x, y, lambda r: r["disagrees"], lambda v: float(any(v)))
    sb = b.scatter(X2, Y2, c=D * 1e3, cmap="magma", s=60, marker="s")
    fig.colorbar(sb, ax=b, label="largest final-position disagreement [mm]")
    flag = F > 0
    if flag.any():
        b.scatter(X2[flag], Y2[flag], marker="x", color="tab:red", s=40, label="beyond the tolerance")
        b.legend(loc="upper right")
    for ax, title in ((a, f"{metric}"), (b, "analytic vs MuJoCo")):
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(title)
    n_var = len({r["variant"] for r in rows})
    fig.suptitle(f"{n_var} variants; {sum(1 for r in mine if r['disagrees'])} disagree beyond the sweep's tolerance")
    fig.tight_layout()
    fig.savefig(tmp, format=str(name).rsplit(".", 1)[-1])
    plt.close(fig)
