"""`python -m orbitview` runs the command-line tool."""

from orbitview.cli.main import main

raise SystemExit(main())
