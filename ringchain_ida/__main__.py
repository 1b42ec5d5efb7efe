"""python -m ringchain_ida -> the command line (ringchain_ida.runner.cli)."""

from .runner.cli import main

raise SystemExit(main())
