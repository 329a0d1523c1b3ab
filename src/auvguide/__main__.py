"""``python -m auvguide`` runs the command-line interface."""

from auvguide.cli.main import main

raise SystemExit(main())
