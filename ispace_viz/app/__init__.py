"""The viser sandbox (the only package that imports viser)."""
