# nav/vision: see architecture.md. Targets are added as the module grows.
