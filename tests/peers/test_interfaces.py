"""The ROS 2 interface package (msg/, package.xml) checked with ROS's own tools.

Tools (Debian bookworm packages): rosidl-tools + python3-rosidl + python3-empy
(`rosidl translate --to idl`, rosidl_adapter, rosidl_parser), python3-catkin-pkg
(package.xml validation, REP-149 format 3), python3-ament-xmllint (schema check).
A missing tool fails the test with the package to install; nothing is skipped.
"""

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MSG_FILES = sorted((REPO / "msg").glob("*.msg"))


def require_tool(command, package):
    path = shutil.which(command)
    if path is None:
        pytest.fail(f"`{command}` not found: apt-get install {package}")
    return path


def require_module(name, package):
    try:
        return __import__(name, fromlist=["_"])
    except ImportError:
        pytest.fail(f"Python module {name} not found: apt-get install {package} "
                    "(and use a venv with --system-site-packages)")


def test_there_are_five_interfaces():
    assert [p.name for p in MSG_FILES] == [
        "GearFault.msg", "GearFaultFeatures.msg", "GearSpectrum.msg", "GearboxState.msg",
        "VibrationBatch.msg"]


def test_rosidl_translates_every_msg_to_idl(tmp_path):
    rosidl = require_tool("rosidl", "rosidl-tools python3-rosidl python3-empy")
    work = tmp_path / "gearbox_sim"
    shutil.copytree(REPO / "msg", work / "msg")
    result = subprocess.run(
        [rosidl, "translate", "-o", str(tmp_path / "idl"), "--to", "idl", "gearbox_sim"]
        + [f"msg/{p.name}" for p in MSG_FILES],
        cwd=work, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    adapter = require_module("rosidl_adapter.parser", "python3-rosidl")
    idl_parser = require_module("rosidl_parser.parser", "python3-rosidl")
    definition = require_module("rosidl_parser.definition", "python3-rosidl")
    for msg in MSG_FILES:
        idl = tmp_path / "idl" / "msg" / msg.with_suffix(".idl").name
        assert idl.exists(), f"{idl} not written"
        spec = adapter.parse_message_string("gearbox_sim", msg.stem, msg.read_text())
        locator = definition.IdlLocator(tmp_path / "idl", Path("msg") / idl.name)
        content = idl_parser.parse_idl_file(locator)
        messages = content.content.get_elements_of_type(definition.Message)
        assert len(messages) == 1
        members = [m.name for m in messages[0].structure.members]
        assert members == [f.name for f in spec.fields], msg.name


def test_catkin_pkg_validates_package_xml():
    package = require_module("catkin_pkg.package", "python3-catkin-pkg")
    parsed = package.parse_package(str(REPO / "package.xml"))
    parsed.validate()
    assert parsed.name == "gearbox_sim"
    assert parsed.package_format == 3
    assert "rosidl_default_generators" in [d.name for d in parsed.buildtool_depends]
    assert "rosidl_default_runtime" in [d.name for d in parsed.exec_depends]
    assert "std_msgs" in [d.name for d in parsed.build_depends]
    assert [g.name for g in parsed.member_of_groups] == ["rosidl_interface_packages"]
    assert [str(lic) for lic in parsed.licenses] == ["Apache-2.0"]


def test_ament_xmllint_accepts_package_xml():
    xmllint = require_tool("ament_xmllint", "python3-ament-xmllint")
    result = subprocess.run([xmllint, str(REPO / "package.xml")],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_cmakelists_generates_every_msg():
    text = (REPO / "CMakeLists.txt").read_text()
    assert "rosidl_generate_interfaces(${PROJECT_NAME}" in text
    for msg in MSG_FILES:
        assert f'"msg/{msg.name}"' in text
    assert "DEPENDENCIES std_msgs" in text
