#!/usr/bin/env bash
# The declared floors, tested: every dependency of pyproject.toml (and of its test extra) installed at its
# declared minimum (`NAME>=X` becomes `NAME==X`, read from pyproject.toml on each run so it cannot drift)
# in .venv-floors by scripts/setup.sh, then the tests below, which between them use every dependency.
# Idempotent; a re-run moves .venv-floors to the floors as pyproject.toml now declares them.
set -euo pipefail
cd "$(dirname "$0")/.."
unset PYTHONPATH  # the floors venv's own editable install, nothing else
PYTHON=${PYTHON:-python3}
VENV=.venv-floors
began=$(date +%s)

# One test (or file) per dependency it is here for; together they use every one.
FLOOR_TESTS=(
  tests/test_files.py                   # filelock (a lock across processes), matplotlib
  tests/test_dataset.py                 # h5py, numpy, torch (Dataset), mujoco/scipy/shapely/tqdm (collect)
  tests/test_validation.py              # hydra-core, omegaconf, hypothesis
  tests/test_import.py                  # opencv-python-headless
  "tests/test_training.py::test_init_from_starts_where_the_source_model_ends_and_train_fraction_counts_taps"  # lightning, mlflow
  "tests/test_crash_safety.py::test_runs_left_running_by_dead_processes_are_failed_and_live_ones_kept"  # psutil
  "tests/test_robot_arm.py::test_a_tap_reaches_its_depth_late"                     # mink
  "tests/test_envs.py::test_env_passes_gymnasium_env_checker_without_warnings"    # gymnasium
  "tests/test_follow.py::test_joblib_multirun_writes_two_child_runs_under_one_parent"  # hydra-joblib-launcher
  "tests/test_launchers.py::test_a_submitit_sweep_writes_its_jobs_as_children_of_one_parent"  # hydra-submitit-launcher
  "tests/test_objects3d.py::test_mesh_file_sphere_heights_and_normals_and_given_route"  # trimesh
)

mkdir -p "$VENV"
constraints="$PWD/$VENV/floors.txt"
"$PYTHON" - pyproject.toml > "$constraints" <<'EOF'
import re, sys, tomllib

project = tomllib.load(open(sys.argv[1], "rb"))["project"]
for req in project["dependencies"] + project["optional-dependencies"]["test"]:
    floor = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)\s*>=\s*([0-9][0-9A-Za-z.]*)(\s*,\s*<\s*[0-9][0-9A-Za-z.]*)?", req.strip())
    if floor is None:
        sys.exit(f"[floors] pyproject.toml: {req!r} is not NAME>=VERSION (optionally ,<UPPER); give every dependency one floor")
    print(f"{floor[1]}=={floor[2]}")
EOF
torch_floor=$(sed -n 's/^torch==//p' "$constraints")
echo "[floors] $(wc -l < "$constraints") floors from pyproject.toml -> $constraints"

VENV="$VENV" TORCH_VERSION="$torch_floor" PIP_CONSTRAINT="$constraints" bash scripts/setup.sh
installed=$(date +%s)

# Each dependency at exactly its floor (pip was constrained to it; this shows it did so).
"$VENV/bin/python" - "$constraints" <<'EOF'
import sys
from importlib.metadata import version
from packaging.version import Version

wrong = []
for line in open(sys.argv[1]):
    name, floor = line.strip().split("==")
    got = version(name)
    wrong += [f"{name} {got} (floor {floor})"] * (Version(Version(got).base_version) != Version(floor))
    print(f"[floors]   {name}=={got}")
if wrong:
    sys.exit("[floors] not at the declared floor: " + ", ".join(wrong))
EOF

"$VENV/bin/python" -m pytest -q -p no:cacheprovider --timeout=900 "${FLOOR_TESTS[@]}"
done_at=$(date +%s)
echo "[floors] passed at the declared floors: install $((installed - began)) s, tests $((done_at - installed)) s ($VENV)"
