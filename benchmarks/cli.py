"""The ``drivebench`` command line (also ``python -m benchmarks``).

Each subcommand imports what it needs when it runs, so ``drivebench --help`` starts fast.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from benchmarks.agents import BUDGETS
from benchmarks.errors import ConfigError, DrivebenchError, UsageError, brief


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors take one line (and exit 2, as argparse's do)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _int_at_least(minimum: int, what: str) -> Callable[[str], int]:
    """An argparse ``type``: an integer >= ``minimum``, refused in one line naming ``what`` otherwise."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, an integer >= {minimum}; got {text!r}")
        return value

    parse.__name__ = what
    return parse


_COUNT = _int_at_least(1, "a count")
_SEED = _int_at_least(0, "a seed")


def _cmd_list(args: argparse.Namespace) -> int:
    from benchmarks import agents, envs, plugins

    print("Suites:")
    for suite in plugins.suites():
        print(f"  {suite.name:<22} {suite.env_prefix + '/*':<26} {suite.description}")
    print("\nEnvironments:")
    for env_id in envs.env_ids():
        print(f"  {env_id}")
    print("\nAgents:")
    for spec in agents.specs():
        kind = "learned " if spec.trainable else "scripted"
        print(f"  {spec.name:<22} {kind}  {spec.envs:<16} {spec.description}")
    return 0


def _json_object(text: str | None, flag: str, example: str) -> dict[str, Any]:
    """The JSON object a flag's value holds; :class:`UsageError` naming ``flag`` if it holds anything else."""
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise UsageError(f"{flag} must be a JSON object, e.g. {example!r}; got {brief(text)} ({exc})") from exc
    if not isinstance(value, dict):
        raise UsageError(
            f"{flag} must be a JSON object, e.g. {example!r}; got {brief(text)}, a JSON {type(value).__name__}"
        )
    return value


def _env_kwargs(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """``gymnasium.make``'s keyword arguments from ``--config`` and ``--env-kwargs``, checked; and the flags given."""
    from benchmarks.runner.suites import check_env_kwargs

    config = _json_object(args.config, "--config", '{"max_steps": 100}')
    extra = _json_object(args.env_kwargs, "--env-kwargs", '{"laps": 1}')
    if config and "config" in extra:
        raise UsageError("--config and the 'config' key of --env-kwargs both set the env config; give it once")
    if "config" in extra and not isinstance(extra["config"], dict):
        raise UsageError(f"--env-kwargs: 'config' must be a JSON object of env settings, got {brief(extra['config'])}")
    if config:
        check_env_kwargs(args.env_id, {"config": config}, "--config")
    check_env_kwargs(args.env_id, extra, "--env-kwargs")
    flags = " and ".join(flag for flag, given in (("--config", config), ("--env-kwargs", extra)) if given)
    return ({"config": config} if config else {}) | extra, flags


def _cmd_eval(args: argparse.Namespace) -> int:
    if args.video and Path(args.video).suffix.lower() not in (".gif", ".mp4"):  # before any episode runs
        from benchmarks.errors import UsageError

        raise UsageError(f"--video must end in .gif or .mp4, got {str(args.video)!r}; e.g. --video episode.gif")
    from benchmarks import agents, envs
    from benchmarks.evaluation import evaluate, summarize
    from benchmarks.runner.leaderboard import write_episodes
    from benchmarks.summary import format_summary

    env_kwargs, flags = _env_kwargs(args)
    agents.get(args.agent, args.env_id)  # an unknown agent is refused before the env is built
    try:
        probe = envs.make(args.env_id, **env_kwargs)
    except ConfigError as exc:  # a bad value in the flags' settings: say which flags
        if flags:
            raise type(exc)(f"{flags}: {exc}") from exc
        raise
    action_space = probe.action_space
    outcomes = getattr(probe.unwrapped, "OUTCOMES", None)
    probe.close()
    agent = agents.make(args.agent, args.env_id, model_dir=args.model, seed=args.seed, action_space=action_space)
    records = evaluate(args.env_id, agent, args.episodes, args.seed, env_kwargs=env_kwargs)
    summary = summarize(records, outcomes=outcomes)
    records = [{"env": args.env_id, "agent": args.agent, "seed": args.seed, **r} for r in records]
    print(format_summary(args.env_id, args.agent, args.seed, summary))
    if args.out:
        path = write_episodes(args.out, records)
        print(f"\nwrote {path}")
    if args.video:
        from benchmarks.runner.video import record

        # A fresh agent replays the first episodes of the evaluation above (same seeds).
        agent = agents.make(args.agent, args.env_id, model_dir=args.model, seed=args.seed, action_space=action_space)
        video = record(
            args.env_id,
            agent,
            args.video,
            episodes=args.video_episodes,
            seed=args.seed,
            env_kwargs=env_kwargs,
            stride=args.video_stride,
        )
        print(f"\nwrote {video['path']} ({video['frames']} frames, {args.video_episodes} episode(s))")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from benchmarks.runner.cells import limit_threads

    limit_threads()  # before anything imports torch
    from benchmarks.runner import load_suite, run_sweep

    suite = load_suite(args.suite)
    cells = suite.cells(envs=args.envs, agents=args.agents, seeds=args.seeds, episodes=args.episodes)
    result = run_sweep(
        cells,
        args.out,
        workers=args.workers,
        backend=args.backend,
        suite=suite.name,
        command=["drivebench", *sys.argv[1:]] if args.argv is None else ["drivebench", *args.argv],
        display=not args.quiet,
        plots=not args.no_plots,
        # report every finished cell of the suite in DIR, not only this invocation's
        report_cells=suite.cells(seeds=args.seeds, episodes=args.episodes, check_models=False),
        publish=args.publish,
    )
    from benchmarks.runner.leaderboard import terminal_summary

    print(terminal_summary(result.leaderboard))
    print(f"the full leaderboard, every metric with its CI: {args.out}/leaderboard.md")
    print(f"{len(result.ok)} cells run, {len(result.skipped)} already done, {len(result.failed)} failed")
    print(
        f"wrote {args.out}/episodes.csv, runs.csv, leaderboard.csv, leaderboard.md, timing.csv, manifest.json, plots/"
    )
    for cell_id, error in result.failed:
        print(f"FAILED {cell_id}: {error}  (see {args.out}/cells/{cell_id}/error.json)", file=sys.stderr)
    if result.exit_code:
        print("some cells failed; rerun the same command to retry them", file=sys.stderr)
    return result.exit_code


def _cmd_compare(args: argparse.Namespace) -> int:
    from benchmarks.runner.compare import compare, format_table, write_comparison

    rows = compare(args.dir_a, args.dir_b)
    print(format_table(rows, str(args.dir_a), str(args.dir_b)))
    if args.csv:
        print(f"\nwrote {write_comparison(args.csv, rows)}")
    return 0


def _cmd_merge(args: argparse.Namespace) -> int:
    from benchmarks.runner.merge import merge

    command = ["drivebench", "merge", *map(str, args.sources), "--out", str(args.out)]
    for flag, names in (("--envs", args.envs), ("--agents", args.agents)):
        command += [flag, *names] if names else []
    result = merge(args.out, args.sources, command=command, envs=args.envs, agents=args.agents)
    for source, kept in zip(args.sources, result["from"], strict=True):
        print(f"{source}: {kept} run rows kept")
    print(
        f"wrote {args.out}/runs.csv, leaderboard.csv, leaderboard.md, manifest.json, plots/ ({len(result['runs'])} runs)"
    )
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from benchmarks import agents

    spec = agents.get(args.agent, args.env_id)
    if not spec.trainable:
        print(f"agent {args.agent!r} is scripted: there is nothing to train", file=sys.stderr)
        return 2
    from benchmarks.agents import accepted_kwargs
    from benchmarks.progress import TqdmProgress

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with TqdmProgress() as progress:
        offered = {
            "env_id": args.env_id,
            "seed": args.seed,
            "budget": args.budget,
            "out_dir": out,
            "progress": progress,
        }
        spec.train(**accepted_kwargs(spec.train, offered))
    print(f"trained {args.agent} on {args.env_id} (seed {args.seed}, budget {args.budget}) -> {out}")
    print(f"evaluate it with: drivebench eval {args.env_id} --agent {args.agent} --model {out}")
    return 0


def _cmd_perf(args: argparse.Namespace) -> int:
    import shlex
    import time

    from benchmarks import plugins
    from benchmarks.perf import write_json

    suite = plugins.get_suite(args.suite)
    start = time.perf_counter()
    result = suite.load_perf().measure(args)
    print(result.table())
    print(f"  (took {time.perf_counter() - start:.0f} s)")
    if args.out is not None:
        argv = sys.argv[1:] if args.argv is None else args.argv
        path = write_json(args.out, result, suite.name, shlex.join(["drivebench", *argv]))
        print(f"wrote {path}")
    return 0


def _perf_parsers(perf_sub: argparse._SubParsersAction) -> None:
    """One ``drivebench perf NAME`` per registered suite with a perf module."""
    from benchmarks import plugins

    for suite in plugins.suites():
        if suite.perf is None:
            continue
        perf = suite.load_perf()
        sp = perf_sub.add_parser(suite.name, help=(perf.__doc__ or suite.name).strip().splitlines()[0])
        perf.add_arguments(sp)
        sp.add_argument(
            "--out",
            type=Path,
            default=None,
            metavar="FILE",
            help="also write the figures as JSON (read by `drivebench report`)",
        )
        sp.set_defaults(func=_cmd_perf, argv=None)


def _cmd_publish(args: argparse.Namespace) -> int:
    from benchmarks.runner.publish import main as publish_main

    return publish_main(args)


def _cmd_report(args: argparse.Namespace) -> int:
    from benchmarks.runner.report import main as report_main

    return int(report_main(list(args.report_args)))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(prog="drivebench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list env IDs and agent names")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("eval", help="evaluate an agent and print a summary")
    p.add_argument("env_id")
    p.add_argument("--agent", required=True)
    p.add_argument("--episodes", type=_COUNT, default=100)
    p.add_argument("--seed", type=_SEED, default=0)
    p.add_argument("--model", type=Path, default=None, help="model directory written by `drivebench train`")
    p.add_argument("--config", default=None, help="env config overrides as a JSON object")
    p.add_argument(
        "--env-kwargs", default=None, help="keyword arguments of gymnasium.make as a JSON object, e.g. '{\"laps\": 1}'"
    )
    p.add_argument("--out", type=Path, default=None, help="directory for episodes.csv")
    p.add_argument("--video", type=Path, default=None, metavar="PATH", help="record episodes to a .gif or .mp4")
    p.add_argument("--video-episodes", type=_COUNT, default=1, help="episodes to record with --video (default 1)")
    p.add_argument("--video-stride", type=_COUNT, default=1, help="keep every N-th frame (smaller files)")
    p.set_defaults(func=_cmd_eval)

    p = sub.add_parser("run", help="run a benchmark suite: train, evaluate, leaderboard")
    p.add_argument("--suite", default="quick", help="smoke|quick|standard|paper, or a suite .yaml path (default quick)")
    p.add_argument("--envs", nargs="+", default=None, metavar="ID", help="only these env IDs")
    p.add_argument(
        "--agents", nargs="+", default=None, metavar="NAME", help="only (or also: any registered) these agents"
    )
    p.add_argument("--seeds", type=_COUNT, default=None, metavar="N", help="seeds 0..N-1 instead of the suite's")
    p.add_argument("--episodes", type=_COUNT, default=None, metavar="N", help="evaluation episodes per cell")
    p.add_argument(
        "--workers", type=_COUNT, default=os.cpu_count() or 1, metavar="N", help="parallel cells (default: CPU count)"
    )
    p.add_argument(
        "--backend", choices=("local", "ray"), default="local", help="local process pool, or Ray (honours RAY_ADDRESS)"
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="sweep directory; rerun to resume")
    p.add_argument("--no-plots", action="store_true", help="skip plots/")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument(
        "--publish",
        action="store_true",
        help="publish each trained model into its env's `models:` directory as soon as it is trained "
        "(a rerun, here or from a fresh clone, evaluates it instead of training again)",
    )
    p.set_defaults(func=_cmd_run, argv=None)

    p = sub.add_parser("compare", help="compare two sweeps: IQMs and probability of improvement")
    p.add_argument("dir_a", type=Path, help="baseline sweep directory")
    p.add_argument("dir_b", type=Path, help="candidate sweep directory")
    p.add_argument("--csv", type=Path, default=None, help="also write the comparison as CSV")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("merge", help="merge sweeps' runs.csv (later wins per env, agent, seed) into one leaderboard")
    p.add_argument("sources", type=Path, nargs="+", help="sweep or results directories, earliest first")
    p.add_argument("--out", type=Path, required=True, help="results directory to write (may be a source)")
    p.add_argument("--envs", nargs="+", metavar="ENV", help="keep only these envs' rows of every source")
    p.add_argument("--agents", nargs="+", metavar="NAME", help="keep only these agents' rows of every source")
    p.set_defaults(func=_cmd_merge)

    p = sub.add_parser("train", help="train a learned agent into a model directory")
    p.add_argument("env_id")
    p.add_argument("--agent", required=True)
    p.add_argument("--seed", type=_SEED, default=0)
    p.add_argument("--budget", choices=BUDGETS, default="standard")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("publish", help="copy a sweep's trained models, inference-only, into a models directory")
    from benchmarks.runner.publish import add_arguments as publish_arguments

    publish_arguments(p)
    p.set_defaults(func=_cmd_publish)

    p = sub.add_parser("perf", help="time a suite's env against a baseline in the same process")
    _perf_parsers(p.add_subparsers(dest="suite", required=True))

    # Its options belong to benchmarks.runner.report: everything after `report` is forwarded.
    p = sub.add_parser("report", add_help=False, help="generate the README's and docs' tables (--check: fail on drift)")
    p.set_defaults(func=_cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``drivebench`` console script."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if args.command == "report":
        args.report_args = extra
    elif extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    if argv is not None and hasattr(args, "argv"):
        args.argv = list(argv)
    try:
        return int(args.func(args))
    except DrivebenchError as exc:  # bad input: one line, no traceback
        print(f"drivebench: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ndrivebench: interrupted; finished cells are kept, rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
