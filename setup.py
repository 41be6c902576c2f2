"""setuptools hook: ship the repository's top-level ``conf/`` inside the package as ``touchlab.conf``.

pyproject.toml maps ``touchlab.conf`` to ``conf/`` (package-dir) and lists its YAML as package data;
this file only adds that package and its config groups to the packages found under ``src/``
(touchlab and the ``hydra_plugins`` namespace of its sweeper), which pyproject.toml's
``packages.find`` cannot combine with a mapped folder.
"""
from setuptools import find_namespace_packages, setup

CONF_PACKAGES = ["touchlab.conf", *(f"touchlab.conf.{group}" for group in find_namespace_packages("conf"))]

setup(packages=[*find_namespace_packages("src", include=["touchlab*", "hydra_plugins*"]), *CONF_PACKAGES])
