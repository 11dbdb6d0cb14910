"""``python -m armlab`` is the ``armlab`` command."""

from armlab.app import main

raise SystemExit(main())
