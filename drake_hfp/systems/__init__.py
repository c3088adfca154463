"""The LeafSystems of the drake_hfp diagram, one per file (docs/layout.md)."""
