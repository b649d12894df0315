"""Serving sessions: one shared sandbox, or one per browser (classroom)."""
