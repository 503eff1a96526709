"""The command line: `orbitview` (`main.py`), `orbitview render` (`batch.py`) and the
option parsing both share (`options.py`).

May import: every layer below.
"""
