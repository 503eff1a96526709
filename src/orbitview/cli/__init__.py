"""The command line, which only parses and prints: `orbitview` (`main.py`, one file
headless in `headless.py`), `orbitview render` (`render_options.py` parses it into a
`DatasetConfig`, `batch.py` runs `render_dataset` and prints), the one table of both
commands' options (`schema.py`) and the types they parse with (`options.py`).

May import: every layer below.
"""
