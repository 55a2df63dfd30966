"""The project's own set-up: the README's two commands and CI agree."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_opens_with_two_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)\n```", readme, flags=re.S)
    install, test = blocks[0].strip(), blocks[1].strip()
    assert "melomotion demo" in install and "pip install" in install
    assert "pytest" in test
    ci = (ROOT / ".ci" / "run").read_text()
    assert test in ci
    # the two commands come before any other section of the README
    assert readme.index(blocks[1]) < readme.index("## ")


def test_lint_is_clean():
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "src", "tests", "benchmarks", "examples", "fuzz"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_public_api_type_checks():
    """mypy over the public API (the files listed under ``[tool.mypy]``): every stage's entry
    module, the contracts and the mode API. The cache goes nowhere, so the test writes nothing."""
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", "/dev/null"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_metrics_doc_lists_every_metric_with_its_unit():
    from melomotion.evaluate import METRICS

    doc = (ROOT / "docs" / "metrics.md").read_text()
    for key, (unit, _meaning) in METRICS.items():
        assert f"| `{key}` | {unit} |" in doc, key
