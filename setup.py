"""Builds the compiled rollout engine; all metadata lives in pyproject.toml.

This file exists only because the C library's include and link paths come from the
installed ``mujoco`` wheel, which a static pyproject table cannot name. The extension is
optional: if it fails to build, eea installs and runs on its NumPy engine.
"""

from pathlib import Path

from setuptools import Extension, setup


def _mujoco_paths() -> tuple[str, str]:
    import mujoco

    root = Path(mujoco.__file__).parent
    lib = sorted(root.glob("libmujoco.so*")) or sorted(root.glob("libmujoco*.dylib"))
    if not lib:
        raise RuntimeError("libmujoco not found in the mujoco wheel")
    return str(root / "include"), str(lib[0])


def _extensions() -> list[Extension]:
    try:
        include, lib = _mujoco_paths()
    except Exception as err:  # noqa: BLE001 - any failure means: no compiled engine
        print(f"eea: not building the compiled engine: {err}")
        return []
    return [
        Extension(
            "eea.rollout._fastloop",
            sources=["src/eea/rollout/_fastloop.c"],
            depends=["src/eea/rollout/_lengths.h"],
            include_dirs=[include],
            extra_compile_args=["-O2", "-std=c11", "-ffp-contract=off", "-fno-fast-math"],
            extra_link_args=[lib, "-lpthread", "-lm", "-Wl,-rpath,$ORIGIN/../../mujoco"],
            optional=True,
        )
    ]


setup(ext_modules=_extensions())
