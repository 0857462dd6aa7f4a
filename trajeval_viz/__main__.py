"""``python -m trajeval_viz`` is the ``trajeval-viz`` command."""

from .cli import main

raise SystemExit(main())
