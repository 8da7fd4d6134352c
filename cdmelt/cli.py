"""The ``cdmelt`` command: plan, run, validate, sweep.

The library raises; only this module turns a :class:`~toolkit.errors.CdmeltError`
into a one-line message on stderr and a non-zero exit code (docs/design.md §5).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from cdmelt import toolkit
from cdmelt.toolkit.errors import CdmeltError

log = logging.getLogger("cdmelt")

EXIT_ERROR = 2
EXIT_CHECKS_FAILED = 1


def _set_threads(n: int | None) -> None:
    if n is None:
        return
    if n < 1 or n > (os.cpu_count() or 1):
        raise CdmeltError(f"--threads = {n} is out of range; allowed [1, {os.cpu_count()}] (the cores here)")
    os.environ["NUMBA_NUM_THREADS"] = str(n)
    import numba

    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def threads_line() -> str:
    """The numba threads a run of this process would use, as `cdmelt plan` states them."""
    import numba

    return (f"threads: {numba.get_num_threads()} of {os.cpu_count()} cores "
            "(numba: DEM, coupling and fluid kernels; --threads N to change)")


def cmd_plan(args) -> int:
    from cdmelt.toolkit.plan import make_plan
    from cdmelt.toolkit.scene import load_scene

    scene = load_scene(args.scene, args.set)
    print(make_plan(scene).text())
    print(threads_line())
    return 0


def cmd_run(args) -> int:
    from cdmelt.toolkit import outdir
    from cdmelt.toolkit.plan import make_plan
    from cdmelt.toolkit.scene import load_scene

    scene = load_scene(args.scene, args.set)
    plan = make_plan(scene)
    for w in scene.warnings:
        log.warning("warning: %s", w)
    out = Path(args.out or Path("results") / scene.scene.name)
    model = args.model or plan.model
    with outdir.open_run_folder(out) as out:
        _run_model(args, scene, plan, model, out)
        outdir.mark_complete(out)
    log.info("results in %s", out)
    return 0


def _run_model(args, scene, plan, model, out) -> None:
    from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError

    if model == "full" and scene.scene.kind == "gasifier":
        from cdmelt.fullmodel.gasifier.run import run_scene as gasifier_full_run

        summary = gasifier_full_run(scene, out, progress=log.isEnabledFor(logging.INFO), log=log.info,
                                    restart_from=out if args.restart else None)
        worst = max(summary["ledger"]["max_relative_error"].values())
        log.info("full gasifier: %.4g s simulated in %.1f s; worst ledger closure over all steps and quantities "
                 "(mass, energy, C, H, O, N, ash) %.2g (relative)", summary["sim_time_s"], summary["wall_time_s"], worst)
    elif model == "full":
        from cdmelt.fullmodel.driver import run_scene as full_run

        summary = full_run(scene, out, restart_from=out if args.restart else None,
                           progress=log.isEnabledFor(logging.INFO), log=log.info)
        closure = summary["ledger"]["closure"]
        log.info("full model: %.4g s simulated in %.1f s; ledger closure mass %.2g, energy %.2g (relative)",
                 summary["sim_time_s"], summary["wall_time_s"], closure["mass_kg"]["relative_error"],
                 closure["energy_J"]["relative_error"])
    elif scene.scene.kind == "single_particle":
        from cdmelt.reduced import single

        run = single.run_with_checkpoints(scene, out, args.model, restart=args.restart, log=log.info)
        single.write_run(run, scene, out, plan.text())
        for name, m in single.metrics(run).items():
            log.info("%s: melting starts at %.4g s, removed at %.4g s, heat %.4g J, ledger error %.2g",
                     name, m["t_melt_start_s"], m["t_removed_s"], m["heat_in_J"], m["ledger_error"])
    elif model == "bed1d":
        try:
            from cdmelt.reduced.bed1d import run as bed_run
        except ImportError:
            raise ModelNotAvailableError("the 1D bed model is not in this version of cdmelt") from None
        result = bed_run.run_scene(scene, out_dir=out, restart=args.restart, log=log.info)
        bed_run.write_results(result, out)
    elif model == "gasifier1d":
        from cdmelt.reduced.gasifier1d import run as gasifier_run

        if args.restart:
            raise ConfigError("--restart: the 1D gasifier writes no checkpoint (a run from its start-up bed takes "
                              "seconds to a minute); run it again without --restart")
        result = gasifier_run.run_scene(scene)
        gasifier_run.write_results(result, out)
        log.info("1D gasifier: %.4g s simulated; results in %s", scene.numerics.t_end_s, out)
    else:
        raise ModelNotAvailableError(
            f"scene {scene.scene.name!r} needs the {model!r} model, which is not in this version of cdmelt; "
            "`cdmelt plan` shows what it would switch on")


def cmd_validate(args) -> int:
    from cdmelt.toolkit import outdir
    from cdmelt.validation.suite import run_suite

    with outdir.open_run_folder(args.out) as out:
        report = run_suite(args.suite, out, jobs=args.jobs)
        outdir.mark_complete(out)
    print(report.summary_line())
    return 0 if report.all_passed else EXIT_CHECKS_FAILED


def cmd_sweep(args) -> int:
    from cdmelt.sweep import command

    return command.run(args, show_progress=log.isEnabledFor(logging.INFO))


def _add_global_options(parser: argparse.ArgumentParser, after_command: bool) -> None:
    """``--threads``, ``--quiet``, ``--verbose`` on ``parser``.

    On a sub-command's parser (``after_command``) an option not given leaves the namespace alone
    (``argparse.SUPPRESS``), so a value given before the sub-command is kept.
    """
    def default(value):
        return argparse.SUPPRESS if after_command else value

    parser.add_argument("--threads", type=int, default=default(None), help="numba threads (default: all cores)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--quiet", action="store_true", default=default(False), help="only errors")
    g.add_argument("--verbose", action="store_true", default=default(False), help="more detail")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cdmelt", description="Melting in packed beds: reduced models (single "
                                "particle, 1D bed, 1D gasifier), the three-fluid CFD-DEM solver and the "
                                "validation report.")
    p.add_argument("--version", action="version", version=f"cdmelt {toolkit.__version__}")
    _add_global_options(p, after_command=False)
    common = argparse.ArgumentParser(add_help=False)  # the same options, accepted after the sub-command
    _add_global_options(common, after_command=True)
    sub = p.add_subparsers(dest="command", required=True)

    sp = sub.add_parser("plan", parents=[common],
                        help="show the physics a scene switches on, the model and the steps")
    sp.add_argument("scene", help="scene file (TOML)")
    sp.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scene value")
    sp.set_defaults(func=cmd_plan)

    sr = sub.add_parser("run", parents=[common], help="run a scene and write its results folder")
    sr.add_argument("scene", help="scene file (TOML)")
    sr.add_argument("--out", default=None, help="results folder (default results/<scene name>)")
    sr.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scene value")
    sr.add_argument("--model", default=None, choices=("lumped", "resolved", "bed1d", "full"),
                    help="override the planned model")
    sr.add_argument("--restart", action="store_true", help="continue from the checkpoint in --out")
    sr.set_defaults(func=cmd_run)

    sv = sub.add_parser("validate", parents=[common], help="run the validation suite and write the HTML report")
    sv.add_argument("--suite", default="quick", choices=("quick", "full"))
    sv.add_argument("--out", default="report", help="report folder (default ./report)")
    sv.add_argument("--jobs", type=int, default=None, help="parallel cases (default: cores)")
    sv.set_defaults(func=cmd_validate)

    from cdmelt.sweep.command import add_arguments as add_sweep_arguments

    sw = sub.add_parser("sweep", parents=[common], help="run a sweep of a scene's cases on Dask (cores, a scheduler, SLURM/PBS)")
    add_sweep_arguments(sw)
    sw.set_defaults(func=cmd_sweep)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.quiet and args.verbose:
        parser.error("--quiet and --verbose exclude each other")
    level = logging.ERROR if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    log.handlers[:] = [handler]
    log.setLevel(level)
    log.propagate = False
    try:
        _set_threads(args.threads)
        return args.func(args)
    except CdmeltError as exc:
        print(f"cdmelt: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except MemoryError:
        print("cdmelt: error: out of memory; shorten the run, lengthen numerics.output_interval_s or use fewer "
              "cells", file=sys.stderr)
        return EXIT_ERROR
    except OSError as exc:
        # a file-system error no module turned into a CdmeltError: still one line, naming the file
        where = f"{exc.filename!r}: " if exc.filename else ""
        print(f"cdmelt: error: {where}{exc.strerror or exc}; check the path and the free space", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("cdmelt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
