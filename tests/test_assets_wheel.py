"""Assets ship inside the wheel and are found through importlib.resources (not the repo)."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

CHECK = textwrap.dedent("""
    import sys, mujoco, hapticsim
    from hapticsim.assets import asset_path
    scenes = sorted(asset_path("ar10_mjcf").glob("scene*.xml"))
    assert scenes, "no scenes packaged"
    for scene in scenes:
        model = mujoco.MjModel.from_xml_path(str(scene))
        assert model.nu > 0
    print(hapticsim.__file__, len(scenes))
""")


@pytest.fixture(scope="module")
def installed_wheel(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp / "dist"), str(REPO)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    wheel = next((tmp / "dist").glob("hapticsim-*.whl"))
    target = tmp / "site"
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                              "--target", str(target), str(wheel)],
                             capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stderr
    return target


def test_installed_wheel_finds_assets(installed_wheel, tmp_path):
    # -S: no site processing, so the editable install's path hook cannot shadow the wheel;
    # dependencies come from this interpreter's site-packages, appended after the wheel.
    site_packages = [p for p in sys.path if p.endswith("site-packages")]
    code = (f"import sys; sys.path[:0] = [{str(installed_wheel)!r}]; sys.path += {site_packages!r}\n"
            + CHECK)
    result = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True,
                            cwd=tmp_path, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(str(installed_wheel))


def test_missing_asset_error_lists_available():
    from hapticsim.assets import asset_path

    with pytest.raises(FileNotFoundError, match="available"):
        asset_path("ar10_mjcf", "no_such_scene.xml")
