"""Scenarios: the typed schema, strict YAML loading, overrides, Drake config checks, the recorded YAML."""
