"""The API reference builds from the docstrings (issue 7), with every public layer in it."""

import shutil
import subprocess
import sys


def test_api_reference_builds(tmp_path):
    layers = ("lti", "laws", "controllers", "sim", "scenarios", "campaigns", "analysis", "codegen",
              "report")  # fmt: skip
    mods = [f"adaptflight.{m}" for m in layers]
    pdoc = shutil.which("pdoc") or f"{sys.prefix}/bin/pdoc"
    res = subprocess.run([pdoc, *mods, "-o", str(tmp_path), "--docformat", "numpy"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    page = (tmp_path / "adaptflight" / "controllers.html").read_text()
    for name in ("AugmentedMRAC", "AugmentedL1", "Augmented", "AxisWise"):
        assert f'id="{name}"' in page
    assert (tmp_path / "adaptflight" / "campaigns.html").stat().st_size > 10_000
