"""`python -m orbitview` runs the command-line tool."""

from orbitview.cli import main

raise SystemExit(main())
