"""Rewrite certificate files in the current format, by the reader's explicit migrations, and
re-render their pages: ``python tools/migrate_certificates.py [FILE.json ...]`` (default: every
``models/*/certificate*.json``).

Each file is read by :func:`workbench.certify.check.read_certificate` (it goes by the file's
``format_version`` and migrates an older one step by step, each step validated against its frozen
schema) and written back as ``certify --out`` writes it (the JSON as ``json.dumps(indent=1)``, the
page by :func:`workbench.report.certificate.certificate_markdown` or, for a family,
:func:`workbench.report.family.family_markdown`), both or neither
(:func:`workbench.atomic_write.write_together`).  Nothing is recomputed: every number is the
file's own (``workbench certify --check FILE`` re-derives them).  A file already in the current
format is rewritten only if its page differs from a fresh render.
"""

from __future__ import annotations

import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def migrate(path: pathlib.Path) -> bool:
    """Rewrite ``path`` (and its ``.md``) in the current format; True if anything changed."""
    from workbench.atomic_write import write_together
    from workbench.certify.check import read_certificate
    from workbench.report.certificate import certificate_markdown
    from workbench.report.family import family_markdown

    obj = read_certificate(path)
    jtext = (json.dumps(obj, indent=1, allow_nan=False) + "\n").encode("utf-8")
    page = family_markdown(obj) if obj["kind"] == "family" else certificate_markdown(obj)
    mtext = page.encode("utf-8")
    mpath = path.with_suffix(".md")
    if path.read_bytes() == jtext and mpath.exists() and mpath.read_bytes() == mtext:
        return False
    write_together([(path, lambda fh: fh.write(jtext)), (mpath, lambda fh: fh.write(mtext))], "certificate")
    return True


def main(argv: list[str]) -> int:
    paths = [pathlib.Path(a) for a in argv] or sorted((ROOT / "models").glob("*/certificate*.json"))
    for p in paths:
        print(f"{p}: {'rewritten' if migrate(p) else 'current'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main(sys.argv[1:]))
