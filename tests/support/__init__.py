"""Support code of the tests that the benchmarks use too (the raw viser websocket client)."""
