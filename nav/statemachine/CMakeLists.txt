# nav/statemachine: see architecture.md. Targets are added as the module grows.
