"""touchlab.dataset_union: several collections become one training file with every tap and label kept."""
from __future__ import annotations

import numpy as np
import pytest

from touchlab.dataset import LABEL_COLUMNS, DatasetWriter, open_dataset
from touchlab.dataset_union import union
from touchlab.errors import TouchlabError


def write(path, taps: int, depth: float, shape=(8, 8)):  # noqa: ANN001, ANN201
    with DatasetWriter(path, shape, 3, taps, {"seed": 1}) as writer:
        for k in range(taps):
            labels = {name: 0 for name in LABEL_COLUMNS}
            labels.update(r_mm=float(k), theta_deg=-float(k), depth_mm=depth, object=f"o{depth:g}")
            writer.write_tap(np.full((3, *shape), k, dtype=np.uint8), labels)
    return path


def test_union_keeps_every_tap_in_order_with_its_labels(tmp_path):
    a, b = write(tmp_path / "a.h5", 3, 2.0), write(tmp_path / "b.h5", 2, 5.0)
    out = union([a, b], tmp_path / "ab.h5")
    with open_dataset(out) as data:
        assert len(data) == 5
        np.testing.assert_array_equal(data.column("depth_mm"), [2, 2, 2, 5, 5])
        np.testing.assert_array_equal(data.column("r_mm"), [0, 1, 2, 0, 1])
        assert list(data.labels["object"]) == ["o2", "o2", "o2", "o5", "o5"]
        assert data.load_images([4])[0].max() == 1
        assert "b.h5" in data.attrs["union_of"]
    assert not list(tmp_path.glob(".*union*"))


def test_union_refuses_mismatched_images_and_an_existing_output(tmp_path):
    a, c = write(tmp_path / "a.h5", 2, 2.0), write(tmp_path / "c.h5", 2, 2.0, shape=(4, 4))
    with pytest.raises(TouchlabError, match="image shape"):
        union([a, c], tmp_path / "ac.h5")
    with pytest.raises(TouchlabError, match="exists"):
        union([a, a], a)
    assert not (tmp_path / "ac.h5").exists()
