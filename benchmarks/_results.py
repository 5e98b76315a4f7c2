"""What the benchmark scripts share: writing their JSON results whole (a temporary file, then renamed), and their
tables into the docs between markers."""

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


def write_sections(doc: Path, sections: dict) -> None:
    """Put each text of ``sections`` between the markers ``<!-- NAME -->`` and ``<!-- /NAME -->`` of the file ``doc``
    (its key is NAME), and say so."""
    doc = Path(doc)
    text = doc.read_text()
    for name, body in sections.items():
        start, end = f"<!-- {name} -->", f"<!-- /{name} -->"
        a, b = text.index(start) + len(start), text.index(end)
        text = text[:a] + "\n" + body + "\n" + text[b:]
    doc.write_text(text)
    print(f"wrote {doc}")
