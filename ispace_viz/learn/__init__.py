"""Intelligent Space behaviour learning (paper §3, SPEC §6–7).

The space traces a teacher robot, computes range scans from its map at the traced poses, fits
the PBG (eq 1–2) and VFB (eq 3–6) neuro-fuzzy guiding models by ridge least squares and replays
them in closed loop with the same tricycle and steering law. Pure numpy; no viser.
"""
