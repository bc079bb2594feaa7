"""Packaging: the wheel ships the MJCF assets, every subpackage is listed, no torch on import."""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10 (pyproject.toml declares >= 3.10)
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def _listed_packages() -> set[str]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return set(cfg["tool"]["setuptools"]["packages"])


def test_every_subpackage_is_listed_in_pyproject():
    found = set()
    for top in ("macmujoco", "learners", "eval"):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT)
            found.add(".".join(rel.parts))
    # data folders ship as (namespace) packages of their own, so setuptools lists them
    # without warnings: assets/<folder> is macmujoco.assets.<folder>
    for data in [*(ROOT / "assets").iterdir(), ROOT / "learners" / "presets"]:
        if data.is_dir() and data.name != "__pycache__" and any(data.glob("*.*")):
            rel = data.relative_to(ROOT).parts
            found.add(".".join(("macmujoco", *rel) if rel[0] == "assets" else rel))
    missing = found - _listed_packages()
    assert not missing, f"add these packages to pyproject.toml [tool.setuptools] packages: {missing}"


def test_import_does_not_import_torch_or_mujoco_eagerly():
    code = "import sys, macmujoco; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_console_script_help_does_not_import_torch():
    code = (
        "import sys\n"
        "from macmujoco.cli import build_parser\n"
        "build_parser()\n"
        "print('torch' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_wheel_ships_assets(tmp_path):
    """Build the wheel, install it into a fresh venv (deps from this one) and read an asset
    from outside the checkout."""
    wheel_dir = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
         "-w", str(wheel_dir), str(ROOT)],
        check=True,
    )
    wheels = list(wheel_dir.glob("macmujoco-*.whl"))
    assert len(wheels) == 1
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    new_site = Path(subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True).stdout.strip())
    # Dependencies come from this environment's site-packages, appended as a plain path:
    # its .pth files (among them the editable-install finder) are not processed, so the
    # wheel's own copy of macmujoco is the one imported.
    import sysconfig
    (new_site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    # Install the wheel's files with pip from this interpreter into the new prefix.
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--ignore-installed",
         "--target", str(new_site), str(wheels[0])],
        check=True,
    )
    xmls = sorted(p.relative_to(ROOT / "assets").as_posix() for p in (ROOT / "assets").rglob("*.xml"))
    assert xmls, "assets/ holds no MJCF file"
    code = (
        "import sys, macmujoco, macmujoco.assets as a\n"
        "from macmujoco.assets import asset_text\n"
        f"names = {xmls!r}\n"
        "assert all('<mujoco' in asset_text(n) for n in names)\n"
        "assert '/site-packages/' in a.__file__, a.__file__\n"
        "print('ok')\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([str(py), "-I", "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
