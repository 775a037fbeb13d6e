"""The .pyi stub lists exactly what the compiled module exports."""

import ast
from pathlib import Path

import ddwmr._ddwmr as ext

STUB = Path(__file__).resolve().parents[1] / "python" / "ddwmr" / "_ddwmr.pyi"


def _stub_names() -> set[str]:
    tree = ast.parse(STUB.read_text())
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names - {"F64"}


def test_stub_matches_module() -> None:
    public = {n for n in dir(ext) if not n.startswith("_")} | {"__version__"}
    assert _stub_names() == public


def test_stub_methods_exist() -> None:
    tree = ast.parse(STUB.read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name in ("Simulation", "Plant"):
            cls = getattr(ext, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"

