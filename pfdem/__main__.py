from pfdem.cli import main

raise SystemExit(main())
