"""docs/cli.md is what tools/make_cli_doc.py makes from the parsers: an option added
without regenerating the document fails here."""

from __future__ import annotations

import argparse
import difflib
import importlib.util
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.cpu


def make_cli_doc() -> object:
    spec = importlib.util.spec_from_file_location("make_cli_doc", ROOT / "tools" /
                                                  "make_cli_doc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_docs_cli_md_is_generated_from_the_parsers() -> None:
    tool = make_cli_doc()
    wanted = tool.render()
    doc = ROOT / "docs" / "cli.md"
    have = doc.read_text(encoding="utf-8") if doc.is_file() else ""
    if have != wanted:
        diff = "".join(list(difflib.unified_diff(
            have.splitlines(keepends=True), wanted.splitlines(keepends=True),
            "docs/cli.md", "from the parsers", n=1))[:40])
        raise AssertionError(f"docs/cli.md is out of date: run '{tool.REGENERATE}' "
                             f"(it regenerates the file from the parsers)\n{diff}")


def test_every_command_and_option_is_in_it(monkeypatch: object) -> None:
    tool = make_cli_doc()
    text = tool.render()
    from vkengine.commands import cli

    assert "## `vkengine`" in text and "## `generator`" in text
    for name, module in cli.SUBCOMMANDS.items():
        if importlib.util.find_spec(module) is not None:
            assert f"## `vkengine {name}`" in text, name
    for title, parser in tool._commands():
        for action in parser._actions:
            for flag in action.option_strings:
                if flag not in ("-h", "--help"):
                    assert flag in text, (title, flag)
    # The seed: an option added to a parser (not to the document) is found missing.
    real = cli.build_parser

    def with_dummy() -> argparse.ArgumentParser:
        p = real()
        p.add_argument("--dummy-option-for-the-doc-test", help="not documented")
        return p

    monkeypatch.setattr(cli, "build_parser", with_dummy)
    assert "--dummy-option-for-the-doc-test" in tool.render() != text


def test_the_check_mode_names_the_command_to_run(tmp_path: Path, monkeypatch: object,
                                                 capsys: object) -> None:
    tool = make_cli_doc()
    monkeypatch.setattr(tool, "DOC", tmp_path / "docs" / "cli.md")
    monkeypatch.setattr(tool, "ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "cli.md").write_text("stale\n")
    assert tool.main(["--check"]) == 1
    assert capsys.readouterr().err == ("docs/cli.md is out of date: run "
                                       "'.venv/bin/python tools/make_cli_doc.py'\n")
    assert tool.main([]) == 0 and tool.main(["--check"]) == 0
