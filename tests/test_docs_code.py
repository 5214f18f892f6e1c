"""The documentation's code runs as written: every Python block of README.md, CONTRIBUTING.md
and docs/*.md is executed (one namespace per file, in order), and every `python -m MODULE ...`
line of their shell blocks is parsed by that module's own command line, as written: the
module's main runs until its argument parser has accepted the line, and stops there (the
training and reproduction the commands start are other tests' work). Data directories named
`real` are the real data when present; the placeholders DATA, D and DIR name the embedded
smoke world, and files a command reads are made empty beside it."""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import runpy
import shlex
import sys
from functools import cache
from pathlib import Path
from unittest import mock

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
def _help(command: str) -> tuple[str, frozenset[str]]:
    """`python -m <command> --help`, run in this process (argparse prints and exits 0): the
    help text, and the option strings of the parser that printed it (the subcommand's own for
    `module sub`). Read from the parser, not the text, which also mentions flags in prose."""
    module, *sub = command.split()
    out, options = io.StringIO(), []
    print_help = argparse.ArgumentParser.print_help

    def keep_options(self, file=None):
        options.append(frozenset(s for action in self._actions for s in action.option_strings))
        print_help(self, file)

    argv = sys.argv
    sys.argv = [module, *sub, "--help"]
    try:
        with (mock.patch.object(argparse.ArgumentParser, "print_help", keep_options),
              contextlib.redirect_stdout(out), pytest.raises(SystemExit) as stopped):
            runpy.run_module(module, run_name="__main__", alter_sys=False)
    finally:
        sys.argv = argv
    assert stopped.value.code in (0, None), f"python -m {command} --help exited {stopped.value.code}"
    assert len(options) == 1, f"python -m {command} --help printed {len(options)} parsers' help"
    return out.getvalue(), options[0]


@cache
def _has_subcommands(module: str) -> bool:
    return "{" in _help(module)[0].split("\n\n")[0]  # argparse lists subcommands as {a,b,c} in the usage line


def test_shell_commands_name_existing_modules_and_flags():
    commands = shell_commands()
    assert len(commands) > 10  # the README's stages at least
    # Whole flags: argparse would accept "--seed" as an abbreviation of "--seeds", and a
    # substring test would too, but the documentation should name the flag the reader must type.
    unknown = [(doc, command, flag) for doc, command, flags in commands for flag in flags
               if flag not in _help(command)[1]]
    assert not unknown, f"flags the commands do not accept: {unknown}"


class _Parsed(Exception):
    """Raised by the patched parse_args once a documented command line has parsed."""


PLACEHOLDER_DIRS = ("DATA", "D", "DIR", "/path/to/data")


def _as_run(words: list[str], smoke: str, files: Path) -> list[str] | None:
    """The argument list of a documented line with its placeholders made real; None for a
    line that names the real data where there is none."""
    out = []
    for word in words:
        if word in PLACEHOLDER_DIRS:
            word = smoke
        elif word == "real" and not (REPO_ROOT.parent / "shared" / "data").is_dir():
            return None
        out.append(word)
    for i, word in enumerate(out):  # files a command reads before it starts: make them exist
        if word.endswith((".tsv", ".json")) and i and out[i - 1] in ("--source", "tsv") or word.startswith("tsv:"):
            path = word.split(":", 1)[-1]
            if not Path(path).exists() and not Path(path).is_absolute():
                (files / Path(path).name).write_text("")
                out[i] = word.replace(path, str(files / Path(path).name))
    return out


def test_every_documented_command_line_parses(smoke_data_dir, tmp_path, monkeypatch):
    original = argparse.ArgumentParser.parse_args

    def parse_then_stop(self, args=None, namespace=None):
        result = original(self, args, namespace)
        raise _Parsed(result)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_then_stop)
    checked, refused = 0, []
    for name, body in blocks("bash"):
        for line in body.replace("\\\n", " ").splitlines():
            line = line.split("#", 1)[0].strip()
            if not line.startswith("python -m ") or "[" in line or "|" in line:
                continue  # usage synopses ([optional], a|b) are not command lines
            words = _as_run(shlex.split(line)[2:], str(smoke_data_dir), tmp_path)
            if words is None:
                continue
            module, *argv = words
            monkeypatch.setattr(sys, "argv", [module, *argv])
            err = io.StringIO()
            try:
                with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                    runpy.run_module(module, run_name="__main__", alter_sys=False)
            except _Parsed:
                checked += 1
                continue
            except SystemExit as stop:
                refused.append((name, line, stop.code, err.getvalue()[-300:]))
                continue
            refused.append((name, line, "returned without parsing", ""))
    assert not refused, refused
    assert checked >= 10
