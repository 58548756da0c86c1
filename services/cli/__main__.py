from services.cli.app import main

raise SystemExit(main())
