"""The live sandbox: simulation loop, view, gizmos, status, play state, field cache."""
