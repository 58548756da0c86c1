from shared.cli.run import service_main

raise SystemExit(service_main("viewer"))
