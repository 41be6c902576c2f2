"""The plugin system: build(), clear errors for bad options, entry-point discovery, broken plugins."""
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from conftest import TOUCHLAB, cli_env
from touchlab.config import check_group_choices, compose
from touchlab.errors import TouchlabError
from touchlab.plugins import available_options, build, load_plugins, register_config_dir


def test_build_checks_the_type():
    cfg = OmegaConf.create({"_target_": "collections.OrderedDict", "name": "od"})
    with pytest.raises(TouchlabError, match=r"od built a OrderedDict, which is not a int"):
        build(cfg, int, kind="thing")


def test_build_names_the_option_when_the_constructor_fails():
    cfg = OmegaConf.create({"_target_": "fractions.Fraction", "name": "frac", "numerator": "x/y"})
    with pytest.raises(TouchlabError, match=r"could not build thing=frac"):
        build(cfg, object, kind="thing")


def test_unknown_option_lists_valid_options():
    with pytest.raises(TouchlabError) as err:
        check_group_choices(["object=nonesuch"])
    message = str(err.value)
    assert "object='nonesuch'" in message
    for option in ["disk", "clover", "spiral", "banana"]:
        assert option in message


def test_cli_unknown_option_is_one_clear_error(outputs):
    proc = subprocess.run([TOUCHLAB, "show", "object=nonesuch"], capture_output=True, text=True,
                          env=cli_env(outputs), timeout=120)
    assert proc.returncode == 2
    assert "object='nonesuch' is not an available option" in proc.stderr
    assert "disk" in proc.stderr and "Traceback" not in proc.stderr


def test_register_config_dir_adds_composable_options(tmp_path):
    (tmp_path / "object").mkdir()
    (tmp_path / "object" / "tiny_disk.yaml").write_text(
        "_target_: touchlab.object.disk.Disk\nname: tiny_disk\ndiameter_mm: 20.0\nheight_mm: 5.0\n")
    assert register_config_dir(tmp_path) == ["object/tiny_disk"]
    assert "tiny_disk" in available_options("object")
    cfg = compose("show", ["object=tiny_disk"])
    assert cfg.object.diameter_mm == 20.0


def _fake_distribution(site: Path, name: str, entry: str, module_source: str) -> None:
    """A minimal installed distribution with a touchlab.plugins entry point (no pip needed)."""
    module = entry.split(":")[0]
    (site / f"{module}.py").write_text(textwrap.dedent(module_source))
    info = site / f"{name}-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text(f"[touchlab.plugins]\n{name} = {entry}\n")


def test_broken_plugin_is_reported_by_name_and_skipped(tmp_path, monkeypatch):
    _fake_distribution(tmp_path, "brokenplug", "brokenplug_mod:register",
                       "def register():\n    raise ImportError('needs libfoo')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.warns(RuntimeWarning, match=r"plugin 'brokenplug'.*skipped.*needs libfoo"):
        statuses = load_plugins(reload=True)
    broken = [s for s in statuses if s.name == "brokenplug"]
    assert len(broken) == 1 and not broken[0].ok
    assert any(s.ok for s in statuses if s.name == "example"), "the good plugin still loads"
    monkeypatch.undo()
    load_plugins(reload=True)


def test_example_plugin_options_are_listed(outputs):
    proc = subprocess.run([TOUCHLAB, "plugins"], capture_output=True, text=True,
                          env=cli_env(outputs), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "example" in proc.stdout and "ok" in proc.stdout
    object_line = next(line for line in proc.stdout.splitlines() if line.strip().startswith("object"))
    for option in ["disk", "teardrop", "clover", "volute", "spiral", "brick", "banana", "rounded_square"]:
        assert option in object_line
    sensor_line = next(line for line in proc.stdout.splitlines() if line.strip().startswith("sensor"))
    assert "tactip_sim" in sensor_line and "tactip_331" in sensor_line


def test_example_plugin_object_and_sensor_variant_build():
    from touchlab.plugins import build_kind
    from touchlab.rig import build_rig

    cfg = compose("collect", ["object=rounded_square", "sensor=tactip_331"])
    square = build_kind("object", cfg.object)
    # perimeter of an 80 mm square with 10 mm corner radii: 4·(80 − 20) + 2π·10 mm
    assert abs(square.contour.length * 1e3 - (240 + 20 * 3.141592653589793)) < 0.2
    with build_rig(cfg) as rig:
        assert rig.sensor.pin_count == 331
        assert rig.sensor.read().shape == (128, 128)
