"""The report's sections, one module per study, each rendered from that study's stored tables."""
