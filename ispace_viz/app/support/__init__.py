"""Gate, errors, muting, jobs, paths: helpers every feature uses (no viser at import)."""
