"""The ``rpud`` command line (DESIGN.md s9).

    rpud run [CONFIG.toml] [--out DIR] [--preset fast|paper] [--set key=value ...] [--only STAGE,...]
    rpud transducer|impact|rotary|chips [CONFIG.toml] ...     one stage (and what it is coupled to)
    rpud config show|check|reference                        the resolved config, validation, key table
    rpud stages                                             which stages are built
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from . import __version__
from .config import ConfigError, Config, describe, resolve, schema_classes
from .pipeline import RunError, check_run, default_folder, preflight, run
from .stages import available, params_classes, presets

EPILOG = """examples:
  rpud run                                   the built-in reference design, all built stages
  rpud run --preset fast --out runs/quick    quicker fidelities, into a chosen folder
  rpud run --set transducer.drive.voltage_amplitude=150 --only transducer
  rpud transducer --tune horn.length --target 20000
  rpud config show --set impact.method=penalty
values are SI units (m, kg, s, Hz, V, N, Pa); --set takes TOML values (1e-3, true, "text", [1, 2])."""


def _common(p: argparse.ArgumentParser, *, stage_flags: bool = True) -> None:
    p.add_argument("config", nargs="?", help="TOML config file (default: the built-in reference design)")
    p.add_argument("--preset", choices=("fast", "paper"), help="fidelity preset applied before the file and --set")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override one key, e.g. --set transducer.drive.voltage_amplitude=150 (repeatable)")
    if stage_flags:
        p.add_argument("--out", type=Path, help="run folder (default: ./runs/<date-time>)")
        p.add_argument("--force", action="store_true", help="overwrite a finished run folder")
        p.add_argument("--quiet", action="store_true", help="print only the run folder and errors")
        p.add_argument("--no-cache", dest="cache", action="store_false",
                       help="recompute every stage instead of reusing cached results")
        p.add_argument("--no-report", dest="report", action="store_false",
                       help="skip report.html/report.pdf at the end of the run")
        p.add_argument("--accuracy", type=float, metavar="TOL",
                       help="before the run each stage picks the cheapest setting whose estimated "
                            "relative error on its key figures is <= TOL (e.g. 0.01); overrides "
                            "run.accuracy")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rpud", description="Rotary-percussive ultrasonic drill design tool: "
        "piezo stack -> impact + rotary drive -> DEM chip transport.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"rpud {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("run", help="run the pipeline (all built stages, coupled)",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(p)
    p.add_argument("--only", help="comma-separated stages to run (plus what they are coupled to)")

    for name, text in (("transducer", "piezoelectric stack: resonance, admittance, amplitudes"),
                       ("impact", "free-mass impact dynamics"),
                       ("rotary", "V-oscillator and friction-drive rotor"),
                       ("chips", "DEM chip transport / benchmark scenes")):
        sp = sub.add_parser(name, help=text, description=f"Run the {name} stage alone "
                            "(with the upstream stages it is coupled to).")
        _common(sp)
        if name == "transducer":
            sp.add_argument("--tune", metavar="LENGTH",
                            help="tune this length (e.g. horn.length or layers[0].length) so f_r hits --target")
            sp.add_argument("--target", type=float, metavar="HZ",
                            help="target f_r for --tune (default: transducer.target_frequency)")
        if name == "chips":
            sp.add_argument("--scene", help="scene to run (e.g. box_settle, transport)")
            sp.add_argument("--unsafe-dt", action="store_true",
                            help="allow a time step above the stability limit (the watchdog still runs)")
            sp.add_argument("--resume", type=Path, metavar="CHECKPOINT",
                            help="continue an interrupted run from its checkpoint file")

    pc = sub.add_parser("config", help="show, check or document the configuration")
    csub = pc.add_subparsers(dest="config_command", metavar="ACTION")
    ps = csub.add_parser("show", help="print the resolved config as TOML")
    _common(ps, stage_flags=False)
    pk = csub.add_parser("check", help="validate a config file")
    _common(pk, stage_flags=False)
    csub.add_parser("reference", help="print the table of every key (Markdown)")

    sub.add_parser("stages", help="list the stages that are built")
    for ext in _extensions():
        ext.add_parsers(sub)
    return parser


EXTENSION_MODULES = ("rpud.studies.cli", "rpud.report.cli", "rpud.calibrate", "rpud.peer")


def _extensions() -> list:
    """Command groups that live in their own modules (studies, calibrate, report, tradeoff).

    Each module provides ``add_parsers(subparsers)`` and ``dispatch(args) -> int | None``
    (None: not mine). A module that is not built yet is simply absent.
    """
    import importlib
    mods = []
    for name in EXTENSION_MODULES:
        try:
            mods.append(importlib.import_module(name))
        except ModuleNotFoundError as exc:
            if exc.name is None or not name.startswith(exc.name):
                raise
    return mods


def _resolve(args: argparse.Namespace, stages: dict) -> Config:
    sets = list(args.sets)
    if getattr(args, "scene", None):
        sets.append(f"chips.scene={args.scene}")
    if getattr(args, "unsafe_dt", False):
        sets.append("chips.unsafe_dt=true")
    return resolve(params_classes(stages), file=args.config, preset=args.preset, sets=sets,
                   stage_presets=presets(stages))


def _fmt_value(v: Any) -> str:
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.6g}"
    if isinstance(v, dict):
        return ", ".join(f"{k}={_fmt_value(x)}" for k, x in v.items())
    return str(v)


def _print_summary(outcome, echo=print) -> None:
    for name, run_ in outcome.stages.items():
        s = outcome.summary[name]
        tag = " (cached)" if run_.cached else ""
        echo(f"{name}{tag}: {s.get('fidelity', s.get('method', ''))}, {run_.wall_s:.3g} s")
        for k, v in s.items():
            if k in ("warnings", "wall_s", "cached", "coupled_to", "fidelity", "method",
                     "error_estimates") or \
                    isinstance(v, (list, tuple)) or (isinstance(v, dict) and (
                        len(v) > 6 or any(isinstance(x, (list, tuple, dict)) for x in v.values()))):
                continue
            echo(f"    {k:28s} {_fmt_value(v)}")
        for k, e in (s.get("error_estimates") or {}).items():
            if isinstance(e, dict) and "value" in e:
                echo(f"    error of {k:19s} {e['value']:.2g}  ({str(e.get('method', ''))[:70]})")
        for w in s.get("warnings", []) or []:
            echo(f"    warning: {w}")


def _cmd_run(args, stages, only=None) -> int:
    if getattr(args, "resume", None):
        from .pipeline import resume
        outcome = resume(stages["chips"], args.resume, args.out or default_folder(), force=args.force,
                         quiet=args.quiet, command=sys.argv)
        if not args.quiet:
            _print_summary(outcome)
        print(f"run folder: {outcome.folder.resolve()}")
        return 0
    config = _resolve(args, stages)
    folder = args.out or default_folder()
    check_run(config, stages, folder, only, args.force)   # refused here: nothing ran or printed
    if getattr(args, "tune", None):
        import transducer
        target = args.target if args.target is not None else config.transducer.target_frequency
        try:
            tuned = transducer.tune(config.transducer, args.tune, target)
        except ValueError as exc:               # a key it cannot tune, a target it cannot reach
            raise ConfigError(f"--tune {args.tune} --target {target:g}: {exc}") from exc
        print(f"tuned {args.tune} = {tuned.value:.6g} m -> f_r = {tuned.result.f_r_hz:.2f} Hz "
              f"(target {target:.2f} Hz)")
        config = Config(sections={**config.sections, "transducer": tuned.params})
    if not args.quiet:
        print(f"stages available: {', '.join(stages)}")
    if getattr(args, "accuracy", None) is not None and not (0 < args.accuracy <= 1):
        raise ConfigError(f"--accuracy {args.accuracy}: allowed: 0 < TOL <= 1 (relative error)")
    outcome = run(config, stages, folder, only=only, force=args.force, quiet=args.quiet,
                  use_cache=args.cache, command=sys.argv, accuracy=getattr(args, "accuracy", None))
    if not args.quiet:
        _print_summary(outcome)
    if args.report:
        from .report import build_report
        rep = build_report(outcome.folder)
        if not args.quiet:
            print(f"report: {rep['html'].resolve()}")
    print(f"run folder: {outcome.folder.resolve()}")
    return 0


def _cmd_config(args, stages) -> int:
    if args.config_command == "reference":
        print(reference_markdown(stages))
        return 0
    if args.config_command == "check":
        if not args.config:
            raise ConfigError("rpud config check FILE: give the file to check")
        preflight(_resolve(args, stages), stages)
        print(f"{args.config}: OK")
        return 0
    if args.config_command == "show":
        print(_resolve(args, stages).to_toml(), end="")
        return 0
    raise ConfigError("rpud config: choose show, check or reference")


def reference_markdown(stages: dict) -> str:
    """The config reference, generated from the schema dataclasses (so it cannot drift)."""
    lines = ["# Configuration reference", "",
             "Generated by `rpud config reference` from the stages' parameter dataclasses. "
             "All values SI. `source = assumption` marks a project assumption (listed in the report).", ""]
    for section, cls in schema_classes(params_classes(stages)).items():
        lines += [f"## `{section}`", "", (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else "", "",
                  "| key | type | default | unit | allowed | meaning | source |",
                  "|---|---|---|---|---|---|---|"]
        for r in describe(cls, section):
            cells = [f"`{r['key']}`", str(r["type"]), f"`{r['default']}`", r["unit"], r["allowed"],
                     r["doc"], r["source"]]
            lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 0
    try:
        stages = available()
        if args.command == "stages":
            for name, st in stages.items():
                doc = (st.module.__doc__ or "").strip().splitlines()
                print(f"{name:11s} {doc[0] if doc else ''}")
            return 0
        if args.command == "config":
            return _cmd_config(args, stages)
        for ext in _extensions():
            code = ext.dispatch(args)
            if code is not None:
                return code
        if args.command == "run":
            only = [s.strip() for s in args.only.split(",")] if args.only else None
            return _cmd_run(args, stages, only)
        if args.command not in stages:
            raise RunError(f"stage {args.command!r} is not built yet; available stages: "
                           f"{', '.join(stages) or 'none'}")
        return _cmd_run(args, stages, [args.command])
    except (ConfigError, RunError) as exc:
        print(f"rpud: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rpud: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


__all__ = ["main", "build_parser", "reference_markdown"]
