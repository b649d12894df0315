"""The lab bench: outcome map, A/B compare, export."""
