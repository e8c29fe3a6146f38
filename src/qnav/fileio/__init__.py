"""Files in and out: :mod:`~qnav.fileio.reading` (regular files only, size limits, TOML and
YAML with one-line errors) and :mod:`~qnav.fileio.writing` (atomic writes, no silent overwrite,
outputs checked and locked before a command works)."""
