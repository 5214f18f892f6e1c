"""The documentation's code runs as written: every Python block of README.md, CONTRIBUTING.md
and docs/*.md is executed (one namespace per file, in order), and every `python -m MODULE
[SUBCOMMAND] --flag` of their shell blocks names a module that exists and flags its parser
knows (each command's `--help` must list them)."""

from __future__ import annotations

import contextlib
import io
import re
import runpy
import shlex
import sys
from functools import cache

import pytest

from altr.paths import REPO_ROOT

DOCS = [REPO_ROOT / "README.md", REPO_ROOT / "CONTRIBUTING.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```(python|bash)\n(.*?)```", re.S)


def blocks(kind: str) -> list[tuple[str, str]]:
    return [(path.name, body) for path in DOCS for lang, body in BLOCK.findall(path.read_text()) if lang == kind]


@pytest.mark.parametrize("name", sorted({name for name, _ in blocks("python")}))
def test_python_blocks_run(name, smoke_data_dir, capsys):
    namespace: dict = {"__name__": "docs"}
    for _, body in (b for b in blocks("python") if b[0] == name):
        exec(compile(body, name, "exec"), namespace)  # noqa: S102 - the documentation's own code


def shell_commands() -> list[tuple[str, str, list[str]]]:
    """(doc, module plus subcommand, flags) of every `python -m` line of the shell blocks."""
    out = []
    for name, body in blocks("bash"):
        text = body.replace("\\\n", " ")
        for line in text.splitlines():
            line = line.split("#", 1)[0].strip()
            if not line.startswith("python -m "):
                continue
            words = shlex.split(line)
            module = words[2]
            sub = words[3] if len(words) > 3 and not words[3].startswith("-") and _has_subcommands(module) else ""
            flags = sorted({w.split("=", 1)[0] for w in words[3:] if w.startswith("--")})
            out.append((name, f"{module} {sub}".strip(), flags))
    return out


@cache
def _help(command: str) -> str:
    """`python -m <command> --help`, run in this process (argparse prints and exits 0)."""
    module, *sub = command.split()
    out = io.StringIO()
    argv = sys.argv
    sys.argv = [module, *sub, "--help"]
    try:
        with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as stopped:
            runpy.run_module(module, run_name="__main__", alter_sys=False)
    finally:
        sys.argv = argv
    assert stopped.value.code in (0, None), f"python -m {command} --help exited {stopped.value.code}"
    return out.getvalue()


@cache
def _has_subcommands(module: str) -> bool:
    return "{" in _help(module).split("\n\n")[0]  # argparse lists subcommands as {a,b,c} in the usage line


def test_shell_commands_name_existing_modules_and_flags():
    commands = shell_commands()
    assert len(commands) > 10  # the README's stages at least
    unknown = [(doc, command, flag) for doc, command, flags in commands for flag in flags
               if flag not in _help(command)]
    assert not unknown, f"flags the commands do not accept: {unknown}"
