"""``touchlab convert-model OLD.pt [NEW.pt]``: rewrite a model file that needs unpickling in the safe format.

This is the only place touchlab unpickles a file (``torch.load(weights_only=False)``), which can run
any code the file carries: convert only files you trust (ones your own ``touchlab train`` wrote).
The new file holds the same config and weights as tensors and plain containers, which
:func:`touchlab.model.store.load_model` reads with ``weights_only=True``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import torch

from touchlab.errors import TouchlabError
from touchlab.files import atomic_open
from touchlab.model.store import FORMAT, model_payload, read_payload

USAGE = """usage: touchlab convert-model OLD.pt [NEW.pt]
  Rewrites a touchlab model file that holds pickled Python objects (an older pin_bayes model.pt) as
  tensors and a plain config, which touchlab loads without unpickling. NEW.pt defaults to OLD.pt
  (replaced atomically). It unpickles OLD.pt, which can run code stored in it: convert only files you trust."""


def convert(old: str | Path, new: str | Path | None = None) -> Path:
    """Unpickle ``old`` (trusted), write it as a format-2 file at ``new`` (default: in place); returns ``new``."""
    old = Path(old)
    new = Path(new) if new is not None else old
    if not old.is_file():
        raise TouchlabError(f"{old}: no such model file")
    try:
        payload = torch.load(old, map_location="cpu", weights_only=False)  # the one unpickling load, by design
    except Exception as exc:
        raise TouchlabError(f"{old} could not be read ({exc}); is it a touchlab model.pt?") from None
    if not isinstance(payload, dict) or "config" not in payload:
        raise TouchlabError(f"{old} is not a touchlab model file")
    config = payload["config"]
    if "object" in payload:
        converted = model_payload(payload["object"], config)
    else:
        converted = {**payload, "format": FORMAT}
    new.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(new, "wb") as fh:
        torch.save(converted, fh)
    read_payload(new)  # the result must load the safe way
    return new


def main(argv: list[str]) -> int:
    if len(argv) not in (1, 2) or argv[0] in ("-h", "--help"):
        print(USAGE)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    try:
        new = convert(*argv)
    except TouchlabError as exc:
        print(f"touchlab convert-model: error: {exc}", file=sys.stderr)
        return 2
    kind = read_payload(new)["config"].get("name", "model")
    print(f"[touchlab convert-model] unpickled {argv[0]} (trusted) and wrote {new}: the {kind} model as tensors and a "
          f"plain config (format {FORMAT}), which touchlab loads with torch.load(weights_only=True)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
