"""The README and docs/ stay true to the repository: every relative link reaches a file (and its heading, where an
anchor is given), and every `posecast ...` command shown in a code block is a real sub-command whose options,
choices, protocols and presets exist. The code's pointers into docs/ (`# protocol:` comments, docstrings, help
texts, presets) reach a page and its heading, and nothing in src/ cites a file the repository does not hold."""

from __future__ import annotations

import functools
import re
import shlex
from pathlib import Path

import pytest

from posecast.cli import COMMAND_MODULES, build_parser, command_name
from posecast.config import list_presets
from posecast.evaluation.protocols import list_protocols

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
IDS = [str(page.relative_to(ROOT)) for page in PAGES]

_FENCE = re.compile(r"^(```|~~~)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_INLINE_CODE = re.compile(r"`[^`]*`")


def _split(text: str) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """A page's prose lines and its fenced code blocks (language, lines)."""
    prose, blocks, block = [], [], None
    for line in text.splitlines():
        if _FENCE.match(line.strip()):
            if block is None:
                block = (line.strip().lstrip("`~").strip().lower(), [])
            else:
                blocks.append(block)
                block = None
        elif block is None:
            prose.append(line)
        else:
            block[1].append(line)
    return prose, blocks


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but hyphens dropped, spaces to hyphens."""
    text = _INLINE_CODE.sub(lambda m: m.group(0)[1:-1], heading)
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # a link in a heading keeps its text
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


@functools.cache
def _anchors(page: Path) -> frozenset[str]:
    seen: dict[str, int] = {}
    for line in _split(page.read_text())[0]:
        match = _HEADING.match(line)
        if match:
            slug = _slug(match.group(2))
            count = seen.get(slug, 0)
            seen[slug] = count + 1
            if count:
                seen[f"{slug}-{count}"] = 1
    return frozenset(seen)


def _links(page: Path) -> list[str]:
    prose, _ = _split(page.read_text())
    text = _INLINE_CODE.sub("code", "\n".join(prose))
    return _LINK.findall(text)


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_every_relative_link_reaches_a_file_and_its_heading(page):
    broken = []
    for target in _links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:: not ours to check
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(f"{target}: no file {file.relative_to(ROOT) if file.is_relative_to(ROOT) else file}")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(f"{target}: {file.relative_to(ROOT)} has no heading #{anchor}")
    assert not broken, f"{page.relative_to(ROOT)}:\n  " + "\n  ".join(broken)


def test_the_docs_tree_holds_the_pages_the_code_points_at():
    """`# protocol:` comments and the docs' own index name these pages; each must exist and be linked from the index."""
    names = {
        *("index", "quickstart", "datasets", "training", "scoring", "representations", "skeletons"),
        *("reports-and-viewer", "python-api", "extending", "architecture"),
        *(f"protocols/{name}" for name in ("index", "rotation", "mpjpe", "stochastic")),
        *(f"models/{name}" for name in ("index", "spl", "simlpe", "gcn", "stars", "dlow", "humanmac")),
    }
    present = {str(p.relative_to(ROOT / "docs").with_suffix("")) for p in (ROOT / "docs").rglob("*.md")}
    assert names <= present, f"missing docs pages: {sorted(names - present)}"
    targets = [(ROOT / "docs" / t.partition("#")[0]).resolve() for t in _links(ROOT / "docs" / "index.md")]
    docs = (ROOT / "docs").resolve()
    linked = {str(t.relative_to(docs).with_suffix("")) for t in targets if t.suffix == ".md" and t.is_relative_to(docs)}
    assert names - {"index"} <= linked, f"pages the index does not link: {sorted(names - {'index'} - linked)}"


# --- commands shown in code blocks ---------------------------------------------------------------------------


def _commands(page: Path) -> list[str]:
    """The `posecast ...` command lines of a page's shell code blocks (continuations joined, comments and heredoc
    bodies dropped; in a transcript block only the `$ ` lines)."""
    found = []
    for language, lines in _split(page.read_text())[1]:
        if language not in ("", "bash", "sh", "shell", "console", "text"):
            continue
        transcript = language in ("console", "text")
        joined, heredoc = [], None
        for line in lines:
            if heredoc is not None:
                heredoc = None if line.strip() == heredoc else heredoc
                continue
            if transcript:
                if not line.startswith("$ "):
                    continue
                line = line[2:]
            marker = re.search(r"<<-?\s*'?(\w+)'?", line)
            if marker:
                heredoc = marker.group(1)
            if joined and joined[-1].endswith("\\"):
                joined[-1] = joined[-1][:-1] + " " + line.strip()
            else:
                joined.append(line.strip())
        for line in joined:
            line = re.split(r"(?:^|\s)#", line, maxsplit=1)[0]
            match = re.search(r"(?:^|[\s;&|(])posecast\s+([a-z][\w-]*)(.*)$", line)
            if match:
                found.append(f"{match.group(1)}{match.group(2)}")
    return found


CASES = [(page, command) for page in PAGES for command in _commands(page)]


@functools.cache
def _parsers() -> dict:
    """Every sub-command's argparse parser, built in process (the command modules import no torch)."""
    parser = build_parser("*")
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return dict(sub.choices)


def _tokens(rest: str) -> list[str]:
    rest = rest.replace("[", " ").replace("]", " ").replace("|", " | ")
    try:
        return shlex.split(rest)
    except ValueError:  # an unbalanced quote in a sketch of a command
        return rest.split()


def _placeholder(word: str) -> bool:
    """DIR, STORE, RUN_DIR, $B, `…` and friends stand for a value."""
    return word.isupper() or "$" in word or "…" in word or "*" in word or word in ("...", "|")


def test_the_pages_show_commands():
    assert len(CASES) > 50, "the code blocks of the README and docs should show the commands"


@pytest.mark.parametrize(("page", "command"), CASES, ids=[f"{p.relative_to(ROOT)}: posecast {c}" for p, c in CASES])
def test_a_shown_command_exists_with_its_options(page, command):
    known = {command_name(module) for module in COMMAND_MODULES}
    name, _, rest = command.partition(" ")
    assert name in known, f"`posecast {name}` is not a sub-command; the CLI has {sorted(known)}"
    parser = _parsers()[name]
    options = {opt for action in parser._actions for opt in action.option_strings}
    words = _tokens(rest)
    for word in words:
        if word.startswith("--"):
            option = word.split("=", 1)[0].rstrip(",")
            assert option in options, f"posecast {name} has no option {option}; it has {sorted(options)}"
    for flag, value in zip(words, words[1:]):
        if flag == "--protocol" and not _placeholder(value):
            assert value in list_protocols(), f"--protocol {value}: not a registered protocol"
    positionals = [a for a in parser._actions if not a.option_strings]
    first = next((w for w in words if not w.startswith("-")), None)
    if positionals and positionals[0].choices and first is not None and not _placeholder(first):
        assert first in positionals[0].choices, f"posecast {name} {first}: expected one of {positionals[0].choices}"
    if name == "train" and words and "/" in words[0] and not words[0].endswith((".yaml", ".yml")):
        assert words[0] in list_presets(), f"posecast train {words[0]}: not a preset (posecast list presets)"


# --- pointers from the code into docs/ -----------------------------------------------------------------------

SOURCE = ROOT / "src" / "posecast"
_SOURCE_SUFFIXES = (".py", ".yaml", ".json", ".html", ".js")
_VENDORED = SOURCE / "viz" / "assets" / "vendor"  # three.js, as released: not ours to edit
_OUTSIDE_SPEC = re.compile(r"SPEC\s*§|SPEC\.md")
_PROTOCOL_COMMENT = re.compile(r"#:?\s*protocol:(.*)$")
_DOCS_POINTER = re.compile(r"docs/([\w./-]+?\.md)(?:#([\w-]+))?")


def _source_lines() -> list[tuple[str, int, str]]:
    found = []
    for path in sorted(SOURCE.rglob("*")):
        if path.suffix in _SOURCE_SUFFIXES and path.is_file() and not path.is_relative_to(_VENDORED):
            rel = str(path.relative_to(ROOT))
            found += [(rel, n, line) for n, line in enumerate(path.read_text().splitlines(), 1)]
    return found


def _pointer_problem(page: str, anchor: str | None) -> str | None:
    file = ROOT / "docs" / page
    if not file.exists():
        return f"docs/{page} does not exist"
    if anchor and anchor not in _anchors(file):
        return f"docs/{page} has no heading #{anchor}"
    return None


def test_the_code_cites_no_file_outside_the_repository():
    """No comment, docstring, help text or preset cites a file the repository does not hold (`SPEC §n`, `SPEC.md`):
    they point at the docs page that explains the rule."""
    cited = [f"{rel}:{n}: {line.strip()[:100]}" for rel, n, line in _source_lines() if _OUTSIDE_SPEC.search(line)]
    assert not cited, "cite the docs page that explains the rule instead:\n  " + "\n  ".join(cited)


def test_every_protocol_comment_names_a_docs_page_that_has_its_heading():
    """A `# protocol:` comment marks a deliberate oddity; the page (and anchor) it names must explain it."""
    bad = []
    for rel, n, line in _source_lines():
        match = _PROTOCOL_COMMENT.search(line)
        if not match:
            continue
        pointers = _DOCS_POINTER.findall(match.group(1))
        if not pointers:
            bad.append(f"{rel}:{n}: names no docs/<page>.md")
        bad += [f"{rel}:{n}: {why}" for page, anchor in pointers if (why := _pointer_problem(page, anchor))]
    assert not bad, "\n  ".join(["broken `# protocol:` comments:", *bad])


def test_every_docs_pointer_in_the_code_reaches_a_page_and_its_heading():
    """Docstrings, help texts and presets that say docs/<page>.md#anchor point at something that exists."""
    bad = [
        f"{rel}:{n}: {why}"
        for rel, n, line in _source_lines()
        for page, anchor in _DOCS_POINTER.findall(line)
        if (why := _pointer_problem(page, anchor))
    ]
    assert not bad, "\n  ".join(["broken docs pointers:", *bad])


# --- tests the pages name -------------------------------------------------------------------------------------

_TEST_REFERENCE = re.compile(r"`(tests/[\w/]+\.py)(?:::(\w+))?`")


def test_every_test_a_page_names_exists():
    """The pages show each "one entry" example by the test that runs it: the file and the test must exist."""
    missing = []
    for page in PAGES:
        for path, name in _TEST_REFERENCE.findall("\n".join(_split(page.read_text())[0])):
            file = ROOT / path
            if not file.is_file():
                missing.append(f"{page.relative_to(ROOT)}: {path} does not exist")
            elif name and not re.search(rf"^\s*(?:async\s+)?def {name}\(|^class {name}\b", file.read_text(), re.M):
                missing.append(f"{page.relative_to(ROOT)}: {path} has no test {name}")
    assert not missing, "\n  ".join(["tests named in the docs that are not there:", *missing])


# --- the Python API page against the code ---------------------------------------------------------------------


def _plain_signatures(module_file: Path) -> dict[str, str]:
    """``{name: "name(a, *, b=1, **kw)"}`` of a module's top-level functions, annotations dropped, read with ``ast``
    (no import: the clip functions load torch)."""
    import ast
    import copy

    found = {}
    for node in ast.parse(module_file.read_text()).body:
        if isinstance(node, ast.FunctionDef):
            args = copy.deepcopy(node.args)
            for arg in [*args.posonlyargs, *args.args, *args.kwonlyargs, args.vararg, args.kwarg]:
                if arg is not None:
                    arg.annotation = None
            found[node.name] = f"{node.name}({ast.unparse(args)})"
    return found


def test_the_python_api_page_gives_every_function_its_signature():
    """docs/python-api.md's tables hold `name(signature)` of every name of `posecast.__all__` and `posecast.api`."""
    import posecast
    import posecast.api as api

    source = ROOT / "src" / "posecast"
    signatures = _plain_signatures(source / "api.py")
    for module in ("data/datasets.py", "evaluation/clips.py"):  # what posecast.api re-exports
        signatures |= _plain_signatures(source / module)
    page = "\n".join(_split((ROOT / "docs" / "python-api.md").read_text())[0])
    assert set(posecast.__all__) <= set(api.__all__)
    missing = [signatures[name] for name in api.__all__ if f"`{signatures[name]}`" not in page]
    assert not missing, "docs/python-api.md lacks (or misstates) these signatures:\n  " + "\n  ".join(missing)
