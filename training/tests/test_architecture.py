"""ARCHITECTURE.md's trainer layers hold: read from its table, checked against the import graph of
gdp_train (module-level and function-level imports alike)."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "training/gdp_train"


def module_names() -> dict[str, Path]:
    """{"corpus.teacher": path, ...} for every module of the package (packages' __init__ left out)."""
    return {
        ".".join(p.relative_to(PACKAGE).with_suffix("").parts): p
        for p in PACKAGE.rglob("*.py")
        if p.name != "__init__.py"
    }


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """The package modules `name` imports anywhere in its file."""
    package = name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            elif (node.module or "").startswith("gdp_train"):
                target = node.module.removeprefix("gdp_train").lstrip(".")
            else:
                continue
            for alias in node.names:
                child = f"{target}.{alias.name}" if target else alias.name
                found.add(child if child in known else target)
        elif isinstance(node, ast.Import):
            found |= {a.name.removeprefix("gdp_train.") for a in node.names if a.name.startswith("gdp_train.")}
    return {m for m in found if m in known and m != name}


def layers() -> tuple[dict[str, str], dict[str, set[str]]]:
    """(module pattern -> layer, layer -> layers it may import) from the trainer layer table."""
    text = (ROOT / "ARCHITECTURE.md").read_text()
    table = text[text.index("| trainer layer |") :].split("\n\n")[0].splitlines()[2:]
    patterns, allowed = {}, {}
    for row in table:
        layer, modules, may = (c.strip() for c in row.strip("|").split("|"))
        for m in re.findall(r"`([^`]+)`", modules):
            patterns[m] = layer
        allowed[layer] = set() if may == "—" else {x.strip() for x in may.split(",")}
    return patterns, allowed


def layer_of(module: str, patterns: dict[str, str]) -> str | None:
    path = module.replace(".", "/")
    hits = [layer for p, layer in patterns.items() if p == path or (p.endswith("/*") and path.startswith(p[:-1]))]
    return hits[0] if len(hits) == 1 else None


def test_every_module_sits_in_exactly_one_layer():
    patterns, allowed = layers()
    assert set(patterns.values()) == set(allowed) and len(allowed) >= 4
    unplaced = [m for m in module_names() if layer_of(m, patterns) is None]
    assert not unplaced, f"modules missing from (or twice in) ARCHITECTURE.md's trainer layers: {unplaced}"


def test_imports_go_down_the_layers_only():
    patterns, allowed = layers()
    modules = module_names()
    wrong = []
    for name, path in modules.items():
        mine = layer_of(name, patterns)
        for dep in imports_of(name, path, set(modules)):
            theirs = layer_of(dep, patterns)
            if theirs != mine and theirs not in allowed[mine]:
                wrong.append(f"{name} ({mine}) imports {dep} ({theirs})")
    assert not wrong, "imports ARCHITECTURE.md's trainer layers do not allow:\n" + "\n".join(wrong)


def test_no_imports_go_round_in_a_circle():
    modules = module_names()
    graph = {name: imports_of(name, path, set(modules)) for name, path in modules.items()}
    circles = []
    for start in graph:
        stack, seen = [(start, [start])], set()
        while stack:
            node, trail = stack.pop()
            for dep in graph[node]:
                if dep == start:
                    circles.append(" -> ".join(trail + [start]))
                elif dep not in seen:
                    seen.add(dep)
                    stack.append((dep, trail + [dep]))
    assert not circles, "import circles:\n" + "\n".join(sorted(set(circles)))


def test_the_graph_reader_sees_relative_absolute_and_function_level_imports(tmp_path):
    path = tmp_path / "x.py"
    path.write_text(
        "import numpy\nfrom .teacher import BILABIALS\nfrom ..lipsync import score\nimport gdp_train.model\n"
        "def f():\n    from gdp_train.corpus import layout\n"
    )
    known = {"corpus.teacher", "corpus.layout", "corpus.x", "lipsync", "model", "data"}
    assert imports_of("corpus.x", path, known) == {"corpus.teacher", "corpus.layout", "lipsync", "model"}
