import logging
import os
import subprocess
import sys

import pytest

from infantroll.render import RenderError, check_gl, gl, gl_error_message, render_episode

from .conftest import zero_policy


@pytest.fixture
def fresh_check(monkeypatch):
    """Forget the cached backend before and after a test that fakes GL failures."""
    check_gl.cache_clear()
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    yield
    check_gl.cache_clear()


def _fake(monkeypatch, *, in_process=None, works=(), imported=True):
    monkeypatch.setattr(gl, "_mujoco_imported", lambda: imported)
    monkeypatch.setattr(gl, "_probe_in_process", lambda: in_process)
    monkeypatch.setattr(gl, "active_backend", lambda: "egl")
    monkeypatch.setattr(gl, "probe_backend",
                        lambda b: None if b in works else f"no {b} here")


def test_this_machine_renders():
    assert check_gl() in ("egl", "osmesa", "glfw")


def test_no_backend_gives_one_line_naming_mujoco_gl_and_packages(monkeypatch, fresh_check):
    _fake(monkeypatch, in_process="EGL device not found")
    with pytest.raises(RenderError) as info:
        check_gl()
    message = str(info.value)
    assert "\n" not in message
    for part in ("MUJOCO_GL=egl", "MUJOCO_GL=osmesa", "EGL device not found",
                 "libegl1 libegl-mesa0", "libosmesa6"):
        assert part in message
    assert isinstance(info.value, RuntimeError)


def test_a_working_backend_that_cannot_be_switched_to_is_named(monkeypatch, fresh_check):
    _fake(monkeypatch, in_process="no EGL", works=("osmesa",))
    with pytest.raises(RenderError, match="rerun with MUJOCO_GL=osmesa"):
        check_gl()


def test_before_mujoco_is_imported_egl_falls_back_to_osmesa(monkeypatch, fresh_check, caplog):
    monkeypatch.setenv("MUJOCO_GL", "egl")
    _fake(monkeypatch, imported=False, works=("osmesa",))
    with caplog.at_level(logging.WARNING, logger=gl.__name__):
        assert check_gl() == "osmesa"
    assert os.environ["MUJOCO_GL"] == "osmesa" == os.environ["PYOPENGL_PLATFORM"]
    assert "falling back to MUJOCO_GL=osmesa" in caplog.text


def test_before_mujoco_is_imported_nothing_works(monkeypatch, fresh_check):
    monkeypatch.setenv("MUJOCO_GL", "egl")
    _fake(monkeypatch, imported=False)
    with pytest.raises(RenderError, match="apt-get install libosmesa6"):
        check_gl()


def test_rendering_with_no_backend_raises_render_error(monkeypatch, fresh_check, tmp_path):
    from infantroll.env import RollEnv

    _fake(monkeypatch, in_process="no EGL")
    with pytest.raises(RenderError, match="MUJOCO_GL"):
        render_episode(RollEnv(max_steps=2), zero_policy, 1000, tmp_path)


def test_a_missing_library_is_named_instead_of_the_traceback(monkeypatch):
    monkeypatch.setattr(gl.ctypes.util, "find_library", lambda name: None)
    assert gl._failure_reason("osmesa", "AttributeError: 'NoneType' ...") == (
        "libOSMesa not found")
    assert "MUJOCO_GL=osmesa failed (libOSMesa not found)" in gl_error_message(
        {"osmesa": "libOSMesa not found"})


def test_real_probe_reports_a_bad_backend():
    assert "bogus" in gl.probe_backend("bogus")


def test_a_fresh_process_falls_back_from_a_broken_backend():
    code = "import infantroll.render as r, sys; print(r.check_gl(), 'mujoco' in sys.modules)"
    env = {**os.environ, "MUJOCO_GL": "bogus"}
    env.pop("PYOPENGL_PLATFORM", None)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() in (["egl", "False"], ["osmesa", "False"])
    assert "falling back" in proc.stderr
