"""The package's documentation matches what it exports."""

from __future__ import annotations

import ast
import doctest
from pathlib import Path

import quadnav
from quadnav import _quadnav

STUB = Path(quadnav.__file__).with_name("_quadnav.pyi")


def stub_names():
    tree = ast.parse(STUB.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {
                n.name if isinstance(n, ast.FunctionDef) else n.target.id
                for n in node.body
                if isinstance(n, ast.FunctionDef)
                or (isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name))
            }
    return top, members


def test_the_type_stubs_cover_the_native_module():
    top, members = stub_names()
    public = {n for n in dir(_quadnav) if not n.startswith("_")} | {"__version__"}
    assert public <= top, f"missing from _quadnav.pyi: {sorted(public - top)}"
    for cls in ("Scene", "Plan", "Flight", "EnvCore"):
        native = {n for n in dir(getattr(_quadnav, cls)) if not n.startswith("_")}
        assert native <= members[cls], f"{cls}: missing {sorted(native - members[cls])}"


def test_the_package_docstring_example_runs():
    failures, tried = doctest.testmod(quadnav, verbose=False)
    assert tried > 0 and failures == 0


def test_csv_columns_are_the_output_contract():
    # the README's output contract, in order
    assert quadnav.CSV_COLUMNS[:4] == ["t", "ref_x", "ref_y", "ref_z"]
    assert quadnav.CSV_COLUMNS[20:23] == ["eta_min", "tracking_error", "cbf_h"]
    assert quadnav.CSV_COLUMNS[23:30] == ["wx", "wy", "wz", "fe_x", "fe_y", "fe_z",
                                          "ground_clearance"]
    assert len(set(quadnav.CSV_COLUMNS)) == len(quadnav.CSV_COLUMNS)
