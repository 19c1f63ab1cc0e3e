"""``python -m impso_ompl``: the same as the ``impso-ompl`` command (:mod:`impso_ompl.cli`)."""

from impso_ompl.cli import main

raise SystemExit(main())
