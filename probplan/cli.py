"""The ``probplan`` command: a thin dispatcher over one module per subcommand.

Each subcommand lives in its own module with ``configure(parser)`` and ``run(args) -> int``.
Only the chosen module is imported, so ``probplan ground`` never pays for torch or pybullet,
and a missing optional dependency is reported for the one command that needs it.  Every
error that is the input's fault ends here as a message and an exit code, never a traceback.
With ``--json`` every exit also prints one JSON object on stdout: a command's own on
success, and for a failure its ``status``, the ``error`` message and its ``location``
(a command may add the keys its contract promises, as ``JSON_ERROR_FIELDS``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from probplan.errors import (
    EXIT_INPUT_ERROR,
    EXIT_INTERNAL_ERROR,
    EXIT_OUT_OF_MEMORY,
    EXIT_OUT_OF_TIME,
    EXIT_UNSOLVABLE,
    EXIT_UNSOLVED_INCOMPLETE,
    EXIT_UNSUPPORTED,
    InputError,
    ProbplanError,
)

COMMANDS: dict[str, tuple[str, str]] = {
    "solve": ("probplan.commands.solve", "plan for a PDDL (.pddl) or probabilistic (.json) problem"),
    "ground": ("probplan.commands.ground", "ground a problem and report atom, action, axiom counts"),
    "validate": ("probplan.commands.validate", "check a plan on the lifted PDDL semantics"),
    "simulate": ("probplan.commands.simulate", "attempt a plan's actions on a belief"),
    "demo": ("probplan_sim.command", "record a simulated demonstration (needs the [sim] extra)"),
    "sgn": ("probplan_grounding.command", "train and query Symbol Grounding Networks (needs [sgn])"),
    "experiment": ("probplan.experiment.command", "run the one-shot imitation experiments"),
}

# Native modules that print when first imported (pybullet: its build date, on stderr), and
# the commands that import them: imported beforehand with the output silenced, so that
# `probplan demo --help` prints its usage only.
NOISY_IMPORTS = {"demo": "pybullet"}

EXTRAS = {
    "torch": "sgn",
    "pybullet": "sim",
    "PIL": "sim",
    "matplotlib": "plots",
    "dask": "cluster",
    "distributed": "cluster",
}


EXIT_INTERRUPTED = 130  # what a shell reports for a process ended by Ctrl-C
_STATUS = {  # of a failure that ends here, by exit code; the outcome statuses' names
    EXIT_UNSOLVABLE: "unsolvable",
    EXIT_UNSOLVED_INCOMPLETE: "unsolved",  # a demonstration that missed its goal
    EXIT_OUT_OF_MEMORY: "out-of-memory",
    EXIT_OUT_OF_TIME: "timeout",
    EXIT_INPUT_ERROR: "input-error",
    EXIT_UNSUPPORTED: "unsupported",
    EXIT_INTERNAL_ERROR: "internal-error",
    EXIT_INTERRUPTED: "interrupted",
}


class _CommandLineError(InputError):
    """A bad command line, worded as argparse words it."""

    def __init__(self, prog: str, message: str) -> None:
        super().__init__(message)
        self.prog = prog

    def __str__(self) -> str:
        return f"{self.prog}: error: {self.message}"


class _ArgumentParser(argparse.ArgumentParser):
    """argparse, with a bad command line raised as an input error instead of exit 2."""

    def error(self, message: str):  # type: ignore[override]
        self.print_usage(sys.stderr)
        raise _CommandLineError(self.prog, message)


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
        import probplan

        print(probplan.__version__)
        return 0
    name = argv[0]
    if name not in COMMANDS:
        print(f"probplan: error: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    module = None
    as_json = "--json" in argv[1:]  # until the command line is read
    try:
        if name in NOISY_IMPORTS:
            _import_silently(NOISY_IMPORTS[name])
        module = importlib.import_module(COMMANDS[name][0])
        parser = _ArgumentParser(prog=f"probplan {name}", description=COMMANDS[name][1])
        module.configure(parser)
        try:
            args = parser.parse_args(argv[1:])
        except SystemExit as exit_:  # --help, --version
            return 0 if exit_.code in (0, None) else EXIT_INPUT_ERROR
        as_json = bool(getattr(args, "json", False))
        return int(module.run(args))
    except ProbplanError as error:
        print(error, file=sys.stderr)
        return _failed(error.exit_code, error.message, error, as_json, module)
    except ModuleNotFoundError as error:
        extra = EXTRAS.get((error.name or "").split(".")[0])
        if extra is None:
            return _failed(EXIT_INTERNAL_ERROR, _internal_error(), None, as_json, module)
        message = (
            f"probplan {name}: needs the optional package {error.name!r}; "
            f"install it with: pip install 'probplan[{extra}]'"
        )
        print(message, file=sys.stderr)
        return _failed(EXIT_INTERNAL_ERROR, message, None, as_json, module)
    except MemoryError:
        print("probplan: out of memory", file=sys.stderr)
        return _failed(EXIT_OUT_OF_MEMORY, "out of memory", None, as_json, module)
    except KeyboardInterrupt:
        print("probplan: interrupted", file=sys.stderr)
        return _failed(EXIT_INTERRUPTED, "interrupted", None, as_json, module)
    except Exception:  # a bug of ours
        return _failed(EXIT_INTERNAL_ERROR, _internal_error(), None, as_json, module)


def _import_silently(name: str) -> None:
    """Import a module with file descriptors 1 and 2 on /dev/null (what native code prints
    bypasses sys.stdout); nothing if it is not installed, the command then says so."""
    import importlib.util

    if name in sys.modules or importlib.util.find_spec(name) is None:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = os.dup(1), os.dup(2)
    except OSError:  # stdout or stderr closed: nothing to keep clean
        importlib.import_module(name)
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        importlib.import_module(name)
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


def _failed(code: int, message: str, error: ProbplanError | None, as_json: bool, module) -> int:
    """The exit code of a failure; with ``--json`` its object on stdout too."""
    if as_json:
        import json

        from probplan.commands.report import location_json

        out = {"status": _STATUS.get(code, "error"), **getattr(module, "JSON_ERROR_FIELDS", {})}
        out["error"] = message
        out["location"] = location_json(error.location if error is not None else None)
        print(json.dumps(out), flush=True)
    return code


def _internal_error() -> str:
    """Say that the fault is ours; keep the traceback for a bug report behind a switch."""
    import traceback  # 10 ms at start for what only a bug needs

    last = traceback.format_exc().strip().splitlines()[-1]
    if os.environ.get("PROBPLAN_DEBUG"):
        traceback.print_exc()
    else:
        print(
            "probplan: internal error (a bug in probplan, not in your input); "
            "run again with PROBPLAN_DEBUG=1 for the traceback:\n  " + last,
            file=sys.stderr,
        )
    return f"internal error (a bug in probplan): {last}"


if __name__ == "__main__":
    sys.exit(main())
