"""The pipeline runs one way: each stage imports only the stages to its left and the contracts
(DESIGN.md, "Packages"). The imports are read from the source with ``ast``, so a new import
against the flow fails here."""

import ast
from pathlib import Path

import melomotion

ROOT = Path(melomotion.__file__).parent
SHARED = {"errors", "limits", "_io", "_yaml", "__version__"}  # helpers every layer may use
CONTRACTS = {"robots", "performance"}  # the Score is music.score: music is upstream of all
# what each stage may import besides SHARED and CONTRACTS
ALLOWED = {
    "music": set(),
    "robots": set(),
    "performance": {"robots"},
    "analysis": {"music"},
    "gestures": {"robots"},
    "choreography": {"music", "analysis", "gestures"},
    "motion": set(),
    "drivers": {"motion"},
    "sim": {"motion"},
    "evaluate": {"music", "analysis", "motion"},
    "render": {"music", "motion", "sim", "gestures"},  # gestures: the arm model the 2D view draws
    "show": {"music", "motion", "drivers"},
    # live performance: the thesis's rules on a live stream (choreography), shows (show)
    "live": {"music", "choreography", "motion", "drivers", "show"},
    # the wiring: the mode API, batch, the studio and the command line
    "modes": {"music", "analysis", "choreography", "motion"},
}


def _imports(path: Path, root: Path = ROOT) -> set[str]:
    parts = path.relative_to(root).parts
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = list(parts[:-1])[: len(parts) - node.level]
            mod = (node.module or "").split(".") if node.module else []
            target = base + mod
            if target:
                out.add(target[0])
            else:
                out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("melomotion."):
            out.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[1] for a in node.names if a.name.startswith("melomotion."))
    return out


def test_every_stage_imports_only_what_is_upstream():
    bad = []
    for f in ROOT.rglob("*.py"):
        stage = f.relative_to(ROOT).parts[0].removesuffix(".py")
        if stage not in ALLOWED:
            continue
        extra = _imports(f) - {stage} - SHARED - CONTRACTS - ALLOWED[stage]
        if stage in ("robots", "music"):  # upstream of the contracts too
            extra |= _imports(f) & ({"performance"} - {stage})
        if extra:
            bad.append(f"{f.relative_to(ROOT)} imports {sorted(extra)}")
    assert not bad, "\n".join(bad)


def test_the_checker_sees_a_backward_import(tmp_path):
    """The import reader resolves relative imports at any depth: a module in ``drivers`` that
    imports ``choreography`` (two dots, or absolute) is seen, a sibling import is not."""
    fake = tmp_path / "drivers" / "emulators" / "x.py"
    fake.parent.mkdir(parents=True)
    fake.write_text(
        "from ...choreography.free import dance\nfrom . import base\nfrom .. import asc16\n"
        "import melomotion.show.runner\n"
    )
    assert _imports(fake, tmp_path) == {"choreography", "drivers", "show"}
