from glintview.cli import main

raise SystemExit(main())
