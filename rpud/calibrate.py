"""``rpud calibrate repose`` - fit chip-chip friction to a measured angle of repose (DESIGN.md s6).

    rpud calibrate repose [CONFIG.toml] [--preset fast|paper] [--set KEY=VALUE ...]
                          [--target 41.5] [--method rolling|static|nelder-mead]
                          [--max-iter 8] [--tol 0.5] [--rolling-max 2.0]
                          [--static-min 0.1] [--static-max 1.2] [--out FILE.toml] [--resume]
                          [--checkpoint-steps 20000] [--seeds 1] [--jobs 1] [--quiet]

Each evaluation pours a heap (`chips.scenes.repose`, the `chips.repose` section of the config,
the same packing seed every time) with trial chip-chip frictions and fits its angle
(`chips.repose.repose_angle`); the search is `chips.repose.calibrate` (bracketing Illinois
regula falsi on the rolling friction by default, bounded iterations), run on the pours by
`chips.calibrate_repose.calibrate`. The result is written as a TOML fragment with the
calibrated `chips.chip_chip.friction` / `.rolling_friction` and the search log as comments;
merge it into a config file to use it. Every finished pour is also
appended to FILE.toml's evaluation log (FILE.log.jsonl), and the running pour checkpoints
itself into FILE.pour.npz; `--resume` continues an interrupted calibration from both (finished
pours are not repeated, the interrupted pour continues from its checkpoint; without --resume
both start afresh).
"""
from __future__ import annotations

import sys
from pathlib import Path


def add_parsers(subparsers) -> None:
    p = subparsers.add_parser("calibrate", help="calibrate model parameters against measurements",
                              description="Calibration commands (DESIGN.md s6).")
    sub = p.add_subparsers(dest="calibrate", metavar="WHAT")
    sp = sub.add_parser("repose", help="chip-chip friction from the angle of repose",
                        description=__doc__.split("\n\n")[2] if __doc__ else None)
    sp.add_argument("config", nargs="?", help="TOML config file")
    sp.add_argument("--preset", choices=("fast", "paper"), help="fidelity preset")
    sp.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override one key (repeatable), e.g. --set chips.repose.n_chips=600")
    sp.add_argument("--target", type=float, default=41.5, help="target angle (deg, default 41.5)")
    sp.add_argument("--method", choices=("rolling", "static", "nelder-mead"), default="rolling",
                    help="searched parameter: rolling friction (default), static friction, or both")
    sp.add_argument("--max-iter", type=int, default=8, help="largest number of pours (default 8)")
    sp.add_argument("--tol", type=float, default=0.5, help="stop within this many degrees")
    sp.add_argument("--rolling-max", type=float, default=2.0,
                    help="upper bound of the rolling friction search (default 2.0: the EPSD2 "
                    "limit torque mu_r r_eff F_n with r_eff = R/2 of equal spheres has then "
                    "the lever arm R, the normal force at the particle's edge; mu_r = 1 holds "
                    "a sphere on a sphere only to atan(1/2) = 26.6 deg)")
    sp.add_argument("--static-min", type=float, default=0.1,
                    help="lower bound of the static friction search (--method static; "
                    "default 0.1)")
    sp.add_argument("--static-max", type=float, default=1.2,
                    help="upper bound of the static friction search (default 1.2)")
    sp.add_argument("--out", type=Path, default=Path("calibrate_repose.toml"),
                    help="TOML fragment to write (default ./calibrate_repose.toml)")
    sp.add_argument("--resume", action="store_true",
                    help="reuse the finished pours of an interrupted calibration (its "
                    "evaluation log next to --out, same settings)")
    sp.add_argument("--checkpoint-steps", type=int, default=20000,
                    help="a running pour checkpoints itself every this many steps into "
                    "FILE.pour.npz (default 20000; 0 = never)")
    sp.add_argument("--seeds", type=int, default=1,
                    help="packings per evaluation: each evaluation is the mean angle of this "
                    "many pours with the packing seeds chips.seed, +1, ... (default 1; the "
                    "heap-to-heap scatter is then part of the uncertainty)")
    sp.add_argument("--jobs", type=int, default=1,
                    help="pours run at the same time in this many processes: the bracket "
                    "ends first, then the packings of an evaluation (default 1; the search "
                    "and its result are the same)")
    sp.add_argument("--quiet", action="store_true", help="no progress line")


def chips_params(args):
    """The resolved chips section (chips.Params) of the CLI arguments (config file, --preset,
    --set): what `rpud calibrate` and `rpud export liggghts` start from."""
    from .config import resolve
    from .stages import available, params_classes, presets
    stages = available()
    if "chips" not in stages:
        raise ValueError("the chips stage is not built")
    cfg = resolve(params_classes(stages), file=args.config, preset=args.preset, sets=args.sets,
                  stage_presets=presets(stages))
    return cfg.sections["chips"]


def dispatch(args) -> int | None:
    if getattr(args, "command", None) != "calibrate":
        return None
    if getattr(args, "calibrate", None) != "repose":
        print("rpud calibrate: choose one of: repose", file=sys.stderr)
        return 2
    from .config import ConfigError
    try:
        if args.checkpoint_steps < 0:
            raise ValueError(f"--checkpoint-steps = {args.checkpoint_steps}: allowed: >= 0")
        params = chips_params(args)
        from chips import calibrate_repose as CR
        from chips import repose as RP
        sec = params.repose

        def progress(frac, msg):
            print(f"  [{frac * 100:5.1f} %] {msg}", file=sys.stderr, flush=True)

        log_path = args.out.with_suffix(".log.jsonl")
        ck_path = args.out.with_suffix(".pour.npz")
        stale = [log_path, ck_path] + sorted(ck_path.parent.glob(ck_path.stem + ".*.npz"))
        for f in stale:
            if not args.resume and f.exists():
                f.unlink()
        args.out.parent.mkdir(parents=True, exist_ok=True)
        res = CR.calibrate(params, sec, args.target, method=args.method,
                           max_iter=args.max_iter, tol_deg=args.tol,
                           bounds={"rolling": (0.0, args.rolling_max),
                                   "static": (args.static_min, args.static_max)},
                           progress=None if args.quiet else progress,
                           log_path=log_path, checkpoint=ck_path,
                           checkpoint_interval=args.checkpoint_steps, jobs=args.jobs,
                           seeds=args.seeds)
    except (ValueError, ConfigError) as exc:
        print(f"rpud calibrate repose: {exc}", file=sys.stderr)
        return 2
    frag = RP.config_fragment(res, static_key="chips.chip_chip.friction",
                              rolling_key="chips.chip_chip.rolling_friction")
    log = "\n".join("# " + line for line in res.log_table().splitlines())
    shape = sec.shape if sec.shape == "spheres" else \
        f"{sec.shape} ({sec.clump_shape}, spacing {sec.clump_spacing:g})"
    seeds = f"packing seed {params.seed}" if args.seeds == 1 else \
        f"packing seeds {params.seed}-{params.seed + args.seeds - 1} (mean per evaluation)"
    text = (f"# chip shape of the pours: {shape}; {sec.n_chips} chips drawn, "
            f"d {sec.d_min:g}-{sec.d_max:g} m, tube {sec.tube_radius:g} m, lift "
            f"{sec.lift_speed:g} m/s, domain {sec.domain} (a heap of "
            f"{CR.heap_chips(sec)} chips), {seeds}\n" + frag
            + "\n# search log\n" + log + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(res.log_table())
    print(f"{'converged' if res.converged else 'NOT converged'}: {res.message}")
    print(f"angle {res.angle_deg:.3f} +- {res.sigma_deg:.3f} deg (target {res.target_deg}) at "
          f"mu_s = {res.static_friction:.4g}, mu_r = {res.rolling_friction:.4g}")
    print(f"wrote {args.out}")
    if not res.converged and "not bracketed" in res.message:
        heap = CR.heap_chips(sec)
        print(f"hint: the angle of a lifting-cylinder heap grows with its size up to ~4000 "
              f"chips (this one: {heap}) and needs a slow lift (5 mm/s); `--preset paper` "
              "pours such a heap as a quarter domain (docs/chips_transport.md s5.3)",
              file=sys.stderr)
    return 0 if res.converged else 1
