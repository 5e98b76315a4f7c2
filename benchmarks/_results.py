"""What the benchmark scripts share: writing their JSON results whole (a temporary file, then renamed)."""

import json
from pathlib import Path


def write_json(path: Path, doc) -> None:
    """Write ``doc`` to ``path`` as indented JSON, atomically, and say so."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=2))
    tmp.replace(path)
    print(f"wrote {path}")
