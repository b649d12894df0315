"""Pure numeric core (no viser): geometry, harmonic fields, tricycle, sliding-mode law, runs."""
