"""``python -m brach_ocp``: the ``brach-ocp`` command line."""

from brach_ocp.cli import main

raise SystemExit(main())
