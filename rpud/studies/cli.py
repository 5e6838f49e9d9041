"""``rpud study motions|sweep|taguchi`` (DESIGN.md s7, s9).

    rpud study taguchi [CONFIG.toml] [--preset fast|paper] [--set KEY=VALUE ...] [--out DIR]
                       [--seeds N] [--executor local|dask] [--scheduler ADDR] [--workers N]
                       [--factor NAME=L1,L2,...] [--force]

A config file may carry a ``[study]`` table (not part of the pipeline config)::

    [study]
    seeds = 3
    executor = "local"
    workers = 2
    [study.factors]
    speed = [0, 80, 160, 240]

Command-line flags win over the ``[study]`` table.
"""
from __future__ import annotations

import sys
from pathlib import Path

STUDIES = {"motions": "rotary+impact vs impact only vs rotary only: K_re(t) curves",
           "sweep": "one factor at a time, others at the reference",
           "taguchi": "L27 orthogonal study of five factors: range, ANOVA, S/N, confirmation"}


def add_parsers(subparsers) -> None:
    p = subparsers.add_parser("study", help="motions / sweep / taguchi studies over the chips transport scene",
                              description="Parameter studies of the DEM chip transport (DESIGN.md s7).")
    sub = p.add_subparsers(dest="study", metavar="STUDY")
    for name, text in STUDIES.items():
        sp = sub.add_parser(name, help=text, description=text)
        sp.add_argument("config", nargs="?", help="TOML config file (may hold a [study] table)")
        sp.add_argument("--preset", choices=("fast", "paper"), help="fidelity preset")
        sp.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override one key of the base config (repeatable)")
        sp.add_argument("--out", type=Path, help="study folder (default ./studies/<study>-<date-time>)")
        sp.add_argument("--seeds", type=int, help="packing seeds per case (default 3)")
        sp.add_argument("--accuracy", type=float, metavar="TOL",
                        help="each case's stages pick the cheapest setting within this relative "
                             "error (= --set run.accuracy=TOL; rpud/accuracy.py)")
        sp.add_argument("--executor", choices=("local", "dask"), help="where cases run (default local)")
        sp.add_argument("--scheduler", metavar="ADDR", help="dask scheduler address (tcp://host:8786)")
        sp.add_argument("--workers", type=int, help="worker processes (default: the cores)")
        sp.add_argument("--factor", action="append", default=[], metavar="NAME=L1,L2,...",
                        help="levels of one factor, e.g. speed=0,80,160,240 (repeatable)")
        sp.add_argument("--force", action="store_true", help="rerun every case, overwrite a finished study")
        sp.add_argument("--quiet", action="store_true", help="no progress line")
        if name == "motions":
            from .motions import TOOL_MOTIONS
            sp.add_argument("--tool-motion", choices=list(TOOL_MOTIONS), default="sinusoid",
                            help="axial motion of the vibrating cases: " + "; ".join(
                                f"{k}: {v}" for k, v in TOOL_MOTIONS.items()))


def _load(args) -> tuple[dict | None, dict]:
    """The config file split into (pipeline data, [study] table)."""
    if not args.config:
        return None, {}
    from ..config import load_toml
    data = load_toml(args.config)
    study = data.pop("study", {}) or {}
    if not isinstance(study, dict):
        raise ValueError(f"{args.config}: [study] must be a table")
    allowed = {"seeds", "executor", "workers", "scheduler", "factors"}
    bad = [k for k in study if k not in allowed]
    if bad:
        raise ValueError(f"unknown key 'study.{bad[0]}'; allowed keys: {', '.join(sorted(allowed))}")
    return data, study


def dispatch(args) -> int | None:
    if getattr(args, "command", None) != "study":
        return None
    if not getattr(args, "study", None):
        print("rpud study: choose one of " + ", ".join(STUDIES), file=sys.stderr)
        return 2
    from ..config import ConfigError
    from ..pipeline import check_folder, plan, preflight
    from . import factors as F
    from .executors import check_executor
    from .cases import PipelineRunner
    try:
        data, table = _load(args)
        levels = {}
        for name, vals in (table.get("factors") or {}).items():
            F.key_of(name)
            if not isinstance(vals, list) or not vals:
                raise ValueError(f"study.factors.{name} = {vals!r}: expected a list of levels")
            levels[name] = tuple(float(v) for v in vals)
        for text in args.factor:
            name, vals = F.parse_factor_arg(text)
            levels[name] = vals
        seeds = args.seeds if args.seeds is not None else int(table.get("seeds", 3))
        executor = args.executor or table.get("executor", "local")
        workers = args.workers if args.workers is not None else table.get("workers")
        scheduler = args.scheduler or table.get("scheduler")
        # refused before any folder exists or any case runs
        check_executor(executor, workers, scheduler)
        out = args.out or _default_out(args.study)
        check_folder(out)
        mod = _module(args.study)
        mod.check_args(seeds, levels or None)
        sets = tuple(args.sets) + ((f"run.accuracy={args.accuracy!r}",)
                                   if getattr(args, "accuracy", None) is not None else ())
        runner = PipelineRunner(file=None, preset=args.preset, sets=sets, data=data)
        from .cases import Case
        try:                                                # fail before any folder exists
            config, stages = runner.config(Case.make("reference", F.factor_overrides({}), 1))
            preflight(config, stages, plan(stages, config, ["chips"]))
        except ConfigError as exc:
            import re
            m = re.search(r"'(\w+(?:\.\w+)+)'", str(exc)) or re.match(r"(\w+(?:\.\w+)+)", str(exc))
            keys = [k for k in {**F.PRESCRIBED, **F.reference_overrides()} if m and k.startswith(m.group(1))]
            if keys:
                raise ConfigError(f"{exc}\n(the study keys {', '.join(keys)} come from "
                                  "rpud/studies/factors.py)") from exc
            raise
        extra = ({"tool_motion": args.tool_motion} if args.study == "motions" else {})
        summary = mod.run(runner, out, seeds=seeds, factor_levels=levels or None, executor=executor,
                          workers=workers, scheduler=scheduler, force=args.force,
                          progress=False if args.quiet else None, **extra)
    except (ConfigError, ValueError, RuntimeError) as exc:   # RunError is a RuntimeError
        print(f"rpud: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.study}: {summary['cases_unique']} cases ({summary['cases_ran']} ran, "
          f"{summary['cases_cached']} cached, {summary['cases_failed']} failed) in {summary['wall_s']:.1f} s")
    for f in summary["failures"]:
        print(f"    failed: {f['label']}: {f['type']}: {f['error']}")
    for w in summary.get("warnings", []):
        print(f"    warning: {w}")
    print(f"study folder: {Path(out).resolve()}")
    rep = summary.get("report") or {}
    if rep.get("html"):
        print(f"report: {rep['html']}" + (f" and {rep['pdf']}" if rep.get("pdf") else ""))
    return 1 if summary["cases_failed"] else 0


def _module(name: str):
    from . import motions, sweep, taguchi
    return {"motions": motions, "sweep": sweep, "taguchi": taguchi}[name]


def _default_out(study: str) -> Path:
    import datetime as dt
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path.cwd() / "studies" / f"{study}-{stamp}"
