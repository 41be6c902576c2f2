"""Datasets made from others: one training set from several collected ones (different depths, objects,
tilts), their taps concatenated; and the first N taps of one (``first_taps``: a labelled budget).

``touchlab train`` reads one file; a model meant to cover what following meets (shallow and deep
contacts, a compliant object) is trained on the union of collections made at each setting:

    python -m touchlab.dataset_union OUT.h5 depth_2.0.h5 depth_5.0.h5 brick_5.h5

The union keeps every label column (``depth_mm`` and ``object`` say where each tap came from) and
records its sources in the ``union_of`` attribute; it is written under a temporary name and renamed,
so a killed merge leaves no partial file.
"""
from __future__ import annotations

import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from touchlab.dataset import LABEL_COLUMNS, DatasetWriter, open_dataset
from touchlab.errors import TouchlabError


def union(sources: Sequence[str | Path], out: str | Path) -> Path:
    """Concatenate the taps of ``sources`` (same frames and image shape) into ``out``; returns ``out``."""
    sources = [Path(p) for p in sources]
    out = Path(out)
    if len(sources) < 2:
        raise TouchlabError(f"a union needs at least two datasets, got {len(sources)}; train on the one directly")
    if out.exists():
        raise TouchlabError(f"{out} exists; remove it or choose another name for the union")
    shapes, total = set(), 0
    for path in sources:
        with open_dataset(path) as data:
            shapes.add((data.frames, data.image_shape))
            total += len(data)
            attrs = dict(data.attrs)
    if len(shapes) > 1:
        raise TouchlabError(f"datasets {', '.join(map(str, sources))} differ in frames or image shape "
                            f"({sorted(shapes)}); collect them with the same sensor and frames_kept")
    (frames, image_shape), = shapes
    attrs = {k: v for k, v in attrs.items() if k not in ("touchlab_version", "planned_taps")}
    attrs["union_of"] = json.dumps([str(p) for p in sources])
    partial = out.with_name(f".{out.name}.union")
    try:
        with DatasetWriter(partial, image_shape, frames, total, attrs, lock_path=out) as writer:
            for path in sources:
                with open_dataset(path) as data:
                    for tap in range(len(data)):
                        writer.write_tap(data.load_images([tap])[0],
                                         {name: data.labels[name][tap] for name in LABEL_COLUMNS})
        os.replace(partial, out)
    finally:
        partial.unlink(missing_ok=True)
    return out


def first_taps(source: str | Path, taps: int, out: str | Path) -> Path:
    """The first ``taps`` taps of ``source`` with all its label columns and attributes, written to ``out``
    (under a temporary name, renamed when complete); the same ``out`` of the same request is kept."""
    source, out = Path(source), Path(out)
    with open_dataset(source) as data:
        if not 1 <= taps <= len(data):
            raise TouchlabError(f"taps={taps} must lie in 1..{len(data)}, the taps of {source}")
        attrs = {k: v for k, v in data.attrs.items() if k not in ("touchlab_version", "planned_taps")}
        attrs["first_taps_of"] = json.dumps({"source": str(source), "taps": taps})
        kinds = {name: column.dtype if column.dtype.kind in "fiub" else LABEL_COLUMNS["object"]
                 for name, column in data.labels.items()}
        partial = out.with_name(f".{out.name}.subset")
        try:
            with DatasetWriter(partial, data.images.shape[2:], data.frames, taps, attrs, label_columns=kinds,
                               lock_path=out) as writer:
                for tap in range(taps):
                    writer.write_tap(data.load_images([tap])[0], {n: data.labels[n][tap] for n in kinds})
            os.replace(partial, out)
        finally:
            partial.unlink(missing_ok=True)
    return out


def main(argv: Sequence[str] | None = None) -> None:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 3:
        raise SystemExit("usage: python -m touchlab.dataset_union OUT.h5 A.h5 B.h5 [...]")
    path = union(args[1:], args[0])
    with open_dataset(path) as data:
        print(f"[touchlab dataset_union] {len(data)} taps from {len(args) - 1} datasets -> {path}")


if __name__ == "__main__":
    main()
