"""``python -m brach_ocp``: the ``brach-ocp`` command line (:mod:`brach_ocp.entry`)."""

from brach_ocp.entry import run

run()
