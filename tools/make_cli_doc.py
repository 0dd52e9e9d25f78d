"""Write docs/cli.md, every command and option of ``vkengine`` and ``generator``, from their
argparse parsers (tests/commands/test_cli_doc.py fails when the file differs from what this makes).

    .venv/bin/python tools/make_cli_doc.py            # rewrite docs/cli.md
    .venv/bin/python tools/make_cli_doc.py --check    # exit 1 if docs/cli.md is out of date

The parsers are built, never run: each module's ``build_parser()`` (``generator.cli``:
``_build_parser()``). The text is made
here from the parsers' actions, not by argparse's help formatter, so that it is the same
on every Python version and terminal width.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "cli.md"
REGENERATE = ".venv/bin/python tools/make_cli_doc.py"


def _module_parser(name: str) -> argparse.ArgumentParser | None:
    """``name``'s parser; None when the module is not there (a command still being
    written is simply not documented yet)."""
    try:
        module = importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            return None
        raise
    for builder in ("build_parser", "_build_parser"):
        if hasattr(module, builder):
            return getattr(module, builder)()
    raise RuntimeError(f"{name} has no build_parser(): every command builds its parser there")


def _commands() -> list[tuple[str, argparse.ArgumentParser]]:
    """(title, parser) of every command, in the order of the document."""
    from vkengine.commands import cli

    out = [("vkengine", cli.build_parser())]
    for name, module in cli.SUBCOMMANDS.items():
        parser = _module_parser(module)
        if parser is not None:
            out.append((f"vkengine {name}", parser))
    generator = _module_parser("generator.cli")
    out.append(("generator", generator))
    for action in generator._actions:
        if isinstance(action, argparse._SubParsersAction):
            out += [(f"generator {name}", sub) for name, sub in action.choices.items()]
    return out


def _code(text: str) -> str:
    return f"`` {text} ``" if "`" in text else f"`{text}`"


def _metavar(action: argparse.Action) -> str:
    if action.metavar is not None:
        return str(action.metavar)
    if action.choices is not None:
        return "|".join(map(str, action.choices))
    return action.dest.upper() if action.option_strings else action.dest


def _argument(action: argparse.Action) -> str:
    """The argument as it is typed: ``-o OUT, --output OUT``, ``SCENE.xml...``."""
    if not action.option_strings:
        word = _metavar(action)
        return word + ("..." if action.nargs in ("+", "*") else "")
    value = "" if action.nargs == 0 else " " + _metavar(action)
    return ", ".join(f"{flag}{value}" for flag in action.option_strings)


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    text = parser._get_formatter()._expand_help(action) if action.help else ""
    text = " ".join(text.split())
    notes = []
    if action.option_strings and action.required:
        notes.append("required")
    if not action.option_strings and action.nargs in ("?", "*"):
        notes.append("optional")
    if notes:
        text = f"({', '.join(notes)}) {text}".strip()
    return text


def _item(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    text = _help(parser, action)
    return f"- {_code(_argument(action))}" + (f": {text}" if text else "")


def _synopsis(title: str, parser: argparse.ArgumentParser) -> str:
    if parser.usage:
        usage = parser.usage.replace("%(prog)s", parser.prog)
        return "\n".join(line.strip() for line in usage.splitlines())
    words = [title]
    if any(a.option_strings and not isinstance(a, argparse._HelpAction)
           for a in parser._actions):
        words.append("[options]")
    for a in parser._actions:
        if a.option_strings and a.required:
            words.append(f"{a.option_strings[0]} {_metavar(a)}")
    for a in parser._actions:
        if a.option_strings or a.help == argparse.SUPPRESS:
            continue
        if isinstance(a, argparse._SubParsersAction):
            words.append("COMMAND ...")
            continue
        word = _argument(a)
        words.append(f"[{word}]" if a.nargs in ("?", "*") else word)
    return " ".join(words)


def _section(title: str, parser: argparse.ArgumentParser, parent_epilog: str | None) -> str:
    lines = [f"## `{title}`", ""]
    if parser.description:
        lines += [" ".join(parser.description.split()), ""]
    lines += ["```", _synopsis(title, parser), "```", ""]
    positionals = [a for a in parser._actions if not a.option_strings
                   and a.help != argparse.SUPPRESS
                   and not isinstance(a, argparse._SubParsersAction)]
    options = [a for a in parser._actions if a.option_strings
               and not isinstance(a, argparse._HelpAction) and a.help != argparse.SUPPRESS]
    subcommands = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if positionals:
        lines += ["Arguments:", ""]
        lines += [_item(parser, a) for a in positionals]
        lines.append("")
    if options:
        lines += ["Options:", ""]
        lines += [_item(parser, a) for a in options]
        lines.append("")
    for action in subcommands:
        lines += ["Commands:", ""]
        helps = {c.dest: c.help for c in action._choices_actions}
        for name in action.choices:
            lines.append(f"- [`{title} {name}`](#{_anchor(f'{title} {name}')}): "
                         f"{' '.join((helps.get(name) or '').split())}")
        lines.append("")
    if parser.epilog and parser.epilog != parent_epilog:
        lines += ["```text", parser.epilog.rstrip(), "```", ""]
    return "\n".join(lines)


def _anchor(title: str) -> str:
    """GitHub's anchor of a ``## `title` `` heading."""
    return "".join(c for c in title.lower().replace(" ", "-") if c.isalnum() or c in "-_")


def render() -> str:
    """The whole of docs/cli.md."""
    commands = _commands()
    head = [
        "# Command line",
        "",
        f"<!-- Generated by tools/make_cli_doc.py from the argparse parsers; do not edit: run "
        f"'{REGENERATE}'. -->",
        "",
        "Every command also takes `-h`/`--help`. Usage errors are one line and exit 2.",
        "",
        "Output paths, one rule everywhere: an output *file* (`vkengine -o`, `vkengine demo "
        "--output`, `vkengine compare --out`, the generator's `OUT`) must be in a folder that "
        "exists, none is made for it; an output *folder* (`vkengine batch --out DIR`, the "
        "window's `--screenshots DIR`) is made when missing, but its parent must exist "
        "(as `mkdir` without `-p`).",
        "",
    ]
    head += [f"- [`{title}`](#{_anchor(title)})" for title, _ in commands]
    head.append("")
    epilogs: dict[str, str | None] = {}
    sections = []
    for title, parser in commands:
        parent = title.rsplit(" ", 1)[0] if " " in title else None
        sections.append(_section(title, parser, epilogs.get(parent)))
        epilogs[title] = parser.epilog
    return "\n".join(head) + "\n" + "\n".join(sections).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="tools/make_cli_doc.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="exit 1 if docs/cli.md differs from the parsers, writing nothing")
    args = parser.parse_args(argv)
    text = render()
    old = DOC.read_text(encoding="utf-8") if DOC.is_file() else None
    if args.check:
        if old != text:
            print(f"{DOC.relative_to(ROOT)} is out of date: run '{REGENERATE}'",
                  file=sys.stderr)
            return 1
        return 0
    if old != text:
        DOC.write_text(text, encoding="utf-8")
        print(f"wrote {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
