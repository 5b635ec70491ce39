"""The ``probplan`` command: a thin dispatcher over one module per subcommand.

Each subcommand lives in its own module with ``configure(parser)`` and ``run(args) -> int``.
Only the chosen module is imported, so ``probplan ground`` never pays for torch or pybullet,
and a missing optional dependency is reported for the one command that needs it.  Every
error that is the input's fault ends here as a message and an exit code, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from probplan.errors import EXIT_INPUT_ERROR, EXIT_INTERNAL_ERROR, EXIT_OUT_OF_MEMORY, ProbplanError

COMMANDS: dict[str, tuple[str, str]] = {
    "solve": ("probplan.commands.solve", "plan for a PDDL (.pddl) or probabilistic (.json) problem"),
    "ground": ("probplan.commands.ground", "ground a problem and report atom, action, axiom counts"),
    "validate": ("probplan.commands.validate", "check a plan on the lifted PDDL semantics"),
    "simulate": ("probplan.belief.command_simulate", "attempt a plan's actions on a belief"),
    "demo": ("sim.command", "record a simulated demonstration (needs the [sim] extra)"),
    "sgn": ("grounding.command", "train and query Symbol Grounding Networks (needs [sgn])"),
    "experiment": ("probplan.experiment.command", "run the one-shot imitation experiments"),
}

EXTRAS = {
    "torch": "sgn",
    "pybullet": "sim",
    "PIL": "sim",
    "matplotlib": "plots",
    "dask": "cluster",
    "distributed": "cluster",
}


def _usage() -> str:
    lines = ["usage: probplan COMMAND [options]   (probplan COMMAND --help for its options)", ""]
    lines += [f"  {name:<11} {summary}" for name, (_, summary) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if hasattr(signal, "SIGPIPE"):  # `probplan ground --list | head` ends quietly, as Unix tools do
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0 if argv else EXIT_INPUT_ERROR
    if argv[0] == "--version":
        from importlib.metadata import version

        print(version("probplan"))
        return 0
    name = argv[0]
    if name not in COMMANDS:
        print(f"probplan: error: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    try:
        module = importlib.import_module(COMMANDS[name][0])
        parser = argparse.ArgumentParser(prog=f"probplan {name}", description=COMMANDS[name][1])
        module.configure(parser)
        try:
            args = parser.parse_args(argv[1:])
        except SystemExit as exit_:  # argparse's own code is 2; bad command lines are input errors
            return 0 if exit_.code == 0 else EXIT_INPUT_ERROR
        return int(module.run(args))
    except ProbplanError as error:
        print(error, file=sys.stderr)
        return error.exit_code
    except ModuleNotFoundError as error:
        extra = EXTRAS.get((error.name or "").split(".")[0])
        if extra is None:
            return _internal_error()
        print(
            f"probplan {name}: needs the optional package {error.name!r}; "
            f"install it with: pip install 'probplan[{extra}]'",
            file=sys.stderr,
        )
        return EXIT_INTERNAL_ERROR
    except MemoryError:
        print("probplan: out of memory", file=sys.stderr)
        return EXIT_OUT_OF_MEMORY
    except KeyboardInterrupt:
        print("probplan: interrupted", file=sys.stderr)
        return 130
    except Exception:  # a bug of ours
        return _internal_error()


def _internal_error() -> int:
    """Say that the fault is ours; keep the traceback for a bug report behind a switch."""
    import traceback  # 10 ms at start for what only a bug needs

    if os.environ.get("PROBPLAN_DEBUG"):
        traceback.print_exc()
    else:
        print(
            "probplan: internal error (a bug in probplan, not in your input); "
            "run again with PROBPLAN_DEBUG=1 for the traceback:\n  "
            + traceback.format_exc().strip().splitlines()[-1],
            file=sys.stderr,
        )
    return EXIT_INTERNAL_ERROR


if __name__ == "__main__":
    sys.exit(main())
