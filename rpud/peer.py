"""``rpud export liggghts`` and ``rpud peer liggghts`` - the transport scene on LIGGGHTS-PUBLIC.

    rpud export liggghts [CONFIG.toml] [--preset fast|paper] [--set KEY=VALUE ...] --out DIR
    rpud peer liggghts DIR [--ranks N] [--var NAME VALUE ...] [--compare RPUD_K_RE.csv]

`export` resolves the config as `rpud run` does (defaults -> preset -> file -> --set), packs
the charge with rpud's own code (the initial state rpud's transport run starts from) and writes
DIR/in.transport, DIR/chips.data, DIR/auger.stl (chips/peer/liggghts.py). The tool motion is
the one `rpud chips` would use: with chips.tool.source = 'coupled' the upstream stages are
solved (transducer, impact, rotary, as the pipeline wires them) and their motion exported - the
equivalent sinusoid, or with chips.tool.motion_shape = 'history' the sampled impact-stage
z_tool(t) as a tabulated mesh velocity (chips/peer/axial.py); with 'prescribed' the chips.tool
values. `peer` runs the deck in DIR (`liggghts`, or `mpirun -np N
liggghts` for N > 1), reads the dumps back into K_re(t), the mean chip height and the tracked
chips, and writes DIR/peer_K_re.csv, DIR/peer_K_re.png and DIR/peer_trajectories.csv.
"""
from __future__ import annotations

import sys
from pathlib import Path


def add_parsers(subparsers) -> None:
    pe = subparsers.add_parser("export", help="write the scene for another engine",
                               description="Export the transport scene for a peer engine.")
    esub = pe.add_subparsers(dest="export_what", metavar="ENGINE")
    p = esub.add_parser("liggghts", help="LIGGGHTS-PUBLIC 3.8 deck of the transport scene",
                        description=__doc__.split("\n\n")[2])
    p.add_argument("config", nargs="?", help="TOML config file (default: the built-in design)")
    p.add_argument("--preset", choices=("fast", "paper"), help="fidelity preset")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override one key (repeatable), e.g. --set chips.transport.t_end=1.0")
    p.add_argument("--out", type=Path, required=True, help="folder to write the deck into")
    p.add_argument("--history-steps", type=int, default=None, metavar="N",
                   help="sampled tool history: steps per velocity segment (default: the "
                   "history's sample spacing)")
    p.add_argument("--mesh-fraction", type=float, default=0.05,
                   help="largest distance of the auger mesh from the analytic auger, as a "
                   "fraction of the smallest chip radius (default 0.05)")

    pp = subparsers.add_parser("peer", help="run an exported scene on a peer engine",
                               description="Run an exported deck and read it back.")
    psub = pp.add_subparsers(dest="peer_what", metavar="ENGINE")
    q = psub.add_parser("liggghts", help="run DIR/in.transport under LIGGGHTS, read it back")
    q.add_argument("folder", type=Path, help="folder written by `rpud export liggghts`")
    q.add_argument("--ranks", type=int, default=1, help="MPI ranks (default 1: no mpirun)")
    q.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="override a deck variable (repeatable), e.g. --var t_end 1e-3")
    q.add_argument("--compare", type=Path, metavar="CSV",
                   help="rpud's chips_K_re.csv to draw beside (a run folder's chips/ file)")
    q.add_argument("--no-run", dest="run", action="store_false",
                   help="only read back the dumps already in DIR")


def coupled_motion(cfg):
    """The chips stage's upstream motion as the pipeline would pass it (`motion` keyword of
    chips.solve), or None when chips.tool.source is not 'coupled': the stages chips couples to
    are solved in pipeline order through their registered adapters (rpud.stages)."""
    from .stages import available
    stages = available()
    chips_stage = stages["chips"]
    if not chips_stage.needs(cfg.sections["chips"]):
        return None
    done: dict = {}

    def solve(name):
        if name in done:
            return done[name]
        st = stages[name]
        par = cfg.sections[name]
        up = {u: solve(u) for u in st.needs(par)}
        kw = st.adapter(par, up) if up else {}
        print(f"[{name}] solving (chips.tool.source = 'coupled') ...", file=sys.stderr,
              flush=True)
        done[name] = st.module.solve(par, **kw)
        return done[name]

    up = {u: solve(u) for u in chips_stage.needs(cfg.sections["chips"])}
    return chips_stage.adapter(cfg.sections["chips"], up).get("motion")


def _export(args) -> int:
    from chips.peer import export_liggghts, scene_from_params

    # the config resolved as `rpud run` resolves it (defaults -> preset -> file -> --set)
    from .config import resolve
    from .stages import available, params_classes, presets
    stages = available()
    if "chips" not in stages:
        raise ValueError("the chips stage is not built")
    cfg = resolve(params_classes(stages), file=args.config, preset=args.preset, sets=args.sets,
                  stage_presets=presets(stages))
    params = cfg.sections["chips"]
    if params.scene != "transport":
        raise ValueError(f"chips.scene = {params.scene!r}: only the transport scene is "
                         "exported; allowed: 'transport'")
    motion = coupled_motion(cfg)
    print("packing the charge (rpud's transport packing) ...", file=sys.stderr, flush=True)
    scene = scene_from_params(params, motion)
    out = export_liggghts(scene, args.out, fraction=args.mesh_fraction,
                          seg_steps=args.history_steps)
    m = out["mesh"]
    for note in scene.notes:
        print(f"note: {note}")
    print(f"{scene.n} chips, dt {scene.dt:.4g} s, {scene.n_steps} steps, sample every "
          f"{scene.sample_interval} steps; auger mesh {len(m.triangles)} triangles within "
          f"{m.deviation:.3g} m of the analytic auger ({m.deviation / scene.radius.min():.3g} of "
          "the smallest chip radius)")
    print(f"deck: {(args.out / 'in.transport').resolve()}")
    return 0


def _peer(args) -> int:
    from chips.peer import liggghts as L
    from chips.peer import run as R
    variables = {k: v for k, v in args.var}
    if args.run:
        info = R.run_liggghts(args.folder, args.ranks, variables)
        print(f"{' '.join(info['command'])}: {info['steps']} steps in {info['loop_s']:.3g} s "
              f"loop time ({info['wall_s']:.3g} s wall), "
              f"{info['particle_steps_per_s']:.3g} particle-steps/s on {info['procs']} ranks")
    series = L.read_back(args.folder, variables)
    if len(series["t"]) == 0:
        raise ValueError(f"{args.folder}: no dumps to read back")
    paths = R.write_outputs(args.folder, series, args.compare)
    print(f"t = {series['t'][-1]:.4g} s: K_re = {series['k_re'][-1]:.4g}, mean chip height "
          f"{series['mean_z'][-1] * 1e3:.4g} mm, {series['n_in'][-1]} chips in the borehole, "
          f"{series['leaks'][-1]} leaks")
    for p in paths:
        print(f"wrote {p.resolve()}")
    return 0


def dispatch(args) -> int | None:
    cmd = getattr(args, "command", None)
    if cmd not in ("export", "peer"):
        return None
    what = getattr(args, "export_what" if cmd == "export" else "peer_what", None)
    if what != "liggghts":
        print(f"rpud {cmd}: choose one of: liggghts", file=sys.stderr)
        return 2
    try:
        return _export(args) if cmd == "export" else _peer(args)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        print(f"rpud: error: {exc}", file=sys.stderr)
        return 2
