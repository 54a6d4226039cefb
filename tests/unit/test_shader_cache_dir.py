"""gpu_shading.gpu.device._shader_cache_per_vector_width: which Mesa shader cache
folder a process gets for a forced llvmpipe vector width (issue 30; the crash it
prevents is tests/gpu/test_vector_width.py's). Environment only, no adapter."""

from __future__ import annotations

import os

import pytest

from gpu_shading.gpu import device

VARS = (
    "LP_NATIVE_VECTOR_WIDTH",
    "MESA_SHADER_CACHE_DIR",
    "MESA_SHADER_CACHE_DISABLE",
    "XDG_CACHE_HOME",
)


@pytest.fixture
def env(monkeypatch, tmp_path):
    for name in VARS:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return monkeypatch


def cache_dir():
    device._shader_cache_per_vector_width()
    return os.environ.get("MESA_SHADER_CACHE_DIR")


def test_default_width_leaves_mesa_alone(env):
    assert cache_dir() is None


def test_forced_width_gets_a_folder_below_mesas_default(env, tmp_path):
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "128")
    got = cache_dir()
    assert got == str(tmp_path / "xdg" / "mesa_shader_cache" / "lp-vector-width-128")
    assert os.path.isdir(got)  # Mesa makes only the last level itself


def test_forced_width_nests_in_the_users_folder(env, tmp_path):
    env.setenv("MESA_SHADER_CACHE_DIR", str(tmp_path / "mine"))
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "256")
    assert cache_dir() == str(tmp_path / "mine" / "lp-vector-width-256")


def test_applying_twice_or_in_a_child_does_not_nest(env, tmp_path):
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "128")
    first = cache_dir()
    assert cache_dir() == first


def test_a_child_at_another_width_moves_to_its_own_folder(env, tmp_path):
    env.setenv("MESA_SHADER_CACHE_DIR", str(tmp_path / "mine"))
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "128")
    cache_dir()
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "256")
    assert cache_dir() == str(tmp_path / "mine" / "lp-vector-width-256")


def test_a_child_without_the_width_goes_back(env, tmp_path):
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "128")
    cache_dir()
    env.delenv("LP_NATIVE_VECTOR_WIDTH")
    assert cache_dir() is None  # Mesa's own default again
    env.setenv("MESA_SHADER_CACHE_DIR", str(tmp_path / "mine"))
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "128")
    cache_dir()
    env.delenv("LP_NATIVE_VECTOR_WIDTH")
    assert cache_dir() == str(tmp_path / "mine")


def test_a_disabled_cache_stays_disabled(env):
    env.setenv("MESA_SHADER_CACHE_DISABLE", "true")
    env.setenv("LP_NATIVE_VECTOR_WIDTH", "128")
    assert cache_dir() is None
