"""Command line: ``crash-env modes | plot | simulate | study | validate``.

Exit codes: 0 done; 1 a simulation that did not end normally (diverged, ran away, left its
track, or failed an EN 15227 verdict: derailed, override, survival_space: no TCSS); 2 bad input
(flag, config key or value) or a missing optional dependency (the message names the extra:
figures need ``[plots]``), reported before anything runs; 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

__all__ = ["main", "build_parser", "load_validation_report", "VALIDATION_TOOL"]

#: the validation-report generator, a tool of the source checkout (not shipped in the package)
VALIDATION_TOOL = "tools/validation_report.py"


def _add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", help="scenario YAML (e.g. configs/paper.yaml; a relative path resolves against the "
                                  "working directory) or a named config shipped in the package (paper, small)")
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
        help="override one config value, e.g. --set scenario.impact_speed=10 (repeatable)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="crash-env",
        description="Three-dimensional collision dynamics of trainsets (Li, Zhu, Xiao 2023).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("modes", help="natural frequencies and named modes of each car type and of the track")
    _add_config(p)
    p.add_argument("--track-modes", type=int, default=6, metavar="N",
                   help="number of track natural frequencies to print per direction (default 6)")

    p = sub.add_parser("plot", help="draw a figure of a model part")
    p.add_argument("what", choices=["contact", "devices"], help="contact: wheel-rail geometry; devices: force laws")
    _add_config(p)
    p.add_argument("-o", "--output", type=Path, required=True, help="image file to write (.png, .pdf, .svg)")

    p = sub.add_parser(
        "simulate", help="simulate the collision, print TCSS and the EN 15227 indicators, write results and plots",
        description="Simulate one collision of the config's scenario and print the result table (TCSS, "
                    "per-vehicle indicators against their limits, energy split). Exit 1 when the run does "
                    "not end normally (no TCSS), 2 on bad input.",
    )
    _add_config(p)
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="folder to write result.json, history.npz and the plots into (created if missing)")
    p.add_argument("--no-plots", action="store_true", help="with --out: write result.json and history.npz only")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (it is shown on stderr only when stderr is a terminal)")
    p.add_argument("--json", action="store_true",
                   help="print the result summary as JSON on stdout instead of the table")
    _add_study_parsers(sub)
    return parser


# ---- studies (crash_env.studies) and the validation report (tools/validation_report.py) ----------
def _add_study_parsers(sub) -> None:
    p = sub.add_parser(
        "study", help="run (or resume) one of the paper's parameter studies, the sensitivity or the uncertainty study",
        description="Run one of the paper's studies (each case for both intermediate-coupler overload modes), "
                    "resumable and distributable through an Optuna storage; writes <out>/<study>.csv and "
                    "<out>/<study>.png. Studies: table4, height, pitch, yaw, anticlimber, all (the five), "
                    "sensitivity (open parameters, one at a time), en15227 (EN 15227 scenario 1: identical "
                    "units at 36 km/h, 0 and 40 mm vertical offset; scenario 2: the unit against an 80 t wagon "
                    "with side buffers at 36 km/h; scenario 3: the unit against a 15 t deformable obstacle at "
                    "110 km/h; pass or fail per vehicle and criterion), uncertainty "
                    "(Morris screening of the config's uncertain inputs, then Sobol' indices of the --top "
                    "ones, at fast fidelity: the spread of the TCSS and the indicators and the probability "
                    "of each failure verdict; writes uncertainty.csv, indices.csv/.json, summary.json and "
                    "the figures into --out, default runs/studies/uncertainty; resumable), robustness (the "
                    "paper's 15 trends and the report's headlines over --samples points of the unknowns, at "
                    "fast fidelity: the fraction of the sample in which each holds and the input that decides "
                    "it; writes robustness.csv/.json into --out, default runs/studies/robustness; resumable).",
    )
    p.add_argument("name", help="table4 | height | pitch | yaw | anticlimber | all | sensitivity | en15227 | "
                                "uncertainty | robustness")
    p.add_argument("--config", default="paper", help="base scenario: paper, small or a YAML path (default paper)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="override one value of the base config (repeatable)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="folder for the CSVs, figures and the default storage (default runs/studies; "
                        "uncertainty: runs/studies/uncertainty)")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="local worker processes pulling cases from the storage (default 1)")
    p.add_argument("--storage", default=None, metavar="URL",
                   help="Optuna storage: sqlite:///file.db, postgresql://..., journal:PATH "
                        "(default journal:<out>/studies.journal); share it to spread a study over machines")
    p.add_argument("--modes", default=None, metavar="M[,M]",
                   help="intermediate-coupler overload modes (default instability,shear; sensitivity and "
                        "en15227: the config's)")
    p.add_argument("--no-plots", action="store_true", help="write the CSVs only")
    p.add_argument("--quiet", action="store_true", help="no per-case progress lines")
    u = p.add_argument_group("study uncertainty only")
    u.add_argument("--trajectories", type=int, default=10, metavar="N",
                   help="Morris trajectories, (inputs + 1) runs each a mode (default 10)")
    u.add_argument("--sobol-n", type=int, default=64, metavar="N",
                   help="Sobol' base points, a power of 2: N (top + 2) runs a mode (default 64)")
    u.add_argument("--top", type=int, default=5, metavar="K", help="inputs taken on from Morris to Sobol' (default 5)")
    u.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the samples and the bootstrap (default 0; also study robustness)")
    u.add_argument("--paper-check", type=int, default=0, metavar="N",
                   help="Sobol' rows rerun at paper fidelity: Spearman agreement of the TCSS (default 0)")
    u.add_argument("--threads", type=int, default=None, metavar="N",
                   help="designs run at once, one per thread (default: all cores; also study robustness)")
    r = p.add_argument_group("study robustness only")
    r.add_argument("--samples", type=int, default=32, metavar="N",
                   help="points of the unknowns (Latin hypercube), about 65 runs each (default 32)")
    u.add_argument("--tcss-failure", type=float, default=None, metavar="X",
                   help="TCSS of a run without one in the indices (default none: the TCSS then has no indices "
                        "where a run failed; 1000 scores it as the design search does)")
    u.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786): the Morris, Sobol' and paper chunks run on its "
                        "workers (start them with --nthreads 1: each chunk is a batch over the worker's cores); "
                        "the same rows and resume as the local run (default: run the batches here; needs the "
                        "[distributed] extra)")
    u.add_argument("--chunk", type=int, default=256, metavar="N",
                   help="rows per batch, and per Dask task (default 256; the CSV is rewritten after each)")

    p = sub.add_parser(
        "validate", help="write docs/VALIDATION.md from stored study results and reference-check results "
                         "(needs a source checkout)",
        description="Render VALIDATION.md from the study CSVs and checks.json in --results (no simulation). "
                    "--checks first reruns the test suite's reference checks (pytest, a few minutes) and "
                    "rewrites checks.json and conicity.json (the wheel-rail pairs' EN 15302 conicity, also computed "
                    "when missing); --figures redraws the study figures from the CSVs. A thin command "
                    f"over the checkout's tool {VALIDATION_TOOL}: it needs a source checkout (that file, "
                    "docs/validation/ with the study CSVs, and tests/ for --checks), found beside an editable "
                    "install or in the working directory; run it from the repository root.",
    )
    p.add_argument("--out", type=Path, default=Path("docs"), metavar="DIR", help="folder of VALIDATION.md (default docs)")
    p.add_argument("--results", type=Path, default=None, metavar="DIR",
                   help="study CSVs and checks.json (default <out>/validation)")
    p.add_argument("--checks", action="store_true", help="rerun the reference checks (pytest) and the conicity table first")
    p.add_argument("--figures", action="store_true", help="redraw the study figures from the CSVs")


def _compile_notice() -> None:
    """Say on stderr that the first run compiles the kernels, where it will."""
    from .simulation import COMPILE_NOTICE, kernels_cached

    if kernels_cached() is False:
        print(COMPILE_NOTICE, file=sys.stderr, flush=True)


#: the flags of ``study uncertainty`` (dest, flag, default)
_UNCERTAINTY_FLAGS = (("trajectories", "--trajectories", 10), ("sobol_n", "--sobol-n", 64), ("top", "--top", 5),
                      ("seed", "--seed", 0), ("paper_check", "--paper-check", 0), ("threads", "--threads", None),
                      ("tcss_failure", "--tcss-failure", None), ("scheduler", "--scheduler", None),
                      ("chunk", "--chunk", 256))


def _cmd_study_uncertainty(args) -> int:
    import math

    from .studies import MODES, StudyError, run_uncertainty_study

    for dest, flag in (("workers", "--workers"), ("storage", "--storage")):
        if getattr(args, dest) not in (None, 1):
            raise _UsageError(f"{flag}: not used by study uncertainty (its runs are batches: --threads)")
    if args.samples != 32:
        raise _UsageError("--samples: only for study robustness")
    if args.trajectories < 2:
        raise _UsageError(f"--trajectories = {args.trajectories}: must be >= 2")
    if args.sobol_n < 2 or args.sobol_n & (args.sobol_n - 1):
        raise _UsageError(f"--sobol-n = {args.sobol_n}: must be a power of 2, at least 2")
    for dest, flag, low in (("top", "--top", 1), ("seed", "--seed", 0), ("paper_check", "--paper-check", 0)):
        if getattr(args, dest) < low:
            raise _UsageError(f"{flag} = {getattr(args, dest)}: must be >= {low}")
    if args.threads is not None and args.threads < 1:
        raise _UsageError(f"--threads = {args.threads}: must be >= 1")
    if args.chunk < 1:
        raise _UsageError(f"--chunk = {args.chunk}: must be >= 1")
    if args.tcss_failure is not None and not math.isfinite(args.tcss_failure):
        raise _UsageError(f"--tcss-failure = {args.tcss_failure}: must be a finite number")
    modes = MODES if args.modes is None else tuple(m.strip() for m in args.modes.split(","))
    if not modes or any(m not in MODES for m in modes) or len(set(modes)) != len(modes):
        raise _UsageError(f"--modes = {args.modes!r}: each must be one of {', '.join(MODES)}, once")
    out = args.out if args.out is not None else Path("runs") / "studies" / "uncertainty"
    _check_out_dir(out)
    _compile_notice()
    try:
        r = run_uncertainty_study(args.config, out=out, overrides=args.overrides or None,
                                  trajectories=args.trajectories, sobol_n=args.sobol_n, top=args.top, seed=args.seed,
                                  paper_check=args.paper_check, modes=modes, threads=args.threads,
                                  tcss_failure=args.tcss_failure, plots=not args.no_plots, progress=not args.quiet,
                                  chunk=args.chunk, scheduler=args.scheduler)
    except StudyError as exc:
        raise _UsageError(str(exc)) from None
    print(f"uncertainty: {r['runs']} runs, {r['computed']} computed, {r['reused']} reused; top inputs "
          f"{', '.join(r['top'])} -> {r['csv']}, {r['indices']}, {r['summary']}"
          + "".join(f", {f}" for f in r["figures"]))
    for mode, s in r["summary_data"]["modes"].items():
        t = s["all_inputs"]["tcss"]
        spread = "no run scored" if not t["n"] else f"TCSS median {t['median']:.3f} (5-95 % {t['p5']:.3f}-{t['p95']:.3f})"
        fail = ", ".join(f"{k} {v['p']:.2f}" for k, v in s["all_inputs"]["failure_probability"].items() if v["n"])
        print(f"  {mode}: {spread}, scored {s['all_inputs']['fraction_scored']:.2f}; P(failed verdict): {fail}")
    return 0


def _cmd_study_robustness(args) -> int:
    from .studies import StudyError
    from .studies.robustness import run_robustness_study

    for dest, flag, default in (("workers", "--workers", 1), ("storage", "--storage", None), ("modes", "--modes", None)):
        if getattr(args, dest) != default:
            raise _UsageError(f"{flag}: not used by study robustness (both modes, batches: --threads)")
    for dest, flag, default in _UNCERTAINTY_FLAGS:
        if dest not in ("seed", "threads") and getattr(args, dest) != default:
            raise _UsageError(f"{flag}: only for study uncertainty")
    if args.samples < 2:
        raise _UsageError(f"--samples = {args.samples}: must be >= 2")
    if args.seed < 0:
        raise _UsageError(f"--seed = {args.seed}: must be >= 0")
    if args.threads is not None and args.threads < 1:
        raise _UsageError(f"--threads = {args.threads}: must be >= 1")
    out = args.out if args.out is not None else Path("runs") / "studies" / "robustness"
    _check_out_dir(out)
    _compile_notice()
    try:
        r = run_robustness_study(args.config, out=out, overrides=args.overrides or None, samples=args.samples,
                                 seed=args.seed, threads=args.threads, progress=not args.quiet)
    except StudyError as exc:
        raise _UsageError(str(exc)) from None
    print(f"robustness: {r['runs']} runs, {r['computed']} computed, {r['reused']} reused -> {r['csv']}, {r['json']}")
    d = r["data"]
    for group in ("headlines", "trends"):
        for vid, v in d[group].items():
            by = (f"; decided by {v['decided_by']} (KS {v['ks']:.2f}, p {v['p_value']:.2g})" if v["decided_by"]
                  else f"; no single input decides it (best {v['ranking'][0]['input']}, p {v['p_value']:.2g})"
                  if v["p_value"] is not None else "")
            print(f"  {vid}: holds in {v['holds']}/{v['n']} ({v['class']}){by}")
    return 0


def _cmd_study(args) -> int:
    from .studies import StudyError, run_study

    if args.name == "uncertainty":
        return _cmd_study_uncertainty(args)
    if args.name == "robustness":
        return _cmd_study_robustness(args)
    if args.samples != 32:
        raise _UsageError("--samples: only for study robustness")
    for dest, flag, default in _UNCERTAINTY_FLAGS:
        if getattr(args, dest) != default:
            raise _UsageError(f"{flag}: only for study uncertainty")
    if args.workers < 1:
        raise _UsageError(f"--workers = {args.workers}: must be >= 1")
    args.out = args.out if args.out is not None else Path("runs") / "studies"
    _check_out_dir(args.out)
    modes = None if args.modes is None else tuple(m.strip() for m in args.modes.split(","))
    _compile_notice()
    try:
        summary = run_study(args.name, args.config, out=args.out, workers=args.workers, storage=args.storage,
                            modes=modes, overrides=args.overrides or None, plots=not args.no_plots,
                            progress=not args.quiet)
    except StudyError as exc:
        raise _UsageError(str(exc)) from None
    failed = 0
    for name, e in summary.items():
        print(f"{name}: {e['cases']} cases, {e['computed']} computed, {e['reused']} reused, "
              f"{e['failed']} without TCSS -> {e['csv']}" + (f", {e['figure']}" if e.get("figure") else ""))
        if e["missing"]:
            failed += len(e["missing"])
            print(f"{name}: {len(e['missing'])} cases not done (a worker failed): rerun to resume", file=sys.stderr)
    return 1 if failed else 0


def load_validation_report():
    """The checkout's validation-report module (:data:`VALIDATION_TOOL`), looked up beside the
    package's own checkout (editable install, ``PYTHONPATH=src``), then in the working directory.
    Raises FileNotFoundError saying where it looked."""
    import importlib.util

    here = Path(__file__).resolve().parents[2]
    places = [here / VALIDATION_TOOL, Path.cwd() / VALIDATION_TOOL]
    for path in places:
        if path.is_file():
            name = "crash_env_validation_report"
            if name in sys.modules and getattr(sys.modules[name], "__file__", None) == str(path):
                return sys.modules[name]
            spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            spec.loader.exec_module(module)
            return module
    raise FileNotFoundError(f"{VALIDATION_TOOL} not found (looked in {', '.join(str(p.parent.parent) for p in places)}): "
                            "crash-env validate needs a source checkout; run it from the repository root")


def _cmd_validate(args) -> int:
    try:
        tool = load_validation_report()
    except FileNotFoundError as exc:
        raise _UsageError(str(exc)) from None
    argv = ["--out", str(args.out)]
    if args.results is not None:
        argv += ["--results", str(args.results)]
    argv += ["--checks"] if args.checks else []
    argv += ["--figures"] if args.figures else []
    return tool.main(argv, prog="crash-env validate")


def _load(args):
    from .config import resolve_config

    return resolve_config(args.config, args.overrides or None)


def _cmd_modes(args) -> int:
    from .model.modal import modal_analysis

    if args.track_modes < 1:
        raise _UsageError(f"--track-modes = {args.track_modes}: must be >= 1")
    print(modal_analysis(_load(args), n_track=args.track_modes).table())
    return 0


def _cmd_plot(args) -> int:
    from .plots import require_matplotlib

    require_matplotlib("crash-env plot")
    config = _load(args)
    if args.output.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise _UsageError(f"--output = {str(args.output)!r}: the file must end in .png, .pdf or .svg")
    if args.what == "contact":
        from .plots.contact import plot_contact as plot
    else:
        from .plots.devices import plot_devices as plot
    plot(config, args.output)
    print(f"wrote {args.output}")
    return 0


def _check_out_dir(out: Path) -> None:
    """Refuse an --out that cannot become a writable folder, before anything runs (creates
    nothing)."""
    if out.exists():
        if not out.is_dir():
            raise _UsageError(f"--out = {str(out)!r}: exists and is not a folder")
        if not os.access(out, os.W_OK):
            raise _UsageError(f"--out = {str(out)!r}: the folder is not writable")
        return
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise _UsageError(f"--out = {str(out)!r}: cannot be created ({str(parent)!r} is not a writable folder)")


def _cmd_simulate(args) -> int:
    from .simulation import simulate

    if args.no_plots and args.out is None:
        raise _UsageError("--no-plots: only meaningful with --out DIR")
    if args.out is not None:
        _check_out_dir(args.out)
        if not args.no_plots:
            from .plots import require_matplotlib

            require_matplotlib("crash-env simulate --out (its plots; --no-plots writes the results only)")
    config = _load(args)
    progress = not args.no_progress and sys.stderr.isatty()
    if not progress:  # with progress, simulate() says it itself
        _compile_notice()
    result = simulate(config, progress=progress)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2, allow_nan=False))
    else:
        print(result.table())
    if args.out is not None:
        written = [result.save(args.out) / "result.json", args.out / "history.npz"]
        if not args.no_plots:
            from .plots.simulation import save_simulation_plots

            written += save_simulation_plots(result, args.out)
        # in --json mode stdout carries the JSON only
        print(f"wrote {args.out}{os.sep}: {', '.join(p.name for p in written)}",
              file=sys.stderr if args.json else sys.stdout)
    if not result.ok:
        print(f"crash-env simulate: the run ended with status {result.status!r} at t = {result.end_time:.4f} s: "
              f"{result.message}; no TCSS", file=sys.stderr)
        return 1
    return 0


class _UsageError(ValueError):
    pass


_COMMANDS = {"modes": _cmd_modes, "plot": _cmd_plot, "simulate": _cmd_simulate, "study": _cmd_study,
             "validate": _cmd_validate}


def main(argv: list[str] | None = None) -> int:
    from .config import ConfigError
    from .extras import MissingExtraError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except (ConfigError, _UsageError, MissingExtraError) as exc:
        print(f"crash-env {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"crash-env {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
