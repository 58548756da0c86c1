from services.launch import service_main

raise SystemExit(service_main("chain"))
